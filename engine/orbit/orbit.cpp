// Shooting, Floquet multipliers and the observables of a cycle (orbit.hpp has the system).
//
// Observables on the orbit. A model's observer reduces a run sampled at t = k sample_dt (with
// its events) to scalars; it was written for transients, with windows at the end of the run.
// On a converged orbit the run is known exactly: one period is integrated once, stopping at
// every phase t mod T the samples need and locating the events, and the observer is fed the
// continuation x(t) = g(c s) x(t - c T) for the c-th period (quadratures plus c times their
// increase over a period). So every window the model takes lies on the exact periodic motion,
// and whole-cycle reductions (between events one period apart) are exact to the integration
// tolerance, with no transient left in them.
#include "orbit.hpp"
#include "multiple_shooting.hpp"
#include "shooting.hpp"

#include "eigen_decomposition.hpp"
#include "error.hpp"
#include "stop.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <optional>
#include <utility>

namespace oddsweep {

const char* orbit_status_name(OrbitStatus status) {
  switch (status) {
    case OrbitStatus::converged:
      return "converged";
    case OrbitStatus::not_converged:
      return "not_converged";
    case OrbitStatus::integration_failed:
      return "integration_failed";
    case OrbitStatus::equilibrium:
      return "equilibrium";
    case OrbitStatus::no_seed:
      return "no_seed";
  }
  return "";
}

const char* stability_name(Stability stability) {
  switch (stability) {
    case Stability::stable:
      return "stable";
    case Stability::unstable:
      return "unstable";
    case Stability::critical:
      return "critical";
    case Stability::not_computed:
      return "";
  }
  return "";
}

namespace {

/// Halvings of a Newton step that does not reduce the residual before the solve gives up.
constexpr int kMaxHalvings = 8;
/// A step that leaves more than this fraction of the residual has the matrix formed again at
/// its end: a shot with the monodromy costs tens of plain shots (branch.hpp), so slow linear
/// convergence of Broyden's updates is still the cheaper way.
constexpr double kStalled = 0.9;
/// Secant updates at most before the matrix is formed again: near a bifurcation (a multiplier
/// near 1) the updates contract slowly along its direction, and the integration's noise
/// enters them.
constexpr int kMaxUpdates = 8;
/// Relative threshold of the least-squares solve: singular values below it times the largest
/// are a family of cycles (a conserved quantity), not a direction to step along.
constexpr double kRankThreshold = 1e-9;
/// Relative step of the differences of a symmetry's action (exact for the linear actions of
/// rotations and translations up to rounding).
constexpr double kSymmetryStep = 1e-6;
/// A multiplier with |Im| at most this times max(1, |mu|) is real (the eigenvalues of a product
/// of segments are powers of complex roots: a real one keeps an imaginary part of rounding).
constexpr double kRealTolerance = 1e-12;

Eigen::VectorXd rhs_at(const Model& model, const Eigen::VectorXd& x) {
  Eigen::VectorXd f(x.size());
  model.rhs(0.0, {x.data(), static_cast<std::size_t>(x.size())},
            {f.data(), static_cast<std::size_t>(f.size())});
  return f;
}

/// G^power g(-s) x for the product of the symmetries (the inverse shift of each, in order) and
/// the discrete one (power 0: none; it commutes with the others).
Eigen::VectorXd pull_back(std::span<const OrbitSymmetry> symmetries, std::span<const double> s,
                          const Eigen::VectorXd& x, const DiscreteSymmetry& discrete, int power) {
  Eigen::VectorXd out = x, tmp(x.size());
  const auto size = static_cast<std::size_t>(x.size());
  for (std::size_t j = 0; j < symmetries.size(); ++j) {
    symmetries[j].apply(-s[j], {out.data(), size}, {tmp.data(), size});
    std::swap(out, tmp);
  }
  if (power != 0) {
    discrete.apply(power, {out.data(), size}, {tmp.data(), size});
    std::swap(out, tmp);
  }
  return out;
}

/// d/dv [G^power g(-s) (x + v)]: central differences along each unit vector.
Eigen::MatrixXd pull_back_derivative(std::span<const OrbitSymmetry> symmetries,
                                     std::span<const double> s, const Eigen::VectorXd& x,
                                     const DiscreteSymmetry& discrete, int power) {
  const Eigen::Index n = x.size();
  if (symmetries.empty() && power == 0) return Eigen::MatrixXd::Identity(n, n);
  Eigen::MatrixXd d(n, n);
  const double h = kSymmetryStep * std::max(1.0, x.lpNorm<Eigen::Infinity>());
  for (Eigen::Index c = 0; c < n; ++c) {
    Eigen::VectorXd plus = x, minus = x;
    plus(c) += h;
    minus(c) -= h;
    d.col(c) = (pull_back(symmetries, s, plus, discrete, power) -
                pull_back(symmetries, s, minus, discrete, power)) /
               (2 * h);
  }
  return d;
}

/// d g_j(s) x / ds at s = 0, the symmetry's tangent at x.
Eigen::VectorXd tangent(const OrbitSymmetry& symmetry, const Eigen::VectorXd& x) {
  const double h = kSymmetryStep;
  Eigen::VectorXd plus(x.size()), minus(x.size());
  const std::span<const double> in{x.data(), static_cast<std::size_t>(x.size())};
  symmetry.apply(h, in, {plus.data(), static_cast<std::size_t>(plus.size())});
  symmetry.apply(-h, in, {minus.data(), static_cast<std::size_t>(minus.size())});
  return (plus - minus) / (2 * h);
}

}  // namespace

Eigen::VectorXd symmetry_tangent(const OrbitSymmetry& symmetry, const Eigen::VectorXd& x) {
  return tangent(symmetry, x);
}

Shooting::Shooting(const Model& model, const OrbitSettings& settings,
                   std::span<const OrbitSymmetry> symmetries, const Eigen::VectorXd& reference,
                   std::span<const OrbitInvariant> invariants, const DiscreteSymmetry& discrete)
    : model_(model),
      settings_(settings),
      symmetries_(symmetries),
      discrete_(discrete),
      n_(static_cast<Eigen::Index>(model.state_size())),
      m_(n_ - static_cast<Eigen::Index>(model.quadratures())),
      k_(static_cast<Eigen::Index>(symmetries.size())),
      flow_(
          model, settings.flow,
          settings.monodromy == MonodromyMethod::sensitivities ? static_cast<std::size_t>(m_) : 0),
      reference_(reference),
      reference_rhs_(rhs_at(model, reference).head(m_)) {
  for (const OrbitSymmetry& g : symmetries) tangents_.push_back(tangent(g, reference).head(m_));
  invariants_ = invariants;
  for (const OrbitInvariant& h : invariants) {
    levels_.push_back(std::isnan(h.level) ? h.value(reference) : h.level);
  }
}

Eigen::VectorXd Shooting::start(const Eigen::VectorXd& z) const {
  Eigen::VectorXd x0 = reference_;
  x0.head(m_) = z.head(m_);
  return x0;
}

Shot Shooting::evaluate(const Eigen::VectorXd& z, bool with_matrix) {
  const Eigen::VectorXd x0 = start(z);
  const double period = z(m_);
  const std::vector<double> s(z.data() + m_ + 1, z.data() + m_ + 1 + k_);
  Eigen::VectorXd end;
  Eigen::MatrixXd phi;
  const bool sens = with_matrix && settings_.monodromy == MonodromyMethod::sensitivities;
  flow_.shoot({x0.data(), static_cast<std::size_t>(n_)}, period, end, sens ? &phi : nullptr);
  if (with_matrix && !sens) {
    phi = monodromy_by_differences(model_, settings_.flow, x0, period, kDifferenceStep);
  }
  Shot shot;
  const Eigen::VectorXd back = pull_back(symmetries_, s, end, discrete_, -discrete_.power);
  shot.residual.resize(equations());
  shot.residual.head(m_) = back.head(m_) - x0.head(m_);
  shot.residual(m_) = reference_rhs_.dot(x0.head(m_) - reference_.head(m_));
  for (Eigen::Index j = 0; j < k_; ++j) {
    shot.residual(m_ + 1 + j) =
        tangents_[static_cast<std::size_t>(j)].dot(x0.head(m_) - reference_.head(m_));
  }
  const Eigen::Index invariants = static_cast<Eigen::Index>(invariants_.size());
  for (Eigen::Index c = 0; c < invariants; ++c) {
    shot.residual(unknowns() + c) =
        invariants_[static_cast<std::size_t>(c)].value(x0) - levels_[static_cast<std::size_t>(c)];
  }
  shot.norm = shot.residual.head(m_).lpNorm<Eigen::Infinity>();
  if (!with_matrix) return shot;
  const Eigen::MatrixXd dg = pull_back_derivative(symmetries_, s, end, discrete_, -discrete_.power);
  shot.monodromy = (dg * phi).topRows(m_);
  shot.matrix.resize(equations(), unknowns());
  shot.matrix.bottomRows(equations() - m_) = conditions(z);
  shot.matrix.topRightCorner(m_, k_ + 1).setZero();
  shot.matrix.topLeftCorner(m_, m_) = shot.monodromy - Eigen::MatrixXd::Identity(m_, m_);
  shot.matrix.block(0, m_, m_, 1) = (dg * rhs_at(model_, end)).head(m_);
  for (Eigen::Index j = 0; j < k_; ++j) {
    std::vector<double> plus = s, minus = s;
    plus[static_cast<std::size_t>(j)] += kSymmetryStep;
    minus[static_cast<std::size_t>(j)] -= kSymmetryStep;
    shot.matrix.block(0, m_ + 1 + j, m_, 1) =
        ((pull_back(symmetries_, plus, end, discrete_, -discrete_.power) -
          pull_back(symmetries_, minus, end, discrete_, -discrete_.power)) /
         (2 * kSymmetryStep))
            .head(m_);
  }
  return shot;
}

Eigen::MatrixXd Shooting::conditions(const Eigen::VectorXd& z) const {
  Eigen::MatrixXd rows = Eigen::MatrixXd::Zero(equations() - m_, unknowns());
  rows.block(0, 0, 1, m_) = reference_rhs_.transpose();
  for (Eigen::Index j = 0; j < k_; ++j) {
    rows.block(1 + j, 0, 1, m_) = tangents_[static_cast<std::size_t>(j)].transpose();
  }
  const Eigen::VectorXd x0 = start(z);
  for (Eigen::Index c = 0; c < static_cast<Eigen::Index>(invariants_.size()); ++c) {
    rows.block(1 + k_ + c, 0, 1, m_) =
        invariants_[static_cast<std::size_t>(c)].gradient(x0).head(m_).transpose();
  }
  return rows;
}

Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> least_squares(
    const Eigen::MatrixXd& matrix) {
  Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> solver;
  solver.setThreshold(kRankThreshold);
  solver.compute(matrix);
  return solver;
}

Eigen::VectorXd newton_step(const Eigen::MatrixXd& matrix, const Eigen::VectorXd& residual) {
  return least_squares(matrix).solve(-residual);
}

void classify(Orbit& orbit, int trivial, double margin) {
  const EigenDecomposition eig = eigen_decomposition(orbit.monodromy, false);
  if (!eig.converged) {
    orbit.stability = Stability::not_computed;
    orbit.reason = "the eigenvalues of the monodromy matrix did not converge";
    return;
  }
  classify(orbit, eig.values, trivial, margin);
}

std::vector<std::complex<double>> flagged_trivial(const Orbit& orbit) {
  std::vector<std::complex<double>> out;
  for (Eigen::Index i = 0; i < orbit.multipliers.size(); ++i) {
    if (orbit.trivial[static_cast<std::size_t>(i)]) out.push_back(orbit.multipliers(i));
  }
  return out;
}

void classify(Orbit& orbit, const Eigen::VectorXcd& eigenvalues, int trivial, double margin) {
  std::vector<Eigen::Index> order(static_cast<std::size_t>(eigenvalues.size()));
  std::iota(order.begin(), order.end(), Eigen::Index{0});
  // Descending modulus, ties (conjugate pairs) by descending imaginary part: an order that
  // does not depend on Eigen's.
  std::sort(order.begin(), order.end(), [&](Eigen::Index a, Eigen::Index b) {
    const std::complex<double> x = eigenvalues(a), y = eigenvalues(b);
    if (std::abs(x) != std::abs(y)) return std::abs(x) > std::abs(y);
    return x.imag() > y.imag();
  });
  orbit.multipliers.resize(eigenvalues.size());
  for (std::size_t i = 0; i < order.size(); ++i) {
    orbit.multipliers(static_cast<Eigen::Index>(i)) = eigenvalues(order[i]);
  }
  const auto mu = [&](std::size_t i) { return orbit.multipliers(static_cast<Eigen::Index>(i)); };
  const auto off_circle = [&](std::size_t i) { return std::abs(std::abs(mu(i)) - 1.0); };
  // The candidates, in the order they are taken: first the multiplier nearest 1, the time
  // shift's (exactly 1 on every orbit: M f(x0) = f(x0)), then by distance from the unit
  // circle, where a symmetry's lie (a translation turned by the orbit's rotation s has
  // e^{+-i s}) and a conserved quantity's. Distance from the circle alone would let a
  // nontrivial multiplier on it (a pair at a torus bifurcation, -1 at a period doubling) that
  // the integration puts closer to it than the time shift's take the time shift's place.
  std::vector<std::size_t> candidates(order.size());
  std::iota(candidates.begin(), candidates.end(), std::size_t{0});
  std::stable_sort(candidates.begin(), candidates.end(),
                   [&](std::size_t a, std::size_t b) { return off_circle(a) < off_circle(b); });
  if (!candidates.empty()) {
    const auto nearest_one =
        std::min_element(candidates.begin(), candidates.end(), [&](std::size_t a, std::size_t b) {
          return std::abs(mu(a) - 1.0) < std::abs(mu(b) - 1.0);
        });
    std::rotate(candidates.begin(), nearest_one, nearest_one + 1);
  }
  orbit.trivial.assign(order.size(), 0);
  // A complex multiplier is taken with its conjugate or not at all: the monodromy is real.
  const auto partner = [&](std::size_t i) {
    std::size_t best = order.size();
    for (std::size_t j = 0; j < order.size(); ++j) {
      if (j == i || orbit.trivial[j]) continue;
      if (best == order.size() ||
          std::abs(mu(j) - std::conj(mu(i))) < std::abs(mu(best) - std::conj(mu(i)))) {
        best = j;
      }
    }
    return best;
  };
  auto left = std::min<std::size_t>(static_cast<std::size_t>(std::max(trivial, 0)), order.size());
  orbit.trivial_deviation = 0;
  for (const std::size_t i : candidates) {
    if (left == 0) break;
    if (orbit.trivial[i]) continue;
    std::vector<std::size_t> taken{i};
    if (std::abs(mu(i).imag()) > kRealTolerance * std::max(1.0, std::abs(mu(i)))) {
      const std::size_t j = partner(i);
      if (j == order.size() || left < 2) continue;
      taken.push_back(j);
    }
    for (const std::size_t t : taken) {
      orbit.trivial[t] = 1;
      orbit.trivial_deviation = std::max(orbit.trivial_deviation, off_circle(t));
    }
    left -= taken.size();
  }
  orbit.largest_nontrivial = 0;
  for (std::size_t i = 0; i < order.size(); ++i) {
    if (orbit.trivial[i] == 0) {
      orbit.largest_nontrivial = std::max(orbit.largest_nontrivial, std::abs(mu(i)));
    }
  }
  orbit.stability = orbit.largest_nontrivial < 1 - margin   ? Stability::stable
                    : orbit.largest_nontrivial > 1 + margin ? Stability::unstable
                                                            : Stability::critical;
}

Eigen::MatrixXd monodromy_by_differences(const Model& model, const FlowSettings& settings,
                                         const Eigen::VectorXd& x0, double period, double step) {
  const Eigen::Index n = x0.size();
  const Eigen::Index m = n - static_cast<Eigen::Index>(model.quadratures());
  Flow flow(model, settings, 0);
  Eigen::MatrixXd phi(n, m);
  Eigen::VectorXd plus, minus;
  for (Eigen::Index c = 0; c < m; ++c) {
    const double h = step * std::max(1.0, std::abs(x0(c)));
    Eigen::VectorXd x = x0;
    x(c) = x0(c) + h;
    flow.shoot({x.data(), static_cast<std::size_t>(n)}, period, plus, nullptr);
    x(c) = x0(c) - h;
    flow.shoot({x.data(), static_cast<std::size_t>(n)}, period, minus, nullptr);
    phi.col(c) = (plus - minus) / (2 * h);
  }
  return phi;
}

std::vector<OrbitInvariant> conserved_invariants(const Model& model) {
  std::vector<OrbitInvariant> out;
  const std::optional<Linearisation> lin = model.linearisation();
  if (!lin || lin->rest_state.size() != static_cast<Eigen::Index>(model.state_size())) return out;
  for (Eigen::Index c = 0; c < lin->conserved_gradients.rows(); ++c) {
    const Eigen::VectorXd g = lin->conserved_gradients.row(c).transpose();
    const Eigen::MatrixXd h = static_cast<std::size_t>(c) < lin->conserved_hessians.size()
                                  ? lin->conserved_hessians[static_cast<std::size_t>(c)]
                                  : Eigen::MatrixXd::Zero(g.size(), g.size());
    const Eigen::VectorXd rest = lin->rest_state;
    out.push_back(
        {[=](const Eigen::VectorXd& x) {
           const Eigen::VectorXd d = x - rest;
           return g.dot(d) + 0.5 * d.dot(h * d);
         },
         [=](const Eigen::VectorXd& x) -> Eigen::VectorXd { return g + h * (x - rest); }});
  }
  return out;
}

void conclude_orbit(const Model& model, const OrbitSettings& settings, int trivial,
                    const DiscreteSymmetry& discrete, const Eigen::VectorXcd& eigenvalues,
                    Orbit& orbit) {
  const auto m = static_cast<Eigen::Index>(model.state_size() - model.quadratures());
  const double motion = rhs_at(model, orbit.state).head(m).lpNorm<Eigen::Infinity>() * orbit.period;
  bool shifted = false;
  for (double s : orbit.shifts) shifted = shifted || std::abs(s) > settings.tolerance;
  if (motion <=
          std::sqrt(settings.tolerance) * (1 + orbit.state.head(m).lpNorm<Eigen::Infinity>()) &&
      !shifted && discrete.power == 0) {
    orbit.status = OrbitStatus::equilibrium;
    orbit.reason = "Newton converged on a rest state (|f(x0)| T = " + std::to_string(motion) +
                   "): no cycle from this seed";
    return;
  }
  orbit.status = OrbitStatus::converged;
  if (eigenvalues.size() == 0) {
    classify(orbit, trivial, settings.stability_margin);
  } else {
    classify(orbit, eigenvalues, trivial, settings.stability_margin);
  }
}

Orbit converge_orbit(const Model& model, const OrbitSeed& seed, const OrbitSettings& settings,
                     std::span<const OrbitSymmetry> symmetries, int trivial,
                     std::span<const OrbitInvariant> invariants, const DiscreteSymmetry& discrete) {
  Orbit orbit;
  orbit.source = seed.source;
  orbit.rolls = discrete.power;
  const auto n = static_cast<Eigen::Index>(model.state_size());
  if (seed.state.size() != n || !(seed.period > 0) || !std::isfinite(seed.period) ||
      !seed.state.allFinite()) {
    orbit.status = OrbitStatus::no_seed;
    orbit.reason = "the seed is not a finite state of the model's size with a positive period";
    return orbit;
  }
  if (settings.segments > 1) {
    return converge_orbit_segments(model, seed, settings, symmetries, trivial, invariants,
                                   discrete);
  }
  solve_recording_failure(orbit, [&] {
    Shooting shooting(model, settings, symmetries, seed.state, invariants, discrete);
    const Eigen::Index m = shooting.motion();
    Eigen::VectorXd z(shooting.unknowns());
    z.head(m) = seed.state.head(m);
    z(m) = seed.period;
    for (std::size_t j = 0; j < symmetries.size(); ++j) {
      z(m + 1 + static_cast<Eigen::Index>(j)) = j < seed.shifts.size() ? seed.shifts[j] : 0.0;
    }
    // Broyden's method (orbit.hpp): the matrix formed at the seed, its closing rows updated
    // along every step, formed again where a step stalls.
    Shot shot = shooting.evaluate(z, true);
    Eigen::MatrixXd matrix = shot.matrix;
    bool exact = true;   // the matrix is the one formed at z
    int updates = 0;     // secant updates since it was formed
    bool secant = true;  // plain shots and secant updates; false: every shot with the matrix
    double last_step = kInfinity;
    for (;;) {
      const double scale = 1 + z.head(m).lpNorm<Eigen::Infinity>();
      orbit.residual = shot.norm;
      if (shot.norm <= settings.tolerance * scale &&
          last_step <= std::sqrt(settings.tolerance) * scale) {
        if (!exact) {
          // One Newton step with the matrix formed here: quadratic, it takes the secant
          // iterate's error (about the tolerance) to its square; the multipliers are then
          // those of the orbit it lands on.
          shot = shooting.evaluate(z, true);
          z += newton_step(shot.matrix, shot.residual);
          shot = shooting.evaluate(z, true);
          orbit.residual = shot.norm;
        }
        break;
      }
      if (orbit.iterations >= settings.max_iterations) {
        orbit.status = OrbitStatus::not_converged;
        orbit.reason = "no convergence in " + std::to_string(settings.max_iterations) +
                       " Newton iterations (max |x(T) - x(0)| = " + std::to_string(shot.norm) + ")";
        orbit.steps = shooting.steps();
        return;
      }
      // a shot of a stiff model may take seconds: a stop waits for one, not for the solve
      if (stop_requested()) throw Interrupted("stopped during an orbit's Newton iterations");
      ++orbit.iterations;
      const Eigen::VectorXd step = newton_step(matrix, shot.residual);
      double fraction = 1;
      Shot trial;
      Eigen::VectorXd next;
      bool reduced = false;
      for (int halving = 0; halving <= kMaxHalvings; ++halving, fraction /= 2) {
        next = z + fraction * step;
        if (!(next(m) > 0)) continue;
        try {
          trial = shooting.evaluate(next, !secant);
        } catch (const IntegrationError&) {
          continue;  // a step too far for the integrator: shorter
        }
        // Newton takes its shortest step even without a decrease: at the integration's noise
        // floor the residual no longer decreases, and the step then says converged
        if (trial.norm < shot.norm || (!secant && halving == kMaxHalvings)) {
          reduced = true;
          break;
        }
      }
      if (!reduced) {
        if (secant) {
          // no decrease along the secant direction, or the plain shots' noise floor (their
          // steps are not those the sensitivities' error test sets): Newton from here on
          secant = false;
          if (!exact) shot = shooting.evaluate(z, true);
          matrix = shot.matrix;
          exact = true;
          continue;
        }
        orbit.status = OrbitStatus::not_converged;
        orbit.reason =
            "the Newton step stalled (max |x(T) - x(0)| = " + std::to_string(shot.norm) + ")";
        orbit.steps = shooting.steps();
        return;
      }
      const Eigen::VectorXd taken = fraction * step;
      last_step = taken.lpNorm<Eigen::Infinity>();
      if (!secant) {
        matrix = trial.matrix;
      } else if (trial.norm > kStalled * shot.norm || ++updates >= kMaxUpdates) {
        updates = 0;
        trial = shooting.evaluate(next, true);
        matrix = trial.matrix;
        exact = true;
      } else {
        if (shot.norm > settings.tolerance * scale) {
          const Eigen::VectorXd change = (trial.residual - shot.residual).head(m);
          matrix.topRows(m) +=
              (change - matrix.topRows(m) * taken) * taken.transpose() / taken.squaredNorm();
        }
        matrix.bottomRows(matrix.rows() - m) = shooting.conditions(next);
        exact = false;
      }
      z = next;
      shot = std::move(trial);
    }
    orbit.state = shooting.start(z);
    orbit.period = z(m);
    orbit.shifts.assign(z.data() + m + 1, z.data() + z.size());
    orbit.monodromy = shot.monodromy.leftCols(m);
    orbit.steps = shooting.steps();
    conclude_orbit(model, settings, trivial, discrete, {}, orbit);
  });
  return orbit;
}

OrbitSeed transient_seed(const Model& model, const FlowSettings& settings, double transient,
                         double max_period, std::string& why,
                         std::span<const OrbitSymmetry> symmetries,
                         const DiscreteSymmetry& discrete) {
  OrbitSeed seed;
  seed.source = "transient";
  const std::size_t n = model.state_size();
  Eigen::VectorXd x(static_cast<Eigen::Index>(n));
  model.initial_state({x.data(), n});
  Flow flow(model, settings, 0);
  Eigen::VectorXd start = x;
  if (transient > 0) flow.shoot({x.data(), n}, transient, start, nullptr);
  const auto m = static_cast<Eigen::Index>(n - model.quadratures());
  const Eigen::VectorXd normal = rhs_at(model, start).head(m);
  if (!(normal.norm() > 0)) {
    why = "the transient ends at rest (f = 0): no cycle to seed";
    return seed;
  }
  constexpr int kSections = 4000;
  std::vector<double> times(kSections);
  for (int k = 0; k < kSections; ++k)
    times[static_cast<std::size_t>(k)] = max_period * (k + 1) / kSections;
  if (discrete.power != 0) {
    // The closest relative return: at each sample the shifts s minimising |r(s)|,
    // r = G^-k g(-s) x(t) - x_s, by Gauss-Newton from the previous sample's.
    const auto k = static_cast<Eigen::Index>(symmetries.size());
    std::vector<double> s(symmetries.size(), 0.0), best_s;
    double best = kInfinity, best_t = kNaN;
    const auto residual = [&](const Eigen::VectorXd& y, const std::vector<double>& at) {
      return Eigen::VectorXd(
          (pull_back(symmetries, at, y, discrete, -discrete.power) - start).head(m));
    };
    flow.sample(
        {start.data(), n}, max_period, times, {},
        [&](std::size_t, double t, std::span<const double> y) {
          const Eigen::VectorXd state =
              Eigen::Map<const Eigen::VectorXd>(y.data(), static_cast<Eigen::Index>(n));
          for (int iteration = 0; iteration < 2 && k > 0; ++iteration) {
            const Eigen::VectorXd r = residual(state, s);
            Eigen::MatrixXd jac(m, k);
            for (Eigen::Index j = 0; j < k; ++j) {
              std::vector<double> plus = s, minus = s;
              plus[static_cast<std::size_t>(j)] += kSymmetryStep;
              minus[static_cast<std::size_t>(j)] -= kSymmetryStep;
              jac.col(j) = (residual(state, plus) - residual(state, minus)) / (2 * kSymmetryStep);
            }
            const Eigen::VectorXd step = least_squares(jac).solve(-r);
            for (Eigen::Index j = 0; j < k; ++j) s[static_cast<std::size_t>(j)] += step(j);
          }
          const double distance = residual(state, s).norm();
          if (distance < best) {
            best = distance;
            best_t = t;
            best_s = s;
          }
        },
        [](std::size_t, double, std::span<const double>) {});
    if (!(best_t < times.back())) {
      why = "no relative return (G^" + std::to_string(discrete.power) +
            ") within max_period = " + std::to_string(max_period) + " s after the transient";
      return seed;
    }
    seed.state = start;
    seed.period = best_t;
    seed.shifts = best_s;
    return seed;
  }
  // g(t) = f(x_s) . (x(t) - x_s) starts rising through 0; its first rise through 0 again is
  // the return to the section.
  double previous = 0, previous_t = 0, found = kNaN;
  bool negative = false;
  flow.sample(
      {start.data(), n}, max_period, times, {},
      [&](std::size_t, double t, std::span<const double> y) {
        if (std::isfinite(found)) return;
        Eigen::Map<const Eigen::VectorXd> state(y.data(), m);
        const double g = normal.dot(state - start.head(m));
        if (negative && previous < 0 && g >= 0) {
          found = previous_t + (t - previous_t) * (-previous) / (g - previous);
        }
        negative = negative || g < 0;
        previous = g;
        previous_t = t;
      },
      [](std::size_t, double, std::span<const double>) {});
  if (!std::isfinite(found)) {
    why = "no return to the section within max_period = " + std::to_string(max_period) +
          " s after the transient";
    return seed;
  }
  seed.state = start;
  seed.period = found;
  return seed;
}

std::vector<double> orbit_observables(const Model& model, const ModelInfo& info, const Orbit& orbit,
                                      const FlowSettings& settings,
                                      const OrbitObservation& observation,
                                      std::span<const OrbitSymmetry> symmetries,
                                      const DiscreteSymmetry& discrete) {
  const std::size_t n = model.state_size();
  const std::size_t m = n - model.quadratures();
  const double period = orbit.period;
  // The sample times, each as (period c, phase).
  const auto samples =
      static_cast<std::size_t>(std::floor(observation.t_end / observation.sample_dt + 1e-9)) + 1;
  std::vector<double> times;
  for (std::size_t k = 0; k < samples; ++k)
    times.push_back(std::min(observation.t_end, static_cast<double>(k) * observation.sample_dt));
  if (times.back() < observation.t_end) times.push_back(observation.t_end);
  std::vector<double> phases(times.size());
  std::vector<long> cycles(times.size());
  for (std::size_t k = 0; k < times.size(); ++k) {
    cycles[k] = static_cast<long>(std::floor(times[k] / period));
    phases[k] = times[k] - static_cast<double>(cycles[k]) * period;
  }
  std::vector<std::size_t> by_phase(times.size());
  std::iota(by_phase.begin(), by_phase.end(), std::size_t{0});
  std::stable_sort(by_phase.begin(), by_phase.end(),
                   [&](std::size_t a, std::size_t b) { return phases[a] < phases[b]; });
  // the phases in order, then the period itself: its state gives the quadratures' increase
  std::vector<double> sorted(times.size() + 1);
  for (std::size_t i = 0; i < by_phase.size(); ++i) sorted[i] = phases[by_phase[i]];
  sorted.back() = period;
  std::vector<Eigen::VectorXd> states(times.size());
  struct Event {
    std::size_t which;
    double t;
    Eigen::VectorXd state;
  };
  std::vector<Event> events;
  std::vector<int> directions;
  for (const EventSpec& e : info.events) directions.push_back(e.direction);
  Flow flow(model, settings, 0);
  Eigen::VectorXd end;
  flow.sample(
      {orbit.state.data(), n}, period, sorted, directions,
      [&](std::size_t i, double, std::span<const double> y) {
        (i < by_phase.size() ? states[by_phase[i]] : end) =
            Eigen::Map<const Eigen::VectorXd>(y.data(), static_cast<Eigen::Index>(n));
      },
      [&](std::size_t which, double t, std::span<const double> y) {
        if (t < period) {
          events.push_back(
              {which, t,
               Eigen::Map<const Eigen::VectorXd>(y.data(), static_cast<Eigen::Index>(n))});
        }
      });
  const Eigen::VectorXd increase = end.tail(static_cast<Eigen::Index>(n - m)) -
                                   orbit.state.tail(static_cast<Eigen::Index>(n - m));
  // The state of the c-th period at phase x: g(c s) G^(c k) x, quadratures plus c times their
  // increase.
  auto continued = [&](const Eigen::VectorXd& x, long c) {
    Eigen::VectorXd y = x;
    if ((!symmetries.empty() || discrete.power != 0) && c != 0) {
      std::vector<double> back(orbit.shifts.size());
      for (std::size_t j = 0; j < back.size(); ++j)
        back[j] = -static_cast<double>(c) * orbit.shifts[j];
      y = pull_back(symmetries, back, x, discrete, static_cast<int>(c) * discrete.power);
    }
    y.tail(static_cast<Eigen::Index>(n - m)) += static_cast<double>(c) * increase;
    return y;
  };
  std::unique_ptr<Observer> observer = model.observer();
  std::size_t next_event = 0;
  long event_cycle = 0;
  for (std::size_t k = 0; k < times.size(); ++k) {
    // events before this sample, in time order
    while (!events.empty()) {
      const Event& e = events[next_event];
      const double t = static_cast<double>(event_cycle) * period + e.t;
      if (t >= times[k]) break;
      const Eigen::VectorXd y = continued(e.state, event_cycle);
      observer->event(e.which, t, {y.data(), n});
      if (++next_event == events.size()) {
        next_event = 0;
        ++event_cycle;
      }
    }
    const Eigen::VectorXd y = continued(states[k], cycles[k]);
    if (!observer->sample(times[k], {y.data(), n})) break;
  }
  std::vector<double> values(info.observables.size(), kNaN);
  observer->finish(values);
  return values;
}

std::vector<double> orbit_series(const Model& model, const ModelInfo& info, const Orbit& orbit,
                                 const FlowSettings& settings, std::vector<double>& times) {
  std::size_t width = 0;
  for (const QuantitySpec& q : info.series) width += q.width;
  times.clear();
  for (int k = 0; k <= kOrbitSeriesSamples; ++k) {
    times.push_back(orbit.period * k / kOrbitSeriesSamples);
  }
  std::vector<double> rows(times.size() * width);
  Flow flow(model, settings, 0);
  flow.sample(
      {orbit.state.data(), model.state_size()}, orbit.period, times, {},
      [&](std::size_t k, double t, std::span<const double> y) {
        model.series(t, y, std::span<double>(rows).subspan(k * width, width));
      },
      [](std::size_t, double, std::span<const double>) {});
  return rows;
}

}  // namespace oddsweep
