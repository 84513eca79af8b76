// The vertex lattice against exact facts: momentum and energy conservation, Eq. (1), motor
// work around a cycle, the analytic Jacobian against central differences (with contacts),
// the mirror symmetry kappa_a -> -kappa_a, linear stability (zero modes, excluded hinge-free
// modes, thresholds converging in k, eigenvalue vs simulated growth rate, the sense of the
// amplified wave), the contact law (restitution, friction), anchors and the bond strain.
//
// Hardware values (docs/physics/README.md#hardware-values): m = 0.2 kg, a = 0.075 m,
// kappa = 48e-3 N m/rad, Q = 2.6 with I = m a^2, Gamma = sqrt(I kappa) / Q, tau_max = 12e-3 N m.
#include "contact.hpp"
#include "error.hpp"
#include "geometry.hpp"
#include "integrate.hpp"
#include "lattice.hpp"
#include "model_run.hpp"
#include "registry.hpp"
#include "search.hpp"

#include <Eigen/Eigenvalues>
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <functional>
#include <memory>
#include <numbers>
#include <random>
#include <string>
#include <vector>

namespace os = oddsweep::studies;
using Eigen::Vector2d;
using std::numbers::pi;

namespace {

constexpr double kMass = 0.2, kArm = 0.075, kKappa = 48e-3, kQuality = 2.6, kTauMax = 12e-3;
const double kGamma = std::sqrt(kMass * kArm * kArm * kKappa) / kQuality;

os::LatticeParameters hardware(double k, double kappa_a) {
  os::LatticeParameters p;
  p.bond_stiffness = k;
  p.hinge_stiffness = kKappa;
  p.hinge_damping = kGamma;
  p.odd_stiffness = kappa_a;
  return p;
}

std::vector<double> rest(const os::Lattice& lattice) {
  std::vector<double> y(lattice.state_size());
  lattice.rest_state(y);
  return y;
}

/// Rest state with every free position moved by up to `dx` and velocities up to `dv`.
std::vector<double> perturbed(const os::Lattice& lattice, std::mt19937& rng, double dx, double dv) {
  std::vector<double> y = rest(lattice);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const std::size_t P = lattice.coordinates();
  for (std::size_t p = 0; p < P; ++p) {
    y[p] += dx * u(rng);
    y[P + p] += dv * u(rng);
  }
  return y;
}

/// Generalised forces Q = M q'' from the rhs.
std::vector<double> forces(const os::Lattice& lattice, const std::vector<double>& y) {
  std::vector<double> dydt(y.size());
  lattice.rhs(y, dydt);
  const std::size_t P = lattice.coordinates();
  std::vector<double> q(P);
  for (int v = 0; v < static_cast<int>(lattice.geometry().vertices.size()); ++v) {
    for (int axis = 0; axis < 2; ++axis) {
      const int s = lattice.coordinate(v, axis);
      if (s >= 0) q[s] = lattice.geometry().vertices[v].mass * dydt[P + s];
    }
  }
  for (std::size_t b = 0; b < lattice.environment().bodies.size(); ++b) {
    const auto& body = lattice.environment().bodies[b];
    const int B = lattice.body_coordinate(static_cast<int>(b));
    q[B] = body.mass * dydt[P + B];
    q[B + 1] = body.mass * dydt[P + B + 1];
    q[B + 2] = body.inertia * dydt[P + B + 2];
  }
  return q;
}

/// A LatticeModel with a test observer: the thin layer a registered study adds.
class ObservedLattice : public os::LatticeModel {
 public:
  using Factory = std::function<std::unique_ptr<oddsweep::Observer>(const os::Lattice&)>;
  ObservedLattice(std::shared_ptr<const os::Lattice> lattice, std::vector<double> y0,
                  Factory factory)
      : LatticeModel(std::move(lattice), std::move(y0)), factory_(std::move(factory)) {}
  std::unique_ptr<oddsweep::Observer> observer() const override { return factory_(lattice()); }

 private:
  Factory factory_;
};

std::vector<double> run(const oddsweep::Model& model, std::size_t observables,
                        const oddsweep::IntegratorSettings& settings) {
  oddsweep::ModelInfo info;
  info.name = "lattice_test";
  for (std::size_t k = 0; k < observables; ++k) {
    info.observables.push_back({"value" + std::to_string(k), "1", "test value"});
  }
  oddsweep::Integrator integrator(settings);
  const oddsweep::RunResult result = integrator.run(model, info, false);
  EXPECT_EQ(result.status, oddsweep::JobStatus::ok) << result.message;
  return result.observables;
}

oddsweep::IntegratorSettings tight(double t_end, double sample_dt = 0.01) {
  oddsweep::IntegratorSettings s;
  s.rtol = 1e-12;
  s.atol = 1e-14;
  s.t_end = t_end;
  s.sample_dt = s.record_dt = sample_dt;
  return s;
}

/// Largest relative drift of momentum, angular momentum and energy from their initial values.
class ConservationObserver : public oddsweep::Observer {
 public:
  explicit ConservationObserver(const os::Lattice& lattice) : lattice_(lattice) {}
  bool sample(double, std::span<const double> y) override {
    const Vector2d p = lattice_.momentum(y);
    const double l = lattice_.angular_momentum(y), e = lattice_.energy(y);
    if (first_) {
      p0_ = p, l0_ = l, e0_ = e, first_ = false;
    }
    drift_[0] = std::max(drift_[0], (p - p0_).norm() / p0_.norm());
    drift_[1] = std::max(drift_[1], std::abs(l - l0_) / std::abs(l0_));
    drift_[2] = std::max(drift_[2], std::abs(e - e0_) / std::abs(e0_));
    return true;
  }
  void finish(std::span<double> values) override {
    for (int k = 0; k < 3; ++k) values[k] = drift_[k];
  }

 private:
  const os::Lattice& lattice_;
  bool first_ = true;
  Vector2d p0_;
  double l0_ = 0, e0_ = 0;
  double drift_[3] = {0, 0, 0};
};

std::vector<double> conservation_drift(std::shared_ptr<const os::Lattice> lattice,
                                       std::vector<double> y0, double t_end) {
  const ObservedLattice model(std::move(lattice), std::move(y0), [](const os::Lattice& l) {
    return std::make_unique<ConservationObserver>(l);
  });
  return run(model, 3, tight(t_end));
}

/// Gives the lattice (y0) a rigid velocity (vx, vy) plus a spin w about the origin.
void add_rigid_velocity(const os::Lattice& lattice, std::vector<double>& y, double vx, double vy,
                        double w) {
  const std::size_t P = lattice.coordinates();
  for (int v = 0; v < static_cast<int>(lattice.geometry().vertices.size()); ++v) {
    const Vector2d r = lattice.position(v, y);
    const Vector2d u(vx - w * r.y(), vy + w * r.x());
    for (int axis = 0; axis < 2; ++axis) {
      if (lattice.coordinate(v, axis) >= 0) y[P + lattice.coordinate(v, axis)] += u[axis];
    }
  }
}

}  // namespace

// ---- conservation laws -----------------------------------------------------------------------

TEST(Lattice, ForcesSumToZeroWithZeroTorqueAtRandomStates) {
  std::mt19937 rng(7);
  const os::HoneycombOptions wall{.rows = 3, .columns = 4};
  for (const double tau_max : {kTauMax, 1e-4}) {  // linear and saturated motors
    for (const os::Geometry& g : {os::ring(6, kArm, kMass, true), os::honeycomb(wall)}) {
      os::LatticeParameters p = hardware(2e3, 0.03);
      p.bond_damping = 0.5;
      p.max_motor_torque = tau_max;
      const os::Lattice lattice(g, p);
      for (int trial = 0; trial < 20; ++trial) {
        const std::vector<double> y = perturbed(lattice, rng, 0.2 * kArm, 0.5);
        const std::vector<double> q = forces(lattice, y);
        Vector2d total = Vector2d::Zero();
        double torque = 0, force_scale = 0, torque_scale = 0;
        for (int v = 0; v < static_cast<int>(g.vertices.size()); ++v) {
          const Vector2d f(q[lattice.coordinate(v, 0)], q[lattice.coordinate(v, 1)]);
          const Vector2d r = lattice.position(v, y);
          total += f;
          torque += r.x() * f.y() - r.y() * f.x();
          force_scale += f.norm();
          torque_scale += r.norm() * f.norm();
        }
        EXPECT_LT(total.norm(), 1e-12 * force_scale);
        EXPECT_LT(std::abs(torque), 1e-12 * torque_scale);
      }
    }
  }
}

TEST(Lattice, FreeRingWithMotorsConservesMomentumOverARun) {
  // No damping, kappa_a above threshold: the ring deforms and spins but P and L stay.
  os::LatticeParameters p = hardware(1e3, 0.03);
  p.hinge_damping = 0.0;
  p.max_motor_torque = kTauMax;
  auto lattice = std::make_shared<const os::Lattice>(os::ring(6, kArm, kMass, true), p);
  std::mt19937 rng(3);
  std::vector<double> y0 = perturbed(*lattice, rng, 0.05 * kArm, 0.05);
  add_rigid_velocity(*lattice, y0, 0.1, -0.05, 2.0);
  const std::vector<double> drift = conservation_drift(lattice, y0, 2.0);
  EXPECT_LT(drift[0], 1e-9) << "linear momentum";
  EXPECT_LT(drift[1], 1e-9) << "angular momentum";
  EXPECT_GT(drift[2], 1e-3) << "the motors do work, energy must change";
  std::printf("[ measured ] free ring, motors on: |dP|/|P| = %.3g, |dL|/|L| = %.3g\n", drift[0],
              drift[1]);
}

TEST(Lattice, PassiveUndampedRingConservesEnergy) {
  os::LatticeParameters p = hardware(1e3, 0.0);
  p.hinge_damping = 0.0;
  auto lattice = std::make_shared<const os::Lattice>(os::ring(6, kArm, kMass, true), p);
  std::mt19937 rng(5);
  std::vector<double> y0 = perturbed(*lattice, rng, 0.05 * kArm, 0.1);
  add_rigid_velocity(*lattice, y0, 0.02, 0.01, 2.0);
  const std::vector<double> drift = conservation_drift(lattice, y0, 2.0);
  EXPECT_LT(drift[0], 1e-9);
  EXPECT_LT(drift[1], 1e-9);
  EXPECT_LT(drift[2], 1e-7) << "energy";
  std::printf("[ measured ] passive ring: |dE|/E = %.3g\n", drift[2]);
}

TEST(Lattice, AnchoredHoneycombConservesEnergyOnTheSparseSolver) {
  // 128 states: CVODE with KLU on the sparse Jacobian. Anchors do no work.
  const os::HoneycombOptions wall{.rows = 3, .columns = 4, .anchor_bottom = true};
  os::LatticeParameters p = hardware(1e3, 0.0);
  p.hinge_damping = 0.0;
  auto lattice = std::make_shared<const os::Lattice>(os::honeycomb(wall), p);
  ASSERT_GE(lattice->state_size(), 64u);
  std::mt19937 rng(29);
  const std::vector<double> y0 = perturbed(*lattice, rng, 0.02 * kArm, 0.05);
  const ObservedLattice model(
      lattice, y0, [](const os::Lattice& l) { return std::make_unique<ConservationObserver>(l); });
  oddsweep::IntegratorSettings s = tight(0.5);
  s.linear_solver = oddsweep::LinearSolver::sparse;
  const std::vector<double> drift = run(model, 3, s);
  EXPECT_LT(drift[2], 1e-8) << "energy";
  std::printf("[ measured ] anchored honeycomb (KLU): |dE|/E = %.3g\n", drift[2]);
}

TEST(Lattice, ElasticBounceOnAWallUnderGravityConservesEnergy) {
  // Contact elastic energy, gravity and lattice energy together; the wall takes momentum.
  os::LatticeParameters p = hardware(1e3, 0.0);
  p.hinge_damping = 0.0;
  os::Environment env;
  env.walls.push_back({0.0, -0.1, 0.0, 1.0});
  env.contact.stiffness = 2e3;
  env.contact.smoothing = 1e-4;
  env.gravity_y = -1.0;
  os::Geometry g = os::ring(6, kArm, kMass, false, 0.0, 0.0);
  auto lattice = std::make_shared<const os::Lattice>(g, p, env);
  std::vector<double> y0 = rest(*lattice);
  add_rigid_velocity(*lattice, y0, 0.05, -0.3, 1.0);
  const std::vector<double> drift = conservation_drift(lattice, y0, 1.0);
  EXPECT_LT(drift[2], 1e-7) << "energy";
  EXPECT_GT(drift[0], 0.5) << "the wall must have reversed the momentum";
  std::printf("[ measured ] elastic bounce: |dE|/E = %.3g\n", drift[2]);
}

TEST(Lattice, ProjectileContactsConserveTotalMomentum) {
  // A disc thrown at a motorized ring off-centre, with contact damping and friction: lattice +
  // body momentum and angular momentum are conserved; the contact dissipates energy.
  os::Environment env;
  os::Body disc;
  disc.radius = 0.05;
  disc.mass = 0.5;
  disc.inertia = 0.5 * disc.mass * disc.radius * disc.radius;
  disc.x = 0.03;
  disc.y = -0.25;
  disc.vy = 0.4;
  disc.spin = 2.0;
  env.bodies.push_back(disc);
  env.contact = {3e3, 2.0, 1e-4, 0.4, 0.02};
  os::LatticeParameters p = hardware(1e3, 0.02);
  p.max_motor_torque = kTauMax;
  auto lattice = std::make_shared<const os::Lattice>(os::ring(12, kArm, kMass, true), p, env);
  std::vector<double> y0 = rest(*lattice);
  add_rigid_velocity(*lattice, y0, 0.01, 0.0, 0.1);
  const std::vector<double> drift = conservation_drift(lattice, y0, 1.0);
  EXPECT_LT(drift[0], 1e-9) << "linear momentum";
  EXPECT_LT(drift[1], 1e-9) << "angular momentum";
  std::printf("[ measured ] disc on ring: |dP|/|P| = %.3g, |dL|/|L| = %.3g\n", drift[0], drift[1]);
}

// ---- Eq. (1) and the motors' work -----------------------------------------------------------

TEST(Lattice, TwoHingeChainHasTheOddBlocksHingeTorquesExactly) {
  const double theta0 = 2.0, kappa_a = 0.017;
  os::LatticeParameters p = hardware(1e4, kappa_a);
  const os::Geometry g = os::open_chain({theta0, theta0}, kArm, kMass, true);
  const os::Lattice lattice(g, p);
  for (const auto& [d1, d2] :
       {std::pair{1e-3, -2e-3}, std::pair{-3e-4, 5e-4}, std::pair{0.2, 0.1}}) {
    // Bonds at rest length, angles theta0 + d: the chain builder's positions.
    const os::Geometry bent = os::open_chain({theta0 + d1, theta0 + d2}, kArm, kMass, true);
    std::vector<double> y(lattice.state_size(), 0.0);
    for (int v = 0; v < 4; ++v) {
      y[lattice.coordinate(v, 0)] = bent.vertices[v].x;
      y[lattice.coordinate(v, 1)] = bent.vertices[v].y;
    }
    const os::HingeState h1 = lattice.hinge(0, y), h2 = lattice.hinge(1, y);
    EXPECT_NEAR(h1.deviation, d1, 1e-15);
    EXPECT_NEAR(h2.deviation, d2, 1e-15);
    // tau = M dtheta, M = [[-kappa, -kappa_a], [kappa_a, -kappa]].
    const double t1 = -kKappa * h1.deviation - kappa_a * h2.deviation;
    const double t2 = kappa_a * h1.deviation - kKappa * h2.deviation;
    EXPECT_NEAR(h1.torque, t1, 1e-15 * std::abs(t1));
    EXPECT_NEAR(h2.torque, t2, 1e-15 * std::abs(t2));
    EXPECT_EQ(h1.motor_torque, -kappa_a * h2.deviation);
    EXPECT_EQ(h2.motor_torque, kappa_a * h1.deviation);
    // The vertex forces are the torques' conjugate forces: Q . dr/dtheta_h = tau_h.
    const std::vector<double> q = forces(lattice, y);
    for (int h = 0; h < 2; ++h) {
      const double step = 1e-6;
      std::vector<double> plus{theta0 + d1, theta0 + d2}, minus = plus;
      plus[h] += step;
      minus[h] -= step;
      const os::Geometry gp = os::open_chain(plus, kArm, kMass, false);
      const os::Geometry gm = os::open_chain(minus, kArm, kMass, false);
      double work = 0;
      for (int v = 0; v < 4; ++v) {
        work += q[lattice.coordinate(v, 0)] * (gp.vertices[v].x - gm.vertices[v].x) / (2 * step);
        work += q[lattice.coordinate(v, 1)] * (gp.vertices[v].y - gm.vertices[v].y) / (2 * step);
      }
      const double tau = h == 0 ? h1.torque : h2.torque;
      EXPECT_NEAR(work, tau, 1e-7 * std::abs(tau));
    }
  }
  // Saturated: |kappa_a dtheta| > tau_max gives exactly +-tau_max.
  p.max_motor_torque = 1e-3;
  const os::Lattice saturated(g, p);
  const os::Geometry bent = os::open_chain({theta0 + 0.1, theta0 - 0.2}, kArm, kMass, true);
  std::vector<double> y(saturated.state_size(), 0.0);
  for (int v = 0; v < 4; ++v) {
    y[saturated.coordinate(v, 0)] = bent.vertices[v].x;
    y[saturated.coordinate(v, 1)] = bent.vertices[v].y;
  }
  EXPECT_EQ(saturated.hinge(0, y).motor_torque, 1e-3);  // -kappa_a (-0.2) > 0
  EXPECT_EQ(saturated.hinge(1, y).motor_torque, 1e-3);  // kappa_a (0.1) > 0
}

TEST(Lattice, MotorWorkAroundAClosedCycleIsTwiceKappaATimesTheArea) {
  // Imposed quasi-static cycle dtheta = A (cos s, sin s), counter-clockwise in the
  // (dtheta_1, dtheta_2) plane, bonds at rest length: W = oint Q . dr with the lattice's own
  // forces. Passive hinges and bonds are conservative and give nothing around the loop.
  const double theta0 = 2.0, kappa_a = 0.02, amplitude = 0.2;
  const os::Lattice lattice(os::open_chain({theta0, theta0}, kArm, kMass, true),
                            hardware(1e4, kappa_a));
  auto state_at = [&](double s) {
    const os::Geometry g = os::open_chain(
        {theta0 + amplitude * std::cos(s), theta0 + amplitude * std::sin(s)}, kArm, kMass, false);
    std::vector<double> y(lattice.state_size(), 0.0);
    for (int v = 0; v < 4; ++v) {
      y[lattice.coordinate(v, 0)] = g.vertices[v].x;
      y[lattice.coordinate(v, 1)] = g.vertices[v].y;
    }
    return y;
  };
  const int steps = 20000;
  double work = 0, paper_w = 0;
  std::vector<double> previous = state_at(0.0);
  for (int k = 0; k < steps; ++k) {
    const double s0 = 2 * pi * k / steps, s1 = 2 * pi * (k + 1) / steps;
    const std::vector<double> next = state_at(s1);
    const std::vector<double> q = forces(lattice, state_at(0.5 * (s0 + s1)));
    for (std::size_t c = 0; c < q.size(); ++c) work += q[c] * (next[c] - previous[c]);
    previous = next;
    // The paper's W = int kappa_a (dtheta_2 dtheta_1' - dtheta_1 dtheta_2') along the same path.
    const double sm = 0.5 * (s0 + s1);
    paper_w += kappa_a * (amplitude * std::sin(sm) * amplitude * (std::cos(s1) - std::cos(s0)) -
                          amplitude * std::cos(sm) * amplitude * (std::sin(s1) - std::sin(s0)));
  }
  const double expected = 2 * pi * kappa_a * amplitude * amplitude;  // 2 kappa_a pi A^2
  EXPECT_NEAR(work, expected, 1e-6 * expected);
  EXPECT_NEAR(paper_w, -expected, 1e-6 * expected);  // W_motor = -W_paper under Eq. (1)
  std::printf("[ measured ] motor work on a ccw cycle: %.9g J (2 pi kappa_a A^2 = %.9g J)\n", work,
              expected);
}

// ---- Jacobian --------------------------------------------------------------------------------

namespace {

/// Largest error of the lattice's analytic Jacobian against central differences
/// (test_support::jacobian_error: pattern exact, dense == sparse).
double jacobian_error(const os::Lattice& lattice, const std::vector<double>& y) {
  // A non-owning handle: the model only forwards to the lattice.
  const os::LatticeModel model(
      std::shared_ptr<const os::Lattice>(&lattice, [](const os::Lattice*) {}));
  return os::test_support::jacobian_error(model, y, lattice.coordinates(), lattice.state_size());
}

}  // namespace

TEST(LatticeJacobian, MatchesCentralDifferencesForBondsHingesAndMotors) {
  std::mt19937 rng(11);
  const os::HoneycombOptions wall{.rows = 2, .columns = 3, .anchor_bottom = true};
  double worst = 0;
  for (const double tau_max : {1.0, 2e-3}) {  // linear and (partly) saturated motors
    for (const os::Geometry& g : {os::ring(6, kArm, kMass, true), os::honeycomb(wall),
                                  os::open_chain({2.0, 2.5, 3.0}, kArm, kMass, true)}) {
      os::LatticeParameters p = hardware(500.0, 0.03);
      p.bond_damping = 0.3;
      p.max_motor_torque = tau_max;
      const os::Lattice lattice(g, p);
      for (int trial = 0; trial < 3; ++trial) {
        worst = std::max(worst, jacobian_error(lattice, perturbed(lattice, rng, 0.2 * kArm, 0.5)));
      }
    }
  }
  EXPECT_LT(worst, 1e-6);
  std::printf("[ measured ] Jacobian vs central differences (lattice): %.3g\n", worst);
}

TEST(LatticeJacobian, MatchesCentralDifferencesWithContactsActive) {
  std::mt19937 rng(13);
  double worst = 0;
  int touching_bodies = 0, touching_walls = 0, edge_contacts = 0, corner_contacts = 0;
  for (const os::BodyShape shape : {os::BodyShape::disc, os::BodyShape::polygon}) {
    for (int trial = 0; trial < 6; ++trial) {
      const os::Geometry g = os::ring(6, kArm, kMass, true);
      os::LatticeParameters p = hardware(500.0, 0.03);
      p.bond_damping = 0.3;
      // Place a floor and a body against the perturbed ring (1..3 mm overlaps), then rebuild.
      const os::Lattice free_ring(g, p);
      const std::vector<double> y_free = perturbed(free_ring, rng, 0.1 * kArm, 0.5);
      double lowest = 1e9;
      int top = 0;
      for (int v = 0; v < 6; ++v) {
        lowest = std::min(lowest, free_ring.position(v, y_free).y());
        if (free_ring.position(v, y_free).y() > free_ring.position(top, y_free).y()) top = v;
      }
      os::Environment env;
      env.contact = {2e3, 3.0, 5e-4, 0.6, 0.4};
      env.walls.push_back({0.0, lowest - 0.025 + 2e-3, 0.1, 1.0});  // tilted floor
      env.walls.push_back({0.5, 0.0, -1.0, 0.0});                   // far away: no contact
      os::Body body;
      body.shape = shape;
      body.mass = 0.3;
      body.inertia = 2e-4;
      const Vector2d r = free_ring.position(top, y_free);
      if (shape == os::BodyShape::disc) {
        body.radius = 0.04;
        body.x = r.x() + 0.01;
        body.y = r.y() + std::sqrt(std::pow(0.065 - 2.5e-3, 2) - 1e-4);
      } else {
        body.corners = {-0.05, -0.04, 0.05, -0.04, 0.06, 0.04, -0.05, 0.03};
        body.x = r.x() + (trial % 2 == 0 ? 0.0 : 0.055);  // an edge, or a corner
        body.y = r.y() + 0.04 + 0.025 - 1.5e-3;
        body.angle = 0.01 * trial;
      }
      env.bodies.push_back(body);
      const os::Lattice lattice(g, p, env);
      std::vector<double> y(lattice.state_size());
      lattice.rest_state(y);
      const std::size_t P = lattice.coordinates(), Pf = free_ring.coordinates();
      std::copy(y_free.begin(), y_free.begin() + Pf, y.begin());
      std::copy(y_free.begin() + Pf, y_free.end(), y.begin() + P);
      std::uniform_real_distribution<double> u(-1.0, 1.0);
      for (int c = 0; c < 3; ++c) y[P + lattice.body_coordinate(0) + c] = 0.3 * u(rng);
      for (int v = 0; v < 6; ++v) {
        const Vector2d rv = lattice.position(v, y);
        touching_walls += os::wall_geometry(lattice.environment().walls[0], rv, 0.025).gap < 0;
        const os::ContactGeometry contact = os::body_geometry(
            lattice.environment().bodies[0], rv, 0.025, Vector2d(body.x, body.y), body.angle);
        touching_bodies += contact.gap < 0;
        // Against the bottom edge the normal is the edge's, R(phi) (0, -1); else a corner.
        const Vector2d edge_normal(std::sin(body.angle), -std::cos(body.angle));
        if (contact.gap < 0 && shape == os::BodyShape::polygon) {
          (std::abs(contact.normal.dot(edge_normal)) > 1 - 1e-9 ? edge_contacts
                                                                : corner_contacts)++;
        }
      }
      worst = std::max(worst, jacobian_error(lattice, y));
    }
  }
  EXPECT_GE(touching_walls, 12);
  EXPECT_GE(touching_bodies, 12);
  EXPECT_GE(edge_contacts, 3);
  EXPECT_GE(corner_contacts, 3);
  EXPECT_LT(worst, 1e-6);
  std::printf(
      "[ measured ] Jacobian vs central differences (contacts, %d wall and %d body "
      "contacts): %.3g\n",
      touching_walls, touching_bodies, worst);
}

// ---- mirror symmetry -------------------------------------------------------------------------

TEST(Lattice, MirrorImageOfAMotionIsAMotionWithOppositeKappaA) {
  // rhs(mirror(G), -kappa_a)(M y) = M rhs(G, kappa_a)(y), M: x -> -x (positions, velocities),
  // with walls, a disc body and gravity mirrored too.
  std::mt19937 rng(17);
  const os::HoneycombOptions wall{.rows = 3, .columns = 3};
  os::Environment env;
  env.walls.push_back({0.0, -0.05, 0.3, 1.0});
  env.contact = {2e3, 3.0, 5e-4, 0.6, 0.4};
  env.gravity_x = 0.3;
  env.gravity_y = -1.0;
  os::Body disc;
  disc.radius = 0.05;
  disc.mass = 0.3;
  disc.inertia = 3e-4;
  disc.x = 0.1;
  disc.y = 0.3;
  env.bodies.push_back(disc);
  os::Environment mirrored_env = env;
  mirrored_env.walls[0].nx = -0.3;
  mirrored_env.gravity_x = -0.3;
  mirrored_env.bodies[0].x = -0.1;
  for (const os::Geometry& g : {os::ring(6, kArm, kMass, true), os::honeycomb(wall),
                                os::open_chain({2.0, 2.5, 3.0}, kArm, kMass, true)}) {
    os::LatticeParameters p = hardware(500.0, 0.03), pm = p;
    p.max_motor_torque = pm.max_motor_torque = kTauMax;
    pm.odd_stiffness = -p.odd_stiffness;
    const os::Lattice lattice(g, p, env), image(os::mirror(g, 0.0), pm, mirrored_env);
    const std::size_t P = lattice.coordinates();
    for (int trial = 0; trial < 5; ++trial) {
      const std::vector<double> y = perturbed(lattice, rng, 0.1 * kArm, 0.5);
      std::vector<double> my = y;
      auto flip = [&](std::vector<double>& s) {
        for (int v = 0; v < static_cast<int>(g.vertices.size()); ++v) {
          s[lattice.coordinate(v, 0)] *= -1;
          s[P + lattice.coordinate(v, 0)] *= -1;
        }
        const int B = lattice.body_coordinate(0);
        for (int c : {0, 2}) s[B + c] *= -1, s[P + B + c] *= -1;  // X and phi change sign
      };
      flip(my);
      std::vector<double> f(y.size()), mf(y.size());
      lattice.rhs(y, f);
      image.rhs(my, mf);
      flip(f);
      double scale = 0, error = 0;
      for (std::size_t c = 0; c < f.size(); ++c) {
        scale = std::max(scale, std::abs(f[c]));
        error = std::max(error, std::abs(f[c] - mf[c]));
      }
      EXPECT_LE(error, 1e-14 * scale);
    }
  }
}

TEST(Lattice, RestStatesAreForceFree) {
  const os::HoneycombOptions wall{.rows = 4, .columns = 5, .anchor_bottom = true};
  for (const os::Geometry& g : {os::ring(6, kArm, kMass, true), os::ring(12, kArm, kMass, true),
                                os::honeycomb(wall), os::open_chain({pi, pi}, kArm, kMass, true)}) {
    const os::Lattice lattice(g, hardware(1e4, 0.03));
    const std::vector<double> y = rest(lattice);
    std::vector<double> f(y.size());
    lattice.rhs(y, f);
    for (double x : f) EXPECT_LT(std::abs(x), 1e-9);
    EXPECT_LT(lattice.max_bond_strain(y), 1e-14);
  }
}

// ---- anchors and the bond strain observable --------------------------------------------------

TEST(Lattice, AnchoredVerticesAreNotInTheStateAndStayPut) {
  const os::HoneycombOptions wall{.rows = 3, .columns = 4, .anchor_bottom = true};
  const os::Geometry g = os::honeycomb(wall);
  int anchored = 0;
  for (const auto& v : g.vertices) anchored += v.anchored();
  ASSERT_EQ(anchored, 4);
  os::Geometry sliding = g;  // one more vertex that may only slide along x
  sliding.vertices.back().fixed_y = true;
  const os::Lattice lattice(sliding, hardware(1e3, 0.03));
  EXPECT_EQ(lattice.coordinates(), 2 * (g.vertices.size() - 4) - 1);
  for (int v = 0; v < static_cast<int>(g.vertices.size()); ++v) {
    EXPECT_EQ(lattice.coordinate(v, 0) < 0, g.vertices[v].anchored());
  }
  EXPECT_LT(lattice.coordinate(static_cast<int>(g.vertices.size()) - 1, 1), 0);
  std::mt19937 rng(19);
  const std::vector<double> y = perturbed(lattice, rng, 0.1 * kArm, 0.3);
  for (int v = 0; v < static_cast<int>(g.vertices.size()); ++v) {
    if (g.vertices[v].anchored()) {
      EXPECT_EQ(lattice.position(v, y), Vector2d(g.vertices[v].x, g.vertices[v].y));
      EXPECT_EQ(lattice.velocity(v, y), Vector2d::Zero());
    }
  }
  EXPECT_EQ(lattice.position(static_cast<int>(g.vertices.size()) - 1, y).y(), g.vertices.back().y);
  EXPECT_LT(jacobian_error(lattice, y), 1e-6);
  EXPECT_FALSE(lattice.rigid_modes().cols() > 0) << "an anchored lattice has no rigid modes";
}

TEST(Lattice, BondStrainOfASpinningHexagonIsTwiceTheCentrifugalStrain) {
  // A regular hexagon set spinning at w from rest lengths breathes between strain 0 and
  // 2 m w^2 / k (tension m w^2 a per bond), hinges unbent by symmetry; the correction from the
  // centrifugal stiffening is 3 m w^2 / k relative.
  const double k = 1e3, w = 2.0;
  os::LatticeParameters p = hardware(k, 0.0);
  auto lattice = std::make_shared<const os::Lattice>(os::ring(6, kArm, kMass, false), p);
  std::vector<double> y0 = rest(*lattice);
  add_rigid_velocity(*lattice, y0, 0.0, 0.0, w);
  const os::LatticeModel model(lattice, y0);
  const std::vector<double> strain = run(model, 1, tight(1.0, 1e-4));
  const double expected = 2 * kMass * w * w / k * (1 - 3 * kMass * w * w / k);
  EXPECT_NEAR(strain[0], expected, 2e-3 * expected);
  std::printf("[ measured ] spinning hexagon: max bond strain %.6g (expected %.6g)\n", strain[0],
              expected);
}

// ---- contact law -----------------------------------------------------------------------------

namespace {

/// One free vertex (no bonds) against a floor y = 0.
std::shared_ptr<const os::Lattice> lone_vertex(const os::ContactLaw& law, double gravity,
                                               double height) {
  os::Geometry g;
  g.vertices.push_back({0.0, height, kMass});
  os::Environment env;
  env.walls.push_back({0.0, 0.0, 0.0, 1.0});
  env.contact = law;
  env.gravity_y = gravity;
  return std::make_shared<const os::Lattice>(g, os::LatticeParameters{}, env);
}

/// Final vertex velocity (vx, vy).
class FinalVelocity : public oddsweep::Observer {
 public:
  explicit FinalVelocity(const os::Lattice& lattice) : lattice_(lattice) {}
  bool sample(double, std::span<const double> y) override {
    v_ = lattice_.velocity(0, y);
    return true;
  }
  void finish(std::span<double> values) override { values[0] = v_.x(), values[1] = v_.y(); }

 private:
  const os::Lattice& lattice_;
  Vector2d v_ = Vector2d::Zero();
};

Vector2d final_velocity(std::shared_ptr<const os::Lattice> lattice, std::vector<double> y0,
                        double t_end) {
  const ObservedLattice model(std::move(lattice), std::move(y0), [](const os::Lattice& l) {
    return std::make_unique<FinalVelocity>(l);
  });
  const std::vector<double> v = run(model, 2, tight(t_end));
  return {v[0], v[1]};
}

}  // namespace

TEST(Contact, OnsetIsASmoothstepWithTheEnergyAsItsPotential) {
  // f(delta) = eps (5/2 u^4 - 3 u^5 + u^6) over the onset, delta - eps/2 beyond: f, f' and f''
  // are continuous at first touch (u = 0) and at the end of the onset (u = 1), where f'' = 0
  // on both sides; the stored energy U has U' = f (contact.hpp). The gap is -delta.
  os::ContactLaw law;
  law.stiffness = 1.0;
  law.smoothing = 1e-4;
  const double eps = law.smoothing;
  const auto f = [&](double delta) { return os::contact_load(law, -delta); };
  const auto U = [&](double delta) { return os::contact_energy(law, -delta); };
  EXPECT_EQ(f(0.0), 0.0);
  EXPECT_NEAR(f(0.5 * eps), eps * (2.5 / 16 - 3.0 / 32 + 1.0 / 64), 1e-20);
  EXPECT_NEAR(f(eps), 0.5 * eps, 1e-20);
  EXPECT_NEAR(f(3 * eps), 2.5 * eps, 1e-19);
  EXPECT_NEAR(U(eps), eps * eps / 7, 1e-24);
  const double h = 1e-3 * eps;
  for (const double delta : {0.0, eps}) {
    const double left = f(delta - h), right = f(delta + h), mid = f(delta);
    const double slope_left = (mid - left) / h, slope_right = (right - mid) / h;
    const double curvature = (right - 2 * mid + left) / (h * h);
    EXPECT_NEAR(slope_left, slope_right, 1e-5) << "f' jumps at delta = " << delta;
    EXPECT_NEAR(curvature, 0.0, 1e-2 / eps) << "f'' jumps at delta = " << delta;
  }
  for (const double delta : {0.1 * eps, 0.5 * eps, 0.9 * eps, 2 * eps}) {
    EXPECT_NEAR((U(delta + h) - U(delta - h)) / (2 * h), f(delta), 1e-6 * eps) << delta;
  }
}

TEST(Contact, NormalForceNeverPullsAndIsSmoothWhereItsClampActs) {
  // A vertex in a floor contact (n = y^), pressed by delta and opening at -delta' (contact.hpp):
  // N = E + D while the dashpot D = c f'(delta) delta' removes less than half the elastic
  // E = k f(delta), N >= 0 always, 0 once D <= -3/2 E, and dN/d delta' continuous at both ends
  // of the clamp (the Jacobian's entry against central differences).
  os::ContactLaw law{5e3, 10.0, 1e-4, 0.0, 1e-3};
  const os::Wall floor{0.0, 0.0, 0.0, 1.0};
  const auto response = [&](double delta, double rate, bool jacobian) {
    os::ContactMotion motion;
    motion.r = Vector2d(0.0, 0.025 - delta);
    motion.v = Vector2d(0.0, -rate);
    motion.X = motion.V = Vector2d::Zero();
    os::ContactResponse out;
    os::contact_response(law, os::wall_geometry(floor, motion.r, 0.025), motion, jacobian, out);
    return out;
  };
  for (const double delta : {2e-6, 5e-5, 3e-4}) {
    const double E = os::contact_load(law, -delta);
    const os::ContactResponse probe = response(delta, 1.0, false);
    const double D_per_rate = probe.force.y() - E;  // D at delta' = 1
    for (const double ratio : {1.0, 0.0, -0.3, -0.5, -0.8, -1.0, -1.2, -1.5, -3.0, -1e6}) {
      const double rate = ratio * E / D_per_rate;  // D = ratio E
      const os::ContactResponse out = response(delta, rate, true);
      const double N = out.force.y();
      EXPECT_GE(N, 0.0) << delta << " " << ratio;
      // (E as contact_load gives it; the response's delta carries the position's rounding)
      if (ratio >= -0.5) {
        EXPECT_NEAR(N, E * (1.0 + ratio), 1e-9 * E);
      }
      if (ratio <= -1.5) {
        EXPECT_LE(N, 1e-9 * E);
      }
      const double h = 1e-7 * std::max(std::abs(rate), E / D_per_rate);
      const double fd = (response(delta, rate + h, false).force.y() -
                         response(delta, rate - h, false).force.y()) /
                        (2 * h);
      // The Jacobian's column for v_y = -delta'.
      EXPECT_NEAR(-out.jacobian(1, 5 + 1), fd, 1e-5 * D_per_rate) << delta << " " << ratio;
    }
  }
}

TEST(Contact, RestitutionIsThatOfTheSpringDashpotThatNeverPulls) {
  // The bare linear spring-dashpot's e = exp(-pi zeta / sqrt(1 - zeta^2)), zeta =
  // c / (2 sqrt(k m)), counts the pull at the end of the contact. Clamped at N = 0 the contact
  // ends when k delta + c delta' = 0, at omega t = pi - atan(2 beta omega / (omega^2 -
  // beta^2)) (beta = zeta omega_0 < omega_0 / sqrt(2), omega = omega_0 sqrt(1 - zeta^2)), and
  // e = exp(-beta t) (Schwager & Poeschel, Phys. Rev. E 2007). The law's clamp is smooth and
  // N >= max(0, k delta + c delta') (contact.hpp), so e lies a little above that, and above
  // the bare dashpot's; eps << penetration (v sqrt(m/k) = 1.8 mm here), so the onset changes
  // e by O(eps / penetration).
  for (const double zeta : {0.05, 0.3}) {
    os::ContactLaw law;
    law.stiffness = 2e3;
    law.damping = 2 * zeta * std::sqrt(law.stiffness * kMass);
    law.smoothing = 1e-7;
    auto lattice = lone_vertex(law, 0.0, 0.03);
    std::vector<double> y0 = {0.0, 0.03, 0.0, -0.18};
    const Vector2d v = final_velocity(lattice, y0, 0.2);
    const double bare = std::exp(-pi * zeta / std::sqrt(1 - zeta * zeta));
    const double root = std::sqrt(1 - zeta * zeta);  // omega / omega_0
    const double end = pi - std::atan(2 * zeta * root / (root * root - zeta * zeta));
    const double clamped = std::exp(-zeta / root * end);
    const double e = v.y() / 0.18;
    std::printf("[ measured ] zeta %.2f: e = %.6f (hard clamp %.6f, bare dashpot %.6f)\n", zeta, e,
                clamped, bare);
    EXPECT_GT(e, bare) << "zeta = " << zeta;
    EXPECT_GE(e, clamped * (1 - 1e-4)) << "zeta = " << zeta;
    EXPECT_LT(e, clamped * 1.01) << "zeta = " << zeta;
    EXPECT_EQ(v.x(), 0.0);
  }
}

TEST(Contact, SlidingFrictionDeceleratesAtMuG) {
  // Resting on the floor under g = 9.81, sliding at 0.5 m/s >> v_s: dv/dt = -mu g until
  // the slip is of order v_s.
  os::ContactLaw law{1e4, 20.0, 1e-5, 0.3, 1e-4};
  const double g = 9.81;
  const double depth = kMass * g / law.stiffness + law.smoothing / 2;  // static penetration
  auto lattice = lone_vertex(law, -g, 0.025 - depth);
  std::vector<double> y0 = {0.0, 0.025 - depth, 0.5, 0.0};
  const Vector2d v = final_velocity(lattice, y0, 0.1);
  EXPECT_NEAR(v.x(), 0.5 - law.friction * g * 0.1, 1e-4);
}

TEST(Contact, PolygonGapIsTheSignedDistance) {
  os::Body square;
  square.shape = os::BodyShape::polygon;
  square.corners = {-1, -1, 1, -1, 1, 1, -1, 1};
  square.mass = square.inertia = 1;
  const double phi = 0.3;
  const Eigen::Matrix2d R = Eigen::Rotation2Dd(phi).toRotationMatrix();
  const Vector2d X(0.5, -0.2);
  // Facing an edge, facing a corner, inside.
  const struct {
    Vector2d body_point;
    double gap;
  } cases[] = {
      {{0.3, 1.5}, 0.5 - 0.1}, {{2.0, 2.0}, std::sqrt(2.0) - 0.1}, {{0.2, 0.7}, -0.3 - 0.1}};
  for (const auto& c : cases) {
    const os::ContactGeometry geo = os::body_geometry(square, X + R * c.body_point, 0.1, X, phi);
    EXPECT_NEAR(geo.gap, c.gap, 1e-14);
    EXPECT_NEAR(geo.normal.norm(), 1.0, 1e-15);
  }
  os::Environment env;
  square.corners = {-1, -1, -1, 1, 1, 1, 1, -1};  // clockwise
  env.bodies.push_back(square);
  EXPECT_THROW(os::validate(env), oddsweep::ModelError);
}

TEST(Contact, DiscRimOnAMovingBodyConservesMomentumAndDissipatesItsSlip) {
  // A vertex disc (radius r_d, spin omega) pressed into a moving, spinning disc body and a
  // polygon body (contact.hpp#vertex-discs): the reaction acts at the rim point c = r - r_d n.
  // Exact: the linear momentum (F on the vertex, -F on the body) and the angular momentum
  // about the origin (r x F + disc torque + X x (-F) + body torque = 0); the power F.v +
  // tau_d omega - F.V + tau_b Omega = -N delta' - F_t v_t, the rim's slip v_t = t.v_rel -
  // r_d (omega - Omega); and the Jacobian, the spin columns included, against central
  // differences.
  const os::ContactLaw law{1e4, 5.0, 1e-4, 0.5, 1e-2};
  const double r_d = 0.025;
  os::Body disc;
  disc.radius = 0.15;
  disc.mass = 8.2;
  disc.inertia = 0.1;
  os::Body square = disc;
  square.shape = os::BodyShape::polygon;
  square.corners = {-0.1, -0.1, 0.1, -0.1, 0.1, 0.1, -0.1, 0.1};
  const Vector2d X(0.02, -0.01);
  const double phi = 0.2;
  struct Case {
    const os::Body* body;
    Vector2d r;
  };
  // the disc body's rim and the polygon's edge and corner, each pressed by about 3e-4 m
  const Case cases[] = {
      {&disc, X + (0.15 + r_d - 3e-4) * Vector2d(0.6, 0.8)},
      {&square, X + Eigen::Rotation2Dd(phi) * Vector2d(0.03, 0.1 + r_d - 3e-4)},
      {&square, X + Eigen::Rotation2Dd(phi) * Vector2d(0.1 + 0.017, 0.1 + 0.017)}};
  // z = (r, X, phi), z' = (v, V, Omega), then omega
  using Vec11 = Eigen::Matrix<double, 11, 1>;
  const auto evaluate = [&](const os::Body& body, const Vec11& s, bool jacobian,
                            os::ContactGeometry& g, os::ContactResponse& out) {
    os::ContactMotion m;
    m.r = s.segment<2>(0);
    m.X = s.segment<2>(2);
    m.v = s.segment<2>(5);
    m.V = s.segment<2>(7);
    m.spin = s(9);
    m.disc_radius = r_d;
    m.disc_spin = s(10);
    g = os::body_geometry(body, m.r, r_d, m.X, s(4));
    os::contact_response(law, g, m, jacobian, out);
  };
  for (const Case& c : cases) {
    Vec11 s;
    s << c.r, X, phi, 0.05, -0.3, -0.02, 0.04, 1.5, -3.0;
    os::ContactGeometry g;
    os::ContactResponse out;
    evaluate(*c.body, s, true, g, out);
    ASSERT_TRUE(out.touching);
    const Vector2d F = out.force.head<2>();
    EXPECT_GT(F.dot(g.normal), 0.0);
    EXPECT_NEAR((out.force.segment<2>(2) + F).norm(), 0.0, 1e-15 * F.norm());
    const auto cross2 = [](const Vector2d& a, const Vector2d& b) {
      return a.x() * b.y() - a.y() * b.x();
    };
    const double angular = cross2(c.r, F) + out.disc_torque - cross2(X, F) + out.force(4);
    EXPECT_NEAR(angular, 0.0, 1e-14 * F.norm());
    const Vector2d n = g.normal, t(-n.y(), n.x());
    const Vector2d v = s.segment<2>(5), V = s.segment<2>(7), lever = c.r - X;
    const Vector2d v_rel = v - V - s(9) * Vector2d(-lever.y(), lever.x());
    const double slip = t.dot(v_rel) - r_d * (s(10) - s(9));
    const double power = F.dot(v) + out.disc_torque * s(10) - F.dot(V) + out.force(4) * s(9);
    // -N delta' - F_t v_t: the elastic power, the dashpot's and friction's losses
    EXPECT_NEAR(power, F.dot(n) * n.dot(v_rel) + F.dot(t) * slip, 1e-12 * F.norm());
    EXPECT_LT(F.dot(t) * slip, 0.0);  // friction opposes the rim's slip
    for (int k = 0; k < 11; ++k) {
      const double h = 1e-7 * (k == 4 || k >= 9 ? 1.0 : 1e-2);
      Vec11 up = s, down = s;
      up(k) += h;
      down(k) -= h;
      os::ContactGeometry gu, gd;
      os::ContactResponse ru, rd;
      evaluate(*c.body, up, false, gu, ru);
      evaluate(*c.body, down, false, gd, rd);
      const Eigen::Matrix<double, 5, 1> dforce = (ru.force - rd.force) / (2 * h);
      const double dtorque = (ru.disc_torque - rd.disc_torque) / (2 * h);
      const Eigen::Matrix<double, 5, 1> analytic =
          k < 10 ? Eigen::Matrix<double, 5, 1>(out.jacobian.col(k)) : out.force_by_spin;
      const double analytic_torque = k < 10 ? out.disc_torque_jacobian(k) : out.disc_torque_by_spin;
      const double scale = std::max(1.0, analytic.norm());
      EXPECT_LT((dforce - analytic).norm(), 1e-5 * scale) << "column " << k;
      EXPECT_NEAR(dtorque, analytic_torque, 1e-5 * std::max(1.0, std::abs(analytic_torque)))
          << "column " << k;
    }
  }
}

// ---- linear stability ------------------------------------------------------------------------

namespace {

os::Lattice hexagon(double k, double kappa_a) {
  return os::Lattice(os::ring(6, kArm, kMass, true), hardware(k, kappa_a));
}

/// kappa_a where the leading counted growth rate crosses zero, by bisection.
double threshold(const std::function<os::Lattice(double)>& lattice_at, double lower, double upper) {
  for (int it = 0; it < 50; ++it) {
    const double mid = 0.5 * (lower + upper);
    (oddsweep::leading_mode(*lattice_at(mid).linearisation()).growth_rate < 0 ? lower : upper) =
        mid;
  }
  return 0.5 * (lower + upper);
}

/// Orthonormal basis of the span of the observed rows (the hinge angles of a polygon sum to a
/// constant, so the rows are dependent).
Eigen::MatrixXd observed_basis(const oddsweep::Linearisation& lin) {
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(lin.observed.transpose());
  return Eigen::MatrixXd(qr.householderQ()).leftCols(qr.rank());
}

/// The leading counted eigenpair (largest real part, Im > 0 of a pair).
std::pair<std::complex<double>, Eigen::VectorXcd> leading_pair(const oddsweep::Linearisation& lin) {
  Eigen::EigenSolver<Eigen::MatrixXd> solver(lin.jacobian);
  const Eigen::MatrixXd basis = observed_basis(lin);
  std::complex<double> best(-1e300, 0);
  Eigen::VectorXcd vector;
  for (Eigen::Index k = 0; k < solver.eigenvalues().size(); ++k) {
    const std::complex<double> lambda = solver.eigenvalues()[k];
    const Eigen::VectorXcd v = solver.eigenvectors().col(k).normalized();
    if ((basis.transpose() * v).norm() <= lin.min_projection || lambda.imag() <= 0) continue;
    if (lambda.real() > best.real()) best = lambda, vector = v;
  }
  return {best, vector};
}

/// Sense of rotation of Re(a e^{i w t}) (w > 0) in the (a_1, a_2) plane: +1 ccw, -1 cw.
double sense(std::complex<double> a1, std::complex<double> a2) {
  double area = 0;
  for (int k = 0; k < 64; ++k) {
    const std::complex<double> p = std::polar(1.0, 2 * pi * k / 64),
                               q = std::polar(1.0, 2 * pi * (k + 1) / 64);
    area += (a1 * p).real() * (a2 * q).real() - (a2 * p).real() * (a1 * q).real();
  }
  return area > 0 ? 1.0 : -1.0;
}

/// Linearised hinge angles d theta_h of a state-space vector.
Eigen::VectorXcd hinge_amplitudes(const os::Lattice& lattice, const Eigen::VectorXcd& v) {
  const oddsweep::Linearisation lin = *lattice.linearisation();
  Eigen::VectorXcd d(lattice.geometry().hinges.size());
  // Rows 2h of `observed` are the angle gradients, each scaled to unit length: a positive
  // factor per hinge, which changes neither phases nor senses of rotation.
  for (Eigen::Index h = 0; h < d.size(); ++h) d[h] = lin.observed.row(2 * h).dot(v);
  return d;
}

}  // namespace

TEST(LatticeStability, ZeroModesAreTheRigidJordanChains) {
  const os::Lattice lattice = hexagon(1e4, 0.02);
  const oddsweep::Linearisation lin = *lattice.linearisation();
  ASSERT_EQ(lin.zero_modes.cols(), 6);  // 2 translations + rotation, displacement and velocity
  const Eigen::Index P = static_cast<Eigen::Index>(lattice.coordinates());
  const double scale = lin.jacobian.cwiseAbs().maxCoeff();
  for (Eigen::Index c = 0; c < 3; ++c) {
    EXPECT_LT((lin.jacobian * lin.zero_modes.col(c)).norm(), 1e-12 * scale);
    Eigen::VectorXd chain = lin.jacobian * lin.zero_modes.col(3 + c);
    chain.head(P) -= lin.zero_modes.col(3 + c).tail(P);  // J (0, xi) = (xi, 0)
    EXPECT_LT(chain.norm(), 1e-12 * scale);
  }
  // Anchored or walled-in lattices with gravity have no rest state or no rigid modes.
  os::Environment falling;
  falling.gravity_y = -1.0;
  EXPECT_FALSE(os::Lattice(os::ring(6, kArm, kMass, true), hardware(1e4, 0.02), falling)
                   .linearisation()
                   .has_value());
}

TEST(LatticeStability, HingeFreeBondModesAreExcludedAndHaveZeroRealPart) {
  for (const double k : {1e2, 1e3, 1e4, 1e5}) {
    const os::Lattice lattice = hexagon(k, 0.02);
    const oddsweep::Linearisation lin = *lattice.linearisation();
    Eigen::EigenSolver<Eigen::MatrixXd> solver(lin.jacobian);
    const Eigen::MatrixXd basis = observed_basis(lin);
    int hinge_free = 0;
    double smallest_counted = 1.0, largest_free = 0.0;
    for (Eigen::Index m = 0; m < solver.eigenvalues().size(); ++m) {
      const std::complex<double> lambda = solver.eigenvalues()[m];
      if (std::abs(lambda) < 1e-3) continue;  // the rigid Jordan chains
      const double projection =
          (basis.transpose() * solver.eigenvectors().col(m).normalized()).norm();
      if (projection <= lin.min_projection) {
        ++hinge_free;
        largest_free = std::max(largest_free, projection);
        EXPECT_LT(projection, 1e-9);
        EXPECT_LT(std::abs(lambda.real()), 1e-9 * std::abs(lambda)) << "k = " << k;
      } else {
        smallest_counted = std::min(smallest_counted, projection);
      }
    }
    EXPECT_EQ(hinge_free, 4) << "two pairs of bond modes move no hinge";
    EXPECT_GT(smallest_counted, 0.3);
    std::printf("[ measured ] k = %g: hinge-free modes |P_O v| <= %.2g, counted >= %.3g\n", k,
                largest_free, smallest_counted);
    EXPECT_EQ(oddsweep::leading_mode(lin).excluded, 10);
  }
}

TEST(LatticeStability, HexagonThresholdConvergesAsBondsStiffen) {
  // kappa_a,c of the hardware hexagon for k = 1e3, 1e4, 1e5 N/m; the distance to the rigid-bar
  // limit falls like 1/k.
  std::vector<double> kc;
  for (const double k : {1e3, 1e4, 1e5}) {
    kc.push_back(threshold([k](double ka) { return hexagon(k, ka); }, 0.0, 0.1));
  }
  std::printf("[ measured ] hexagon kappa_a,c: k=1e3: %.9g, k=1e4: %.9g, k=1e5: %.9g N m/rad\n",
              kc[0], kc[1], kc[2]);
  const double d1 = kc[1] - kc[0], d2 = kc[2] - kc[1];
  EXPECT_GT(d1, 0);
  EXPECT_NEAR(d2 / d1, 0.1, 0.01);
  EXPECT_NEAR(kc[2], 0.0233511, 1e-6);  // regression pin (docs/physics/lattice.md#wheel-threshold)
  const oddsweep::LeadingMode at = oddsweep::leading_mode(*hexagon(1e5, kc[2]).linearisation());
  EXPECT_TRUE(at.complex_pair) << "a Hopf bifurcation";
  EXPECT_NEAR(at.frequency, 14.31, 0.01);  // regression pin
}

TEST(LatticeStability, GrowthRateMatchesASimulatedRun) {
  // Above threshold, unsaturated motors: small deformations grow at Re(lambda) of the leading
  // mode. Fit d ln A / dt, A^2 = sum_h dtheta_h^2, over t in [3, 6] s.
  const double k = 1e4, kappa_a = 0.03;
  auto lattice =
      std::make_shared<const os::Lattice>(os::ring(6, kArm, kMass, true), hardware(k, kappa_a));
  const double predicted = oddsweep::leading_mode(*lattice->linearisation()).growth_rate;
  class GrowthObserver : public oddsweep::Observer {
   public:
    explicit GrowthObserver(const os::Lattice& l) : lattice_(l) {}
    bool sample(double t, std::span<const double> y) override {
      if (t < 3.0) return true;
      double a2 = 0;
      for (int h = 0; h < 6; ++h) a2 += std::pow(lattice_.hinge(h, y).deviation, 2);
      const double u = 0.5 * std::log(a2);
      n_ += 1, st_ += t, su_ += u, stt_ += t * t, stu_ += t * u;
      return true;
    }
    void finish(std::span<double> values) override {
      values[0] = (n_ * stu_ - st_ * su_) / (n_ * stt_ - st_ * st_);
    }

   private:
    const os::Lattice& lattice_;
    double n_ = 0, st_ = 0, su_ = 0, stt_ = 0, stu_ = 0;
  };
  std::mt19937 rng(23);
  const std::vector<double> y0 = perturbed(*lattice, rng, 1e-7, 0.0);
  const ObservedLattice model(
      lattice, y0, [](const os::Lattice& l) { return std::make_unique<GrowthObserver>(l); });
  oddsweep::IntegratorSettings s = tight(6.0, 0.005);
  s.rtol = 1e-9;
  s.atol = 1e-14;
  const double fitted = run(model, 1, s)[0];
  EXPECT_NEAR(fitted, predicted, 0.01 * predicted);
  std::printf("[ measured ] hexagon growth rate: eigenvalue %.6g 1/s, simulation %.6g 1/s\n",
              predicted, fitted);
}

TEST(LatticeStability, AmplifiedWavesRunCounterClockwiseForPositiveKappaA) {
  // Motor power on a wave dtheta_j = cos(q j - w t) is 2 kappa_a w sin q sum_j sin^2(...):
  // for kappa_a > 0 the wave running towards increasing hinge index (counter-clockwise) grows.
  // Two-hinge chain: (dtheta_1, dtheta_2) turns counter-clockwise, as z of the odd block.
  // Hexagon: with S1 = (d1 - d3)/sqrt(2), S2 = (d1 + d3 - 2 d5)/sqrt(6) (hinges numbered
  // counter-clockwise) that counter-clockwise wave turns (S1, S2) clockwise.
  for (const double sign : {1.0, -1.0}) {
    const os::Lattice chain(os::open_chain({2.0, 2.0}, kArm, kMass, true),
                            hardware(1e4, sign * 0.05));
    const auto [lambda_c, v_c] = leading_pair(*chain.linearisation());
    ASSERT_GT(lambda_c.real(), 0);
    const Eigen::VectorXcd dc = hinge_amplitudes(chain, v_c);
    EXPECT_EQ(sense(dc[0], dc[1]), sign);

    for (const int n : {6, 12}) {
      const os::Lattice ring(os::ring(n, kArm, kMass, true), hardware(1e4, sign * 0.04));
      const auto [lambda, v] = leading_pair(*ring.linearisation());
      ASSERT_GT(lambda.real(), 0) << n;
      const Eigen::VectorXcd d = hinge_amplitudes(ring, v);
      for (int j = 0; j < n; ++j) {
        // Phase of hinge j+1 lags hinge j: the crest moves to larger j (ccw) when sign > 0.
        EXPECT_EQ(std::arg(d[(j + 1) % n] / d[j]) < 0 ? 1.0 : -1.0, sign) << n << " " << j;
      }
      if (n == 6) {
        EXPECT_NEAR(std::abs(std::arg(d[1] / d[0])), 2 * pi / 3, 1e-6);  // the q = 2 shear wave
        const std::complex<double> s1 = (d[0] - d[2]) / std::sqrt(2.0),
                                   s2 = (d[0] + d[2] - 2.0 * d[4]) / std::sqrt(6.0);
        EXPECT_EQ(sense(s1, s2), -sign);
      }
    }
  }
}

TEST(LatticeStability, TwoHingeChainSpectrumIsThatOfItsVertexInertiaNotTheBlocks) {
  // The open chain of two hinges has the block's hinge law exactly
  // (TwoHingeChainHasTheOddBlocksHingeTorquesExactly) but not its inertia: the masses sit at
  // the 4 vertices, so in the angles the kinetic energy
  // is (1/2) dtheta'^T M_eff dtheta', M_eff = m U^T U with U_h the vertex displacements per unit
  // dtheta_h with the rigid motion removed (zero momentum and angular momentum: mass-weighted
  // projection). With rigid bars the linear motion is M_eff dtheta'' = -kappa dtheta -
  // Gamma dtheta' + A dtheta, A = [[0, -kappa_a], [kappa_a, 0]] (Eq. (1)). The chain is
  // symmetric under swapping its hinges, so M_eff = [[p, q], [q, p]]: the bending mode
  // (d1 = d2) and the zig-zag mode (d1 = -d2) have inertias p + q and p - q, both unlike the
  // block's I = m a^2 (docs/physics/odd-block.md) of its single frequency sqrt(kappa / I).
  const double theta0 = 2.0, step = 1e-6;
  const double k = 1e7;  // N/m: finite-k shift of the hinge modes ~ kappa/(k a^2) ~ 1e-6
  Eigen::MatrixXd u(8, 2);
  for (int h = 0; h < 2; ++h) {
    std::vector<double> plus{theta0, theta0}, minus = plus;
    plus[h] += step;
    minus[h] -= step;
    const os::Geometry gp = os::open_chain(plus, kArm, kMass, false);
    const os::Geometry gm = os::open_chain(minus, kArm, kMass, false);
    for (int v = 0; v < 4; ++v) {
      u(2 * v, h) = (gp.vertices[v].x - gm.vertices[v].x) / (2 * step);
      u(2 * v + 1, h) = (gp.vertices[v].y - gm.vertices[v].y) / (2 * step);
    }
  }
  const os::Geometry rest_chain = os::open_chain({theta0, theta0}, kArm, kMass, true);
  Eigen::MatrixXd rigid = Eigen::MatrixXd::Zero(8, 3);  // x, y translations, rotation
  for (int v = 0; v < 4; ++v) {
    rigid(2 * v, 0) = rigid(2 * v + 1, 1) = 1.0;
    rigid(2 * v, 2) = -rest_chain.vertices[v].y;
    rigid(2 * v + 1, 2) = rest_chain.vertices[v].x;
  }
  // Equal masses: the mass-weighted projection is the Euclidean one.
  u -= rigid * (rigid.transpose() * rigid).ldlt().solve(rigid.transpose() * u);
  const Eigen::Matrix2d inertia = kMass * u.transpose() * u;
  EXPECT_NEAR(inertia(0, 0), inertia(1, 1), 1e-9 * inertia(0, 0));
  const double bending = inertia(0, 0) + inertia(0, 1), zigzag = inertia(0, 0) - inertia(0, 1);
  const double block = kMass * kArm * kArm;

  double largest_growth = -1e300;  // 1/s, over the hinge modes at both kappa_a
  for (const double kappa_a : {0.0, 0.02}) {
    const os::Lattice chain(rest_chain, hardware(k, kappa_a));
    const oddsweep::Linearisation lin = *chain.linearisation();
    Eigen::EigenSolver<Eigen::MatrixXd> solver(lin.jacobian, false);
    std::vector<std::complex<double>> lattice_modes;
    for (const std::complex<double> lambda : solver.eigenvalues()) {
      if (std::abs(lambda) > 1e-3 && std::abs(lambda) < 1e3) lattice_modes.push_back(lambda);
    }
    ASSERT_EQ(lattice_modes.size(), 4u) << "two hinge modes, each a pair";
    for (const std::complex<double> lambda : lattice_modes) {
      largest_growth = std::max(largest_growth, lambda.real());
    }

    Eigen::Matrix2d odd;
    odd << 0.0, -kappa_a, kappa_a, 0.0;
    const Eigen::Matrix2d inverse = inertia.inverse();
    Eigen::Matrix4d reduced = Eigen::Matrix4d::Zero();
    reduced.topRightCorner<2, 2>() = Eigen::Matrix2d::Identity();
    reduced.bottomLeftCorner<2, 2>() = inverse * (odd - kKappa * Eigen::Matrix2d::Identity());
    reduced.bottomRightCorner<2, 2>() = -kGamma * inverse;
    const Eigen::Vector4cd predicted =
        Eigen::EigenSolver<Eigen::Matrix4d>(reduced, false).eigenvalues();
    for (const std::complex<double> lambda : lattice_modes) {
      double nearest = 1e300;
      for (Eigen::Index m = 0; m < 4; ++m)
        nearest = std::min(nearest, std::abs(predicted[m] - lambda));
      EXPECT_LT(nearest, 1e-5 * std::abs(lambda)) << "kappa_a = " << kappa_a << ", " << lambda;
    }
    std::printf("[ measured ] chain kappa_a = %g: lattice modes", kappa_a);
    for (const std::complex<double> lambda : lattice_modes) {
      std::printf(" %.5g%+.5gi", lambda.real(), lambda.imag());
    }
    // The block (docs/physics/odd-block.md#linear-modes): I s^2 + Gamma s + kappa - i kappa_a = 0
    // (z = e^{st}).
    const std::complex<double> disc =
        std::sqrt(std::complex<double>(kGamma * kGamma - 4 * block * kKappa, 4 * block * kappa_a));
    std::printf("; block %.5g%+.5gi, %.5g%+.5gi\n", ((-kGamma + disc) / (2 * block)).real(),
                ((-kGamma + disc) / (2 * block)).imag(), ((-kGamma - disc) / (2 * block)).real(),
                ((-kGamma - disc) / (2 * block)).imag());
  }
  // The two hinge modes have inertias a factor > 5 apart (the block has one, m a^2), so the
  // odd coupling, which mixes them, meets unequal frequencies: at kappa_a = 0.02 N m/rad the
  // block is beyond its Hopf point (xi = 1.08) while every mode of the chain still decays.
  EXPECT_GT(bending / zigzag, 5.0);
  EXPECT_GT(std::abs(zigzag / block - 1.0), 0.5);
  EXPECT_GT(0.02 / kGamma * std::sqrt(block / kKappa), 1.0);
  EXPECT_LT(largest_growth, 0.0);
  std::printf(
      "[ measured ] chain inertias: bending %.5g, zig-zag %.5g kg m^2 (block m a^2 = "
      "%.5g): omega = %.4g, %.4g rad/s against %.4g\n",
      bending, zigzag, block, std::sqrt(kKappa / bending), std::sqrt(kKappa / zigzag),
      std::sqrt(kKappa / block));
}
