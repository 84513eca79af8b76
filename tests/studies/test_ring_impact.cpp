// The odd projectile (studies/ring_impact.cpp) against exact facts and theory:
//   - the launch is mirror symmetric bit for bit, so kappa_a -> -kappa_a flips Psi and p_x
//     (to 1e-6 relative) and keeps p_y, and kappa_a = 0 gives a standing wave: Psi = 0, p_x = 0;
//   - Psi < 0 for kappa_a > 0, from the impacts and from the free ring's leading q = 2
//     eigenvector (its (S1, S2) turns clockwise), the sign of the continuum's theory line;
//   - after release no force acts: the momentum at t_end is the outgoing momentum;
//   - the outcome of every job says whether it rebounded and, if not, why (self-intersection
//     in contact, still touching at t_end, never touching);
//   - the free ring's threshold (growth-rate criterion of its q = 2 modes) converges as the
//     bonds stiffen, tends for large N to the continuum ring's 3/(2 sqrt 5) of the straight
//     chain's threshold, and both configs' thresholds (lattice and continuum) come out of the
//     engine's search;
//   - results do not depend on the thread count.
#include "integrate.hpp"
#include "lattice.hpp"
#include "model_run.hpp"
#include "plan.hpp"
#include "reductions.hpp"
#include "ring_impact.hpp"
#include "schedule.hpp"
#include "search.hpp"
#include "study.hpp"

#include <Eigen/Eigenvalues>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdio>
#include <limits>
#include <map>
#include <numbers>
#include <random>
#include <string>
#include <utility>
#include <vector>

namespace oddsweep::studies {
namespace {

using std::numbers::pi;
using test_support::all_models;
using test_support::config_path;
using test_support::Overrides;
using test_support::threshold_of;

/// The paper's continuum threshold for the projectile's fitted values:
/// 2 pi Gamma sqrt(kappa/m) / (N a).
const double kContinuumThreshold = 2 * pi * 4e-3 * std::sqrt(20e-3 / 0.2) / (12 * 0.075);

const ModelInfo& impact_info() {
  static const ModelInfo info = ring_impact_info();
  return info;
}

ParameterValues parameters(const Overrides& overrides) {
  return test_support::with_overrides(impact_info(), overrides);
}

/// One impact with the model's integrator defaults (t_end replaced when given); it must
/// succeed.
struct Impact : test_support::ModelRun<RingImpact> {
  explicit Impact(const Overrides& overrides, double t_end = 0.0, bool record = false)
      : ModelRun(impact_info(), overrides, test_support::integrator_until(impact_info(), t_end),
                 record) {
    EXPECT_EQ(result().status, JobStatus::ok) << result().message;
  }
};

/// Largest Re(lambda) of the free ring's q = 2 modes.
double q2_growth_rate(const Overrides& overrides) {
  return leading_mode(*RingImpact(parameters(overrides)).linearisation()).growth_rate;
}

/// kappa_a where q2_growth_rate crosses zero, by bisection in [lower, upper] to `relative`.
double q2_threshold(Overrides overrides, double lower, double upper, double relative = 1e-9) {
  overrides.push_back({"kappa_a", 0.0});
  auto g = [&](double kappa_a) {
    overrides.back().second = kappa_a;
    return q2_growth_rate(overrides);
  };
  EXPECT_LT(g(lower), 0.0);
  EXPECT_GT(g(upper), 0.0);
  while (upper - lower > relative * upper) {
    const double middle = 0.5 * (lower + upper);
    (g(middle) > 0.0 ? upper : lower) = middle;
  }
  return 0.5 * (lower + upper);
}

// ---- the launch ------------------------------------------------------------------------------

TEST(RingImpact, LaunchIsMirrorSymmetricBitForBitAboutTheLowestVertex) {
  const RingImpact impact(parameters({{"v0", 0.26}}));
  const Lattice& ring = impact.lattice();
  std::vector<double> y(ring.state_size());
  impact.initial_state(y);
  const int n = 12;
  // Vertex 9 (= 3N/4) is the lowest, on the axis x = 0; vertex 6 - j mirrors vertex j.
  EXPECT_EQ(ring.position(9, y).x(), 0.0);
  EXPECT_EQ(ring.position(3, y).x(), 0.0);
  EXPECT_NEAR(ring.position(9, y).y() - 0.025, 1e-3, 1e-15);  // launch_gap above the wall
  for (int j = 0; j < n; ++j) {
    const int image = (n / 2 - j + n) % n;
    EXPECT_EQ(ring.position(image, y).x(), -ring.position(j, y).x()) << j;
    EXPECT_EQ(ring.position(image, y).y(), ring.position(j, y).y()) << j;
    EXPECT_GE(ring.position(j, y).y(), ring.position(9, y).y());
    EXPECT_EQ(ring.velocity(j, y), Eigen::Vector2d(0.0, -0.26)) << j;  // no rotation
  }
  EXPECT_DOUBLE_EQ(impact.incoming_momentum(), 12 * 0.2 * 0.26);
  // At rest the ring is undeformed: S1 = S2 = 0.
  const RingModes s = ring_modes(ring, y);
  EXPECT_LT(s.amplitude(), 1e-14);
}

TEST(RingImpact, SecondHarmonicIsThePapersS1S2WithCompressionPositive) {
  const RingImpact impact(parameters({}));
  const Lattice& ring = impact.lattice();
  std::vector<double> y(ring.state_size());
  impact.initial_state(y);
  // Squeeze the ring vertically by 1%: the bottom and top flatten, the sides sharpen.
  for (int v = 0; v < 12; ++v) {
    const int s = ring.coordinate(v, 1);
    y[s] = 0.99 * (y[s] - 0.17) + 0.17;
  }
  double S1 = 0, S2 = 0;
  for (int j = 1; j <= 12; ++j) {  // the Methods' formulas, j = 1..12
    const double d = ring.hinge(j % 12, y).deviation;
    S1 -= std::cos(j * pi / 3) * d / 6;
    S2 += std::sin(j * pi / 3) * d / 6;
  }
  const RingModes modes = ring_modes(ring, y);
  EXPECT_NEAR(modes.S1, S1, 1e-15);
  EXPECT_NEAR(modes.S2, S2, 1e-15);
  EXPECT_GT(modes.S1, 1e-3);                        // compression along y: S1 > 0
  EXPECT_LT(std::abs(modes.S2), 1e-12 * modes.S1);  // symmetric: no S2
}

// ---- symmetry ----------------------------------------------------------------------------------

TEST(RingImpact, MirrorImageFlipsFluxAndSidewaysMomentum) {
  for (const auto& [kappa_a, v0] : {std::pair{9.9e-3, 0.26}, std::pair{16.5e-3, 0.18}}) {
    const Impact plus({{"kappa_a", kappa_a}, {"v0", v0}});
    const Impact minus({{"kappa_a", -kappa_a}, {"v0", v0}});
    ASSERT_EQ(plus["outcome"], 0.0);
    ASSERT_EQ(minus["outcome"], 0.0);
    for (const char* odd : {"flux", "phase_rate", "px_out", "px_out_over_py_in", "spin_out",
                            "outgoing_angle", "S2_mean"}) {
      EXPECT_LE(std::abs(plus[odd] + minus[odd]), 1e-6 * std::abs(plus[odd])) << odd;
    }
    for (const char* even : {"py_out", "growth_rate", "A_end", "S1_mean", "contact_time",
                             "phase_rate_error", "flux_error"}) {
      EXPECT_LE(std::abs(plus[even] - minus[even]), 1e-6 * std::abs(plus[even])) << even;
    }
    // The amplified wave runs counter-clockwise and turns (S1, S2) clockwise; the ring is
    // steered towards +x. Measured: Psi = -4.823 rad/s at (9.9e-3 N m/rad, 0.26 m/s).
    EXPECT_LT(plus["flux"], -4.0);
    EXPECT_GT(plus["px_out_over_py_in"], 0.3);
    EXPECT_GT(plus["growth_rate"], 0.0);  // above the threshold the window's amplitude grows
    // The phase rate's batch-means error (reductions.hpp): the wave's phase rate drifts over
    // the window, by a few per cent of Omega.
    std::printf(
        "[ measured ] kappa_a %.4g, v0 %.2f: phase_rate %.5g +- %.3g rad/s, window %.3g s\n",
        kappa_a, v0, plus["phase_rate"], plus["phase_rate_error"], plus["window"]);
    EXPECT_GT(plus["phase_rate_error"], 0.0);
    EXPECT_LT(plus["phase_rate_error"], 0.1 * std::abs(plus["phase_rate"]));
    EXPECT_DOUBLE_EQ(plus["flux_error"] / plus["phase_rate_error"],
                     plus["flux"] / plus["phase_rate"]);
  }
}

TEST(RingImpact, SidewaysMomentumIsLinearInKappaA) {
  // docs/physics/shear-box.md#small-theta: the lattice's p_x,out/p_y,in at 0.18 m/s, made by the
  // wall's friction on the travelling wave, is first order in kappa_a (the box's is cubic):
  // the values there to their printed digits, 34.16 to 34.19 per N m/rad.
  const std::vector<std::pair<double, double>> documented{
      {0.5e-3, 0.01709}, {1e-3, 0.03417}, {2e-3, 0.06832}, {4e-3, 0.13664}};
  for (const auto& [kappa_a, px] : documented) {
    const Impact impact({{"kappa_a", kappa_a}, {"v0", 0.18}});
    ASSERT_EQ(impact["outcome"], 0.0);
    EXPECT_NEAR(impact["px_out_over_py_in"], px, 5e-6) << kappa_a;
    EXPECT_NEAR(impact["px_out_over_py_in"] / kappa_a, 34.1735, 0.016) << kappa_a;
  }
}

TEST(RingImpact, PassiveImpactIsAStandingWave) {
  for (double v0 : {0.18, 0.26}) {
    const Impact passive({{"kappa_a", 0.0}, {"v0", v0}});
    ASSERT_EQ(passive["outcome"], 0.0);
    EXPECT_LT(std::abs(passive["flux"]), 1e-9);
    EXPECT_LT(std::abs(passive["phase_rate"]), 1e-9);
    EXPECT_LT(passive["phase_rate_error"], 1e-9);  // no batch turns either
    // Zero up to rounding: the floating-point sums are not mirror-symmetric, and the stiff
    // contact amplifies their asymmetry to a few 1e-12 (measured 1.1e-12 and S2_rms 4.2e-12 S1_rms
    // at 0.18 m/s; 3.6e-12 and 1.0e-11 S1_rms with a smoother onset tried, bench/README.md).
    EXPECT_LT(std::abs(passive["px_out_over_py_in"]), 1e-11);
    EXPECT_LT(std::abs(passive["spin_out"]), 1e-10);
    EXPECT_LT(std::abs(passive["S2_rms"]), 1e-10 * passive["S1_rms"]);
    EXPECT_GT(passive["py_out_over_py_in"], 0.3);  // a rebound, inelastic
    EXPECT_LT(passive["py_out_over_py_in"], 0.5);
  }
}

TEST(RingImpact, BatchMeansErrorIsTheBatchesStandardErrorOfTheMean) {
  // reductions.hpp: 2 samples before 4 batches of 25 (the remainder, dropped), the quantity
  // rising at 1, 2, 3, 4 per second in the four batches: the batches' rates have mean 5/2 and
  // sample variance 5/3, so the error is sqrt(5/3 / 4); a constant rate has error 0.
  struct Sample {
    double t, value, uniform_rate;
  };
  std::vector<Sample> samples;
  for (int k = 0; k < 102; ++k) {
    const double t = 0.1 * k, batch = k < 2 ? -1.0 : static_cast<double>((k - 2) / 25);
    // each batch on its own line (offset 1000 per batch), the dropped samples anywhere
    samples.push_back({t, k < 2 ? 100.0 * k : 1000.0 * batch + (batch + 1.0) * t, 2.0 * t});
  }
  EXPECT_NEAR(slope_error(samples, &Sample::value, 4), std::sqrt(5.0 / 12.0), 1e-12);
  EXPECT_NEAR(slope_error(samples, &Sample::uniform_rate, 4), 0.0, 1e-12);
  EXPECT_TRUE(std::isnan(slope_error(samples, &Sample::value, 60)));  // < 2 samples a batch
  // The time average of a range is exact for a quantity linear in t.
  EXPECT_NEAR(time_average(samples.begin() + 10, samples.begin() + 20, &Sample::uniform_rate),
              2.0 * 1.45, 1e-12);
}

// ---- vertex discs (disc.hpp) ------------------------------------------------------------------

TEST(RingImpact, DiscsJacobianMatchesCentralDifferencesInItsSparsePattern) {
  // The three lowest vertices pressed into the wall, spinning discs, twisted locks.
  const RingImpact impact(parameters({{"kappa_a", 9.9e-3}, {"disc_inertia", 6.25e-5}}));
  const Lattice& l = impact.lattice();
  const std::size_t P = l.coordinates(), n = impact.state_size();
  ASSERT_EQ(n, 2 * P + 24);
  std::vector<double> y(n);
  impact.initial_state(y);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> jitter(-1.0, 1.0);
  for (std::size_t i = 0; i < P; ++i) {
    y[i] += 1e-3 * jitter(rng);
    y[P + i] = 0.05 * jitter(rng);
  }
  for (int v : {8, 9, 10}) {  // two beyond the onset's eps = 1e-4, one within it
    y[l.coordinate(v, 1)] += 0.025 - l.position(v, y).y() - (v == 8 ? 5e-5 : 1e-4 * (v - 7));
  }
  for (int v = 0; v < 12; ++v) {
    y[impact.discs().angle(v)] = 0.01 * jitter(rng);
    y[impact.discs().spin(v)] = 2.0 * jitter(rng);
  }
  ASSERT_TRUE(impact.wall_contact(9, y, false).touching);
  ASSERT_NE(impact.wall_contact(8, y, false).torque, 0.0);
  const double worst = test_support::jacobian_error(impact, y, P, n);
  std::printf("[ measured ] ring with discs: Jacobian vs central differences %.3g, %zu entries\n",
              worst, impact.sparsity()->nonzeros());
  EXPECT_LT(worst, 1e-4);
}

TEST(RingImpact, DiscsMirrorImageFlipsFluxAndSidewaysMomentumWithTheArm) {
  // A disc fixed to its counter-clockwise arm mirrors into one fixed to its clockwise arm:
  // (kappa_a, disc_arm) -> (-kappa_a, -disc_arm); at kappa_a = 0 the arm alone steers the ring.
  for (double kappa_a : {0.0, 9.9e-3}) {
    const Impact plus({{"kappa_a", kappa_a}, {"disc_inertia", 6.25e-5}, {"disc_arm", 1.0}});
    const Impact minus({{"kappa_a", -kappa_a}, {"disc_inertia", 6.25e-5}, {"disc_arm", -1.0}});
    ASSERT_EQ(plus["outcome"], 0.0);
    ASSERT_EQ(minus["outcome"], 0.0);
    for (const char* odd : {"flux", "phase_rate", "px_out_over_py_in", "spin_out"}) {
      EXPECT_LE(std::abs(plus[odd] + minus[odd]), 1e-6 * std::abs(plus[odd])) << odd;
    }
    for (const char* even : {"py_out_over_py_in", "growth_rate", "phase_rate_error"}) {
      EXPECT_LE(std::abs(plus[even] - minus[even]), 1e-6 * std::abs(plus[even])) << even;
    }
    std::printf("[ measured ] discs, kappa_a %.4g: p_x/p_y,in %.5f, p_y/p_y,in %.5f, flux %.4f\n",
                kappa_a, plus["px_out_over_py_in"], plus["py_out_over_py_in"], plus["flux"]);
    // docs/physics/ring-and-flux.md#vertex-discs: the point vertices' values, then the discs'.
    const Impact point({{"kappa_a", kappa_a}});
    const bool passive = kappa_a == 0.0;
    EXPECT_NEAR(point["px_out_over_py_in"], passive ? 0.0 : 0.32627, 5e-5);
    EXPECT_NEAR(point["py_out_over_py_in"], passive ? 0.42011 : 0.54687, 5e-5);
    EXPECT_NEAR(point["flux"], passive ? 0.0 : -4.4001, 5e-4);
    EXPECT_NEAR(plus["px_out_over_py_in"], passive ? -0.03365 : 0.27290, 5e-5);
    EXPECT_NEAR(plus["py_out_over_py_in"], passive ? 0.40782 : 0.53633, 5e-5);
    EXPECT_NEAR(plus["flux"], passive ? -0.0874 : -4.4885, 5e-4);
  }
}

// ---- the phase velocity as a ratio of averages ------------------------------------------------

/// The paper's unweighted estimator, <dphi/dt> exp(<(ln A)'> t_c), from the same run: the
/// integral of dphi/dt (phase_change) over the window, t_c = 1 s.
double unweighted_flux(const test_support::ModelRun<RingImpact>& impact) {
  return impact["phase_change"] / impact["window"] * std::exp(impact["growth_rate"]);
}

/// The model's integrator at another rtol.
IntegratorSettings at_rtol(double rtol) {
  IntegratorSettings settings = impact_info().integrator;
  settings.rtol = rtol;
  return settings;
}

TEST(RingImpact, ImplicitRungeKuttaAgreesWithBdfThroughTheSameSparseNewtonMatrix) {
  // arkode_dirk runs the KLU path (the model's sparse Jacobian, M = I - gamma J formed by the
  // integrator) under ARKStep: the same impact as BDF within both methods' errors at rtol 1e-9
  // (measured: 8e-9 relative on the flux, 5e-10 on the momenta), and its own counts of
  // Jacobians and setups.
  IntegratorSettings dirk = at_rtol(1e-9);
  dirk.method = Method::arkode_dirk;
  const test_support::ModelRun<RingImpact> bdf(impact_info(), {{"kappa_a", 9.9e-3}, {"v0", 0.26}},
                                               at_rtol(1e-9));
  const test_support::ModelRun<RingImpact> rk(impact_info(), {{"kappa_a", 9.9e-3}, {"v0", 0.26}},
                                              dirk);
  ASSERT_EQ(rk.result().status, JobStatus::ok) << rk.result().message;
  for (const char* name : {"flux", "px_out_over_py_in", "py_out_over_py_in", "contact_time"}) {
    EXPECT_NEAR(rk[name], bdf[name], 1e-7 * std::abs(bdf[name])) << name;
  }
  EXPECT_GT(rk.result().stats.jacobian_evaluations, 0);
  EXPECT_GT(rk.result().stats.linear_setups, 0);
  EXPECT_GT(rk.result().stats.linear_solver_seconds, 0.0);
}

TEST(RingImpact, TiltedLaunchIsARigidTurnAtTheSameGap) {
  const double tilt = 1e-3;
  const RingImpact upright(parameters({})), tilted(parameters({{"launch_tilt", tilt}}));
  std::vector<double> y0(upright.state_size()), y1(tilted.state_size());
  upright.initial_state(y0);
  tilted.initial_state(y1);
  const Lattice& a = upright.lattice();
  const Lattice& b = tilted.lattice();
  double lowest = std::numeric_limits<double>::infinity();
  for (int v = 0; v < 12; ++v) lowest = std::min(lowest, b.position(v, y1).y());
  EXPECT_NEAR(lowest - 0.025, 1e-3, 1e-15);  // launch_gap above the wall, as upright
  // Every bond and hinge at rest (a rigid turn), each vertex turned by the tilt about the
  // centroid, every vertex moving with (0, -v0).
  for (int j = 0; j < 12; ++j) {
    EXPECT_NEAR(b.hinge(j, y1).deviation, 0.0, 1e-14) << j;
    EXPECT_EQ(b.geometry().bonds[j].rest_length, a.geometry().bonds[j].rest_length) << j;
  }
  Eigen::Vector2d ca = Eigen::Vector2d::Zero(), cb = Eigen::Vector2d::Zero();
  for (int v = 0; v < 12; ++v) {
    ca += a.position(v, y0) / 12;
    cb += b.position(v, y1) / 12;
  }
  for (int v = 0; v < 12; ++v) {
    const Eigen::Vector2d ra = a.position(v, y0) - ca, rb = b.position(v, y1) - cb;
    EXPECT_NEAR(std::atan2(ra.x() * rb.y() - ra.y() * rb.x(), ra.dot(rb)), tilt, 1e-12) << v;
    EXPECT_EQ(b.velocity(v, y1).y(), -0.18) << v;
  }
}

TEST(RingImpact, PassiveFluxSurvivesATiltedLaunchAndALooseTolerance) {
  // A standing wave passes through A = 0 twice a period; there the unweighted <dphi/dt> turns
  // any asymmetry into half turns (ring_impact.cpp, "Why a ratio of averages"): rounding alone
  // at rtol 1e-7 gave it 0.73 rad/s at 0.26 m/s (with the former quadratic contact onset), a
  // launch tilted by 1e-3 rad gives -0.95 and -0.76 rad/s. The ratio of averages weights those
  // passages by A^2 = 0: the upright launch at rtol 1e-7 keeps Psi at rounding level; the
  // tilted one leaves Psi = -2.3e-3 (0.18 m/s) and -4.1e-4 rad/s (0.26 m/s), the tilt's own
  // travelling component (the tilted impact is not mirror symmetric): it is odd in the tilt, grows
  // with it and is the same at rtol 1e-6 and 1e-9, so it is physics, not the estimator's noise.
  // (The bound 1e-3 rad/s asked for holds at 0.26 m/s only; 3e-3 at both.)
  for (double v0 : {0.18, 0.26}) {
    const auto tilted = [v0](double tilt, double rtol) {
      return test_support::ModelRun<RingImpact>(
          impact_info(), {{"kappa_a", 0.0}, {"v0", v0}, {"launch_tilt", tilt}}, at_rtol(rtol));
    };
    const auto loose = tilted(1e-3, 1e-6);
    ASSERT_EQ(loose.result().status, JobStatus::ok) << loose.result().message;
    ASSERT_EQ(loose["outcome"], 0.0);
    EXPECT_LT(std::abs(loose["flux"]), 3e-3) << v0;
    EXPECT_LT(std::abs(loose["flux"]), 0.01 * std::abs(unweighted_flux(loose))) << v0;
    const auto tight = tilted(1e-3, 1e-9);
    EXPECT_NEAR(tight["flux"], loose["flux"], 0.02 * std::abs(loose["flux"])) << v0;
    // Odd in the tilt (the mirror image, to the integration's 1e-5 of this small value) and
    // growing with it (x1.95 at 0.18 m/s, x1.23 at 0.26 m/s for twice the tilt: x2.6 there
    // while the contact's dashpot could pull at lift-off, studies/contact.hpp).
    const auto twice = tilted(2e-3, 1e-9);
    EXPECT_GT(std::abs(twice["flux"]), 1.15 * std::abs(tight["flux"])) << v0;
    EXPECT_EQ(std::signbit(twice["flux"]), std::signbit(tight["flux"])) << v0;
    const auto mirrored = tilted(-1e-3, 1e-9);
    EXPECT_NEAR(mirrored["flux"], -tight["flux"], 1e-4 * std::abs(tight["flux"])) << v0;
    // The values of docs/physics/ring-and-flux.md#measured, to their printed digits.
    const bool slow = v0 == 0.18;
    EXPECT_NEAR(tight["flux"], slow ? -2.313e-3 : -4.136e-4, 5e-7) << v0;
    EXPECT_NEAR(twice["flux"], slow ? -4.51e-3 : -5.09e-4, 5e-6) << v0;
    EXPECT_NEAR(unweighted_flux(loose), slow ? -0.948 : -0.764, 5e-4) << v0;
    std::printf(
        "[ measured ] v0 = %g, tilt 1e-3 rad, rtol 1e-6, kappa_a = 0: Psi = %.3g rad/s "
        "(unweighted <dphi/dt>: %.3g rad/s); rtol 1e-9: %.4g, tilt 2e-3: %.4g rad/s\n",
        v0, loose["flux"], unweighted_flux(loose), tight["flux"], twice["flux"]);
    const test_support::ModelRun<RingImpact> rounded(impact_info(), {{"kappa_a", 0.0}, {"v0", v0}},
                                                     at_rtol(1e-7));
    ASSERT_EQ(rounded["outcome"], 0.0);
    EXPECT_LT(std::abs(rounded["flux"]), 1e-9) << v0;
    std::printf(
        "[ measured ] v0 = %g, upright, rtol 1e-7, kappa_a = 0: Psi = %.3g rad/s "
        "(unweighted: %.3g rad/s)\n",
        v0, rounded["flux"], unweighted_flux(rounded));
  }
}

TEST(RingImpact, TheRatioOfAveragesWeightsThePhaseRateByTheSquaredAmplitude) {
  // From the recorded (S1, S2) after release (record_dt 0.01 s): the plain mean of the turning
  // rate reproduces the unweighted <dphi/dt> and its A^2-weighted mean the model's Omega; they
  // differ (1.9 % at 0.18 m/s, kappa_a = 9.9e-3) because the phase rate slows along the window
  // while A grows (measured: -3.71 then -3.33 rad/s over the two halves, <A^2> 0.067 then
  // 0.104 rad^2), and Omega gives the later, larger cycle more weight.
  const Impact impact({{"kappa_a", 9.9e-3}, {"v0", 0.18}}, 0.0, true);
  const RunResult& run = impact.result();
  const std::size_t width = run.series.size() / run.series_times.size();
  double plain = 0, weighted = 0, weights = 0, span = 0;
  std::vector<double> turned(2, 0.0), squares(2, 0.0), times(2, 0.0);
  const double start = impact["release_time"], end = run.series_times.back();
  for (std::size_t k = 1; k < run.series_times.size(); ++k) {
    if (run.series_times[k - 1] < start) continue;
    const double dt = run.series_times[k] - run.series_times[k - 1];
    const double* a = &run.series[(k - 1) * width + 12];  // (S1, S2), columns 12 and 13
    const double* b = &run.series[k * width + 12];
    const double turn = std::atan2(a[0] * b[1] - a[1] * b[0], a[0] * b[0] + a[1] * b[1]);
    const double squared = 0.5 * (a[0] * a[0] + a[1] * a[1] + b[0] * b[0] + b[1] * b[1]);
    plain += turn;
    weighted += turn * squared;
    weights += squared * dt;
    span += dt;
    const int half = run.series_times[k] <= 0.5 * (start + end) ? 0 : 1;
    turned[half] += turn;
    squares[half] += squared * dt;
    times[half] += dt;
  }
  // The series starts at the first sample after release, the observer at the release itself.
  EXPECT_NEAR(plain / span, impact["phase_change"] / impact["window"],
              5e-3 * std::abs(plain / span));
  EXPECT_NEAR(weighted / weights, impact["phase_rate"], 5e-3 * std::abs(weighted / weights));
  EXPECT_GT(std::abs(turned[0] / times[0]), 1.05 * std::abs(turned[1] / times[1]));
  EXPECT_GT(squares[1] / times[1], 1.3 * squares[0] / times[0]);
  // the values of docs/physics/ring-and-flux.md#measured, to their printed digits
  EXPECT_NEAR(turned[0] / times[0], -3.71, 5e-3);
  EXPECT_NEAR(turned[1] / times[1], -3.33, 5e-3);
  EXPECT_NEAR(squares[0] / times[0], 0.067, 5e-4);
  EXPECT_NEAR(squares[1] / times[1], 0.104, 5e-4);
  EXPECT_NEAR(plain / span, -3.520, 5e-4);
  EXPECT_NEAR(weighted / weights, -3.452, 5e-4);
  std::printf(
      "[ measured ] plain %.6g, weighted %.6g rad/s; halves: dphi/dt %.6g, %.6g rad/s, "
      "<A^2> %.4g, %.4g\n",
      plain / span, weighted / weights, turned[0] / times[0], turned[1] / times[1],
      squares[0] / times[0], squares[1] / times[1]);
}

TEST(RingImpact, RatioOfAveragesKeepsTheFluxOfTheTravellingWave) {
  // Above threshold the wave travels and A stays away from 0: weighting dphi/dt by A^2 changes
  // the flux by 0.50 % at 0.26 m/s and by 1.9 % at 0.18 m/s (the weighting, previous test).
  for (double v0 : {0.18, 0.26}) {
    for (double kappa_a : {9.9e-3, -9.9e-3}) {
      const Impact impact({{"kappa_a", kappa_a}, {"v0", v0}});
      ASSERT_EQ(impact["outcome"], 0.0);
      const double before = unweighted_flux(impact);
      const double bound = v0 == 0.26 ? 0.01 : 0.025;
      EXPECT_NEAR(impact["flux"], before, bound * std::abs(before)) << kappa_a << ", " << v0;
      EXPECT_LT(std::abs(impact["flux"]), std::abs(before));  // the slower, larger late cycle
      EXPECT_EQ(std::signbit(impact["flux"]), kappa_a > 0);
      // the table of docs/physics/ring-and-flux.md#measured, to its printed digits
      const double sign = kappa_a > 0 ? 1.0 : -1.0;
      EXPECT_NEAR(impact["flux"], sign * (v0 == 0.26 ? -4.8230 : -4.4001), 5e-5);
      EXPECT_NEAR(before, sign * (v0 == 0.26 ? -4.8472 : -4.4861), 5e-5);
      EXPECT_NEAR(100 * (impact["flux"] / before - 1), v0 == 0.26 ? -0.50 : -1.92, 5e-3);
      std::printf(
          "[ measured ] v0 = %g, kappa_a = %g: Psi = %.6g rad/s, unweighted %.6g rad/s "
          "(%+.3g%%)\n",
          v0, kappa_a, impact["flux"], before, 100 * (impact["flux"] / before - 1));
    }
  }
}

// ---- the sense of the wave from linear theory ------------------------------------------------

TEST(RingImpact, LeadingQ2ModeTurnsS1S2ClockwiseForPositiveKappaA) {
  for (double kappa_a : {4e-3, 9.9e-3, -9.9e-3}) {
    const RingImpact impact(parameters({{"kappa_a", kappa_a}}));
    const Linearisation lin = *impact.linearisation();
    const LeadingMode lead = leading_mode(lin);
    Eigen::EigenSolver<Eigen::MatrixXd> solver(lin.jacobian, true);
    Eigen::Index best = -1;
    for (Eigen::Index k = 0; k < solver.eigenvalues().size(); ++k) {
      const std::complex<double> lambda = solver.eigenvalues()(k);
      if (std::abs(lambda.real() - lead.growth_rate) < 1e-9 && lambda.imag() > 0) best = k;
    }
    ASSERT_GE(best, 0);
    const Eigen::VectorXcd v = solver.eigenvectors().col(best);
    // (S1, S2)(t) = Re(c e^{lambda t}), c = (grad S1 . v, grad S2 . v): it turns with the
    // sign of omega Im(c1 conj(c2)).
    const std::complex<double> c1 = lin.observed.row(0).cast<std::complex<double>>() * v;
    const std::complex<double> c2 = lin.observed.row(1).cast<std::complex<double>>() * v;
    const double omega = solver.eigenvalues()(best).imag();
    const double turn = omega * (c1 * std::conj(c2)).imag();
    EXPECT_EQ(turn<0, kappa_a> 0) << kappa_a;
    // A q = 2 mode: (S1, S2) on a circle, the travelling wave's.
    EXPECT_NEAR(std::abs(c1), std::abs(c2), 1e-8 * std::abs(c1));
    EXPECT_NEAR(omega, lead.frequency, 1e-9);
  }
}

// ---- the window and the outcome ------------------------------------------------------------

TEST(RingImpact, OutgoingMomentumIsConservedAfterRelease) {
  const Impact impact({{"kappa_a", 9.9e-3}, {"v0", 0.26}}, 0.0, true);
  ASSERT_EQ(impact["outcome"], 0.0);
  const RunResult& run = impact.result();
  const std::size_t width = 12 + 2 + 4;
  const std::size_t last = run.series_times.size() - 1;
  EXPECT_DOUBLE_EQ(run.series_times[last], 3.0);
  const double mass = 12 * 0.2;
  const double vx = run.series[last * width + 16], vy = run.series[last * width + 17];
  EXPECT_NEAR(mass * vx, impact["px_out"], 1e-9 * std::abs(impact["py_out"]));
  EXPECT_NEAR(mass * vy, impact["py_out"], 1e-9 * std::abs(impact["py_out"]));
  // First touch: the launch gap covered at v0, located by the event to the tolerance.
  EXPECT_NEAR(impact["first_contact_time"], 1e-3 / 0.26, 1e-8);
  // Stiff bonds: the paper's inextensible bars within 1e-3.
  EXPECT_LT(impact["max_bond_strain"], 1e-3);
}

TEST(RingImpact, OutcomeSaysWhyThereIsNoRebound) {
  // Still touching the wall at t_end.
  const Impact early({{"kappa_a", 9.9e-3}}, 0.5);
  EXPECT_EQ(early["outcome"], 2.0);
  EXPECT_TRUE(std::isnan(early["px_out"]));
  EXPECT_TRUE(std::isnan(early["flux"]));
  EXPECT_GE(early["contacts"], 1.0);
  // Never reaching the wall.
  const Impact far({{"launch_gap", 1.0}}, 0.5);
  EXPECT_EQ(far["outcome"], 3.0);
  EXPECT_EQ(far["contacts"], 0.0);
  // A hard launch folds the ring against the wall: self-intersection in contact, the run ends.
  const Impact folded({{"v0", 0.5}}, 0.0);
  EXPECT_EQ(folded["outcome"], 1.0);
  EXPECT_EQ(folded["self_intersected"], 1.0);
  EXPECT_TRUE(std::isnan(folded["py_out"]));
  EXPECT_LT(folded.result().t_final, 1.0);
  // Harder still: it bounces off first, then folds; the window stops at the fold.
  const Impact bounced({{"v0", 1.0}, {"kappa_a", 9.9e-3}}, 0.0);
  EXPECT_EQ(bounced["outcome"], 0.0);
  EXPECT_EQ(bounced["self_intersected"], 1.0);
  EXPECT_GT(bounced["self_intersection_time"], bounced["release_time"]);
  EXPECT_NEAR(bounced["window"],
              bounced["self_intersection_time"] - 0.005 - bounced["release_time"], 1e-12);
  EXPECT_TRUE(std::isfinite(bounced["flux"]));
}

TEST(RingImpact, EveryJobAcrossTheSweepRebounds) {
  // The sweep's extremes and its recorded runs at both launch speeds.
  for (double v0 : {0.18, 0.26}) {
    for (double kappa_a : {-22e-3, -9.9e-3, 0.0, 9.9e-3, 22e-3}) {
      const Impact impact({{"kappa_a", kappa_a}, {"v0", v0}});
      EXPECT_EQ(impact["outcome"], 0.0) << kappa_a << " " << v0;
      EXPECT_EQ(impact["self_intersected"], 0.0);
      EXPECT_GT(impact["window"], 1.0);
      EXPECT_GT(impact["py_out_over_py_in"], 0.3);
      EXPECT_LT(impact["max_bond_strain"], 1e-3);
    }
  }
}

// ---- thresholds ------------------------------------------------------------------------------

TEST(RingImpact, FreeRingThresholdConvergesAsBondsStiffen) {
  std::vector<double> thresholds;
  for (double k : {1e4, 1e5, 1e6}) {
    thresholds.push_back(q2_threshold({{"bond_stiffness", k}, {"bond_damping", 0.0}}, 5e-3, 8e-3));
  }
  // Measured: 6.693182e-3, 6.693807e-3, 6.693869e-3 N m/rad: differences fall tenfold. The
  // value is a regression pin, the tenfold fall the bond compliance's 1/k.
  EXPECT_NEAR(thresholds[2], 6.69387e-3, 2e-8);
  EXPECT_LT(std::abs(thresholds[2] - thresholds[1]), 0.2 * std::abs(thresholds[1] - thresholds[0]));
  // Bond damping overdamps stretching only: it leaves the hinge threshold in place (measured
  // shift 1.4e-9 N m/rad at the default k = 1e5 N/m, c_b = 200 N s/m).
  EXPECT_NEAR(q2_threshold({}, 5e-3, 8e-3), thresholds[1], 1e-8);
}

TEST(RingImpact, LargeRingThresholdTendsToTheContinuumRing) {
  // For an inextensible ring of radius R and mode n the curvature is (n^2 - 1) u_r / R^2 and
  // the tangential motion adds 1/n^2 to the kinetic energy, so omega_ring / omega_chain =
  // (n^2 - 1) / (n sqrt(n^2 + 1)); the odd torque being a complex stiffness proportional to
  // kappa, kappa_a,c = Gamma omega / (2 a q) scales with omega. For n = 2: 3 / (2 sqrt 5).
  // The lattice approaches it as 1/N^2 (measured: 0.7580, 0.6909, 0.6757, 0.6720 for
  // N = 12, 24, 48, 96), so Richardson's extrapolation from N = 24, 48 is the N -> inf limit.
  auto ratio = [](double n) {
    const double chain = 2 * pi * 4e-3 * std::sqrt(20e-3 / 0.2) / (n * 0.075);
    return q2_threshold({{"N", n}}, 0.5 * chain, 0.9 * chain, 1e-6) / chain;
  };
  const double r24 = ratio(24), r48 = ratio(48);
  EXPECT_NEAR(r48, 0.6757, 1e-4);  // regression pin; the limit below is the closed form
  EXPECT_NEAR((4 * r48 - r24) / 3, 3 / (2 * std::sqrt(5.0)), 5e-4);
}

TEST(RingImpact, StudyThresholdsLatticeBesideContinuum) {
  const ModelRegistry models = all_models();
  const ThresholdResult lattice =
      threshold_of(parse_study(config_path("flux_kappa_a.yaml"), models), 2);
  const ThresholdResult theory =
      threshold_of(parse_study(config_path("flux_theory.yaml"), models), 2);
  ASSERT_EQ(lattice.points.size(), 2u);  // one per launch speed: the free ring has no v0
  ASSERT_EQ(theory.points.size(), 1u);
  for (const ThresholdPoint& p : lattice.points) {
    ASSERT_TRUE(p.found) << p.message;
    EXPECT_NEAR(p.value, 6.693808e-3, 1e-9);  // regression pin (configs/flux_kappa_a.yaml)
    EXPECT_TRUE(p.hopf);
    EXPECT_NEAR(p.frequency, 2.8985, 1e-4);  // rad/s, the q = 2 mode's: a regression pin
  }
  ASSERT_TRUE(theory.points[0].found);
  EXPECT_NEAR(theory.points[0].value, kContinuumThreshold, 1e-9);
  EXPECT_NEAR(kContinuumThreshold, 8.8307e-3, 1e-7);  // closed form 2 pi Gamma sqrt(kappa/m)/(N a)
  EXPECT_NEAR(theory.points[0].frequency,
              16 * pi * pi * std::sqrt(20e-3 / (0.2 * 0.075 * 0.075)) / 144, 1e-9);
  // The lattice ring goes unstable at 0.758 of the straight chain's threshold: between the
  // continuum ring's 3/(2 sqrt 5) = 0.671 and 1 (discreteness at N = 12).
  EXPECT_NEAR(lattice.points[0].value / theory.points[0].value, 0.7580, 1e-4);  // regression pin
}

// ---- determinism -------------------------------------------------------------------------------

TEST(RingImpact, ResultsDoNotDependOnTheThreadCount) {
  const ModelRegistry models = all_models();
  const std::string text =
      "study: threads\nmodel: ring_impact\nsweep:\n  v0: [0.18, 0.26]\n"
      "  kappa_a: [-9.9e-3, 0.0, 1.1e-3, 16.5e-3]\n";
  const Study study = parse_study_text(text, "threads.yaml", models);
  const ModelInfo& info = models.find(study.model);
  const Plan plan(study, info);
  std::map<int, std::map<std::uint64_t, std::vector<double>>> rows;
  for (int threads : {1, 2}) {
    SweepOptions options;
    options.threads = threads;
    run_sweep(
        study, info, plan,
        [&](std::span<const JobResult> block) {
          for (const JobResult& r : block) rows[threads][r.index] = r.observables;
        },
        options);
  }
  ASSERT_EQ(rows[1].size(), 8u);
  for (const auto& [job, values] : rows[1]) {
    const std::vector<double>& other = rows[2].at(job);
    ASSERT_EQ(values.size(), other.size());
    for (std::size_t k = 0; k < values.size(); ++k) {
      if (std::isnan(values[k])) {
        EXPECT_TRUE(std::isnan(other[k])) << job << " " << k;
      } else {
        EXPECT_EQ(values[k], other[k]) << job << " " << info.observables[k].name;
      }
    }
  }
}

}  // namespace
}  // namespace oddsweep::studies
