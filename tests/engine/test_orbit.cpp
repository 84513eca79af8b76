// Periodic orbits (engine/orbit) against closed forms: the Hopf and Bautin normal forms of
// tests/engine/orbit_test_models.hpp (radius, period, nontrivial multiplier, stability of both
// Bautin cycles), the monodromy by sensitivities against differences of the flow, a relative
// periodic orbit (the drifting variant: speed R^2), the observables over the orbit's periodic
// continuation, and failures as results (a seed at rest, a stable focus without a cycle).
#include "orbit.hpp"
#include "orbit_test_models.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace oddsweep {
namespace {

using test_models::PolarNormalForm;
constexpr double kPi = std::numbers::pi;

OrbitSeed seed_at(double r, double period, std::size_t n = 2) {
  OrbitSeed seed;
  seed.state = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(n));
  seed.state(0) = r;
  seed.state(1) = 0.05 * r;  // off the phase the orbit converges to
  seed.period = period;
  seed.source = "test";
  return seed;
}

/// The nontrivial multiplier: the one not flagged trivial (a planar cycle has two).
std::complex<double> nontrivial(const Orbit& orbit) {
  for (Eigen::Index i = 0; i < orbit.multipliers.size(); ++i) {
    if (!orbit.trivial[static_cast<std::size_t>(i)]) return orbit.multipliers(i);
  }
  return {kNaN, kNaN};
}

TEST(Orbit, HopfNormalFormCycleRadiusPeriodAndMultiplier) {
  const double mu = 0.3, w = 2.0;
  const PolarNormalForm model(mu, w, -1, 0, 0.5, false);
  const Orbit orbit = converge_orbit(model, seed_at(0.45, 3.0), OrbitSettings{}, {}, 1);
  ASSERT_TRUE(orbit.converged()) << orbit.reason;
  EXPECT_NEAR(orbit.state.head(2).norm(), std::sqrt(mu), 1e-8);
  EXPECT_NEAR(orbit.period, 2 * kPi / w, 1e-8);
  ASSERT_EQ(orbit.multipliers.size(), 2);
  EXPECT_LT(orbit.trivial_deviation, 1e-8);
  const std::complex<double> mult = nontrivial(orbit);
  EXPECT_NEAR(mult.real(), std::exp(-4 * kPi * mu / w), 1e-8);
  EXPECT_NEAR(mult.imag(), 0, 1e-8);
  EXPECT_EQ(orbit.stability, Stability::stable);
}

TEST(Orbit, BautinBothCyclesAndTheirStability) {
  const double mu = -0.2, w = 3.0;
  const PolarNormalForm model(mu, w, 1, -1, 0.5, false);
  for (const double sign : {+1.0, -1.0}) {
    const double r2 = (1 + sign * std::sqrt(1 + 4 * mu)) / 2;
    const Orbit orbit =
        converge_orbit(model, seed_at(std::sqrt(r2) * 1.02, 2 * kPi / w * 1.01), {}, {}, 1);
    ASSERT_TRUE(orbit.converged()) << orbit.reason;
    EXPECT_NEAR(orbit.state.head(2).squaredNorm(), r2, 1e-8);
    EXPECT_NEAR(orbit.period, 2 * kPi / w, 1e-8);
    EXPECT_LT(orbit.trivial_deviation, 1e-8);
    const double expected = std::exp(2 * kPi * (mu + 3 * r2 - 5 * r2 * r2) / w);
    EXPECT_NEAR(nontrivial(orbit).real(), expected, 1e-8 * std::max(1.0, expected));
    EXPECT_EQ(orbit.stability, sign > 0 ? Stability::stable : Stability::unstable);
  }
}

TEST(Orbit, SensitivitiesAgreeWithDifferencesOfTheFlow) {
  const PolarNormalForm model(0.3, 2.0, -1, 0, 0.5, true);
  Eigen::VectorXd x0(3);
  x0 << 0.6, -0.2, 0.1;
  // Tight tolerances, so that the differences' error (rtol / h + h^2) is ~1e-8.
  const FlowSettings tight{1e-12, 1e-14, 1000000};
  Flow flow(model, tight, 3);
  Eigen::VectorXd end;
  Eigen::MatrixXd phi;
  flow.shoot({x0.data(), 3}, 2.5, end, &phi);
  const Eigen::MatrixXd fd = monodromy_by_differences(model, tight, x0, 2.5, 1e-4);
  EXPECT_LT((phi - fd).lpNorm<Eigen::Infinity>(), 1e-7 * phi.lpNorm<Eigen::Infinity>());
  // and the converged orbit is the same whichever gives the Newton matrix
  OrbitSettings by_differences;
  by_differences.monodromy = MonodromyMethod::finite_differences;
  const PolarNormalForm planar(0.3, 2.0, -1, 0, 0.5, false);
  const Orbit a = converge_orbit(planar, seed_at(0.5, 3.0), OrbitSettings{}, {}, 1);
  const Orbit b = converge_orbit(planar, seed_at(0.5, 3.0), by_differences, {}, 1);
  ASSERT_TRUE(a.converged() && b.converged());
  EXPECT_NEAR(a.period, b.period, 1e-9);
  EXPECT_NEAR(nontrivial(a).real(), nontrivial(b).real(), 1e-7);
}

TEST(Orbit, RelativePeriodicOrbitClosesUpToTheDriftAndGivesItsSpeed) {
  const double mu = 0.4, w = 2.0;
  const PolarNormalForm model(mu, w, -1, 0, 0.5, true);
  const OrbitSymmetry shift{"u", [](double s, std::span<const double> x, std::span<double> out) {
                              out[0] = x[0];
                              out[1] = x[1];
                              out[2] = x[2] + s;
                            }};
  OrbitSeed seed = seed_at(0.5, 3.0, 3);
  seed.shifts = {1.0};
  const Orbit orbit = converge_orbit(model, seed, OrbitSettings{}, {&shift, 1}, 2);
  ASSERT_TRUE(orbit.converged()) << orbit.reason;
  EXPECT_NEAR(orbit.period, 2 * kPi / w, 1e-8);
  ASSERT_EQ(orbit.shifts.size(), 1u);
  EXPECT_NEAR(orbit.shifts[0] / orbit.period, mu, 1e-8);  // the speed, exactly R^2
  EXPECT_LT(orbit.trivial_deviation, 1e-8);               // time shift and translation
  EXPECT_EQ(orbit.stability, Stability::stable);
}

TEST(Orbit, TransientSeedAndObservablesOverThePeriodicContinuation) {
  const double mu = 0.25, w = 2.0;
  const PolarNormalForm model(mu, w, -1, 0, 0.1, false);
  std::string why;
  const OrbitSeed seed = transient_seed(model, FlowSettings{}, 5.0, 10.0, why);
  ASSERT_TRUE(why.empty()) << why;
  EXPECT_NEAR(seed.period, 2 * kPi / w, 0.05);
  const Orbit orbit = converge_orbit(model, seed, OrbitSettings{}, {}, 1);
  ASSERT_TRUE(orbit.converged()) << orbit.reason;
  const ModelInfo info = test_models::polar_normal_form_info("hopf", -1, 0);
  const std::vector<double> values =
      orbit_observables(model, info, orbit, FlowSettings{}, {0.01, 10.0}, {});
  EXPECT_NEAR(values[0], std::sqrt(mu), 1e-8);  // |z| is constant on the cycle
  // turns: y rises through 0 once per period, over 10 s
  EXPECT_NEAR(values[1], std::floor(10.0 / orbit.period), 1.0);
}

TEST(Orbit, NoCycleIsAResultWithItsReason) {
  // A stable focus: its spiral crosses the section once a turn, so a transient seeds, but
  // Newton finds no cycle from that seed.
  const PolarNormalForm focus(-0.5, 2.0, -1, 0, 0.5, false);
  std::string why;
  const OrbitSeed spiral = transient_seed(focus, FlowSettings{}, 2.0, 10.0, why);
  ASSERT_TRUE(why.empty()) << why;
  OrbitSettings few;
  few.max_iterations = 10;
  const Orbit orbit = converge_orbit(focus, spiral, few, {}, 1);
  EXPECT_FALSE(orbit.converged()) << orbit_status_name(orbit.status);
  EXPECT_FALSE(orbit.reason.empty());
  // A node (w = 0) never comes back to the section: no seed, and why.
  const PolarNormalForm node(-0.5, 0.0, -1, 0, 0.5, false);
  const OrbitSeed none = transient_seed(node, FlowSettings{}, 1.0, 10.0, why);
  EXPECT_NE(why.find("no return"), std::string::npos) << why;
  const Orbit bad = converge_orbit(node, none, OrbitSettings{}, {}, 1);
  EXPECT_EQ(bad.status, OrbitStatus::no_seed);
}

}  // namespace
}  // namespace oddsweep
