// Linear stability and threshold location (search.hpp).
//
// Leading mode. The Jacobian J at the rest state is eigen-decomposed (Eigen's real Schur based
// EigenSolver, which returns real eigenvalues with an exactly zero imaginary part, so "complex
// pair" is an exact test). An eigenvector v (unit norm) is
//   - a zero mode when its distance to span(zero_modes), |v - P_Z v|, is below
//     kZeroModeTolerance: rigid motions give a defective eigenvalue 0 (a Jordan block per
//     rigid degree of freedom), whose computed eigenvectors are accurate only to about
//     sqrt(machine epsilon), hence a tolerance far above rounding but far below any
//     deformation mode;
//   - unobserved when |P_O v| <= min_projection, P_O the orthogonal projector onto the span of
//     the rows of `observed` (so the projection is a fraction in [0, 1]).
// Of the rest, the eigenvalue with the largest real part leads.
//
// Threshold p* of g(p) on [lower, upper]:
//   1. scan: g at scan_points evenly spaced points (in parallel when a single threshold is
//      sought); the first consecutive pair whose signs differ brackets p* (g = 0 counts as
//      non-negative).
//   2. refine: with S = {p : g(p) >= 0}, p* is the end of S next to the crossing. For a rising
//      crossing (g < 0 then g >= 0), COBYLA minimises p subject to g(p) >= 0 on the bracket,
//      started from its feasible upper end; for a falling one it maximises p, started from the
//      lower end. The objective is linear and the constraint is g itself, so the problem is
//      well posed where |g| (non-smooth at p*) is not. rhoend = xtol. Every criterion
//      evaluation shrinks the bracket (the nearest evaluated points on either side whose g
//      have the two signs). COBYLA's own iterate is never the answer: stopped at its
//      evaluation limit it may be a point with g < 0 outside the bracket (an infeasible
//      iterate on a criterion that is flat on one side). COBYLA is the fast path, not a
//      guarantee, so bisection of the bracket follows until it is at most xtol wide, as in
//      Brent's safeguard: each step halves it. COBYLA gets max_evaluations less the R steps
//      bisection of the scan's bracket needs (bisection_steps), so the total stays within
//      max_evaluations and the bracket always reaches xtol when max_evaluations >= R; below
//      that the point is not found (found = 0, the bracket kept, why in its message).
//   3. report: p* = the bracket's end in S (rising: its upper end, falling: its lower), a
//      point evaluated with g >= 0, within xtol of the crossing of a continuous g. Growth_rate
//      thresholds get the crossing mode (complex pair = Hopf), its frequency and period, and
//      the crossing speed dRe(lambda)/dp by a central difference of step kSpeedStep
//      (upper - lower).
// Each threshold is a pure function of its point of the remaining axes: every thread owns its
// ParameterResolver and Integrator, points are stored by index, and COBYLA is deterministic,
// so results do not depend on the number of threads.
//
// NLopt 2.7.1: an nlopt::opt is never copied (a copy shares the original's internals); one is
// built for every refinement. A C++ exception cannot cross NLopt's C code: the constraint
// callback keeps it and asks NLopt to stop, and it is rethrown after optimize().
#include "search.hpp"

#include "eigen_decomposition.hpp"
#include "error.hpp"
#include "evaluate.hpp"
#include "parallel.hpp"

#include <nlopt.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <exception>
#include <limits>
#include <memory>
#include <numbers>
#include <optional>
#include <sstream>

namespace oddsweep {

namespace {

/// Distance of a unit eigenvector from span(zero_modes) below which it is a zero mode.
constexpr double kZeroModeTolerance = 1e-6;
/// Central-difference step of the crossing speed, as a fraction of the bracket.
constexpr double kSpeedStep = 1e-4;
constexpr const char* kAlgorithm = "NLOPT_LN_COBYLA";

std::string number(double value) {
  std::ostringstream out;
  out.precision(17);
  out << value;
  return out.str();
}

/// Orthonormal basis (columns) of the span of the columns of `a`.
Eigen::MatrixXd orthonormal_basis(const Eigen::MatrixXd& a) {
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(a);
  const Eigen::Index rank = qr.rank();
  return Eigen::MatrixXd(qr.householderQ()).leftCols(rank);
}

/// One evaluation of the criterion.
struct CriterionValue {
  double g = kNaN;
  LeadingMode mode;  ///< growth_rate only
};

/// The criterion at one point of the remaining axes, for one thread.
class Criterion {
 public:
  Criterion(const Study& study, const ModelInfo& model)
      : model_(model), spec_(*study.threshold), evaluator_(study, model) {
    if (spec_.criterion == ThresholdCriterion::observable) {
      observable_ = model.observable_index(spec_.observable);
      if (observable_ < 0) {
        throw SearchError("threshold.observable: model '" + model.name + "' has no observable '" +
                          spec_.observable + "'");
      }
    }
  }

  /// The normal form of the Hopf point at p (growth_rate criterion).
  HopfNormalForm hopf(std::span<const double> axis_values, double p) {
    const Override searched{spec_.parameter, p};
    const std::unique_ptr<Model> instance = evaluator_.build(axis_values, {&searched, 1});
    const std::optional<Linearisation> lin = instance->linearisation();
    if (!lin) throw SearchError("threshold: the model has no rest state to linearise");
    const LeadingMode mode = leading_mode(*lin);
    return hopf_normal_form(*instance, *lin, mode.eigenvalue, mode.eigenvector);
  }

  CriterionValue operator()(std::span<const double> axis_values, double p) {
    const Override searched{spec_.parameter, p};
    const std::unique_ptr<Model> instance = evaluator_.build(axis_values, {&searched, 1});
    CriterionValue value;
    if (spec_.criterion == ThresholdCriterion::growth_rate) {
      const std::optional<Linearisation> lin = instance->linearisation();
      if (!lin) {
        throw SearchError("threshold: model '" + model_.name +
                          "' has no rest state to "
                          "linearise (use criterion: observable)");
      }
      value.mode = leading_mode(*lin);
      value.g = value.mode.growth_rate;
    } else {
      const RunResult run = evaluator_.integrator().run(*instance, model_, false);
      if (run.status != JobStatus::ok) {
        throw IntegrationError("threshold: the run at " + spec_.parameter + " = " + number(p) +
                               " failed (" + status_name(run.status) + "): " + run.message);
      }
      value.g = run.observables[static_cast<std::size_t>(observable_)] - spec_.level;
    }
    if (!std::isfinite(value.g)) {
      throw SearchError("threshold: the criterion is not finite at " + spec_.parameter + " = " +
                        number(p));
    }
    return value;
  }

 private:
  const ModelInfo& model_;
  const ThresholdSpec& spec_;
  Evaluator evaluator_;
  int observable_ = -1;
};

using Criteria = std::vector<std::unique_ptr<Criterion>>;

bool non_negative(double g) { return g >= 0; }

/// What the constraint callback and the bisection see: the criterion, the bracket every
/// evaluation shrinks, the evaluations made.
struct Refinement {
  Criterion* criterion = nullptr;
  std::span<const double> axis_values;
  double& lower;  ///< current bracket
  double& upper;
  bool lower_non_negative = false;                           ///< sign class of g at `lower`
  std::vector<std::pair<double, CriterionValue>> evaluated;  ///< the scan's bracket first
  int& evaluations;                                          ///< new ones
  std::exception_ptr error;

  CriterionValue evaluate(double p) {
    for (const auto& [q, value] : evaluated) {
      if (q == p) return value;
    }
    evaluated.emplace_back(p, (*criterion)(axis_values, p));
    ++evaluations;
    const double g = evaluated.back().second.g;
    if (p > lower && p < upper) {
      if (non_negative(g) == lower_non_negative)
        lower = p;
      else
        upper = p;
    }
    return evaluated.back().second;
  }
};

double objective(unsigned, const double* x, double* gradient, void*) {
  if (gradient) gradient[0] = 1.0;
  return x[0];
}

/// NLopt inequality constraints read c(x) <= 0: here c(p) = -g(p).
double constraint(unsigned, const double* x, double*, void* data) {
  auto* refinement = static_cast<Refinement*>(data);
  try {
    return -refinement->evaluate(x[0]).g;
  } catch (...) {
    refinement->error = std::current_exception();
    throw nlopt::forced_stop();
  }
}

/// Bisection steps that bring a bracket of `width` to at most `xtol`: each halves it, up to
/// the rounding of the midpoint, hence one step more than exact halving needs.
int bisection_steps(double width, double xtol) {
  int steps = 0;
  for (double w = width; w > xtol; w /= 2) ++steps;
  return steps > 0 ? steps + 1 : 0;
}

/// COBYLA on the refinement's bracket, at most `max_evaluations` calls of the constraint
/// (repeated points included). Its iterate is not the answer: the evaluations it makes shrink
/// the bracket, and the bracket is. Returns NLopt's result code name.
std::string cobyla(Refinement& refinement, double xtol, int max_evaluations, bool rising) {
  nlopt::opt optimizer(nlopt::LN_COBYLA, 1);
  optimizer.set_lower_bounds(std::vector<double>{refinement.lower});
  optimizer.set_upper_bounds(std::vector<double>{refinement.upper});
  if (rising)
    optimizer.set_min_objective(objective, nullptr);
  else
    optimizer.set_max_objective(objective, nullptr);
  optimizer.add_inequality_constraint(constraint, &refinement, 0.0);
  optimizer.set_xtol_abs(xtol);
  optimizer.set_maxeval(max_evaluations);
  optimizer.set_initial_step(0.5 * (refinement.upper - refinement.lower));
  std::vector<double> x{rising ? refinement.upper : refinement.lower};
  double optimum = 0;
  nlopt::result result = nlopt::FAILURE;
  try {
    result = optimizer.optimize(x, optimum);
  } catch (const nlopt::roundoff_limited&) {
    result = nlopt::ROUNDOFF_LIMITED;
  } catch (const nlopt::forced_stop&) {
    if (refinement.error) std::rethrow_exception(refinement.error);
    throw SearchError("threshold: NLopt stopped the refinement without a reason");
  } catch (const std::exception& e) {
    throw SearchError(std::string("threshold: NLopt COBYLA failed: ") + e.what());
  }
  return std::string("NLOPT_") + nlopt_result_to_string(static_cast<nlopt_result>(result));
}

/// Locates p* at one point of the remaining axes; `parallel` spreads the scan over threads.
void locate_point(ThresholdPoint& point, std::span<const double> axis_values,
                  const ThresholdSpec& spec, Criteria& criteria, bool parallel, int threads,
                  int thread) {
  // 1. scan
  const int n = spec.scan_points;
  std::vector<double> grid(static_cast<std::size_t>(n));
  std::vector<CriterionValue> g(grid.size());
  for (int k = 0; k < n; ++k) {
    grid[static_cast<std::size_t>(k)] =
        k == n - 1 ? spec.upper : spec.lower + k * (spec.upper - spec.lower) / (n - 1);
  }
  parallel_for_index(n, parallel, threads, thread, [&](int k, int t) {
    const auto i = static_cast<std::size_t>(k);
    g[i] = (*criteria[static_cast<std::size_t>(t)])(axis_values, grid[i]);
  });
  std::size_t cross = 0;
  while (cross + 1 < grid.size() && non_negative(g[cross].g) == non_negative(g[cross + 1].g)) {
    ++cross;
  }
  if (cross + 1 == grid.size()) {
    point.message = "no sign change of the criterion on [" + number(spec.lower) + ", " +
                    number(spec.upper) + "] at " + std::to_string(n) + " scan points (from " +
                    number(g.front().g) + " to " + number(g.back().g) + "); widen the bracket";
    return;
  }

  // 2. refine: COBYLA, then bisection of whatever bracket it leaves
  point.bracket_lower = grid[cross];
  point.bracket_upper = grid[cross + 1];
  Refinement refinement{criteria[static_cast<std::size_t>(thread)].get(),
                        axis_values,
                        point.bracket_lower,
                        point.bracket_upper,
                        non_negative(g[cross].g),
                        {{grid[cross], g[cross]}, {grid[cross + 1], g[cross + 1]}},
                        point.evaluations,
                        {}};
  const bool rising = !refinement.lower_non_negative;
  const int reserve = bisection_steps(refinement.upper - refinement.lower, spec.xtol);
  if (reserve > 0 && spec.max_evaluations > reserve) {  // reserve 0: the scan's is at xtol
    point.nlopt_result = cobyla(refinement, spec.xtol, spec.max_evaluations - reserve, rising);
  }
  const bool after_cobyla = !point.nlopt_result.empty();
  const double cobyla_lower = refinement.lower, cobyla_upper = refinement.upper;
  const int cobyla_evaluations = point.evaluations;
  bool converged = refinement.upper - refinement.lower <= spec.xtol;
  while (!converged && point.evaluations < spec.max_evaluations) {
    const double middle = refinement.lower + 0.5 * (refinement.upper - refinement.lower);
    if (!(middle > refinement.lower && middle < refinement.upper)) {
      point.roundoff_limited = true;  // adjacent doubles: nothing lies between them
      break;
    }
    refinement.evaluate(middle);
    converged = refinement.upper - refinement.lower <= spec.xtol;
  }
  if (!converged && !point.roundoff_limited) {
    point.message = "max_evaluations = " + std::to_string(spec.max_evaluations) +
                    " reached with the bracket [" + number(refinement.lower) + ", " +
                    number(refinement.upper) + "] wider than xtol = " + number(spec.xtol) +
                    " (bisection of the scan's bracket alone needs " + std::to_string(reserve) +
                    "): raise max_evaluations or xtol";
    return;
  }

  // 3. report: p* is the end of the bracket in S, a point evaluated with g >= 0
  point.found = true;
  point.value = rising ? refinement.upper : refinement.lower;
  const CriterionValue at = refinement.evaluate(point.value);
  point.criterion = at.g;
  if (point.roundoff_limited) {
    point.message = "the bracket reached adjacent doubles before xtol; the answer is kept";
  } else if (after_cobyla && point.evaluations > cobyla_evaluations) {
    point.message = "COBYLA stopped (" + point.nlopt_result + ") with the bracket [" +
                    number(cobyla_lower) + ", " + number(cobyla_upper) + "]; bisection " +
                    "brought it to xtol in " +
                    std::to_string(point.evaluations - cobyla_evaluations) + " evaluations";
  } else if (!after_cobyla && point.evaluations > 0) {
    point.message = "bisection only: max_evaluations = " + std::to_string(spec.max_evaluations) +
                    " leaves COBYLA nothing beyond the " + std::to_string(reserve) +
                    " evaluations bisection may need";
  }
  if (spec.criterion == ThresholdCriterion::growth_rate) {
    const double h = kSpeedStep * (spec.upper - spec.lower);
    Criterion& criterion = *refinement.criterion;
    point.hopf = at.mode.complex_pair;
    point.frequency = at.mode.frequency;
    point.period = point.hopf ? 2 * std::numbers::pi / at.mode.frequency : kNaN;
    try {
      point.crossing_speed =
          (criterion(axis_values, point.value + h).g - criterion(axis_values, point.value - h).g) /
          (2 * h);
    } catch (const Error& e) {  // p* +- h may leave the parameter's bounds: keep p*
      point.crossing_speed = kNaN;
      point.message +=
          (point.message.empty() ? "" : "; ") + std::string("no crossing speed: ") + e.what();
    }
    if (point.hopf) {
      const HopfNormalForm form = criterion.hopf(axis_values, point.value);
      point.criticality = form.criticality;
      if (form.criticality != Criticality::not_computed) {
        point.lyapunov_coefficient = form.l1;
        point.lyapunov_error = form.l1_error;
      }
      if (form.criticality == Criticality::supercritical ||
          form.criticality == Criticality::subcritical) {
        point.radius_squared_slope = -point.crossing_speed / form.c1.real();
      }
      if (!form.message.empty()) {
        point.message += (point.message.empty() ? "" : "; ") + form.message;
      }
    }
  }
}

std::string criterion_note(const Study& study) {
  const ThresholdSpec& spec = *study.threshold;
  if (spec.criterion == ThresholdCriterion::growth_rate) {
    return "growth_rate: g = largest Re(lambda) of the Jacobian at the rest state, declared "
           "zero modes and unobserved modes excluded";
  }
  return "observable: g = " + spec.observable + " - " + number(spec.level) +
         " from simulations of t_end = " + number(study.integrator.t_end) +
         " s. Biased: near a bifurcation the growth rate vanishes (critical slowing down), so "
         "a run of finite length has not yet grown or decayed to the level there and the "
         "crossing is shifted from the linear threshold by about ln(level / initial amplitude "
         "of the critical mode) / (t_end dRe(lambda)/dp); compare with the growth_rate "
         "criterion or lengthen t_end";
}

}  // namespace

LeadingMode leading_mode(const Linearisation& linearisation) {
  const Eigen::MatrixXd& jacobian = linearisation.jacobian;
  const Eigen::Index n = jacobian.rows();
  if (n == 0 || jacobian.cols() != n) {
    throw SearchError("linearisation: the Jacobian is " + std::to_string(n) + " x " +
                      std::to_string(jacobian.cols()) + ", not a non-empty square matrix");
  }
  if (!jacobian.allFinite()) throw SearchError("linearisation: the Jacobian is not finite");
  const Eigen::MatrixXd& zero = linearisation.zero_modes;
  const Eigen::MatrixXd& observed = linearisation.observed;
  if (zero.cols() > 0 && zero.rows() != n) {
    throw SearchError("linearisation: zero_modes has " + std::to_string(zero.rows()) +
                      " rows for a state of " + std::to_string(n));
  }
  if (observed.rows() > 0 && observed.cols() != n) {
    throw SearchError("linearisation: observed has " + std::to_string(observed.cols()) +
                      " columns for a state of " + std::to_string(n));
  }

  const EigenDecomposition modes = eigen_decomposition(jacobian, true);
  if (!modes.converged) {
    throw SearchError("linearisation: the eigenvalue iteration did not converge");
  }
  const Eigen::MatrixXcd zero_basis =
      zero.cols() > 0 ? orthonormal_basis(zero).cast<std::complex<double>>() : Eigen::MatrixXcd();
  const Eigen::MatrixXcd observed_basis =
      observed.rows() > 0 ? orthonormal_basis(observed.transpose()).cast<std::complex<double>>()
                          : Eigen::MatrixXcd();

  LeadingMode lead;
  std::optional<std::complex<double>> best;
  Eigen::Index best_index = 0;
  for (Eigen::Index k = 0; k < n; ++k) {
    const std::complex<double> lambda = modes.values(k);
    const Eigen::VectorXcd v = modes.vectors.col(k).normalized();
    const bool is_zero_mode =
        zero_basis.cols() > 0 &&
        (v - zero_basis * (zero_basis.adjoint() * v)).norm() < kZeroModeTolerance;
    const bool unobserved = observed_basis.cols() > 0 &&
                            (observed_basis.adjoint() * v).norm() <= linearisation.min_projection;
    if (is_zero_mode || unobserved) {
      ++lead.excluded;
      continue;
    }
    if (!best || lambda.real() > best->real()) {
      best = lambda;
      best_index = k;
    }
  }
  if (!best) {
    throw SearchError("linearisation: all " + std::to_string(n) +
                      " modes are excluded as zero or unobserved modes");
  }
  lead.growth_rate = best->real();
  lead.frequency = std::abs(best->imag());
  lead.complex_pair = best->imag() != 0.0;
  lead.eigenvalue = *best;
  lead.eigenvector = modes.vectors.col(best_index).normalized();
  return lead;
}

ThresholdResult search_threshold(const Study& study, const ModelInfo& model, const Plan& plan,
                                 int threads) {
  if (!study.threshold) {
    throw SearchError("study '" + study.name + "' (" + study.path + ") has no threshold block");
  }
  const ThresholdSpec& spec = *study.threshold;
  if (!(spec.lower < spec.upper) || !std::isfinite(spec.lower) || !std::isfinite(spec.upper) ||
      !(spec.xtol > 0) || spec.scan_points < 2 || spec.max_evaluations < 1) {
    throw SearchError(
        "threshold: needs a finite bracket lower < upper, xtol > 0, "
        "scan_points >= 2 and max_evaluations >= 1");
  }
  if (threads < 1) throw SearchError("the search needs at least one thread");

  ThresholdResult result;
  result.spec = spec;
  result.algorithm = kAlgorithm;
  result.note = criterion_note(study);

  // The curve runs over the axes other than the searched parameter: row-major over them for
  // a product sweep; along the common index for a zip sweep, whose one curve axis is then
  // "job" (0, 1, ...), the dimension of the zip in the results file: point i belongs to job i.
  // The searched axis keeps a placeholder value: it is overridden.
  const std::vector<Axis>& axes = plan.axes();
  std::vector<std::size_t> curve;  // indices into axes
  for (std::size_t a = 0; a < axes.size(); ++a) {
    if (axes[a].name == spec.parameter) continue;
    curve.push_back(a);
    result.point_axes.push_back(axes[a].name);
  }
  std::size_t count = 1;
  if (!curve.empty() && plan.combine() == Combine::zip) {
    count = axes[curve.front()].values.size();
    Axis job{"job", {}};
    for (std::size_t i = 0; i < count; ++i) job.values.push_back(static_cast<double>(i));
    result.curve_axes.push_back(std::move(job));
  } else {
    for (std::size_t a : curve) {
      count *= axes[a].values.size();
      result.curve_axes.push_back(axes[a]);
    }
  }
  std::vector<std::vector<double>> axis_values(count);
  result.points.resize(count);
  for (std::size_t i = 0; i < count; ++i) {
    auto& values = axis_values[i];
    for (const Axis& axis : axes) values.push_back(axis.values.front());
    std::size_t rest = i;
    for (auto c = curve.rbegin(); c != curve.rend(); ++c) {
      const std::size_t length = axes[*c].values.size();
      const std::size_t at = plan.combine() == Combine::zip ? i : rest % length;
      rest /= length;
      values[*c] = axes[*c].values[at];
      result.points[i].axis_values.insert(result.points[i].axis_values.begin(),
                                          axes[*c].values[at]);
    }
  }

  // A sampling study searches per draw: every curve point with each sample point's inputs,
  // the sample its last curve axis (0, 1, ...), as in the per-job datasets.
  if (const SampleDesign* sample = plan.sample()) {
    const std::uint64_t draws = sample->size();
    std::vector<std::vector<double>> drawn_values;
    std::vector<ThresholdPoint> drawn_points;
    for (std::size_t i = 0; i < count; ++i) {
      for (std::uint64_t s = 0; s < draws; ++s) {
        std::vector<double> values = axis_values[i];
        const auto inputs = sample->point(s);
        values.insert(values.end(), inputs.begin(), inputs.end());
        drawn_values.push_back(std::move(values));
        ThresholdPoint point = result.points[i];
        point.axis_values.push_back(static_cast<double>(s));
        drawn_points.push_back(std::move(point));
      }
    }
    Axis index{"sample", {}};
    for (std::uint64_t s = 0; s < draws; ++s) index.values.push_back(static_cast<double>(s));
    result.curve_axes.push_back(std::move(index));
    result.point_axes.push_back("sample");
    axis_values = std::move(drawn_values);
    result.points = std::move(drawn_points);
    count *= draws;
  }

  Criteria criteria;
  try {
    for (int t = 0; t < threads; ++t) criteria.push_back(std::make_unique<Criterion>(study, model));
  } catch (const Error& e) {  // the criterion cannot be evaluated at all: no point is found
    for (ThresholdPoint& point : result.points) point.message = e.what();
    return result;
  }

  const bool one_point = count == 1;
  parallel_for_index(static_cast<int>(count), !one_point, threads, 0, [&](int k, int thread) {
    const auto i = static_cast<std::size_t>(k);
    ThresholdPoint& point = result.points[i];
    try {
      locate_point(point, axis_values[i], spec, criteria, one_point, threads, thread);
    } catch (const Error& e) {
      point.found = false;
      point.message = e.what();
    }
  });

  return result;
}

std::string point_name(const ThresholdResult& result, const ThresholdPoint& point) {
  if (point.axis_values.empty()) return "the threshold point";
  std::string name;
  for (std::size_t a = 0; a < point.axis_values.size(); ++a) {
    // 6 significant digits: a linspace's 0.059999999999999998 reads 0.06, as the study wrote it
    std::array<char, 32> text{};
    std::snprintf(text.data(), text.size(), "%.6g", point.axis_values[a]);
    name += (a > 0 ? ", " : "") +
            (a < result.point_axes.size() ? result.point_axes[a] : "axis " + std::to_string(a)) +
            " = " + text.data();
  }
  return name;
}

std::string threshold_failure(const ThresholdResult& result) {
  // Enough to see a pattern; every point's reason is in /threshold/message.
  constexpr std::size_t kNamedFailures = 10;
  const std::size_t count = result.points.size();
  std::size_t missed = 0;
  std::string named;
  for (const ThresholdPoint& point : result.points) {
    if (point.found) continue;
    if (++missed <= kNamedFailures) {
      named += (count > 1 ? "\n  " + point_name(result, point) + ": " : "") + point.message;
    }
  }
  if (count == 0) return "threshold on " + result.spec.parameter + ": no point to search";
  if (missed == 0) return {};
  std::string failure = "threshold on " + result.spec.parameter + ": not found";
  if (count > 1) {
    failure +=
        " at " + std::to_string(missed) + " of the " + std::to_string(count) + " curve points";
  }
  failure += ": " + named;
  if (missed > kNamedFailures) {
    failure += "\n  ... and " + std::to_string(missed - kNamedFailures) +
               " more (/threshold/message says why at each)";
  }
  return failure;
}

ThresholdResult locate_threshold(const Study& study, const ModelInfo& model, const Plan& plan,
                                 int threads) {
  ThresholdResult result = search_threshold(study, model, plan, threads);
  if (std::none_of(result.points.begin(), result.points.end(),
                   [](const ThresholdPoint& p) { return p.found; })) {
    throw SearchError(threshold_failure(result));
  }
  return result;
}

}  // namespace oddsweep
