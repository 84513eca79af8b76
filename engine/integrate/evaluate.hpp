// One evaluation of a study's model, as the sweep, the threshold search and the calibration
// all make it: resolve the parameters at a point (axis values, then overrides), build the
// model there, run it through the Integrator, pick the observables. One place, so that a
// point means the same model run in each of them.
#pragma once

#include "integrate.hpp"
#include "job_result.hpp"
#include "model.hpp"
#include "plan.hpp"
#include "registry.hpp"

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

namespace oddsweep {

struct Study;

/// A named symbol and the value it takes before the derived parameters are evaluated (see
/// ParameterResolver::resolve).
using Override = std::pair<std::string, double>;

/// What one thread needs to evaluate a study's model: its ParameterResolver (muparser state)
/// and its Integrator (SUNDIALS memory reused across runs, made at the first run).
class Evaluator {
 public:
  Evaluator(const Study& study, const ModelInfo& model);
  Evaluator(const Evaluator&) = delete;
  Evaluator& operator=(const Evaluator&) = delete;

  /// The model instance at a point. Throws the resolver's or the model's error (values
  /// outside the bounds, a model that refuses them): callers that report these themselves.
  std::unique_ptr<Model> build(std::span<const double> axis_values,
                               std::span<const Override> overrides = {});
  /// The model built at a point and run to its end (record_series: with its series). Throws
  /// as build() for the parameters; a failed run is the result's status, never an exception.
  RunResult run(std::span<const double> axis_values, std::span<const Override> overrides,
                bool record_series);
  /// One job of the plan as its stored row: the study's observables `stored` (from
  /// stored_observable_indices) picked from the model's. Never throws: parameters the
  /// resolver refuses are status invalid_parameters, a model that refuses them
  /// model_failure, each with the error's message. Adds the run's counters to `stats`.
  JobResult job(std::uint64_t index, const Plan& plan, std::span<const int> stored,
                bool record_series, SolverStats* stats = nullptr);

  /// The integrator, made on first use (the scheduler sets its abandon check).
  Integrator& integrator();
  const ModelInfo& model() const { return model_; }

 private:
  const ModelInfo& model_;
  const IntegratorSettings& settings_;
  ParameterResolver resolver_;
  std::optional<Integrator> integrator_;
};

/// The indices in the model's observable table of the study's stored observables.
std::vector<int> stored_observable_indices(const Study& study, const ModelInfo& model);

/// The part of `settings` a row records (RowSettings: what a retry may change).
RowSettings row_settings(const IntegratorSettings& settings);

/// Adds the counters of one run to a total.
void add_solver_stats(SolverStats& total, const SolverStats& run);

}  // namespace oddsweep
