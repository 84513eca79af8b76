// Multiple shooting, branches of cycles over segments (the Bautin form's through its fold onto
// its strongly unstable inner cycles, relative orbits), the eigenvalues of a product of
// segments, the Hopf seed and the trivial multipliers' identification
// (engine/orbit/multiple_shooting.hpp, branch.hpp, hopf_seed.hpp, orbit.cpp's classify) against
// closed forms of tests/engine/orbit_test_models.hpp.
#include "branch.hpp"
#include "hopf_seed.hpp"
#include "multiple_shooting.hpp"
#include "orbit.hpp"
#include "orbit_test_models.hpp"
#include "orbit_test_shooting.hpp"
#include "shooting.hpp"
#include "eigen_decomposition.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <complex>
#include <cstdio>
#include <ctime>
#include <memory>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

namespace oddsweep {
namespace {

using namespace test_models;  // the normal forms and orbit_test_shooting.hpp
constexpr double kPi = std::numbers::pi;

OrbitSettings with_segments(int m) {
  OrbitSettings settings;
  settings.segments = m;
  return settings;
}

/// The Bautin form's inner cycle at mu = -0.2 (orbit_test_models.hpp): r^2 = (1 - sqrt(1 +
/// 4 mu)) / 2, period 2 pi / w, nontrivial multiplier exp(2 pi (mu + 3 r^2 - 5 r^4) / w), unstable.
struct InnerCycle {
  double mu = -0.2, w;
  double r2 = (1 - std::sqrt(1 + 4 * mu)) / 2;
  double period() const { return 2 * kPi / w; }
  double multiplier() const { return std::exp((mu + 3 * r2 - 5 * r2 * r2) * period()); }
  PolarNormalForm model() const { return {mu, w, 1, -1, 0.5, false}; }
  /// 1 % outside the cycle in radius and 0.5 % off in period.
  OrbitSeed seed() const { return circle_seed(1.01 * std::sqrt(r2), 1.005 * period()); }
};

TEST(MultipleShooting, StronglyUnstableCycleThatOneShotCannotHold) {
  // w = 0.05: T = 125.7 s and the multiplier 3.1e13. One shot of the seed, 1 % off the
  // cycle, leaves it within the period (it spirals out to the stable outer cycle, on which
  // single shooting then converges); 16 and 32 segments grow the seed's error by
  // 3.1e13^(1/16) = 6.9 and 2.6 each and converge on the unstable cycle.
  const InnerCycle inner{.w = 0.05};
  const PolarNormalForm model = inner.model();
  EXPECT_NEAR(inner.multiplier(), 3.1e13, 0.01e13);
  const Orbit single = converge_orbit(model, inner.seed(), OrbitSettings{}, {}, 1);
  ASSERT_TRUE(single.converged()) << single.reason;
  EXPECT_NEAR(single.state.head(2).squaredNorm(), (1 + std::sqrt(1 + 4 * inner.mu)) / 2, 1e-8)
      << "single shooting did not go to the outer cycle";
  EXPECT_EQ(single.stability, Stability::stable);
  for (const int m : {16, 32}) {
    const Orbit orbit = converge_orbit(model, inner.seed(), with_segments(m), {}, 1);
    ASSERT_TRUE(orbit.converged()) << m << ": " << orbit.reason;
    const double mult = nontrivial(orbit).real();
    std::printf(
        "Bautin inner cycle, w 0.05, %d segments: radius error %.2e, period error %.2e, "
        "multiplier relative error %.2e, trivial ||mu| - 1| %.2e\n",
        m, orbit.state.head(2).norm() - std::sqrt(inner.r2), orbit.period - inner.period(),
        mult / inner.multiplier() - 1, orbit.trivial_deviation);
    EXPECT_NEAR(orbit.state.head(2).norm(), std::sqrt(inner.r2), 1e-10) << m;
    EXPECT_NEAR(orbit.period, inner.period(), 1e-9) << m;
    EXPECT_NEAR(mult / inner.multiplier(), 1, 5e-8) << m;
    EXPECT_NEAR(nontrivial(orbit).imag(), 0, 1e-8 * inner.multiplier()) << m;
    EXPECT_LT(orbit.trivial_deviation, 1e-9) << m;
    EXPECT_EQ(orbit.stability, Stability::unstable) << m;
    // the stored monodromy is the product of the segments': its largest eigenvalue is the
    // multiplier (the small one drowns in its rounding, hence the cyclic matrix)
    EXPECT_NEAR(orbit.monodromy.trace() / inner.multiplier(), 1, 1e-7) << m;
  }
}

/// The Bautin form's branch at w (orbit_test_models.hpp) from its outer cycle at mu = -0.1
/// towards the fold of cycles at mu = -1/4 and through it onto the inner cycles, until mu
/// leaves [-0.3, -0.04], with `segments` per period. The residual fixes the period only to
/// m max |r| / |f| (the segments' rows change by f / m per unit of T), and |f| = w r is small
/// at w = 0.05: at the default tolerance 1e-9 that allows 16 1e-9 1.5 / 0.02 = 1e-6 on the
/// inner cycles, so a test of the period to 1e-8 asks Newton for 1e-11, and the plain shots,
/// whose integration error the corrector's residual carries, for rtol 1e-12.
Branch bautin_branch(double w, int segments) {
  const double mu = -0.1, outer = (1 + std::sqrt(1 + 4 * mu)) / 2;
  const BranchModelAt model_at = [w](double p) {
    return BranchModel{std::make_unique<PolarNormalForm>(p, w, 1, -1, 0.5, false), {}, {}, {}};
  };
  OrbitSettings orbit = with_segments(segments);
  orbit.tolerance = 1e-11;
  orbit.flow.rtol = 1e-12;
  orbit.flow.atol = 1e-14;
  BranchSettings settings;
  settings.lower = -0.3;
  settings.upper = -0.04;
  settings.step = 0.05;
  settings.max_points = 60;
  return continue_branch_from(model_at, circle_seed(std::sqrt(outer), 2 * kPi / w), mu, -0.01,
                              orbit, settings);
}

/// The closed-form nontrivial multiplier of the Bautin form's cycle of radius^2 r2 at w:
/// exp(T (mu + 3 r^2 - 5 r^4)) with mu = r^4 - r^2.
double bautin_multiplier(double r2, double w) {
  return std::exp(2 * r2 * (1 - 2 * r2) * 2 * kPi / w);
}

TEST(MultipleShooting, BranchThroughTheFoldOntoTheStronglyUnstableInnerCycles) {
  // w = 0.05: T = 125.7 s, and on the inner cycles (r^2 < 1/2) the nontrivial multiplier
  // exp(2 r^2 (1 - 2 r^2) T), up to 4.4e13 at r^2 = 1/4. With 16 segments the corrector goes
  // on with the segments past the first two cycles: round the fold, located to its closed
  // form mu = -1/4, T = 2 pi / w, and along the inner cycles on their closed forms, unstable,
  // until mu leaves the bounds. One shot per period amplifies its integration's error by the
  // multiplier: that branch turns the fold but its steps shrink to nothing on the inner side
  // (its corrector fails there) before the multipliers reach 1e6.
  const double w = 0.05, period = 2 * kPi / w;
  const std::clock_t cpu = std::clock();
  const Branch branch = bautin_branch(w, 16);
  ASSERT_TRUE(branch.started) << branch.end;
  EXPECT_NE(branch.end.find("left"), std::string::npos) << branch.end;
  ASSERT_EQ(branch.bifurcations.size(), 1u) << branch.end;
  const BranchBifurcation& fold = branch.bifurcations[0];
  EXPECT_EQ(fold.kind, "fold");
  EXPECT_TRUE(fold.located);
  EXPECT_NEAR(fold.parameter, -0.25, 1e-6);
  EXPECT_NEAR(fold.period, period, 1e-8);
  double worst_radius = 0, worst_period = 0, worst_multiplier = 0, worst_trivial = 0;
  double largest = 0;
  int inner = 0;
  for (const BranchPoint& point : branch.points) {
    const double mu = point.parameter, r2 = point.orbit.state.head(2).squaredNorm();
    EXPECT_NEAR(mu + r2 - r2 * r2, 0, 1e-8) << "mu " << mu;  // on the closed-form branch
    if (r2 > 0.48) continue;  // the outer cycles, and the fold where a multiplier nears 1
    ++inner;
    const double radius = std::sqrt((1 - std::sqrt(1 + 4 * mu)) / 2);
    const double multiplier = bautin_multiplier(radius * radius, w);
    const double mult = nontrivial(point.orbit).real();
    worst_radius = std::max(worst_radius, std::abs(std::sqrt(r2) - radius));
    worst_period = std::max(worst_period, std::abs(point.orbit.period - period));
    worst_multiplier = std::max(worst_multiplier, std::abs(mult / multiplier - 1));
    worst_trivial = std::max(worst_trivial, point.orbit.trivial_deviation);
    largest = std::max(largest, multiplier);
    EXPECT_NEAR(std::sqrt(r2), radius, 1e-10) << "mu " << mu;
    EXPECT_NEAR(point.orbit.period, period, 1e-8) << "mu " << mu;
    EXPECT_NEAR(mult / multiplier, 1, 1e-7) << "mu " << mu;
    EXPECT_LT(point.orbit.trivial_deviation, 1e-8) << "mu " << mu;
    EXPECT_EQ(point.orbit.stability, Stability::unstable) << "mu " << mu;
  }
  std::printf(
      "Bautin branch, w 0.05, 16 segments: %zu points (%d inner, multipliers up to %.1e), fold "
      "mu error %.2e, T error %.2e; inner cycles: radius error %.2e, period error %.2e, "
      "multiplier relative error %.2e, trivial ||mu| - 1| %.2e; CPU %.2f s\n",
      branch.points.size(), inner, largest, fold.parameter + 0.25, fold.period - period,
      worst_radius, worst_period, worst_multiplier, worst_trivial,
      static_cast<double>(std::clock() - cpu) / CLOCKS_PER_SEC);
  EXPECT_GE(inner, 10);
  EXPECT_GT(largest, 1e13);

  const Branch one = bautin_branch(w, 1);
  ASSERT_TRUE(one.started) << one.end;
  EXPECT_EQ(one.end.find("left"), std::string::npos) << one.end;
  double reached = 0;
  for (const BranchPoint& point : one.points) {
    const double r2 = point.orbit.state.head(2).squaredNorm();
    if (r2 < 0.5) reached = std::max(reached, bautin_multiplier(r2, w));
  }
  std::printf("one shot per period: %zu points, inner multipliers up to %.1e, end: %s\n",
              one.points.size(), reached, one.end.c_str());
  EXPECT_LT(reached, 1e6);
}

TEST(MultipleShooting, SameOrbitAsSingleShootingWhereBothConverge) {
  // Planar cycles: Bautin's inner one at w = 0.3 (multiplier 177) and both at w = 3, Hopf's.
  struct Case {
    PolarNormalForm model;
    double r2, period;
  };
  const InnerCycle inner{.w = 0.3};
  const double outer = (1 + std::sqrt(1 + 4 * -0.2)) / 2;
  const std::vector<Case> cases = {
      {inner.model(), inner.r2, inner.period()},
      {PolarNormalForm(-0.2, 3.0, 1, -1, 0.5, false), outer, 2 * kPi / 3},
      {PolarNormalForm(0.3, 2.0, -1, 0, 0.5, false), 0.3, kPi},
  };
  for (const Case& c : cases) {
    const OrbitSeed seed = circle_seed(1.01 * std::sqrt(c.r2), 1.005 * c.period);
    const Orbit one = converge_orbit(c.model, seed, OrbitSettings{}, {}, 1);
    ASSERT_TRUE(one.converged()) << one.reason;
    EXPECT_NEAR(one.state.head(2).squaredNorm(), c.r2, 1e-8);
    for (const int m : {2, 5, 16}) {
      const Orbit many = converge_orbit(c.model, seed, with_segments(m), {}, 1);
      ASSERT_TRUE(many.converged()) << m << ": " << many.reason;
      EXPECT_LT((many.state - one.state).lpNorm<Eigen::Infinity>(), 1e-8) << m;
      EXPECT_NEAR(many.period, one.period, 1e-8) << m;
      EXPECT_NEAR(nontrivial(many).real(), nontrivial(one).real(),
                  1e-8 * std::max(1.0, nontrivial(one).real()))
          << m;
      EXPECT_EQ(many.stability, one.stability) << m;
    }
  }
}

TEST(MultipleShooting, RelativeOrbitsCloseOnTheFirstSegmentsPullBack) {
  // The drifting Hopf form (orbit_test_models.hpp): closing up to the drift u -> u + s, speed
  // R^2 = mu, and on the quarter turn G as well (a quarter period); multiplier exp(-2 mu T).
  const double mu = 0.4, w = 2.0;
  const PolarNormalForm model(mu, w, -1, 0, 0.5, true);
  const OrbitSymmetry drift = model_symmetry(model, 0, "u");
  for (const int k : {0, 1}) {
    const double period = k == 0 ? kPi : kPi / 4;
    OrbitSeed seed = circle_seed(0.6, 1.05 * period, 3);
    seed.shifts = {0.5};
    const DiscreteSymmetry discrete = model_discrete_symmetry(model, k);
    const Orbit one = converge_orbit(model, seed, OrbitSettings{}, {&drift, 1}, 2, {}, discrete);
    ASSERT_TRUE(one.converged()) << one.reason;
    for (const int m : {3, 8}) {
      const Orbit many =
          converge_orbit(model, seed, with_segments(m), {&drift, 1}, 2, {}, discrete);
      ASSERT_TRUE(many.converged()) << k << ", " << m << ": " << many.reason;
      EXPECT_NEAR(many.period, period, 1e-8) << k << ", " << m;
      EXPECT_NEAR(std::hypot(many.state(0), many.state(1)), std::sqrt(mu), 1e-8);
      EXPECT_NEAR(many.shifts[0] / many.period, mu, 1e-8) << k << ", " << m;
      EXPECT_NEAR(many.shifts[0], one.shifts[0], 1e-8) << k << ", " << m;
      EXPECT_LT(many.trivial_deviation, 1e-8) << k << ", " << m;
      EXPECT_NEAR(nontrivial(many).real(), std::exp(-2 * mu * period), 1e-8) << k << ", " << m;
    }
  }
}

TEST(MultipleShooting, BranchOfRelativeOrbitsOverSegments) {
  // The drifting Hopf form's branch in mu from its cycle at mu = 0.4 over 3 segments, closed
  // up to the drift (and on the quarter turn: a quarter period): the shift on the first
  // segment's pull-back is an unknown of the corrector, and every point has R^2 = mu, speed
  // s / T = mu and the multiplier exp(-2 mu T) beside the two trivial ones.
  const double w = 2.0;
  for (const int k : {0, 1}) {
    const BranchModelAt model_at = [k, w](double mu) {
      auto model = std::make_unique<PolarNormalForm>(mu, w, -1, 0, 0.5, true);
      const PolarNormalForm* at = model.get();
      BranchModel bm{std::move(model), {}, {}, {}};
      bm.symmetries.push_back(
          {"u", [at](double s, std::span<const double> x, std::span<double> out) {
             at->apply_symmetry(0, s, x, out);
           }});
      if (k > 0) {
        bm.discrete = {[at](int power, std::span<const double> x, std::span<double> out) {
                         at->apply_discrete_symmetry(power, x, out);
                       },
                       k};
      }
      return bm;
    };
    const double period = k == 0 ? 2 * kPi / w : kPi / (2 * w);
    OrbitSeed seed = circle_seed(std::sqrt(0.4), period, 3);
    seed.shifts = {0.4 * period};
    BranchSettings settings;
    settings.lower = 0.1;
    settings.upper = 0.6;
    settings.step = 0.05;
    settings.trivial = 2;
    const Branch branch =
        continue_branch_from(model_at, seed, 0.4, -0.02, with_segments(3), settings);
    ASSERT_TRUE(branch.started) << k << ": " << branch.end;
    EXPECT_NE(branch.end.find("left"), std::string::npos) << k << ": " << branch.end;
    EXPECT_TRUE(branch.bifurcations.empty()) << k;
    ASSERT_GT(branch.points.size(), 5u) << k << ": " << branch.end;
    for (const BranchPoint& point : branch.points) {
      const double mu = point.parameter;
      const Orbit& orbit = point.orbit;
      EXPECT_NEAR(orbit.state.head(2).squaredNorm(), mu, 1e-8) << k << ", mu " << mu;
      EXPECT_NEAR(orbit.period, period, 1e-8) << k << ", mu " << mu;
      EXPECT_NEAR(orbit.shifts[0] / orbit.period, mu, 1e-8) << k << ", mu " << mu;
      EXPECT_NEAR(nontrivial(orbit).real(), std::exp(-2 * mu * period), 1e-7) << k;
      EXPECT_LT(orbit.trivial_deviation, 1e-7) << k << ", mu " << mu;
      EXPECT_EQ(orbit.stability, Stability::stable) << k << ", mu " << mu;
    }
  }
}

/// A matrix with entries of order one, invertible (diagonally dominant).
Eigen::MatrixXd basis(Eigen::Index n, int salt) {
  Eigen::MatrixXd s(n, n);
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index j = 0; j < n; ++j)
      s(i, j) = std::sin(1.0 + static_cast<double>(3 * i + 7 * j + salt));
  }
  return s + 3.0 * Eigen::MatrixXd::Identity(n, n);
}

TEST(MultipleShooting, ProductEigenvaluesFromTheCyclicMatrix) {
  // B_i = S_{i+1} D S_i^-1 (S_m = S_0): the product is S_0 D^m S_0^-1, its eigenvalues those of
  // D^m: a pair rho^m e^{+-i m phi} near the negative real axis (m phi = 0.98 pi), a negative
  // one (-a)^m (m odd), a growing one and a decaying one.
  const int m = 7;
  const double rho = 1.1, phi = 0.98 * kPi / m;
  Eigen::MatrixXd d = Eigen::MatrixXd::Zero(5, 5);
  d.block(0, 0, 2, 2) << rho * std::cos(phi), -rho * std::sin(phi), rho * std::sin(phi),
      rho * std::cos(phi);
  d(2, 2) = -0.9;
  d(3, 3) = 2.5;
  d(4, 4) = 0.3;
  std::vector<Eigen::MatrixXd> blocks;
  for (int i = 0; i < m; ++i) {
    blocks.push_back(basis(5, (i + 1) % m) * d * basis(5, i).inverse());
  }
  const Eigen::VectorXcd values = product_eigenvalues(blocks);
  ASSERT_EQ(values.size(), 5);
  const std::vector<std::complex<double>> expected = {
      std::polar(std::pow(rho, m), m * phi), std::polar(std::pow(rho, m), -m * phi),
      std::pow(-0.9, m), std::pow(2.5, m), std::pow(0.3, m)};
  for (const std::complex<double> e : expected) {
    double nearest = kInfinity;
    for (Eigen::Index i = 0; i < 5; ++i) nearest = std::min(nearest, std::abs(values(i) - e));
    EXPECT_LT(nearest, 1e-12 * std::max(1.0, std::abs(e))) << e;
  }
  // Strongly unstable: D = diag(e^2, 1, 0.5) over 16 segments, product eigenvalues 7.9e13, 1,
  // 1.5e-5. The product formed loses its small eigenvalues to rounding (eps 7.9e13 times the
  // basis' condition); the cyclic matrix keeps them.
  const Eigen::Vector3d growth(std::exp(2.0), 1.0, 0.5);
  std::vector<Eigen::MatrixXd> unstable;
  for (int i = 0; i < 16; ++i) {
    unstable.push_back(basis(3, (i + 1) % 16) * growth.asDiagonal() * basis(3, i).inverse());
  }
  const Eigen::VectorXcd lifted = product_eigenvalues(unstable);
  Eigen::MatrixXd product = unstable.front();
  for (int i = 1; i < 16; ++i) product = unstable[static_cast<std::size_t>(i)] * product;
  const auto nearest_to = [](const Eigen::VectorXcd& v, double x) {
    double best = kInfinity;
    for (Eigen::Index i = 0; i < v.size(); ++i) best = std::min(best, std::abs(v(i) - x));
    return best;
  };
  const Eigen::VectorXcd formed = eigen_decomposition(product, false).values;
  std::printf("product of 16 segments: |mu - 1| cyclic %.2e, formed %.2e\n",
              nearest_to(lifted, 1.0), nearest_to(formed, 1.0));
  EXPECT_LT(nearest_to(lifted, 1.0), 1e-12);
  EXPECT_LT(nearest_to(lifted, std::pow(0.5, 16)), 1e-12);
  EXPECT_LT(nearest_to(lifted, std::exp(32.0)), 1e-12 * std::exp(32.0));
  EXPECT_GT(nearest_to(formed, 1.0), 1e3 * nearest_to(lifted, 1.0));
}

/// An orbit whose monodromy S D S^-1 has the eigenvalues of `reals` and the pairs
/// rho e^{+-i phi} of `pairs`, classified with `trivial` trivial multipliers.
Orbit classified(const std::vector<double>& reals,
                 const std::vector<std::pair<double, double>>& pairs, int trivial) {
  const auto n = static_cast<Eigen::Index>(reals.size() + 2 * pairs.size());
  Eigen::MatrixXd d = Eigen::MatrixXd::Zero(n, n);
  Eigen::Index at = 0;
  for (const double mu : reals) d(at, at) = mu, ++at;
  for (const auto& [rho, phi] : pairs) {
    d.block(at, at, 2, 2) << rho * std::cos(phi), -rho * std::sin(phi), rho * std::sin(phi),
        rho * std::cos(phi);
    at += 2;
  }
  Orbit orbit;
  orbit.monodromy = basis(n, 5) * d * basis(n, 5).inverse();
  classify(orbit, trivial, 1e-6);
  return orbit;
}

TEST(Classify, TheTimeShiftsMultiplierIsTheOneNearestOneNotTheNearestToTheCircle) {
  // At a torus bifurcation a nontrivial pair lies on the unit circle, at a period doubling -1
  // does; the integration may put them closer to it than the time shift's 1 (1e-10 off here).
  // The trivial one is still the one near 1, its deviation 1e-10, and the verdict critical.
  for (const Orbit& orbit : {classified({1 + 1e-10, 0.4}, {{1 - 1e-12, 1.0}}, 1),
                             classified({1 - 1e-10, -1 + 1e-12, 0.5}, {}, 1)}) {
    const std::vector<std::complex<double>> trivial = flagged_trivial(orbit);
    ASSERT_EQ(trivial.size(), 1u);
    EXPECT_LT(std::abs(trivial[0] - 1.0), 2e-10) << trivial[0];
    EXPECT_NEAR(orbit.trivial_deviation, 1e-10, 1e-13);
    EXPECT_NEAR(orbit.largest_nontrivial, 1, 1e-11);
    EXPECT_EQ(orbit.stability, Stability::critical);
  }
  // Two trivial ones (the time shift's and a translation's, split 3e-10 by the integration)
  // beside a nontrivial pair nearer the circle: a pair is taken whole or not at all, so the
  // two real ones.
  const Orbit two = classified({1 + 1e-10, 1 - 2e-10, 0.2}, {{1 + 1e-13, 0.7}}, 2);
  for (const std::complex<double> mu : flagged_trivial(two))
    EXPECT_LT(std::abs(mu - 1.0), 3e-10) << mu;
  EXPECT_EQ(flagged_trivial(two).size(), 2u);
  EXPECT_NEAR(two.trivial_deviation, 2e-10, 1e-13);
  // A relative periodic orbit turning by s = 0.3 per period: the time shift's 1 and a turned
  // translation's e^{+-0.3 i}, taken as the trivial ones; the cycle stable (0.5).
  const Orbit turned = classified({1, 0.5}, {{1, 0.3}}, 3);
  EXPECT_EQ(flagged_trivial(turned).size(), 3u);
  EXPECT_LT(turned.trivial_deviation, 1e-12);
  EXPECT_NEAR(turned.largest_nontrivial, 0.5, 1e-12);
  EXPECT_EQ(turned.stability, Stability::stable);
}

TEST(HopfSeed, TheL1LawSeedsTheNormalFormsCycles) {
  // Hopf (supercritical, mu = 0.3): the law r^2 = -sigma / Re(c1) is exact for the normal form,
  // |x| = 2 r |Re q| = sqrt(mu), T = 2 pi / w; Newton keeps it, with one segment or four.
  const PolarNormalForm hopf(0.3, 2.0, -1, 0, 0.5, false);
  std::string why;
  const OrbitSeed seed = job_hopf_seed(hopf, FlowSettings{}, 0, why);
  ASSERT_TRUE(why.empty()) << why;
  EXPECT_EQ(seed.source, "hopf");
  EXPECT_NEAR(seed.state.norm(), std::sqrt(0.3), 1e-9);
  EXPECT_NEAR(seed.period, kPi, 1e-12);
  EXPECT_NEAR(seed.curve(seed.period / 4).norm(), std::sqrt(0.3), 1e-9);
  for (const int m : {1, 4}) {
    const Orbit orbit = converge_orbit(hopf, seed, with_segments(m), {}, 1);
    ASSERT_TRUE(orbit.converged()) << orbit.reason;
    EXPECT_EQ(orbit.source, "hopf");
    EXPECT_NEAR(orbit.state.norm(), std::sqrt(0.3), 1e-8) << m;
    EXPECT_NEAR(orbit.period, kPi, 1e-8) << m;
    EXPECT_EQ(orbit.stability, Stability::stable);
  }
  // Bautin (subcritical, mu = -0.2): the law gives |x|^2 = 2 r^2 = 0.2, the cubic order of
  // the inner cycle's r^2 = 0.276; Newton converges on that unstable cycle.
  const InnerCycle inner{.w = 3.0};
  const OrbitSeed subcritical = job_hopf_seed(inner.model(), FlowSettings{}, 0, why);
  ASSERT_TRUE(why.empty()) << why;
  EXPECT_NEAR(subcritical.state.squaredNorm(), 0.2, 1e-8);
  const Orbit orbit = converge_orbit(inner.model(), subcritical, OrbitSettings{}, {}, 1);
  ASSERT_TRUE(orbit.converged()) << orbit.reason;
  EXPECT_NEAR(orbit.state.squaredNorm(), inner.r2, 1e-8);
  EXPECT_NEAR(orbit.period, inner.period(), 1e-8);
  EXPECT_EQ(orbit.stability, Stability::unstable);
  // Below a supercritical Hopf point (mu = -0.3) the law has the wrong sign: no seed, and why.
  const OrbitSeed none =
      job_hopf_seed(PolarNormalForm(-0.3, 2.0, -1, 0, 0.5, false), FlowSettings{}, 0, why);
  EXPECT_EQ(none.state.size(), 0);
  EXPECT_NE(why.find("no cycle from the amplitude law"), std::string::npos) << why;
}

}  // namespace
}  // namespace oddsweep
