// Outer loops over the model: linear stability (Eigen) and threshold location (NLopt).
//
// Threshold: the parameter p* in [lower, upper] where a criterion g(p) crosses zero.
//   growth_rate: g(p) = largest real part of the eigenvalues of the model's Jacobian at its
//                rest state, excluding the zero modes (and unobserved modes) it declares;
//   observable:  g(p) = (simulated observable) - level, biased near a bifurcation by slow
//                transients (the result says so).
// A coarse parallel scan brackets the first sign change, then NLopt refines it in a well-posed
// form: COBYLA on "minimise p subject to g(p) >= 0" (for a crossing from - to +), started from
// the upper end of the bracket, safeguarded by bisection of the bracket so that it always
// converges within max_evaluations (search.cpp). When other axes are swept, a threshold is
// located at every point of the remaining axes (a threshold curve), in parallel.
#pragma once

#include "hopf.hpp"
#include "integrate.hpp"
#include "model.hpp"
#include "plan.hpp"
#include "registry.hpp"
#include "study.hpp"

#include <complex>
#include <limits>
#include <string>
#include <vector>

namespace oddsweep {

/// The leading deformation mode of a linearisation.
struct LeadingMode {
  double growth_rate = 0;           ///< Re(lambda), 1/s
  double frequency = 0;             ///< |Im(lambda)|, rad/s (0 for a real eigenvalue)
  bool complex_pair = false;        ///< a conjugate pair (a crossing of it is a Hopf bifurcation)
  int excluded = 0;                 ///< eigenvalues excluded as zero or unobserved modes
  std::complex<double> eigenvalue;  ///< the leading eigenvalue itself
  Eigen::VectorXcd eigenvector;     ///< its eigenvector, unit norm
};

/// Eigen-decomposes the Jacobian and returns its leading mode after the exclusions.
/// Throws SearchError when every mode is excluded.
LeadingMode leading_mode(const Linearisation& linearisation);

/// Threshold at one point of the remaining axes.
struct ThresholdPoint {
  static constexpr double kNotComputed = std::numeric_limits<double>::quiet_NaN();
  std::vector<double> axis_values;  ///< values of the axes other than the searched parameter
  // A value that does not exist at this point (no crossing, no bracket, not the growth rate)
  // is NaN, never a number that could be read as a result.
  bool found = false;               ///< p* located: bracket_lower <= value <= bracket_upper,
                                    ///< the bracket at most xtol wide (or at round-off)
  std::string message;              ///< why not found, or notes (e.g. roundoff_limited)
  double value = kNotComputed;      ///< p*
  double criterion = kNotComputed;  ///< g(p*)
  /// The final bracket: g has one sign class at each end (NaN where the scan found none).
  double bracket_lower = kNotComputed, bracket_upper = kNotComputed;
  int evaluations = 0;            ///< criterion evaluations made by the refinement
  std::string nlopt_result;       ///< NLopt's result code name ("" where COBYLA did not run)
  bool roundoff_limited = false;  ///< the bracket reached adjacent doubles before xtol
  // growth_rate criterion only
  bool hopf = false;                     ///< the crossing mode is a complex pair
  double frequency = kNotComputed;       ///< rad/s at p*
  double period = kNotComputed;          ///< 2 pi / frequency, s
  double crossing_speed = kNotComputed;  ///< d Re(lambda) / dp at p*
  // Hopf points (hopf.hpp): the first Lyapunov coefficient and the predicted cycle
  // x = x* + 2 r Re(q e^{i omega t}), |q| = 1, r^2 = radius_squared_slope (p - p*) on the side
  // where it is positive. NaN where not computed or degenerate.
  Criticality criticality = Criticality::not_computed;
  double lyapunov_coefficient = kNotComputed;  ///< l1 = Re(c1) / omega, 1/[x]^2
  double lyapunov_error = kNotComputed;        ///< its estimated error
  double radius_squared_slope = kNotComputed;  ///< d r^2 / dp = -crossing_speed / Re(c1)
};

struct ThresholdResult {
  ThresholdSpec spec;
  std::string algorithm;                ///< e.g. "NLOPT_LN_COBYLA"
  std::vector<Axis> curve_axes;         ///< the axes the curve runs over (may be empty)
  std::vector<std::string> point_axes;  ///< the names of every point's axis_values
  std::vector<ThresholdPoint> points;   ///< row-major over curve_axes
  std::string note;                     ///< caveats (observable criterion bias)
};

/// Locates the study's threshold at every curve point (study.threshold must be set), with
/// `threads` (>= 1) OpenMP threads. A point where it is not found says why in its message; nothing
/// is thrown for that, so the caller can still store the result.
ThresholdResult search_threshold(const Study& study, const ModelInfo& model, const Plan& plan,
                                 int threads);
/// "Q = 2.6, profile_angle = 5" for a point of `result` ("the threshold point" without
/// curve axes).
std::string point_name(const ThresholdResult& result, const ThresholdPoint& point);
/// Where and why `result` did not find the threshold ("threshold on xi: not found at 2 of 6
/// curve points: Q = 20: no sign change ..."; at most kNamedFailures points named), or empty
/// when every point found it.
std::string threshold_failure(const ThresholdResult& result);
/// search_threshold, throwing SearchError with threshold_failure() when no point found it.
ThresholdResult locate_threshold(const Study& study, const ModelInfo& model, const Plan& plan,
                                 int threads);

}  // namespace oddsweep
