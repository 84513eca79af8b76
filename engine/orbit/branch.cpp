// Pseudo-arclength continuation of cycles (branch.hpp has the method).
#include "branch.hpp"

#include "error.hpp"
#include "hopf_seed.hpp"
#include "multiple_shooting.hpp"
#include "shooting.hpp"
#include "stop.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <optional>

namespace oddsweep {

namespace {

/// Relative step of dF/dp's forward difference.
constexpr double kParameterStep = 1e-5;
/// The corrector's step halvings before the branch ends there.
constexpr int kMaxStepHalvings = 6;
/// Corrector iterations (plain shots) at most for the next step to double.
constexpr int kQuickCorrector = 6;
/// A Broyden step that leaves more than this fraction of the residual forms the matrix again
/// at the iterate: a plain shot costs about 1/50 of one with the monodromy (the hexagon's 24
/// sensitivities), so slow linear convergence is still the cheaper way.
constexpr double kStalled = 0.9;
/// Refinements of a fold (parabolic) or of a test function's zero (Illinois).
constexpr int kMaxRefinements = 30;

/// A branch point's unknowns: z (the segments' starts on the motion, T, shifts) and p.
struct State {
  Eigen::VectorXd z;
  double p = kNaN;
  Eigen::VectorXd full;      ///< x0 with its quadratures (the next point's phase reference)
  Eigen::MatrixXd jacobian;  ///< [dF/dz dF/dp] here (empty: not formed), the next corrector's
  Eigen::VectorXd residual;  ///< F here (empty: not known), the predictor's secant from here
  Orbit orbit;
};

class Continuation {
 public:
  Continuation(const BranchModelAt& model_at, const OrbitSettings& settings,
               const BranchSettings& branch)
      : model_at_(model_at), settings_(settings), branch_(branch) {}

  double weight = 1;  ///< w of the norm (branch.hpp)

  /// <a, b>_w over (x_0's motion, p): the other segments' starts, T and the shifts are left
  /// out (branch.hpp).
  double dot(const State& a, const State& b, Eigen::Index m) const {
    return a.p * b.p + weight * weight * a.z.head(m).dot(b.z.head(m));
  }

  /// Newton at fixed p from `guess` (the branch's first cycles), over the segments.
  std::optional<State> at_fixed(const OrbitSeed& seed, double p, std::string& why) {
    BranchModel bm = model_at_(p);
    State s;
    Orbit orbit = settings_.segments > 1
                      ? converge_orbit_segments(*bm.model, seed, settings_, bm.symmetries,
                                                branch_.trivial, bm.invariants, bm.discrete, &s.z)
                      : converge_orbit(*bm.model, seed, settings_, bm.symmetries, branch_.trivial,
                                       bm.invariants, bm.discrete);
    if (!orbit.converged()) {
      why = orbit.reason.empty() ? orbit_status_name(orbit.status) : orbit.reason;
      return std::nullopt;
    }
    s.p = p;
    s.full = orbit.state;
    if (settings_.segments == 1) {
      const Eigen::Index m =
          static_cast<Eigen::Index>(bm.model->state_size() - bm.model->quadratures());
      s.z.resize(m + 1 + static_cast<Eigen::Index>(orbit.shifts.size()));
      s.z.head(m) = orbit.state.head(m);
      s.z(m) = orbit.period;
      for (std::size_t j = 0; j < orbit.shifts.size(); ++j)
        s.z(m + 1 + static_cast<Eigen::Index>(j)) = orbit.shifts[j];
    }
    s.orbit = std::move(orbit);
    return s;
  }

  /// The cycle at p from a seed of the Hopf point's amplitude law by the corrector with p
  /// held (branch.hpp): Broyden from the matrix formed at the seed, or from that of the start
  /// cycle before it (`previous`, also its phase reference). Fails on the rest state.
  std::optional<State> from_hopf(const OrbitSeed& seed, double p, const State* previous,
                                 std::string& why) {
    const Eigen::Index m = motion_;
    const BranchModel bm = model_at_(p);
    State guess, row;
    guess.p = p;
    guess.full = seed.state;
    try {
      guess.z =
          Segments(*bm.model, settings_, bm.symmetries, seed.state, bm.invariants, bm.discrete)
              .unknowns_from(seed);
    } catch (const IntegrationError& e) {
      why = std::string("the seed's segments failed: ") + e.what();
      return std::nullopt;
    }
    row.z = Eigen::VectorXd::Zero(guess.z.size());
    row.p = 1;
    const State& anchor = previous != nullptr ? *previous : guess;
    std::optional<State> s = correct(guess, row, anchor, p - anchor.p, why, true);
    if (!s) return s;
    s->orbit.source = seed.source;
    // converge_orbit's test (orbit.hpp): |f(x0)| T vanishing is the rest state, no cycle
    Eigen::VectorXd f(s->full.size());
    bm.model->rhs(0.0, {s->full.data(), static_cast<std::size_t>(f.size())},
                  {f.data(), static_cast<std::size_t>(f.size())});
    const double scale = 1 + s->full.head(m).lpNorm<Eigen::Infinity>();
    if (f.head(m).lpNorm<Eigen::Infinity>() * s->z(period_index()) <=
        std::sqrt(settings_.tolerance) * scale) {
      why = "the corrector converged on the rest state";
      return std::nullopt;
    }
    return s;
  }

  /// Newton on F(Z) = 0 and <tau, Z - anchor>_w = sigma from `guess` by Broyden's method from
  /// the anchor's matrix (formed at `guess` when it has none; branch.hpp), its first update
  /// along the predictor's step from the anchor. `fixed_parameter`: tau is (0, 1), p stays at
  /// guess.p (a landing). Polls the stop.
  std::optional<State> correct(State guess, const State& tau, const State& anchor, double sigma,
                               std::string& why, bool fixed_parameter = false) {
    const Eigen::Index n = guess.z.size();
    // x_0's motion (the arclength's), and the segments' closing rows (as many as T's index)
    const Eigen::Index m = motion_, time = period_index();
    double last = kInfinity, previous_norm = kInfinity;
    Eigen::MatrixXd jacobian = anchor.jacobian;  // e x (n + 1); empty: formed at the guess
    Eigen::VectorXd previous_residual, previous_step;
    double base_norm = kInfinity;  // max |r| where previous_step starts
    if (jacobian.size() > 0 && anchor.residual.size() > 0) {
      previous_residual = anchor.residual;
      previous_step.resize(n + 1);
      previous_step.head(n) = guess.z - anchor.z;
      previous_step(n) = guess.p - anchor.p;
      base_norm = anchor.residual.head(time).lpNorm<Eigen::Infinity>();
    }
    bool stalled = false;
    for (int iteration = 0; iteration <= settings_.max_iterations; ++iteration) {
      if (stop_requested()) throw Interrupted("stopped during a branch of cycles");
      if (!(guess.z(time) > 0)) {
        why = "the period became negative";
        return std::nullopt;
      }
      BranchModel bm = model_at_(guess.p);
      Segments system(*bm.model, settings_, bm.symmetries, anchor.full, bm.invariants, bm.discrete);
      State diff = guess;
      diff.z -= anchor.z;
      diff.p -= anchor.p;
      const double arc = dot(tau, diff, m) - sigma;
      Segments::Result shot;
      try {
        const bool fresh = jacobian.size() == 0 || stalled;
        shot = system.evaluate(guess.z, false);
        const double scale = 1 + guess.z.head(time).lpNorm<Eigen::Infinity>();
        if (!fresh && previous_step.squaredNorm() > 0 &&
            std::max(base_norm, shot.norm) > settings_.tolerance * scale) {
          // Broyden's update of the closing rows along the last step (below the tolerance at
          // both ends the differences are the integration's noise).
          const Eigen::VectorXd change = (shot.residual - previous_residual).head(time);
          jacobian.topRows(time) += (change - jacobian.topRows(time) * previous_step) *
                                    previous_step.transpose() / previous_step.squaredNorm();
        }
        if (shot.norm <= settings_.tolerance * scale &&
            last <= std::sqrt(settings_.tolerance) * scale &&
            std::abs(arc) <= std::sqrt(settings_.tolerance) * branch_.step) {
          if (branch_.multipliers) {
            shot = system.evaluate(guess.z, true);  // the monodromy of this point
            guess.jacobian = full_jacobian(shot, guess, anchor.full);
          } else {
            guess.jacobian = std::move(jacobian);  // the secant matrix goes on to the next
          }
          guess.residual = shot.residual;
          guess.full = system.start(guess.z);
          guess.orbit = Orbit{};
          guess.orbit.status = OrbitStatus::converged;
          guess.orbit.source = "branch";
          guess.orbit.iterations = iteration;
          guess.orbit.residual = shot.norm;
          guess.orbit.state = guess.full;
          guess.orbit.period = guess.z(time);
          guess.orbit.shifts.assign(guess.z.data() + time + 1, guess.z.data() + n);
          guess.orbit.rolls = bm.discrete.power;
          guess.orbit.steps = system.steps();
          if (branch_.multipliers) {
            classify_segments(guess.orbit, shot.blocks, branch_.trivial,
                              settings_.stability_margin);
          }
          return guess;
        }
        const Eigen::Index e = shot.residual.size();
        if (fresh && branch_.multipliers) {
          jacobian = full_jacobian(system.evaluate(guess.z, true), guess, anchor.full);
        } else if (fresh) {
          // only to steer Newton (branch.hpp): the sensitivities out of the error test, dF/dp
          // against this plain shot's residual (the same steps as the one at p + h)
          OrbitSettings steering = settings_;
          steering.flow.sensitivities_in_error_test = false;
          Segments coarse(*bm.model, steering, bm.symmetries, anchor.full, bm.invariants,
                          bm.discrete);
          Segments::Result matrix_shot = coarse.evaluate(guess.z, true);
          matrix_shot.residual = shot.residual;
          jacobian = full_jacobian(matrix_shot, guess, anchor.full);
        } else {
          jacobian.bottomRows(e - time).leftCols(n) = system.conditions(guess.z);
        }
      } catch (const Interrupted&) {
        throw;  // a stop request met while the model was built for dF/dp
      } catch (const Error& e) {
        why = e.what();
        return std::nullopt;
      }
      const Eigen::Index e = shot.residual.size();  // the shooting's equations
      Eigen::MatrixXd matrix(e + 1, n + 1);
      matrix.topRows(e) = jacobian;
      matrix.bottomRows(1).setZero();
      matrix.block(e, 0, 1, m) = weight * weight * tau.z.head(m).transpose();
      matrix(e, n) = tau.p;
      Eigen::VectorXd residual(e + 1);
      residual.head(e) = shot.residual;
      residual(e) = arc;
      Eigen::VectorXd step = least_squares(matrix).solve(-residual);
      if (fixed_parameter) step(n) = 0;  // its row says so up to rounding
      const double scale = 1 + guess.z.head(time).lpNorm<Eigen::Infinity>();
      stalled = shot.norm > kStalled * previous_norm && shot.norm > settings_.tolerance * scale;
      previous_norm = shot.norm;
      base_norm = shot.norm;
      previous_residual = shot.residual;
      previous_step = step;
      guess.z += step.head(n);
      guess.p += step(n);
      last = step.head(time).lpNorm<Eigen::Infinity>();
    }
    why = "the corrector did not converge in " + std::to_string(settings_.max_iterations) +
          " iterations";
    return std::nullopt;
  }

  /// [dF/dz dF/dp] at `at` from its shot with the matrix: dF/dp a forward difference of the
  /// residual (one shot of the model rebuilt at p + h; the matrix only steers Newton).
  Eigen::MatrixXd full_jacobian(const Segments::Result& shot, const State& at,
                                const Eigen::VectorXd& reference) const {
    const Eigen::Index n = at.z.size();
    Eigen::MatrixXd out(shot.matrix.rows(), n + 1);
    out.leftCols(n) = shot.matrix;
    const double h = kParameterStep * std::max(std::abs(at.p), branch_.step);
    BranchModel plus = model_at_(at.p + h);
    Segments sp(*plus.model, settings_, plus.symmetries, reference, plus.invariants, plus.discrete);
    out.col(n) = (sp.evaluate(at.z, false).residual - shot.residual) / h;
    return out;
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
  /// T's index in z: after the segments' starts on the motion.
  Eigen::Index period_index() const { return settings_.segments * motion_; }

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

/// The test functions of a point's nontrivial multipliers (branch.hpp).
struct TestFunctions {
  double flip = 1;          ///< prod (mu + 1) over the real ones
  double torus = 1;         ///< prod (|mu|^2 - 1) over the complex pairs
  int complex_outside = 0;  ///< complex ones with |mu| > 1
};

/// The trivial ones are those nearest `trivial` (one each): a point's own flags (orbit.hpp:
/// the closest to the unit circle), or, for a point refined onto a bifurcation, those of a
/// point beside it, since there the critical multiplier lies on the circle within the
/// integration's error and may be closer to it than the time shift's.
TestFunctions test_functions(const Orbit& orbit, const std::vector<std::complex<double>>& trivial) {
  const Eigen::Index n = orbit.multipliers.size();
  std::vector<char> skip(static_cast<std::size_t>(n), 0);
  for (const std::complex<double> t : trivial) {
    Eigen::Index nearest = -1;
    for (Eigen::Index i = 0; i < n; ++i) {
      if (skip[static_cast<std::size_t>(i)]) continue;
      if (nearest < 0 ||
          std::abs(orbit.multipliers(i) - t) < std::abs(orbit.multipliers(nearest) - t)) {
        nearest = i;
      }
    }
    if (nearest >= 0) skip[static_cast<std::size_t>(nearest)] = 1;
  }
  TestFunctions out;
  for (Eigen::Index i = 0; i < n; ++i) {
    if (skip[static_cast<std::size_t>(i)]) continue;
    const std::complex<double> mu = orbit.multipliers(i);
    if (std::abs(mu.imag()) <= 1e-12 * std::max(1.0, std::abs(mu))) {
      out.flip *= mu.real() + 1;
    } else {
      if (mu.imag() > 0) out.torus *= std::norm(mu) - 1;
      if (std::abs(mu) > 1) ++out.complex_outside;
    }
  }
  return out;
}

/// The value lower + k grid nearest beyond p (above it when `up`), at least grid/1e9 away: a
/// point landed on one moves on to the next.
double next_grid_value(double p, bool up, const BranchSettings& b) {
  const double margin = 1e-9 * b.grid, at = (p - b.lower) / b.grid;
  const double k = up ? std::floor(at + margin / b.grid) + 1 : std::ceil(at - margin / b.grid) - 1;
  return b.lower + k * b.grid;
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
  std::vector<State> states;
  for (const double r : {start_amplitude, 2 * start_amplitude}) {
    if (stop_requested()) throw Interrupted("stopped during a branch of cycles");
    const double p = hopf.parameter + r * r / hopf.radius_squared_slope;
    std::string why;
    const OrbitSeed seed = hopf_cycle_seed(hopf.rest, hopf.eigenvector, hopf.frequency, r,
                                           model_at(p).symmetries.size());
    // with multipliers, converge_orbit's last Newton step (quadratic) for theirs (branch.hpp)
    std::optional<State> s =
        settings_branch.multipliers
            ? c.at_fixed(seed, p, why)
            : c.from_hopf(seed, p, states.empty() ? nullptr : &states.back(), why);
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
    if (stop_requested()) throw Interrupted("stopped during a branch of cycles");
    const State& last = states.back();
    if (!inside(last.p)) {
      branch.end = "left [" + std::to_string(settings_branch.lower) + ", " +
                   std::to_string(settings_branch.upper) + "]";
      break;
    }
    const double margin = 1e-9 * settings_branch.grid;  // next_grid_value's
    if (settings_branch.grid > 0 && states.size() > 2 &&
        (std::abs(last.p - settings_branch.lower) <= margin ||
         std::abs(last.p - settings_branch.upper) <= margin)) {
      branch.end = "landed on a bound of [" + std::to_string(settings_branch.lower) + ", " +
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
    if (settings_branch.grid > 0 && tau.p != 0) {
      // A landing on the grid value next along tau where it is at most two steps away
      // (branch.hpp), p held there.
      const double target = next_grid_value(last.p, tau.p > 0, settings_branch);
      const double to = (target - last.p) / tau.p;
      if (to <= 2 * h) {
        State guess = last, row;
        guess.z += to * tau.z;
        guess.p = target;
        row.z = Eigen::VectorXd::Zero(tau.z.size());
        row.p = 1;
        next = c.correct(guess, row, last, target - last.p, why, true);
      }
    }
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
    if (settings_branch.on_point) settings_branch.on_point(states.size(), states.back().p);
  }
  for (const State& s : states) branch.points.push_back({s.p, s.orbit});

  // A test function's zero between points k - 1 and k (branch.hpp): the Illinois method on
  // the arclength along their chord, each iterate corrected on the branch; the estimate
  // interpolated linearly in p where a corrector fails.
  const auto locate = [&](const char* kind, std::size_t k, bool torus, double g0, double g1) {
    const State& from = states[k - 1];
    const std::vector<std::complex<double>> trivial = flagged_trivial(from.orbit);
    const auto value = [&](const Orbit& orbit) {
      const TestFunctions f = test_functions(orbit, trivial);
      return torus ? f.torus : f.flip;
    };
    const double t = g0 / (g0 - g1);
    BranchBifurcation out{kind, false, from.p + t * (states[k].p - from.p),
                          from.orbit.period + t * (states[k].orbit.period - from.orbit.period),
                          k - 1};
    const State chord = c.secant(from, states[k]);
    double s0 = 0, s1 = chord_length(c, from, states[k]), previous = kNaN;
    int kept = 0;  // the end kept by the last step: -1 the first, +1 the second
    for (int it = 0; it < kMaxRefinements; ++it) {
      const double sigma = (s0 * g1 - s1 * g0) / (g1 - g0);
      State guess = from;
      guess.z += sigma * chord.z;
      guess.p += sigma * chord.p;
      std::string why;
      std::optional<State> at = c.correct(guess, chord, from, sigma, why);
      if (!at) break;
      const double g = value(at->orbit);
      const bool done = std::abs(at->p - previous) <= settings_branch.fold_tolerance || g == 0;
      previous = at->p;
      if (done) {
        out.located = true;
        out.parameter = at->p;
        out.period = at->orbit.period;
        break;
      }
      // Illinois: an end kept twice in a row has its value halved.
      if ((g < 0) == (g0 < 0)) {
        s0 = sigma;
        g0 = g;
        if (kept == +1) g1 /= 2;
        kept = +1;
      } else {
        s1 = sigma;
        g1 = g;
        if (kept == -1) g0 /= 2;
        kept = -1;
      }
    }
    return out;
  };

  // Bifurcations between consecutive points.
  for (std::size_t k = 1; k < states.size(); ++k) {
    const Orbit &left = states[k - 1].orbit, &right = states[k].orbit;
    const TestFunctions f0 = test_functions(left, flagged_trivial(left));
    const TestFunctions f1 = test_functions(right, flagged_trivial(right));
    if ((f0.flip < 0) != (f1.flip < 0)) {
      branch.bifurcations.push_back(locate("period_doubling", k, false, f0.flip, f1.flip));
    }
    // Two real multipliers meeting inside the circle and leaving as a pair change the sign
    // too; only a pair through the circle changes the count outside it.
    if ((f0.torus < 0) != (f1.torus < 0) && f0.complex_outside != f1.complex_outside) {
      branch.bifurcations.push_back(locate("torus", k, true, f0.torus, f1.torus));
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
        double fold_sigma = 0;  // the estimate's sigma: below 0 it lies before point k
        bool located = false;
        for (int it = 0; it < kMaxRefinements; ++it) {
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
          fold_sigma = vertex;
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
                                       located ? fold_period : states[k].orbit.period,
                                       located && fold_sigma < 0 ? k - 1 : k});
      }
    }
  }
}

}  // namespace

}  // namespace oddsweep
