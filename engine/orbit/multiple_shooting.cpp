// Multiple shooting and the eigenvalues of a product of segments (multiple_shooting.hpp has
// the system).
#include "multiple_shooting.hpp"

#include "eigen_decomposition.hpp"
#include "error.hpp"
#include "stop.hpp"
#include "shooting.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <numbers>
#include <string>
#include <vector>

namespace oddsweep {

namespace {

/// Halvings of a Newton step that does not reduce the residual before the solve gives up.
constexpr int kMaxHalvings = 8;

}  // namespace

Segments::Segments(const Model& model, const OrbitSettings& settings,
                   std::span<const OrbitSymmetry> symmetries, const Eigen::VectorXd& reference,
                   std::span<const OrbitInvariant> invariants, const DiscreteSymmetry& discrete)
    : model_(model),
      settings_(settings),
      pulled_back_(!symmetries.empty() || discrete.power != 0),
      count_(settings.segments),
      first_(model, settings, symmetries, reference, invariants, discrete),
      mo_(first_.motion()),
      k_(first_.unknowns() - mo_ - 1),
      conditions_(first_.equations() - mo_) {
  if (count_ > 1) rest_.emplace(model, settings, std::span<const OrbitSymmetry>{}, reference);
}

Eigen::VectorXd Segments::first(const Eigen::VectorXd& z) const {
  Eigen::VectorXd out(mo_ + 1 + k_);
  out.head(mo_) = z.head(mo_);
  out(mo_) = period(z) / count_;
  out.tail(k_) = z.tail(k_);
  return out;
}

Eigen::VectorXd Segments::unknowns_from(const OrbitSeed& seed) {
  const Eigen::Index time = closing();
  Eigen::VectorXd z(unknowns());
  z.head(mo_) = seed.state.head(mo_);
  z(time) = seed.period;
  for (Eigen::Index j = 0; j < k_; ++j) {
    const auto s = static_cast<std::size_t>(j);
    z(time + 1 + j) = s < seed.shifts.size() ? seed.shifts[s] : 0.0;
  }
  const double step = seed.period / count_;
  if (seed.curve && !pulled_back_) {
    for (int i = 1; i < count_; ++i) z.segment(i * mo_, mo_) = seed.curve(i * step).head(mo_);
  } else if (count_ > 1) {
    // the pulled-back solution from x_1 = P phi_{T/m}(x_0), sampled at the segments' starts
    Eigen::VectorXd x1 = start(z);
    x1.head(mo_) = first_.evaluate(first(z), false).residual.head(mo_) + z.head(mo_);
    z.segment(mo_, mo_) = x1.head(mo_);
    std::vector<double> times;
    for (int i = 2; i < count_; ++i) times.push_back((i - 1) * step);
    if (!times.empty()) {
      Flow flow(model_, settings_.flow, 0);
      flow.sample(
          {x1.data(), static_cast<std::size_t>(x1.size())}, times.back(), times, {},
          [&](std::size_t k, double, std::span<const double> y) {
            z.segment(static_cast<Eigen::Index>(k + 2) * mo_, mo_) =
                Eigen::Map<const Eigen::VectorXd>(y.data(), mo_);
          },
          [](std::size_t, double, std::span<const double>) {});
    }
  }
  return z;
}

Segments::Result Segments::evaluate(const Eigen::VectorXd& z, bool with_matrix) {
  Result out;
  if (count_ == 1) {
    Shot shot = first_.evaluate(z, with_matrix);
    out.residual = std::move(shot.residual);
    out.matrix = std::move(shot.matrix);
    out.norm = shot.norm;
    if (with_matrix) out.blocks.push_back(std::move(shot.monodromy));
    return out;
  }
  const Eigen::Index rows = closing(), time = closing();
  const double m = count_;
  out.residual.resize(equations());
  if (with_matrix) out.matrix = Eigen::MatrixXd::Zero(equations(), unknowns());
  for (int i = 0; i < count_; ++i) {
    const Eigen::Index at = i * mo_, next = ((i + 1) % count_) * mo_;
    Shot shot;
    if (i == 0) {
      shot = first_.evaluate(first(z), with_matrix);
      out.residual.tail(conditions_) = shot.residual.tail(conditions_);
    } else {
      Eigen::VectorXd zi(mo_ + 1);
      zi.head(mo_) = z.segment(at, mo_);
      zi(mo_) = period(z) / m;
      shot = rest_->evaluate(zi, with_matrix);
    }
    // the Shooting's residual is the segment's end less its start
    out.residual.segment(at, mo_) =
        shot.residual.head(mo_) + z.segment(at, mo_) - z.segment(next, mo_);
    if (!with_matrix) continue;
    out.matrix.block(at, at, mo_, mo_) = shot.monodromy;
    out.matrix.block(at, next, mo_, mo_) -= Eigen::MatrixXd::Identity(mo_, mo_);
    out.matrix.block(at, time, mo_, 1) = shot.matrix.block(0, mo_, mo_, 1) / m;
    if (i == 0) {
      out.matrix.block(at, time + 1, mo_, k_) = shot.matrix.block(0, mo_ + 1, mo_, k_);
      out.matrix.block(rows, 0, conditions_, mo_) =
          shot.matrix.bottomRows(conditions_).leftCols(mo_);
    }
    out.blocks.push_back(shot.monodromy);
  }
  out.norm = out.residual.head(rows).lpNorm<Eigen::Infinity>();
  return out;
}

Eigen::MatrixXd Segments::conditions(const Eigen::VectorXd& z) const {
  if (count_ == 1) return first_.conditions(z);
  // the first segment's rows act on x_0 alone (Shooting::conditions: zero on T and s)
  Eigen::MatrixXd rows = Eigen::MatrixXd::Zero(conditions_, unknowns());
  rows.leftCols(mo_) = first_.conditions(first(z)).leftCols(mo_);
  return rows;
}

Eigen::MatrixXd segments_monodromy(std::span<const Eigen::MatrixXd> blocks) {
  Eigen::MatrixXd product = blocks.front();
  for (std::size_t i = 1; i < blocks.size(); ++i) product = blocks[i] * product;
  return product;
}

void classify_segments(Orbit& orbit, std::span<const Eigen::MatrixXd> blocks, int trivial,
                       double margin) {
  orbit.monodromy = segments_monodromy(blocks);
  const Eigen::VectorXcd values =
      blocks.size() > 1 ? product_eigenvalues(blocks) : Eigen::VectorXcd();
  if (values.size() == 0) {
    classify(orbit, trivial, margin);
  } else {
    classify(orbit, values, trivial, margin);
  }
}

Eigen::VectorXcd product_eigenvalues(std::span<const Eigen::MatrixXd> blocks) {
  const auto m = static_cast<Eigen::Index>(blocks.size());
  const Eigen::Index n = blocks.front().rows();
  if (m == 1) {
    const EigenDecomposition eig = eigen_decomposition(blocks.front(), false);
    return eig.converged ? eig.values : Eigen::VectorXcd();
  }
  Eigen::MatrixXd cyclic = Eigen::MatrixXd::Zero(m * n, m * n);
  cyclic.block(0, (m - 1) * n, n, n) = blocks.back();
  for (Eigen::Index i = 0; i + 1 < m; ++i) {
    cyclic.block((i + 1) * n, i * n, n, n) = blocks[static_cast<std::size_t>(i)];
  }
  const EigenDecomposition eig = eigen_decomposition(cyclic, false);
  if (!eig.converged) return {};
  const double inner = std::numbers::pi / (2.0 * static_cast<double>(m)), outer = 3 * inner;
  std::vector<std::complex<double>> picked;
  for (Eigen::Index i = 0; i < eig.values.size(); ++i) {
    const std::complex<double> root = eig.values(i);
    const double angle = std::abs(std::arg(root));
    if (angle < inner || (angle <= outer && root.imag() > 0)) {
      // a real root's power stays real; std::pow of a complex one rounds its argument
      picked.push_back(root.imag() == 0
                           ? std::complex<double>(std::pow(root.real(), static_cast<int>(m)))
                           : std::pow(root, static_cast<int>(m)));
    }
  }
  if (static_cast<Eigen::Index>(picked.size()) == n) {
    return Eigen::Map<const Eigen::VectorXcd>(picked.data(), n);
  }
  const EigenDecomposition direct = eigen_decomposition(segments_monodromy(blocks), false);
  return direct.converged ? direct.values : Eigen::VectorXcd();
}

Orbit converge_orbit_segments(const Model& model, const OrbitSeed& seed,
                              const OrbitSettings& settings,
                              std::span<const OrbitSymmetry> symmetries, int trivial,
                              std::span<const OrbitInvariant> invariants,
                              const DiscreteSymmetry& discrete, Eigen::VectorXd* unknowns) {
  Orbit orbit;
  orbit.source = seed.source;
  orbit.rolls = discrete.power;
  const int count = settings.segments;
  solve_recording_failure(orbit, [&] {
    Segments system(model, settings, symmetries, seed.state, invariants, discrete);
    const Eigen::Index time = system.closing();
    Eigen::VectorXd z = system.unknowns_from(seed);
    Segments::Result at = system.evaluate(z, true);
    double last_step = kInfinity;
    for (;;) {
      const double scale = 1 + z.head(time).lpNorm<Eigen::Infinity>();
      orbit.residual = at.norm;
      if (at.norm <= settings.tolerance * scale &&
          last_step <= std::sqrt(settings.tolerance) * scale) {
        break;
      }
      if (orbit.iterations >= settings.max_iterations) {
        orbit.status = OrbitStatus::not_converged;
        orbit.reason = "no convergence in " + std::to_string(settings.max_iterations) +
                       " Newton iterations of " + std::to_string(count) +
                       " segments (max |r| = " + std::to_string(at.norm) + ")";
        orbit.steps = system.steps();
        return;
      }
      // a shot of a stiff model may take seconds: a stop waits for one, not for the solve
      if (stop_requested()) throw Interrupted("stopped during an orbit's Newton iterations");
      ++orbit.iterations;
      const Eigen::VectorXd direction = newton_step(at.matrix, at.residual);
      double fraction = 1;
      bool reduced = false;
      Eigen::VectorXd next;
      Segments::Result trial;
      for (int halving = 0; halving <= kMaxHalvings && !reduced; ++halving, fraction /= 2) {
        next = z + fraction * direction;
        if (!(next(time) > 0)) continue;
        try {
          trial = system.evaluate(next, true);
        } catch (const IntegrationError&) {
          continue;  // a step too far for the integrator: shorter
        }
        // the shortest step is taken even without a decrease: at the integration's noise
        // floor the residual no longer decreases, and the step then says converged
        reduced = trial.norm < at.norm || halving == kMaxHalvings;
      }
      if (!reduced) {
        orbit.status = OrbitStatus::not_converged;
        orbit.reason = "the Newton step of " + std::to_string(count) +
                       " segments stalled (max |r| = " + std::to_string(at.norm) + ")";
        orbit.steps = system.steps();
        return;
      }
      last_step = (next - z).lpNorm<Eigen::Infinity>();
      z = std::move(next);
      at = std::move(trial);
    }
    orbit.state = system.start(z);
    orbit.period = system.period(z);
    orbit.shifts.assign(z.data() + time + 1, z.data() + z.size());
    orbit.monodromy = segments_monodromy(at.blocks);
    orbit.steps = system.steps();
    if (unknowns != nullptr) *unknowns = z;
    // empty where the cyclic matrix's eigenvalues did not converge: then the product's
    conclude_orbit(model, settings, trivial, discrete, product_eigenvalues(at.blocks), orbit);
  });
  return orbit;
}

}  // namespace oddsweep
