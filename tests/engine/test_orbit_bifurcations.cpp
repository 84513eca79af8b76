// Period doubling and torus bifurcations of cycles on a branch (engine/orbit/branch.hpp)
// against the closed forms of tests/engine/orbit_test_models.hpp's TransverseHopfForm: the
// Hopf circle |z|^2 = mu of period T = 2 pi / w with a transverse pair whose multipliers are
// -exp((mu - mu_c) T) and -exp(-lambda T) (Moebius frame: period doubling at mu_c) or
// exp((mu - mu_c +- i beta) T) (focus: torus at mu_c, angle beta T). Each branch is followed
// from the Hopf point mu = 0 across mu_c (one shot per period; and over 3 segments, the
// multipliers from their cyclic matrix): the bifurcation reported once, of its kind, at mu_c;
// every point's multipliers the closed form's; the cycles stable below mu_c and unstable
// above; nothing else reported. A third transverse block (node-focus) has two real multipliers
// meet inside the unit circle at mu_c and leave as a complex pair: no bifurcation reported.
#include "branch.hpp"
#include "orbit_test_models.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <cstdio>
#include <numbers>
#include <vector>

namespace oddsweep {
namespace {

using test_models::TransverseHopfForm;
using Transverse = TransverseHopfForm::Transverse;
constexpr double kPi = std::numbers::pi;
constexpr double kW = 2.0, kCritical = 0.31, kLambda = 1.0;
const double kBeta = std::sqrt(2.0);  // beta / w = 1 / sqrt 2: no resonance

/// The branch from the Hopf point mu = 0, started from its closed form: frequency w, rest 0,
/// q = (1, -i, 0, 0) / sqrt 2 (x = 2 r Re q: |x|^2 = 2 r^2), |x|^2 = mu: d r^2 / d mu = 1/2;
/// `segments` shots per period (branch.hpp).
Branch transverse_branch(Transverse kind, int segments = 1) {
  HopfStart start;
  start.parameter = 0;
  start.frequency = kW;
  start.radius_squared_slope = 0.5;
  start.rest = Eigen::VectorXd::Zero(4);
  start.eigenvector = Eigen::VectorXcd::Zero(4);
  start.eigenvector(0) = 1 / std::sqrt(2.0);
  start.eigenvector(1) = std::complex<double>(0, -1 / std::sqrt(2.0));
  const BranchModelAt model_at = [kind](double mu) {
    return BranchModel{
        std::make_unique<TransverseHopfForm>(kind, mu, kW, kCritical, kBeta, kLambda), {}, {}, {}};
  };
  BranchSettings settings;
  settings.lower = -0.1;
  settings.upper = 0.5;
  settings.step = 0.05;
  settings.max_points = 80;
  OrbitSettings orbit;
  orbit.segments = segments;
  return continue_branch(model_at, start, 0.1, orbit, settings);
}

/// The closed-form nontrivial multipliers at mu (the header of orbit_test_models.hpp).
std::vector<std::complex<double>> expected_multipliers(Transverse kind, double mu) {
  const double T = 2 * kPi / kW, grow = std::exp((mu - kCritical) * T);
  std::vector<std::complex<double>> out{std::exp(-4 * kPi * mu / kW)};
  if (kind == Transverse::moebius) {
    out.insert(out.end(), {-grow, -std::exp(-kLambda * T)});
  } else if (kind == Transverse::node_focus) {
    const std::complex<double> root = std::sqrt(std::complex<double>(mu - kCritical));
    out.insert(out.end(), {std::exp((-kLambda + root) * T), std::exp((-kLambda - root) * T)});
  } else {
    out.insert(out.end(), {grow * std::polar(1.0, kBeta * T), grow * std::polar(1.0, -kBeta * T)});
  }
  return out;
}

/// Asserts the branch's one bifurcation: its kind, at mu_c between the points around it.
void check_bifurcation(const Branch& branch, const char* expected_kind) {
  const BranchBifurcation& b = branch.bifurcations[0];
  EXPECT_EQ(b.kind, expected_kind);
  std::printf("%s: mu %.12f (error %.2e), located %d, period error %.2e, bracket [%.6f, %.6f]\n",
              expected_kind, b.parameter, b.parameter - kCritical, b.located,
              b.period - 2 * kPi / kW, branch.points[b.after].parameter,
              branch.points[b.after + 1].parameter);
  EXPECT_TRUE(b.located);
  EXPECT_NEAR(b.parameter, kCritical, 1e-8);  // fold_tolerance 1e-9 on successive estimates
  EXPECT_NEAR(b.period, 2 * kPi / kW, 1e-8);
  EXPECT_LT(branch.points[b.after].parameter, kCritical);
  EXPECT_GT(branch.points[b.after + 1].parameter, kCritical);
}

/// Asserts the branch's bifurcation list (one of `expected_kind`, or none where it is null),
/// multipliers and stabilities (stable below mu_c, unstable above where a bifurcation is
/// expected, stable throughout where none is) against the closed form.
void check_branch(Transverse kind, const Branch& branch, const char* expected_kind) {
  ASSERT_TRUE(branch.started) << branch.end;
  EXPECT_NE(branch.end.find("left"), std::string::npos) << branch.end;
  ASSERT_GT(branch.points.size(), 8u);
  if (expected_kind == nullptr) {
    EXPECT_TRUE(branch.bifurcations.empty()) << branch.bifurcations[0].kind;
  } else {
    ASSERT_EQ(branch.bifurcations.size(), 1u);  // no fold, nor the other kind
    check_bifurcation(branch, expected_kind);
  }
  // Every point's multipliers to 1e-8 but the first cycle's, at mu = 0.02 next to the Hopf
  // point (the radial multiplier 0.88): up to 2.5e-8 off there, by the integration's error
  // (the same with the Newton tolerance at 1e-11).
  double worst = 0;
  int stable = 0, unstable = 0, above = 0;
  for (const BranchPoint& point : branch.points) {
    const double mu = point.parameter;
    const Orbit& orbit = point.orbit;
    EXPECT_NEAR(orbit.state.head(2).squaredNorm(), mu, 1e-8) << "mu " << mu;
    EXPECT_NEAR(orbit.period, 2 * kPi / kW, 1e-8) << "mu " << mu;
    EXPECT_LT(orbit.trivial_deviation, 1e-8) << "mu " << mu;
    std::vector<std::complex<double>> found;
    for (Eigen::Index i = 0; i < orbit.multipliers.size(); ++i) {
      if (!orbit.trivial[static_cast<std::size_t>(i)]) found.push_back(orbit.multipliers(i));
    }
    const std::vector<std::complex<double>> expected = expected_multipliers(kind, mu);
    ASSERT_EQ(found.size(), expected.size()) << "mu " << mu;
    for (const std::complex<double> e : expected) {
      double nearest = kInfinity;
      for (const std::complex<double> f : found) nearest = std::min(nearest, std::abs(f - e));
      worst = std::max(worst, nearest);
      EXPECT_LT(nearest, &point == &branch.points.front() ? 5e-8 : 1e-8)
          << "mu " << mu << " expected " << e;
    }
    const bool below = mu < kCritical || expected_kind == nullptr;
    EXPECT_EQ(orbit.stability, below ? Stability::stable : Stability::unstable) << "mu " << mu;
    (below ? stable : unstable) += 1;
    above += mu > kCritical ? 1 : 0;
  }
  EXPECT_GT(stable, 3);
  EXPECT_GT(above, 1);
  if (expected_kind != nullptr) {
    EXPECT_GT(unstable, 1);
  }
  std::printf("%s: %zu points, multipliers' largest error %.2e\n",
              expected_kind != nullptr ? expected_kind : "no bifurcation", branch.points.size(),
              worst);
}

TEST(BranchBifurcations, PeriodDoublingWhereTheMoebiusMultiplierPassesMinusOne) {
  check_branch(Transverse::moebius, transverse_branch(Transverse::moebius), "period_doubling");
}

TEST(BranchBifurcations, TorusWhereTheTransversePairPassesTheUnitCircle) {
  check_branch(Transverse::focus, transverse_branch(Transverse::focus), "torus");
}

// Over 3 segments the multipliers come from the segments' cyclic matrix (multiple_shooting.hpp):
// -1 and the pair on the circle are each the cube of one of its eigenvalues, and the same
// bifurcations are found where they pass.
TEST(BranchBifurcations, TheSameOverSegments) {
  check_branch(Transverse::moebius, transverse_branch(Transverse::moebius, 3), "period_doubling");
  check_branch(Transverse::focus, transverse_branch(Transverse::focus, 3), "torus");
}

// Two real multipliers meet inside the unit circle and leave as a complex pair: the test
// function of the complex pairs changes sign there, though nothing crosses the circle.
TEST(BranchBifurcations, NoTorusWhereTwoRealMultipliersMeetInsideTheCircle) {
  check_branch(Transverse::node_focus, transverse_branch(Transverse::node_focus), nullptr);
}

}  // namespace
}  // namespace oddsweep
