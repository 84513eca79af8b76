// Calibration (calibrate.hpp): the loss over the targets, its minimisation by NLopt, and the
// fit applied to the study.
//
// One evaluation of the loss at the trial values p runs every target once. Target i's run is
// resolved like a job, with the overrides (fitted symbols = p, then the target's conditions;
// every swept axis is among the conditions, so the axis values passed to the resolver are
// placeholders that the overrides replace), built, and integrated by the Integrator with the
// study's settings. Targets run in parallel, each thread with its own ParameterResolver and
// Integrator; the residuals are stored by target index and summed in index order, so the loss,
// and with it every NLopt iterate, is bit-identical for any number of threads (a run depends
// only on its parameters: the scheduler's guarantee). The first evaluation runs on one thread
// and decides whether the runs are long enough to share (parallel_run_seconds). The four algorithms
// offered are deterministic (none draws random numbers).
//
// A run that fails, or an observable that is not finite, at a trial point ends the fit with a
// SearchError naming the target, the trial values and the run's status and message: a loss
// cannot be defined there, and an optimiser fed a made-up value would report a fit that means
// nothing. The objective keeps the exception and asks NLopt to stop (a C++ exception cannot
// cross NLopt's C code), and it is rethrown after optimize().
//
// Outcome. The fit is the best point evaluated (the point NLopt returns); the targets'
// observables there are those of the evaluation that produced it (kept, not recomputed). It is
//   converged        when NLopt stopped on xtol_rel or ftol_abs (or at its round-off limit,
//                    flagged roundoff_limited: the fit is kept, as NLopt's own documentation
//                    advises), not on max_evaluations;
//   on a bound       when a fitted value lies within xtol_rel (upper - lower) of a bound: the
//                    best fit may lie beyond it.
// Either problem is written into `message`; apply_calibration refuses such a fit.
//
// NLopt 2.7.1: an nlopt::opt is never copied (copies share internals); one is built per fit
// and owned by this function's stack frame.
#include "calibrate.hpp"

#include "error.hpp"
#include "evaluate.hpp"
#include "parallel.hpp"

#include <nlopt.hpp>

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <exception>
#include <limits>
#include <memory>

namespace oddsweep {

namespace {

nlopt::algorithm algorithm_id(const std::string& name) {
  const nlopt_algorithm id = nlopt_algorithm_from_string(name.c_str());
  if (static_cast<int>(id) < 0) {
    throw SearchError("calibration: unknown NLopt algorithm '" + name + "'");
  }
  return static_cast<nlopt::algorithm>(id);
}

/// "Sigma = 0.42, kappa = 0.02"
std::string assignments(const std::vector<CalibrationParameter>& parameters,
                        std::span<const double> values) {
  std::string out;
  for (std::size_t j = 0; j < parameters.size(); ++j) {
    out += (j ? ", " : "") + parameters[j].name + " = " + format_number(values[j]);
  }
  return out;
}

/// Runs targets on one thread.
class TargetRunner {
 public:
  TargetRunner(const Study& study, const ModelInfo& model)
      : model_(model), evaluator_(study, model) {
    for (const Axis& axis : study.axes) placeholders_.push_back(axis.values.front());
  }

  /// The observable of `target` at the fitted values `p`; throws SearchError on failure.
  double operator()(const CalibrationSpec& spec, const CalibrationTarget& target,
                    std::span<const double> p) {
    overrides_.clear();
    for (std::size_t j = 0; j < spec.parameters.size(); ++j) {
      overrides_.emplace_back(spec.parameters[j].name, p[j]);
    }
    overrides_.insert(overrides_.end(), target.at.begin(), target.at.end());
    const auto where = [&] {
      return "calibration: target " + target.observable + " = " + format_number(target.value) +
             " (" + target.source + ") at " + assignments(spec.parameters, p);
    };
    RunResult run;
    try {
      run = evaluator_.run(placeholders_, overrides_, false);
    } catch (const Error& e) {
      throw SearchError(where() + ": " + e.what());
    }
    if (run.status != JobStatus::ok) {
      throw SearchError(where() + ": the run failed (" + status_name(run.status) +
                        "): " + run.message);
    }
    const double value =
        run.observables[static_cast<std::size_t>(model_.observable_index(target.observable))];
    if (!std::isfinite(value)) {
      throw SearchError(where() + ": the observable is " + format_number(value) +
                        " (the model leaves it undefined there; narrow the bounds)");
    }
    return value;
  }

 private:
  const ModelInfo& model_;
  Evaluator evaluator_;
  std::vector<double> placeholders_;
  std::vector<Override> overrides_;
};

/// What the NLopt objective sees.
struct Fit {
  const CalibrationSpec* spec = nullptr;
  std::vector<std::unique_ptr<TargetRunner>> runners;  ///< one per thread
  int threads = 1;
  /// Opening a parallel region for every evaluation costs more than sub-millisecond runs
  /// (bench/README.md#measurements-behind-engine-constants), so targets share the threads only
  /// when a run takes longer.
  double parallel_run_seconds = 1e-3;
  bool parallel = false;  ///< decided by the first evaluation, which runs on one thread
  std::exception_ptr error;
  CalibrationResult* result = nullptr;
  // The best evaluation so far: NLopt returns its point.
  double best_loss = std::numeric_limits<double>::infinity();
  std::vector<double> best_point;
  std::vector<double> best_observables;

  /// The loss at p; also records the evaluation.
  double loss(std::span<const double> p) {
    const auto& targets = spec->targets;
    const int n = static_cast<int>(targets.size());
    std::vector<double> observed(targets.size());
    const auto start = std::chrono::steady_clock::now();
    parallel_for_index(n, parallel, threads, 0, [&](int i, int thread) {
      observed[static_cast<std::size_t>(i)] = (*runners[static_cast<std::size_t>(thread)])(
          *spec, targets[static_cast<std::size_t>(i)], p);
    });
    if (result->evaluations == 0) {
      const std::chrono::duration<double> took = std::chrono::steady_clock::now() - start;
      parallel = threads > 1 && took.count() > parallel_run_seconds * n;
    }
    double sum = 0;
    for (std::size_t k = 0; k < targets.size(); ++k) {
      const double r = (observed[k] - targets[k].value) / targets[k].sigma;
      sum += spec->loss == CalibrationLoss::least_squares ? r * r : std::abs(r);
    }
    ++result->evaluations;
    result->history_loss.push_back(sum);
    result->history_values.emplace_back(p.begin(), p.end());
    if (sum < best_loss) {
      best_loss = sum;
      best_point.assign(p.begin(), p.end());
      best_observables = observed;
    }
    return sum;
  }
};

double objective(unsigned n, const double* x, double* gradient, void* data) {
  auto* fit = static_cast<Fit*>(data);
  if (gradient) {  // never asked by the derivative-free algorithms offered
    fit->error = std::make_exception_ptr(SearchError("calibration: NLopt asked for a gradient"));
    throw nlopt::forced_stop();
  }
  try {
    return fit->loss({x, n});
  } catch (...) {
    fit->error = std::current_exception();
    throw nlopt::forced_stop();
  }
}

/// NLopt's first step from the start: a quarter of the bounds' width, but no more than the
/// distance to the nearer bound (BOBYQA moves a start that lies closer than one step to a
/// bound onto the bound or one step from it), nor less than a hundredth of the width.
double initial_step(const CalibrationParameter& p) {
  const double width = p.upper - p.lower;
  const double room = std::min(p.start - p.lower, p.upper - p.start);
  if (room <= 0) return 0.25 * width;  // on a bound: the algorithms step inwards
  return std::clamp(room, 0.01 * width, 0.25 * width);
}

bool converged_result(nlopt::result result) {
  return result == nlopt::SUCCESS || result == nlopt::STOPVAL_REACHED ||
         result == nlopt::FTOL_REACHED || result == nlopt::XTOL_REACHED ||
         result == nlopt::ROUNDOFF_LIMITED;
}

void append(std::string& message, const std::string& line) {
  message += (message.empty() ? "" : "; ") + line;
}

/// The condition symbols of every target and the value each took in its run.
void record_conditions(const Study& study, const ModelInfo& model, CalibrationResult& result) {
  for (const CalibrationTarget& target : result.spec.targets) {
    for (const auto& [name, value] : target.at) {
      if (std::find(result.condition_names.begin(), result.condition_names.end(), name) ==
          result.condition_names.end()) {
        result.condition_names.push_back(name);
      }
    }
  }
  for (const CalibrationTarget& target : result.spec.targets) {
    std::vector<double> row;
    for (const std::string& name : result.condition_names) {
      const auto given = std::find_if(target.at.begin(), target.at.end(),
                                      [&](const auto& c) { return c.first == name; });
      row.push_back(given != target.at.end() ? given->second : study_value(study, model, name));
    }
    result.conditions.push_back(std::move(row));
  }
}

}  // namespace

CalibrationResult fit_calibration(const Study& study, const ModelInfo& model, int threads,
                                  double parallel_run_seconds) {
  if (!study.calibration) {
    throw SearchError("study '" + study.name + "' (" + study.path + ") has no calibrate block");
  }
  const CalibrationSpec& spec = *study.calibration;
  if (threads < 1) throw SearchError("the calibration needs at least one thread");
  threads = std::min<int>(threads, static_cast<int>(spec.targets.size()));

  CalibrationResult result;
  result.spec = spec;
  result.algorithm = std::string("NLOPT_") + spec.algorithm;
  record_conditions(study, model, result);

  Fit fit;
  fit.spec = &result.spec;
  fit.threads = threads;
  fit.parallel_run_seconds = parallel_run_seconds;
  fit.result = &result;
  for (int t = 0; t < threads; ++t)
    fit.runners.push_back(std::make_unique<TargetRunner>(study, model));

  const auto n = static_cast<unsigned>(spec.parameters.size());
  std::vector<double> lower, upper, step, x;
  for (const CalibrationParameter& p : spec.parameters) {
    lower.push_back(p.lower);
    upper.push_back(p.upper);
    step.push_back(initial_step(p));
    x.push_back(p.start);
  }
  nlopt::opt optimizer(algorithm_id(spec.algorithm), n);
  optimizer.set_lower_bounds(lower);
  optimizer.set_upper_bounds(upper);
  optimizer.set_min_objective(objective, &fit);
  optimizer.set_xtol_rel(spec.xtol_rel);
  if (spec.ftol_abs > 0) optimizer.set_ftol_abs(spec.ftol_abs);
  optimizer.set_maxeval(spec.max_evaluations);
  optimizer.set_initial_step(step);

  double optimum = 0;
  nlopt::result outcome = nlopt::FAILURE;
  try {
    outcome = optimizer.optimize(x, optimum);
  } catch (const nlopt::roundoff_limited&) {
    outcome = nlopt::ROUNDOFF_LIMITED;  // x holds NLopt's best point
    result.roundoff_limited = true;
  } catch (const nlopt::forced_stop&) {
    if (fit.error) std::rethrow_exception(fit.error);
    throw SearchError("calibration: NLopt stopped the fit without a reason");
  } catch (const std::bad_alloc&) {
    throw;
  } catch (const std::exception& e) {
    throw SearchError("calibration: NLopt " + spec.algorithm + " failed: " + e.what());
  }
  if (fit.best_point.empty()) {
    throw SearchError("calibration: NLopt " + spec.algorithm +
                      " ended without evaluating the "
                      "loss");
  }

  result.nlopt_result =
      std::string("NLOPT_") + nlopt_result_to_string(static_cast<nlopt_result>(outcome));
  result.converged = converged_result(outcome);
  result.loss = fit.best_loss;
  for (std::size_t j = 0; j < spec.parameters.size(); ++j) {
    const CalibrationParameter& p = spec.parameters[j];
    CalibratedValue fitted;
    fitted.name = p.name;
    const int index = model.parameter_index(p.name);
    fitted.units = index >= 0 ? model.parameters[static_cast<std::size_t>(index)].unit : "1";
    fitted.lower = p.lower;
    fitted.upper = p.upper;
    fitted.start = p.start;
    fitted.value = fit.best_point[j];
    const double tolerance = spec.xtol_rel * (p.upper - p.lower);
    fitted.at_bound = fitted.value <= p.lower + tolerance   ? -1
                      : fitted.value >= p.upper - tolerance ? 1
                                                            : 0;
    if (fitted.at_bound != 0) {
      result.bound_active = true;
      append(result.message, p.name + " = " + format_number(fitted.value) + " is on its " +
                                 (fitted.at_bound < 0 ? "lower" : "upper") + " bound " +
                                 format_number(fitted.at_bound < 0 ? p.lower : p.upper) +
                                 ": the best fit may lie beyond it (widen calibrate.parameters." +
                                 p.name + ".bounds, or check the targets)");
    }
    result.parameters.push_back(std::move(fitted));
  }
  for (std::size_t k = 0; k < spec.targets.size(); ++k) {
    const CalibrationTarget& target = spec.targets[k];
    const double value = fit.best_observables[k];
    result.targets.push_back({target, value, (value - target.value) / target.sigma});
  }
  if (!result.converged) {
    append(result.message, "not converged: NLopt stopped with " + result.nlopt_result + " after " +
                               std::to_string(result.evaluations) +
                               " evaluations (raise calibrate.max_evaluations or loosen "
                               "xtol_rel/ftol_abs)");
  }
  if (result.roundoff_limited) {
    append(result.message, "NLopt stopped at its round-off limit; the fit is kept");
  }
  return result;
}

Study apply_calibration(const Study& study, CalibrationResult& result) {
  if (!result.usable()) {
    throw SearchError("calibration of study '" + study.name +
                      "' not applied (apply: true): " + result.message + "; the sweep was not run");
  }
  Study applied = study;
  for (const CalibratedValue& fitted : result.parameters) {
    const auto set = [&](std::vector<std::pair<std::string, double>>& values) {
      for (auto& [name, value] : values) {
        if (name == fitted.name) {
          value = fitted.value;
          return true;
        }
      }
      return false;
    };
    if (!set(applied.constants) && !set(applied.parameters)) {
      applied.parameters.emplace_back(fitted.name, fitted.value);
    }
  }
  result.applied = true;
  return applied;
}

}  // namespace oddsweep
