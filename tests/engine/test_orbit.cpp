// Periodic orbits (engine/orbit) against closed forms: the Hopf and Bautin normal forms of
// tests/engine/orbit_test_models.hpp (radius, period, nontrivial multiplier, stability of both
// Bautin cycles), the monodromy by sensitivities against differences of the flow, a relative
// periodic orbit (the drifting variant: speed R^2), the observables over the orbit's periodic
// continuation, failures as results (a seed at rest, a stable focus without a cycle), the
// branches from a Hopf point (one shot or four segments per period), and a stop request
// ending a branch.
#include "branch.hpp"
#include "hopf.hpp"
#include "job_orbits.hpp"
#include "orbit.hpp"
#include "error.hpp"
#include "flow.hpp"
#include "search.hpp"
#include "stop.hpp"
#include "study.hpp"
#include "study_test_models.hpp"
#include "orbit_test_models.hpp"
#include "orbit_test_shooting.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <numbers>

namespace oddsweep {
namespace {

using namespace test_models;  // the normal forms and orbit_test_shooting.hpp
constexpr double kPi = std::numbers::pi;

TEST(Orbit, HopfNormalFormCycleRadiusPeriodAndMultiplier) {
  const double mu = 0.3, w = 2.0;
  const PolarNormalForm model(mu, w, -1, 0, 0.5, false);
  const Orbit orbit = converge_orbit(model, circle_seed(0.45, 3.0), OrbitSettings{}, {}, 1);
  ASSERT_TRUE(orbit.converged()) << orbit.reason;
  EXPECT_NEAR(orbit.state.head(2).norm(), std::sqrt(mu), 1e-8);
  EXPECT_NEAR(orbit.period, 2 * kPi / w, 1e-8);
  ASSERT_EQ(orbit.multipliers.size(), 2);
  EXPECT_LT(orbit.trivial_deviation, 1e-8);
  for (Eigen::Index i = 0; i < 2; ++i) {
    if (orbit.trivial[static_cast<std::size_t>(i)]) {
      EXPECT_LT(std::abs(orbit.multipliers(i) - 1.0), 1e-8);  // the time shift's, at 1
    }
  }
  const std::complex<double> mult = nontrivial(orbit);
  std::printf(
      "Hopf normal form: radius error %.2e, period error %.2e, multiplier error %.2e, "
      "trivial ||mu| - 1| %.2e\n",
      orbit.state.head(2).norm() - std::sqrt(mu), orbit.period - 2 * kPi / w,
      std::abs(mult - std::exp(-4 * kPi * mu / w)), orbit.trivial_deviation);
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
        converge_orbit(model, circle_seed(std::sqrt(r2) * 1.02, 2 * kPi / w * 1.01), {}, {}, 1);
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
  const Orbit a = converge_orbit(planar, circle_seed(0.5, 3.0), OrbitSettings{}, {}, 1);
  const Orbit b = converge_orbit(planar, circle_seed(0.5, 3.0), by_differences, {}, 1);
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
  OrbitSeed seed = circle_seed(0.5, 3.0, 3);
  seed.shifts = {1.0};
  const Orbit orbit = converge_orbit(model, seed, OrbitSettings{}, {&shift, 1}, 2);
  ASSERT_TRUE(orbit.converged()) << orbit.reason;
  EXPECT_NEAR(orbit.period, 2 * kPi / w, 1e-8);
  ASSERT_EQ(orbit.shifts.size(), 1u);
  EXPECT_NEAR(orbit.shifts[0] / orbit.period, mu, 1e-8);  // the speed, exactly R^2
  EXPECT_LT(orbit.trivial_deviation, 1e-8);               // time shift and translation
  EXPECT_EQ(orbit.stability, Stability::stable);
}

TEST(Orbit, DiscreteSymmetryClosesAQuarterTurnWithTheExactSpeedAndMultiplier) {
  // The drifting Hopf form closes on the quarter turn G (orbit_test_models.hpp) and the drift:
  // k quarter turns per period T_k = k pi / (2 w), speed R^2 = mu, multiplier exp(-k pi mu / w).
  const double mu = 0.4, w = 2.0;
  const PolarNormalForm model(mu, w, -1, 0, 0.5, true);
  const OrbitSymmetry drift = model_symmetry(model, 0, "u");
  for (const int k : {1, 2, 3, -1}) {
    const double quarters = k > 0 ? k : 4 + k;  // G^-1 closes after three quarters
    OrbitSeed seed = circle_seed(0.6, 1.05 * quarters * kPi / (2 * w), 3);
    seed.shifts = {0.5};
    const Orbit orbit = converge_orbit(model, seed, OrbitSettings{}, {&drift, 1}, 2, {},
                                       model_discrete_symmetry(model, k));
    ASSERT_TRUE(orbit.converged()) << k << ": " << orbit.reason;
    EXPECT_EQ(orbit.rolls, k);
    EXPECT_NEAR(orbit.period, quarters * kPi / (2 * w), 1e-8) << k;
    EXPECT_NEAR(std::hypot(orbit.state(0), orbit.state(1)), std::sqrt(mu), 1e-8) << k;
    EXPECT_NEAR(orbit.shifts[0] / orbit.period, mu, 1e-8) << k;  // the speed, exactly R^2
    EXPECT_LT(orbit.trivial_deviation, 1e-8) << k;               // time shift and drift
    EXPECT_NEAR(nontrivial(orbit).real(), std::exp(-quarters * kPi * mu / w), 1e-8) << k;
    EXPECT_EQ(orbit.stability, Stability::stable);
  }
  // Without the quarter turn a quarter period closes nothing: from the same seed Newton goes
  // to the whole period (or fails), never to T/4.
  OrbitSeed quarter = circle_seed(0.6, 1.05 * kPi / (2 * w), 3);
  quarter.shifts = {0.5};
  const Orbit whole = converge_orbit(model, quarter, OrbitSettings{}, {&drift, 1}, 2);
  EXPECT_FALSE(whole.converged() && std::abs(whole.period - kPi / (2 * w)) < 1e-3);
  // The transient's closest relative return seeds the quarter-turn orbit.
  const PolarNormalForm start(mu, w, -1, 0, 0.1, true);
  std::string why;
  const OrbitSeed from_transient = transient_seed(start, FlowSettings{}, 10.0, 0.75 * kPi / w, why,
                                                  {&drift, 1}, model_discrete_symmetry(model, 1));
  ASSERT_TRUE(why.empty()) << why;
  EXPECT_NEAR(from_transient.period, kPi / (2 * w), 1e-3);
  EXPECT_NEAR(from_transient.shifts[0], mu * kPi / (2 * w), 1e-2);  // not yet settled
  const Orbit orbit = converge_orbit(start, from_transient, OrbitSettings{}, {&drift, 1}, 2, {},
                                     model_discrete_symmetry(model, 1));
  ASSERT_TRUE(orbit.converged()) << orbit.reason;
  EXPECT_NEAR(orbit.shifts[0] / orbit.period, mu, 1e-8);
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

/// The branch of the polar normal form with cubic a and quintic b from its Hopf point at
/// mu = 0, as the engine sees it: the leading mode and l1 of the linearisation there.
Branch normal_form_branch(double a, double b, double w, double lower, double upper,
                          HopfStart& start, double grid = 0, bool multipliers = true,
                          int segments = 1,
                          const std::function<void(std::size_t, double)>& on_point = {}) {
  const PolarNormalForm at_hopf(0.0, w, a, b, 0.0, false);
  const Linearisation lin = *at_hopf.linearisation();
  const LeadingMode mode = leading_mode(lin);
  const HopfNormalForm form = hopf_normal_form(at_hopf, lin, mode.eigenvalue, mode.eigenvector);
  start.parameter = 0;
  start.frequency = mode.frequency;
  start.radius_squared_slope = -1.0 / form.c1.real();  // d Re(lambda)/d mu = 1
  start.rest = lin.rest_state;
  start.eigenvector = mode.eigenvector;
  const BranchModelAt model_at = [=](double mu) {
    return BranchModel{std::make_unique<PolarNormalForm>(mu, w, a, b, 0.0, false), {}, {}, {}};
  };
  BranchSettings settings;
  settings.lower = lower;
  settings.upper = upper;
  settings.step = 0.05;
  settings.max_points = 80;
  settings.grid = grid;
  settings.multipliers = multipliers;
  settings.on_point = on_point;
  OrbitSettings orbit;
  orbit.segments = segments;
  return continue_branch(model_at, start, 0.1, orbit, settings);
}

TEST(Branch, BautinFoldOfCyclesLocatedAtMuMinusAQuarter) {
  const double w = 3.0;
  HopfStart start;
  std::vector<std::pair<std::size_t, double>> told;  // the progress the branch tells
  const Branch branch =
      normal_form_branch(1, -1, w, -0.5, 0.3, start, 0, true, 1,
                         [&](std::size_t n, double mu) { told.emplace_back(n, mu); });
  ASSERT_EQ(told.size() + 2, branch.points.size());  // every point after the two start cycles
  for (std::size_t k = 0; k < told.size(); ++k) {
    EXPECT_EQ(told[k].first, k + 3);
    EXPECT_EQ(told[k].second, branch.points[k + 2].parameter);
  }
  ASSERT_TRUE(branch.started) << branch.end;
  EXPECT_NEAR(start.radius_squared_slope, -0.5, 1e-6);  // subcritical: cycles for mu < 0
  ASSERT_GT(branch.points.size(), 10u) << branch.end;
  EXPECT_NE(branch.end.find("left"), std::string::npos) << branch.end;
  int folds = 0;
  for (const BranchBifurcation& b : branch.bifurcations) {
    ASSERT_EQ(b.kind, "fold");
    ++folds;
    std::printf("Bautin fold: mu %.12f (error %.2e), period error %.2e\n", b.parameter,
                b.parameter + 0.25, b.period - 2 * kPi / w);
    EXPECT_TRUE(b.located);
    EXPECT_NEAR(b.parameter, -0.25, 1e-6);
    EXPECT_NEAR(b.period, 2 * kPi / w, 1e-8);
    // the fold (r^2 = 1/2) lies between the point it comes after and the next
    ASSERT_LT(b.after + 1, branch.points.size());
    const double r2_before = branch.points[b.after].orbit.state.head(2).squaredNorm();
    const double r2_next = branch.points[b.after + 1].orbit.state.head(2).squaredNorm();
    EXPECT_LT((r2_before - 0.5) * (r2_next - 0.5), 0) << "after point " << b.after;
  }
  EXPECT_EQ(folds, 1);
  for (const BranchPoint& point : branch.points) {
    const double r2 = point.orbit.state.head(2).squaredNorm(), mu = point.parameter;
    EXPECT_NEAR(mu + r2 - r2 * r2, 0, 1e-8) << "mu " << mu;  // on the closed-form branch
    // away from the fold, where a second multiplier passes 1: the inner cycles (r^2 < 1/2)
    // unstable, the outer stable, the trivial multiplier at 1 (to 1e-7 here: the unstable
    // inner cycles amplify the monodromy's integration error; 1e-8 at fixed mu above)
    if (std::abs(r2 - 0.5) > 0.02) {
      EXPECT_LT(point.orbit.trivial_deviation, 1e-7) << "mu " << mu;
      EXPECT_EQ(point.orbit.stability, r2 < 0.5 ? Stability::unstable : Stability::stable)
          << "mu " << mu << " r^2 " << r2;
    }
  }
}

TEST(Branch, HopfBranchAmplitudeSquaredGrowsAtTheL1Slope) {
  HopfStart start;
  const Branch branch = normal_form_branch(-1, 0, 2.0, -0.1, 0.5, start);
  ASSERT_TRUE(branch.started) << branch.end;
  ASSERT_GT(branch.points.size(), 5u) << branch.end;
  EXPECT_TRUE(branch.bifurcations.empty());
  // |x|^2 = 2 r^2 (|q| = 1, x = 2 r Re q) = 2 slope mu: slope 1/2 from l1, |x|^2 = mu exactly
  EXPECT_NEAR(2 * start.radius_squared_slope, 1.0, 1e-6);
  for (const BranchPoint& point : branch.points) {
    EXPECT_NEAR(point.orbit.state.head(2).squaredNorm(), point.parameter, 1e-8);
    EXPECT_EQ(point.orbit.stability, Stability::stable);
  }
}

// Over 4 segments (branch.hpp) the Hopf branch from the amplitude law is the same: its start
// cycles by multiple shooting (with multipliers) or by the corrector with p held from the
// seed's ellipse (without), every point on |x|^2 = mu with T = 2 pi / w and the nontrivial
// multiplier exp(-4 pi mu / w) from the segments' cyclic matrix; and, the arclength being
// measured on the first segment's start alone, at the parameters of the one-shot branch.
TEST(Branch, SegmentsFollowTheHopfBranchWithOrWithoutMultipliers) {
  const double w = 2.0;
  HopfStart start;
  const Branch one = normal_form_branch(-1, 0, w, -0.1, 0.5, start);
  ASSERT_TRUE(one.started) << one.end;
  for (const bool multipliers : {true, false}) {
    const Branch branch = normal_form_branch(-1, 0, w, -0.1, 0.5, start, 0, multipliers, 4);
    ASSERT_TRUE(branch.started) << branch.end;
    EXPECT_NE(branch.end.find("left"), std::string::npos) << branch.end;
    EXPECT_TRUE(branch.bifurcations.empty());
    ASSERT_GT(branch.points.size(), 5u) << branch.end;
    for (const BranchPoint& point : branch.points) {
      const double mu = point.parameter;
      EXPECT_NEAR(point.orbit.state.head(2).squaredNorm(), mu, 1e-8) << multipliers;
      EXPECT_NEAR(point.orbit.period, 2 * kPi / w, 1e-8) << multipliers;
      if (multipliers) {
        // to 1e-7, as the one-shot branch's: the corrector's points meet the tolerance 1e-9
        // by Broyden's steps (the multipliers at fixed mu come to 1e-8, Orbit above)
        EXPECT_NEAR(nontrivial(point.orbit).real(), std::exp(-4 * kPi * mu / w), 1e-7);
        EXPECT_LT(point.orbit.trivial_deviation, 1e-7);
        EXPECT_EQ(point.orbit.stability, Stability::stable);
      } else {
        EXPECT_EQ(point.orbit.stability, Stability::not_computed);
      }
    }
    if (multipliers) {
      ASSERT_EQ(branch.points.size(), one.points.size());
      for (std::size_t k = 0; k < one.points.size(); ++k) {
        EXPECT_NEAR(branch.points[k].parameter, one.points[k].parameter, 1e-8) << k;
      }
    }
  }
}

// With a grid (branch.hpp, "Landing on a grid") the branch has a point at exactly every
// lower + k grid it passes, on the closed-form branch |x|^2 = mu; with multipliers none the
// same points, no multipliers and no stability, and the Bautin fold still located.
TEST(Branch, AGridLandsAPointOnEveryValueItPassesWithOrWithoutMultipliers) {
  const double lower = -0.11, upper = 0.5, grid = 0.03;  // not a divisor of the step 0.05
  for (const bool multipliers : {true, false}) {
    HopfStart start;
    const Branch branch = normal_form_branch(-1, 0, 2.0, lower, upper, start, grid, multipliers);
    ASSERT_TRUE(branch.started) << branch.end;
    EXPECT_NE(branch.end.find("left"), std::string::npos) << branch.end;
    // after the two start cycles (at mu = 0.02 and 0.08, from the amplitude law)
    ASSERT_GT(branch.points.size(), 2u);
    const double second = branch.points[1].parameter;
    int landed = 0;
    for (double k = std::ceil((second - lower) / grid); lower + k * grid <= upper; ++k) {
      const double value = lower + k * grid;
      const auto at = std::find_if(branch.points.begin(), branch.points.end(),
                                   [&](const BranchPoint& p) { return p.parameter == value; });
      EXPECT_NE(at, branch.points.end()) << "no point at mu = " << value;
      landed += at != branch.points.end();
    }
    EXPECT_EQ(landed, 14);  // mu = 0.10, 0.13, ..., 0.49
    for (const BranchPoint& point : branch.points) {
      EXPECT_NEAR(point.orbit.state.head(2).squaredNorm(), point.parameter, 1e-8);
      EXPECT_EQ(point.orbit.stability, multipliers ? Stability::stable : Stability::not_computed);
      EXPECT_EQ(point.orbit.multipliers.size(), multipliers ? 2 : 0);
    }
  }
  HopfStart start;
  const Branch bautin = normal_form_branch(1, -1, 3.0, -0.5, 0.3, start, 0.1, false);
  ASSERT_EQ(bautin.bifurcations.size(), 1u) << bautin.end;
  EXPECT_EQ(bautin.bifurcations[0].kind, "fold");
  EXPECT_TRUE(bautin.bifurcations[0].located);
  EXPECT_NEAR(bautin.bifurcations[0].parameter, -0.25, 1e-6);
}

// A stop request (SIGTERM, SIGINT: stop.hpp) while a branch is followed ends it as
// Interrupted within the corrector iteration it arrives in, not after the branch: the
// request is made from inside the model's construction at the 12th point's corrector, and
// at most the two models that iteration builds (its shot's and dF/dp's) follow it.
TEST(Branch, AStopRequestEndsTheBranchAsInterruptedWithinOneIteration) {
  const double w = 2.0;
  const PolarNormalForm at_hopf(0.0, w, -1, 0, 0.0, false);
  const Linearisation lin = *at_hopf.linearisation();
  const LeadingMode mode = leading_mode(lin);
  const HopfNormalForm form = hopf_normal_form(at_hopf, lin, mode.eigenvalue, mode.eigenvector);
  const HopfStart start{0, mode.frequency, -1.0 / form.c1.real(), lin.rest_state, mode.eigenvector};
  int built = 0, after_stop = 0;
  const BranchModelAt model_at = [&](double mu) {
    if (stop_requested()) ++after_stop;
    if (++built == 60) request_stop(std::chrono::milliseconds(0));
    return BranchModel{std::make_unique<PolarNormalForm>(mu, w, -1, 0, 0.0, false), {}, {}, {}};
  };
  BranchSettings settings;
  settings.lower = -0.1;
  settings.upper = 0.5;
  settings.step = 0.05;
  settings.max_points = 80;
  EXPECT_THROW(continue_branch(model_at, start, 0.1, OrbitSettings{}, settings), Interrupted);
  const bool stopped = stop_requested();
  clear_stop_request();
  EXPECT_TRUE(stopped);
  EXPECT_LE(after_stop, 2);
  // without the request the same branch runs to its end, far beyond the 60th model
  built = -1000000;
  const Branch whole = continue_branch(model_at, start, 0.1, OrbitSettings{}, settings);
  EXPECT_NE(whole.end.find("left"), std::string::npos) << whole.end;
  EXPECT_GT(built + 1000000, 60);
}

TEST(Orbit, AStopRequestEndsTheNewtonSolveAsInterrupted) {
  const PolarNormalForm form(0.25, 2.0, -1, 0, 0.0, false);
  OrbitSeed seed;
  seed.state = Eigen::Vector2d(0.8, 0.0);  // off the cycle of radius 0.5: Newton iterates
  seed.period = 3.0;
  OrbitSettings settings;
  for (const int segments : {1, 4}) {
    settings.segments = segments;
    request_stop(std::chrono::milliseconds(0));
    EXPECT_THROW(converge_orbit(form, seed, settings, {}, 1, {}, {}), Interrupted) << segments;
    clear_stop_request();
    EXPECT_EQ(converge_orbit(form, seed, settings, {}, 1, {}, {}).status, OrbitStatus::converged)
        << segments;
  }
}

TEST(Orbit, AStopRequestPastItsGraceAbandonsAShotInsideItsIntegration) {
  const PolarNormalForm form(0.25, 2.0, -1, 0, 0.0, false);
  Flow flow(form, FlowSettings{}, 0);
  Eigen::VectorXd end, unstopped;
  const Eigen::Vector2d x0(0.8, 0.0);
  flow.shoot({x0.data(), 2}, 3.0, unstopped, nullptr);
  request_stop(std::chrono::hours(1));  // within its grace: the shot runs to its end
  flow.shoot({x0.data(), 2}, 3.0, end, nullptr);
  EXPECT_EQ(end, unstopped);
  clear_stop_request();
  request_stop(std::chrono::milliseconds(0));
  try {
    flow.shoot({x0.data(), 2}, 3.0, end, nullptr);
    ADD_FAILURE() << "the shot ran on past the stop request";
  } catch (const Interrupted& e) {
    EXPECT_EQ(std::string(e.what()).rfind("integration abandoned at t = 0.0", 0), 0u) << e.what();
  }
  clear_stop_request();
  flow.shoot({x0.data(), 2}, 3.0, end, nullptr);  // the same Flow runs again after the stop
  EXPECT_EQ(end, unstopped);
}

TEST(Orbit, TheRunSaysWhereEachBranchWentAndWhyItEnded) {
  OrbitTable table;
  table.spec.continuation = BranchSpec{};
  table.spec.continuation->parameter = "mu";
  table.branch_axes = {"w"};
  StudyBranch followed;
  followed.axis_values = {3};
  for (const auto& [mu, stability] : {std::pair{-0.1, Stability::stable},
                                      {-0.25, Stability::stable},
                                      {-0.2, Stability::unstable}}) {
    BranchPoint point;
    point.parameter = mu;
    point.orbit.stability = stability;
    followed.branch.points.push_back(point);
  }
  followed.branch.bifurcations.push_back({"fold", true, -0.25, 2.0, 1});
  followed.branch.end = "left [-0.5, 0.3]";
  StudyBranch none;
  none.axis_values = {4};
  none.branch.end = "no Hopf point here: the crossing mode is real";
  table.branches = {followed, none};
  EXPECT_EQ(branch_summaries(table),
            (std::vector<std::string>{
                "branch 1 of 2 (w = 3): 3 points, mu -0.25 .. -0.1 (2 stable, 1 unstable), fold "
                "at -0.25; ends: left [-0.5, 0.3]",
                "branch 2 of 2 (w = 4): no start: no Hopf point here: the crossing mode is real"}));
  table.branches[0].branch.points[2].orbit.stability = Stability::not_computed;
  table.branches[0].branch.points[1].orbit.stability = Stability::not_computed;
  table.branches[0].branch.points[0].orbit.stability = Stability::not_computed;
  EXPECT_NE(branch_summaries(table)[0].find("(stability not computed)"), std::string::npos);
  table.spec.jobs = false;
  EXPECT_EQ(orbit_summary(table), "orbit: the branches only (orbit.jobs false)");
}

/// The StudyError of parsing `orbit_block` as the orbit block of a toy study.
std::string orbit_block_error(const std::string& orbit_block) {
  const std::string text = "study: t\nmodel: toy\n" + orbit_block;
  try {
    parse_study_text(text, "s.yaml", test_models::registry());
  } catch (const StudyError& e) {
    return e.what();
  }
  return "";
}

TEST(OrbitBlock, MistakesAreRefusedWithTheirPlace) {
  EXPECT_EQ(orbit_block_error("orbit:\n  max_period: 3\n"),
            "s.yaml:4:3: orbit.transient: required key is missing (s from the model's initial "
            "state to the seed of the orbit)");
  EXPECT_EQ(orbit_block_error("orbit:\n  transient: -1\n  max_period: 3\n"),
            "s.yaml:4:14: orbit.transient: needs a duration >= 0 s");
  const std::string symmetry =
      orbit_block_error("orbit:\n  transient: 1\n  max_period: 3\n  symmetries: [rotation]\n");
  EXPECT_EQ(symmetry.rfind("s.yaml:6:16: orbit.symmetries[0]: 'rotation' is not one of the "
                           "symmetries of model 'toy'",
                           0),
            0u)
      << symmetry;
  const std::string branch = orbit_block_error(
      "orbit:\n  transient: 1\n  max_period: 3\n  continuation: {bounds: [0, 1]}\n");
  EXPECT_NE(branch.find("s.yaml:6:3: orbit.continuation: a branch starts at the Hopf point of "
                        "a `threshold` block"),
            std::string::npos)
      << branch;
  EXPECT_NE(orbit_block_error("orbit:\n  transient: 1\n  max_period: 3\n  shots: 2\n")
                .find("orbit.shots: unknown key"),
            std::string::npos);
  EXPECT_NE(orbit_block_error("orbit:\n  transient: 1\n  max_period: 3\n  jobs: false\n")
                .find("orbit.continuation: required key is missing"),
            std::string::npos);
  const std::string rolls =
      orbit_block_error("orbit:\n  transient: 1\n  max_period: 3\n  rolls: 1\n");
  EXPECT_EQ(rolls.rfind("s.yaml:6:3: orbit.rolls: model 'toy' declares no discrete symmetry", 0),
            0u)
      << rolls;
  // A branch from the jobs' orbits: a parameter of the model, a nonzero start_step, no radius.
  const std::string from_jobs = orbit_block_error(
      "orbit:\n  transient: 1\n  max_period: 3\n  continuation:\n    parameter: nope\n"
      "    start_step: 0.1\n    bounds: [0, 1]\n    step: 0.1\n");
  EXPECT_NE(from_jobs.find("s.yaml:7:16: orbit.continuation.parameter: model 'toy' has no "
                           "parameter 'nope'"),
            std::string::npos)
      << from_jobs;
  EXPECT_NE(orbit_block_error("orbit:\n  transient: 1\n  max_period: 3\n  continuation:\n"
                              "    parameter: kappa\n    start_step: 0\n    bounds: [0, 1]\n")
                .find("needs a nonzero step"),
            std::string::npos);
  const std::string jobs_branch =
      "orbit:\n  transient: 1\n  max_period: 3\n  continuation:\n    parameter: kappa\n"
      "    start_step: 0.1\n    bounds: [0, 1]\n    step: 0.1\n";
  EXPECT_NE(orbit_block_error(jobs_branch + "    grid: -1\n")
                .find("s.yaml:11:11: orbit.continuation.grid"),
            std::string::npos);
  EXPECT_NE(orbit_block_error(jobs_branch + "    multipliers: ends\n")
                .find("s.yaml:11:18: orbit.continuation.multipliers"),
            std::string::npos);
  EXPECT_EQ(orbit_block_error(jobs_branch + "    grid: 0.05\n    multipliers: none\n"), "");
  EXPECT_EQ(orbit_block_error("orbit:\n  transient: 1\n  max_period: 3\n"), "");
}

TEST(OrbitBlock, SegmentsAndSeedAreValidatedWithTheirPlace) {
  const std::string base = "orbit:\n  transient: 1\n  max_period: 3\n";
  EXPECT_EQ(orbit_block_error(base + "  segments: 8\n"), "");
  EXPECT_EQ(orbit_block_error(base + "  segments: 0\n"),
            "s.yaml:6:13: orbit.segments: must be from 1 to 1000 segments, got 0");
  EXPECT_EQ(orbit_block_error(base + "  segments: 2.5\n"),
            "s.yaml:6:13: orbit.segments: expected an integer, got 2.5");
  EXPECT_EQ(orbit_block_error("orbit:\n  seed: hopf\n  segments: 4\n"), "");
  // a Hopf seed integrates no transient and looks for no return
  EXPECT_EQ(orbit_block_error("orbit:\n  seed: hopf\n  transient: 1\n"),
            "s.yaml:5:3: orbit.transient: seed: hopf starts from the rest state's Hopf mode, not "
            "a transient");
  EXPECT_EQ(orbit_block_error("orbit:\n  seed: hopf\n  max_period: 1\n"),
            "s.yaml:5:3: orbit.max_period: seed: hopf starts from the rest state's Hopf mode, not "
            "a transient");
  EXPECT_EQ(orbit_block_error("orbit:\n  seed: sideways\n"),
            "s.yaml:4:9: orbit.seed: unknown value 'sideways' (allowed: transient, hopf)");
  EXPECT_EQ(
      orbit_block_error("orbit:\n  seed: transient\n"),
      "s.yaml:4:3: orbit.transient: required key is missing (s from the model's initial state "
      "to the seed of the orbit)");
}

}  // namespace
}  // namespace oddsweep
