// Calibration: fit symbols of a study (model parameters or constants) so that the model's
// observables meet targets, by NLopt, before the sweep; optionally run the sweep at the fit.
//
// With targets i = 1..n (observable o_i, value v_i, scale sigma_i, conditions at_i) and the
// fitted symbols p in their bounds, each evaluation of the loss runs the model once per
// target, through the same Integrator as the sweep, at
//
//     model defaults -> `parameters` -> conditions at_i (every axis among them) and p -> derived,
//
// and sums, in target order,
//
//     least_squares:  L(p) = sum_i r_i^2,   absolute:  L(p) = sum_i |r_i|,
//     r_i = (o_i(p) - v_i) / sigma_i.
//
// NLopt (a local derivative-free algorithm that honours bounds; LN_BOBYQA by default)
// minimises L from the start values. Schema: configs/README.md, `calibrate`.
#pragma once

#include "model.hpp"
#include "registry.hpp"
#include "study.hpp"

#include <string>
#include <vector>

namespace oddsweep {

/// One fitted symbol.
struct CalibratedValue {
  std::string name;
  std::string units;  ///< the model parameter's unit, "1" for a constant
  double lower = 0, upper = 0, start = 0;
  double value = 0;  ///< the fit
  /// -1: the fit sits on the lower bound, +1: on the upper bound, 0: inside (see
  /// at_bound_tolerance in calibrate.cpp).
  int at_bound = 0;
};

/// One target at the fitted values.
struct CalibratedTarget {
  CalibrationTarget target;
  double value = 0;     ///< the observable at the fit
  double residual = 0;  ///< (value - target.value) / target.sigma
};

struct CalibrationResult {
  CalibrationSpec spec;
  std::string algorithm;  ///< "NLOPT_LN_BOBYQA", ...
  std::vector<CalibratedValue> parameters;
  std::vector<CalibratedTarget> targets;
  /// The union of the targets' condition symbols, in order of first appearance, and for each
  /// target the value each of them took in its run (given, or the study's own value).
  std::vector<std::string> condition_names;
  std::vector<std::vector<double>> conditions;  ///< [target][condition]
  double loss = 0;                              ///< L at the fit
  int evaluations = 0;                          ///< loss evaluations (each runs every target)
  std::string nlopt_result;                     ///< "NLOPT_XTOL_REACHED", ...
  bool converged = false;            ///< NLopt stopped on a tolerance, not on max_evaluations
  bool roundoff_limited = false;     ///< NLopt stopped at round-off; the fit is kept
  bool bound_active = false;         ///< some parameter sits on a bound
  bool applied = false;              ///< the sweep ran at the fitted values
  std::string message;               ///< warnings: not converged, bound active, round-off
  std::vector<double> history_loss;  ///< L of every evaluation, in order
  std::vector<std::vector<double>> history_values;  ///< [evaluation][parameter]
  /// True when the fit can be applied: converged and no bound active.
  bool usable() const { return converged && !bound_active; }
};

/// Runs the study's calibration (study.calibration must be set) on `threads` (>= 1) OpenMP
/// threads: the targets of an evaluation run in parallel when the first evaluation shows that a run
/// takes longer than `parallel_run_seconds` (shorter runs cost less than the threads' start),
/// and the result does not depend on either. Throws SearchError when a run inside the fit
/// fails (its status and message, the trial values and the target are named) or NLopt fails;
/// a fit that does not converge or ends on a bound is returned with `message` saying so.
CalibrationResult fit_calibration(const Study& study, const ModelInfo& model, int threads,
                                  double parallel_run_seconds = 1e-3);

/// The study the sweep runs with the fit applied: each fitted model parameter becomes (or
/// replaces) a fixed value under `parameters`, each fitted constant takes its value; marks
/// result.applied. Throws SearchError, with result.message, when the fit is not usable().
Study apply_calibration(const Study& study, CalibrationResult& result);

}  // namespace oddsweep
