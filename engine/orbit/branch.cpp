// Pseudo-arclength continuation of cycles (branch.hpp has the method).
#include "branch.hpp"

#include "error.hpp"
#include "shooting.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>

namespace oddsweep {

namespace {

/// Relative step of dF/dp's central difference.
constexpr double kParameterStep = 1e-5;
/// The corrector's step halvings before the branch ends there.
constexpr int kMaxStepHalvings = 6;
/// Corrector iterations (chord steps) at most for the next step to double.
constexpr int kQuickCorrector = 6;
/// Parabolic refinements of a fold.
constexpr int kMaxFoldRefinements = 30;

/// A branch point's unknowns: z (motion, T, shifts) and p.
struct State {
  Eigen::VectorXd z;
  double p = kNaN;
  Eigen::VectorXd full;  ///< x0 with its quadratures (the next point's phase reference)
  Orbit orbit;
};

class Continuation {
 public:
  Continuation(const BranchModelAt& model_at, const OrbitSettings& settings,
               const BranchSettings& branch)
      : model_at_(model_at), settings_(settings), branch_(branch) {}

  double weight = 1;  ///< w of the norm (branch.hpp)

  /// <a, b>_w over (motion, p): T and the shifts are left out.
  double dot(const State& a, const State& b, Eigen::Index m) const {
    return a.p * b.p + weight * weight * a.z.head(m).dot(b.z.head(m));
  }

  /// Newton at fixed p from `guess` (the Hopf point's first cycles).
  std::optional<State> at_fixed(const OrbitSeed& seed, double p, std::string& why) {
    BranchModel bm = model_at_(p);
    Orbit orbit = converge_orbit(*bm.model, seed, settings_, bm.symmetries, branch_.trivial,
                                 bm.invariants, bm.discrete);
    if (!orbit.converged()) {
      why = orbit.reason.empty() ? orbit_status_name(orbit.status) : orbit.reason;
      return std::nullopt;
    }
    State s;
    s.p = p;
    s.full = orbit.state;
    const Eigen::Index m =
        static_cast<Eigen::Index>(bm.model->state_size() - bm.model->quadratures());
    s.z.resize(m + 1 + static_cast<Eigen::Index>(orbit.shifts.size()));
    s.z.head(m) = orbit.state.head(m);
    s.z(m) = orbit.period;
    for (std::size_t j = 0; j < orbit.shifts.size(); ++j)
      s.z(m + 1 + static_cast<Eigen::Index>(j)) = orbit.shifts[j];
    s.orbit = std::move(orbit);
    return s;
  }

  /// Newton on F(Z) = 0 and <tau, Z - anchor>_w = sigma from `guess`: a chord method, whose
  /// matrix (a shot with the monodromy and two for dF/dp) is formed at the first iteration and
  /// again only after a step that did not halve the residual; the converged point's monodromy
  /// is its own.
  std::optional<State> correct(State guess, const State& tau, const State& anchor, double sigma,
                               std::string& why) {
    const Eigen::Index n = guess.z.size();
    const Eigen::Index m = motion_;
    double last = kInfinity, previous_norm = kInfinity;
    bool fresh = true;  // form the matrix at this iteration
    Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> chord;
    for (int iteration = 0; iteration <= settings_.max_iterations; ++iteration) {
      if (!(guess.z(m) > 0)) {
        why = "the period became negative";
        return std::nullopt;
      }
      BranchModel bm = model_at_(guess.p);
      Shooting shooting(*bm.model, settings_, bm.symmetries, anchor.full, bm.invariants,
                        bm.discrete);
      Shot shot;
      Eigen::VectorXd dfdp;
      State diff = guess;
      diff.z -= anchor.z;
      diff.p -= anchor.p;
      const double arc = dot(tau, diff, m) - sigma;
      try {
        shot = shooting.evaluate(guess.z, fresh);
        const double scale = 1 + guess.z.head(m).lpNorm<Eigen::Infinity>();
        // A chord step shrinks the error linearly: the last one as small as the tolerance.
        if (shot.norm <= settings_.tolerance * scale && last <= settings_.tolerance * scale &&
            std::abs(arc) <= settings_.tolerance * branch_.step) {
          if (!fresh) shot = shooting.evaluate(guess.z, true);  // the monodromy of this point
          guess.full = shooting.start(guess.z);
          guess.orbit = Orbit{};
          guess.orbit.status = OrbitStatus::converged;
          guess.orbit.source = "branch";
          guess.orbit.iterations = iteration;
          guess.orbit.residual = shot.norm;
          guess.orbit.state = guess.full;
          guess.orbit.period = guess.z(m);
          guess.orbit.shifts.assign(guess.z.data() + m + 1, guess.z.data() + n);
          guess.orbit.rolls = bm.discrete.power;
          guess.orbit.monodromy = shot.monodromy.leftCols(m);
          guess.orbit.steps = shooting.steps();
          classify(guess.orbit, branch_.trivial, settings_.stability_margin);
          return guess;
        }
        if (fresh) {
          const double h = kParameterStep * std::max(std::abs(guess.p), branch_.step);
          BranchModel plus = model_at_(guess.p + h), minus = model_at_(guess.p - h);
          Shooting sp(*plus.model, settings_, plus.symmetries, anchor.full, plus.invariants,
                      plus.discrete);
          Shooting sm(*minus.model, settings_, minus.symmetries, anchor.full, minus.invariants,
                      minus.discrete);
          dfdp = (sp.evaluate(guess.z, false).residual - sm.evaluate(guess.z, false).residual) /
                 (2 * h);
        }
      } catch (const Error& e) {
        why = e.what();
        return std::nullopt;
      }
      const Eigen::Index e = shot.residual.size();  // the shooting's equations
      if (fresh) {
        Eigen::MatrixXd matrix = Eigen::MatrixXd::Zero(e + 1, n + 1);
        matrix.topLeftCorner(e, n) = shot.matrix;
        matrix.topRightCorner(e, 1) = dfdp;
        matrix.block(e, 0, 1, m) = weight * weight * tau.z.head(m).transpose();
        matrix(e, n) = tau.p;
        chord = least_squares(matrix);
      }
      Eigen::VectorXd residual(e + 1);
      residual.head(e) = shot.residual;
      residual(e) = arc;
      const Eigen::VectorXd step = chord.solve(-residual);
      fresh = shot.norm > 0.5 * previous_norm;
      previous_norm = shot.norm;
      guess.z += step.head(n);
      guess.p += step(n);
      last = step.head(m).lpNorm<Eigen::Infinity>();
    }
    why = "the corrector did not converge in " + std::to_string(settings_.max_iterations) +
          " iterations";
    return std::nullopt;
  }

  /// The unit secant from a to b in the w-norm.
  State secant(const State& a, const State& b) const {
    State t;
    t.z = b.z - a.z;
    t.p = b.p - a.p;
    const double norm = std::sqrt(dot(t, t, motion_));
    t.z /= norm;
    t.p /= norm;
    return t;
  }

  Eigen::Index motion_ = 0;

 private:
  const BranchModelAt& model_at_;
  const OrbitSettings& settings_;
  const BranchSettings& branch_;
};

/// |b - a|_w over (motion, p).
double chord_length(const Continuation& c, const State& a, const State& b) {
  State d = b;
  d.z -= a.z;
  d.p -= a.p;
  return std::sqrt(c.dot(d, d, c.motion_));
}

/// prod (mu + 1) over the real nontrivial multipliers, prod (|mu|^2 - 1) over the complex.
std::pair<double, double> test_functions(const Orbit& orbit) {
  double flip = 1, torus = 1;
  for (Eigen::Index i = 0; i < orbit.multipliers.size(); ++i) {
    if (orbit.trivial[static_cast<std::size_t>(i)]) continue;
    const std::complex<double> mu = orbit.multipliers(i);
    if (std::abs(mu.imag()) <= 1e-12 * std::max(1.0, std::abs(mu))) {
      flip *= mu.real() + 1;
    } else if (mu.imag() > 0) {
      torus *= std::norm(mu) - 1;
    }
  }
  return {flip, torus};
}

/// The secant steps from the two start points `states`, then the bifurcations between the
/// points, into `branch`.
void follow(Continuation& c, std::vector<State> states, const BranchSettings& settings_branch,
            Branch& branch);

}  // namespace

Branch continue_branch(const BranchModelAt& model_at, const HopfStart& hopf, double start_amplitude,
                       const OrbitSettings& settings, const BranchSettings& settings_branch) {
  Branch branch;
  branch.hopf_parameter = hopf.parameter;
  if (!(std::isfinite(hopf.radius_squared_slope) && hopf.radius_squared_slope != 0 &&
        hopf.frequency > 0)) {
    branch.end = "no amplitude law at the Hopf point (degenerate or not computed): no start";
    return branch;
  }
  // The conserved quantities at the rest state's levels (branch.hpp).
  const BranchModelAt at_rest_levels = [&](double p) {
    BranchModel bm = model_at(p);
    for (OrbitInvariant& h : bm.invariants) h.level = h.value(hopf.rest);
    return bm;
  };
  Continuation c(at_rest_levels, settings, settings_branch);
  c.motion_ =
      hopf.rest.size() - static_cast<Eigen::Index>(model_at(hopf.parameter).model->quadratures());
  const Eigen::VectorXd direction = 2 * hopf.eigenvector.real();
  const double period = 2 * std::numbers::pi / hopf.frequency;
  std::vector<State> states;
  for (const double r : {start_amplitude, 2 * start_amplitude}) {
    const double p = hopf.parameter + r * r / hopf.radius_squared_slope;
    std::string why;
    OrbitSeed seed;
    seed.state = hopf.rest + r * direction;
    seed.period = period;
    seed.shifts.assign(model_at(p).symmetries.size(), 0.0);
    seed.source = "hopf";
    std::optional<State> s = c.at_fixed(seed, p, why);
    if (!s) {
      branch.end =
          "the Hopf point's cycle at r = " + std::to_string(r) + " did not converge: " + why;
      return branch;
    }
    states.push_back(std::move(*s));
  }
  follow(c, std::move(states), settings_branch, branch);
  return branch;
}

Branch continue_branch_from(const BranchModelAt& model_at, const OrbitSeed& seed, double start,
                            double start_step, const OrbitSettings& settings,
                            const BranchSettings& settings_branch) {
  Branch branch;
  Continuation c(model_at, settings, settings_branch);
  c.motion_ = seed.state.size() - static_cast<Eigen::Index>(model_at(start).model->quadratures());
  std::vector<State> states;
  OrbitSeed next = seed;
  for (const double p : {start, start + start_step}) {
    std::string why;
    std::optional<State> s = c.at_fixed(next, p, why);
    if (!s) {
      branch.end = "the start's cycle at " + std::to_string(p) + " did not converge: " + why;
      return branch;
    }
    next.state = s->orbit.state;
    next.period = s->orbit.period;
    next.shifts = s->orbit.shifts;
    next.source = "branch";
    states.push_back(std::move(*s));
  }
  follow(c, std::move(states), settings_branch, branch);
  return branch;
}

namespace {

void follow(Continuation& c, std::vector<State> states, const BranchSettings& settings_branch,
            Branch& branch) {
  branch.started = true;
  const double dx = (states[1].z.head(c.motion_) - states[0].z.head(c.motion_)).norm();
  c.weight = dx > 0 ? std::abs(states[1].p - states[0].p) / dx : 1;
  // The first step is the start's own chord; it adapts from there (branch.hpp).
  double h = std::min(settings_branch.step, chord_length(c, states[0], states[1]));
  const auto inside = [&](double p) {
    return p >= settings_branch.lower && p <= settings_branch.upper;
  };
  for (;;) {
    const State& last = states.back();
    if (!inside(last.p)) {
      branch.end = "left [" + std::to_string(settings_branch.lower) + ", " +
                   std::to_string(settings_branch.upper) + "]";
      break;
    }
    if (static_cast<int>(states.size()) >= settings_branch.max_points) {
      branch.end = "max_points reached";
      break;
    }
    const State tau = c.secant(states[states.size() - 2], last);
    std::optional<State> next;
    std::string why;
    for (int halving = 0; halving <= kMaxStepHalvings && !next; ++halving) {
      State guess = last;
      guess.z += h * tau.z;
      guess.p += h * tau.p;
      next = c.correct(guess, tau, last, h, why);
      if (!next) h /= 2;
    }
    if (!next) {
      branch.end = "the corrector failed at p = " + std::to_string(last.p) + ": " + why;
      break;
    }
    // A quick corrector: the next step twice as long, up to `step`.
    if (next->orbit.iterations <= kQuickCorrector) h = std::min(2 * h, settings_branch.step);
    states.push_back(std::move(*next));
  }
  for (const State& s : states) branch.points.push_back({s.p, s.orbit});

  // Bifurcations between consecutive points.
  for (std::size_t k = 1; k < states.size(); ++k) {
    const auto [flip0, torus0] = test_functions(states[k - 1].orbit);
    const auto [flip1, torus1] = test_functions(states[k].orbit);
    const auto interpolated = [&](double a, double b) {
      const double t = a / (a - b);
      return std::pair{
          states[k - 1].p + t * (states[k].p - states[k - 1].p),
          states[k - 1].orbit.period + t * (states[k].orbit.period - states[k - 1].orbit.period)};
    };
    if ((flip0 < 0) != (flip1 < 0)) {
      const auto [p, T] = interpolated(flip0, flip1);
      branch.bifurcations.push_back({"period_doubling", false, p, T, k - 1});
    }
    if ((torus0 < 0) != (torus1 < 0)) {
      const auto [p, T] = interpolated(torus0, torus1);
      branch.bifurcations.push_back({"torus", false, p, T, k - 1});
    }
    if (k + 1 < states.size()) {
      const double before = states[k].p - states[k - 1].p, after = states[k + 1].p - states[k].p;
      if ((before > 0) != (after > 0) && before != 0 && after != 0) {
        // Parabolic refinement of p over sigma = <chord, Z - Z_k>_w, monotonic through it.
        const State chord = c.secant(states[k - 1], states[k + 1]);
        std::vector<std::pair<double, State>> pts;
        for (std::size_t i : {k - 1, k, k + 1}) {
          State d = states[i];
          d.z -= states[k].z;
          d.p -= states[k].p;
          pts.emplace_back(c.dot(chord, d, c.motion_), states[i]);
        }
        double estimate = states[k].p, fold_period = states[k].orbit.period;
        bool located = false;
        for (int it = 0; it < kMaxFoldRefinements; ++it) {
          std::sort(pts.begin(), pts.end(),
                    [](const auto& a, const auto& b) { return a.first < b.first; });
          const double s0 = pts[0].first, s1 = pts[1].first, s2 = pts[2].first;
          const double p0 = pts[0].second.p, p1 = pts[1].second.p, p2 = pts[2].second.p;
          const double d01 = (p1 - p0) / (s1 - s0), d12 = (p2 - p1) / (s2 - s1);
          const double curvature = (d12 - d01) / (s2 - s0);
          if (curvature == 0) break;
          const double vertex = 0.5 * (s0 + s1) - d01 / (2 * curvature);
          // the point on the branch at sigma = vertex, from the nearest one
          std::size_t near = 0;
          for (std::size_t i = 1; i < 3; ++i) {
            if (std::abs(pts[i].first - vertex) < std::abs(pts[near].first - vertex)) near = i;
          }
          State guess = pts[near].second;
          std::string why;
          std::optional<State> at = c.correct(guess, chord, states[k], vertex, why);
          if (!at) break;
          const double change = std::abs(at->p - estimate);
          estimate = at->p;
          fold_period = at->orbit.period;
          // replace the point farthest from the vertex
          std::size_t far = 0;
          for (std::size_t i = 1; i < 3; ++i) {
            if (std::abs(pts[i].first - vertex) > std::abs(pts[far].first - vertex)) far = i;
          }
          pts[far] = {vertex, std::move(*at)};
          if (change <= settings_branch.fold_tolerance && it > 0) {
            located = true;
            break;
          }
        }
        branch.bifurcations.push_back({"fold", located, located ? estimate : states[k].p,
                                       located ? fold_period : states[k].orbit.period, k});
      }
    }
  }
}

}  // namespace

}  // namespace oddsweep
