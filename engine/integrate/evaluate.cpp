#include "evaluate.hpp"

#include "error.hpp"
#include "stop.hpp"
#include "study.hpp"

#include <exception>
#include <limits>

namespace oddsweep {

Evaluator::Evaluator(const Study& study, const ModelInfo& model)
    : model_(model), settings_(study.integrator), resolver_(study, model) {}

Integrator& Evaluator::integrator() {
  if (!integrator_) {
    integrator_.emplace(settings_);
    integrator_->set_abandon_check(abandon_due);  // a stop request's grace is over
  }
  return *integrator_;
}

std::unique_ptr<Model> Evaluator::build(std::span<const double> axis_values,
                                        std::span<const Override> overrides) {
  // The searches' and the calibration's evaluations, like the sweep's jobs, do not start on
  // a stop request.
  if (stop_requested()) throw Interrupted("stopped before this evaluation (SIGTERM/SIGINT)");
  return model_.create(
      ParameterValues(model_.parameters, resolver_.resolve(axis_values, overrides)));
}

RunResult Evaluator::run(std::span<const double> axis_values, std::span<const Override> overrides,
                         bool record_series) {
  const std::unique_ptr<Model> instance = build(axis_values, overrides);
  return integrator().run(*instance, model_, record_series);
}

JobResult Evaluator::job(std::uint64_t index, const Plan& plan, std::span<const int> stored,
                         bool record_series, SolverStats* stats) {
  JobResult job;
  job.index = index;
  job.settings = row_settings(settings_);
  job.observables.assign(stored.size(), std::numeric_limits<double>::quiet_NaN());
  std::vector<double> values;
  try {
    values = resolver_.resolve(plan.axis_values(index));
  } catch (const std::exception& e) {
    job.status = JobStatus::invalid_parameters;
    job.message = e.what();
    return job;
  }
  std::unique_ptr<Model> instance;
  try {
    instance = model_.create(ParameterValues(model_.parameters, std::move(values)));
  } catch (const std::exception& e) {
    job.status = JobStatus::model_failure;
    job.message = e.what();
    return job;
  }
  RunResult run = integrator().run(*instance, model_, record_series);
  job.status = run.status;
  job.message = std::move(run.message);
  job.solver_steps = run.stats.steps;
  if (stats) add_solver_stats(*stats, run.stats);
  if (job.status == JobStatus::ok) {
    for (std::size_t k = 0; k < stored.size(); ++k) {
      job.observables[k] = run.observables[static_cast<std::size_t>(stored[k])];
    }
  }
  job.series = std::move(run.series);
  job.series_times = std::move(run.series_times);
  return job;
}

std::vector<int> stored_observable_indices(const Study& study, const ModelInfo& model) {
  std::vector<int> idx;
  for (const auto& name : study.observables) idx.push_back(model.observable_index(name));
  return idx;
}

RowSettings row_settings(const IntegratorSettings& settings) {
  return {settings.rtol, settings.atol, static_cast<std::int64_t>(settings.max_steps)};
}

void add_solver_stats(SolverStats& total, const SolverStats& s) {
  total.steps += s.steps;
  total.rhs_evaluations += s.rhs_evaluations;
  total.jacobian_evaluations += s.jacobian_evaluations;
  total.linear_setups += s.linear_setups;
  total.error_test_failures += s.error_test_failures;
  total.nonlinear_failures += s.nonlinear_failures;
  total.root_evaluations += s.root_evaluations;
  total.linear_solver_seconds += s.linear_solver_seconds;
}

}  // namespace oddsweep
