// The odd-ratio calibration (studies/odd_ratio.hpp; paper S2): force balance at the end of
// every quasistatic step, the fits against the exact tangent, the mirror symmetry
// kappa_a -> -kappa_a, a passive wall has no odd response, the Poisson ratio of the
// near-incompressible wall, the linearity of nu^o at small kappa_a / kappa with the cubic fit
// of the paper, the paper's published fit against this wall's and the size dependence that
// explains the gap, the stability of the paper's overdamped relaxation, and the registered model;
// the bulk limit (a periodic cell: closed-form bulk modulus, isotropy, odd symmetry) and the
// approach of self-similar walls to it (configs/odd_ratio_sizes.yaml,
// configs/odd_ratio_bulk.yaml).
#include "odd_ratio.hpp"

#include "error.hpp"
#include "model_run.hpp"
#include "plan.hpp"
#include "registry.hpp"
#include "study.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

namespace os = oddsweep::studies;

namespace {

os::WallMaterial material(double kappa_a_over_kappa) {
  os::WallMaterial m = os::hardware_wall();
  m.kappa_a = kappa_a_over_kappa * m.kappa;
  return m;
}

/// The paper's map nu^o = c1 r + c3 r^3 by least squares over (r, nu^o).
struct CubicFit {
  double c1 = 0, c3 = 0, rms = 0;
};
CubicFit odd_cubic(const std::vector<double>& r, const std::vector<double>& nu_o) {
  Eigen::MatrixXd V(static_cast<Eigen::Index>(r.size()), 2);
  Eigen::VectorXd b(static_cast<Eigen::Index>(r.size()));
  for (std::size_t k = 0; k < r.size(); ++k) {
    const auto i = static_cast<Eigen::Index>(k);
    V(i, 0) = r[k];
    V(i, 1) = r[k] * r[k] * r[k];
    b[i] = nu_o[k];
  }
  const Eigen::Vector2d c = V.colPivHouseholderQr().solve(b);
  return {c[0], c[1], std::sqrt((V * c - b).squaredNorm() / static_cast<double>(r.size()))};
}

}  // namespace

TEST(OddRatio, EveryQuasistaticStepEndsInForceBalance) {
  const os::CompressionSettings settings;  // 1e-10 N
  for (os::RowConstraint rows : {os::RowConstraint::sliding, os::RowConstraint::clamped}) {
    const os::QuasistaticWall wall({}, material(0.8), rows);
    const std::vector<os::BalancedState> states = wall.compression(settings);
    ASSERT_EQ(states.size(), 2u * settings.steps + 1);
    double largest = 0.0;
    for (std::size_t k = 0; k < states.size(); ++k) {
      EXPECT_LE(states[k].force_residual, settings.force_tolerance);
      EXPECT_LE(states[k].iterations, 4);  // Newton from the tangent predictor: quadratic
      const double expected = settings.max_strain * (static_cast<double>(k) / settings.steps - 1);
      EXPECT_NEAR(states[k].imposed, expected, 1e-15);
      largest = std::max(largest, states[k].force_residual);
    }
    std::printf(
        "[ measured ] %s rows, kappa_a/kappa = 0.8: largest force at balance %.2e N "
        "(tolerance %.0e N)\n",
        rows == os::RowConstraint::sliding ? "sliding" : "clamped", largest,
        settings.force_tolerance);
  }
  // An impossible tolerance is reported, not silently accepted.
  os::CompressionSettings strict = settings;
  strict.force_tolerance = 1e-30;
  strict.max_iterations = 3;
  const os::QuasistaticWall wall({}, material(0.5), os::RowConstraint::sliding);
  std::vector<double> free = wall.rest();
  EXPECT_THROW(wall.balance(-0.01, free, strict), oddsweep::ModelError);
}

TEST(OddRatio, FitsAgreeWithTheExactTangentAndTheMirror) {
  const os::CompressionSettings settings;
  const os::Calibration plus = os::calibrate({}, material(0.5), settings);
  const os::Calibration minus = os::calibrate({}, material(-0.5), settings);
  // The polynomial fits over |u_yy| <= 1 % against the tangent at u_yy = 0.
  EXPECT_NEAR(plus.nu_o, plus.nu_o_linear, 1e-5 * std::abs(plus.nu_o));
  EXPECT_NEAR(plus.nu, plus.nu_linear, 1e-5);
  EXPECT_NEAR(plus.E, plus.E_linear, 1e-5 * plus.E);
  EXPECT_NEAR(plus.K_o, plus.K_o_linear, 1e-4 * std::abs(plus.K_o));
  // Mirror: odd quantities odd, even ones even, to 1e-6 relative.
  EXPECT_NEAR(minus.nu_o, -plus.nu_o, 1e-6 * std::abs(plus.nu_o));
  EXPECT_NEAR(minus.K_o, -plus.K_o, 1e-6 * std::abs(plus.K_o));
  EXPECT_NEAR(minus.nu, plus.nu, 1e-6);
  EXPECT_NEAR(minus.E, plus.E, 1e-6 * plus.E);
  EXPECT_GT(plus.nu_o, 0.0);  // kappa_a > 0 (Eq. (M1)): u_xy grows under compression
  EXPECT_GT(plus.K_o, 0.0);
  EXPECT_NEAR(plus.K_o, 12.77, 5e-3);  // configs/odd_ratio.yaml's header (regression pin)
  std::printf(
      "[ measured ] kappa_a/kappa = 0.5: nu^o = %.6f (tangent %.6f), nu = %.6f, "
      "E = %.4f N/m, K^o = %.4f N/m, u_xy fit rms %.1e, max bond strain %.1e\n",
      plus.nu_o, plus.nu_o_linear, plus.nu, plus.E, plus.K_o, plus.fit_residual,
      plus.max_bond_strain);
}

TEST(OddRatio, PassiveWallHasNoOddResponseAndIsNearlyIncompressible) {
  const os::Calibration c = os::calibrate({}, material(0.0), {});
  EXPECT_LT(std::abs(c.nu_o), 1e-12);
  EXPECT_LT(std::abs(c.nu_o_linear), 1e-12);
  EXPECT_LT(std::abs(c.K_o), 1e-9 * c.E);
  // Stiff bars (k a^2 / kappa = 11719): nu close to 1 from below (docs/physics/odd-wall.md#bars:
  // k a^2/kappa ~ 10 is far from 1).
  EXPECT_GT(c.nu, 0.99);
  EXPECT_LT(c.nu, 1.0);
  os::WallMaterial soft = material(0.0);
  soft.bond_stiffness = 10 * soft.kappa / (soft.a * soft.a);
  const double soft_nu = os::calibrate({}, soft, {}).nu;
  EXPECT_LT(soft_nu, 0.9);
  std::printf(
      "[ measured ] Poisson ratio: %.6f (k a^2/kappa = 11719), %.4f (k a^2/kappa = 10); "
      "E = %.3f N/m\n",
      c.nu, soft_nu, c.E);
}

TEST(OddRatio, YoungsModulusGrowsWithTheOddRatioAsEqEPredicts) {
  // Eq. (M31) at B -> infinity: E = 4 mu (1 + (K^o/mu)^2) = 4 mu (1 + nu^o^2), so with mu set by
  // the passive hinges alone E(r) / E(0) = 1 + nu^o(r)^2.
  const os::Calibration passive = os::calibrate({}, material(0.0), {});
  const os::Calibration driven = os::calibrate({}, material(0.5), {});
  const double predicted = 1.0 + driven.nu_o * driven.nu_o;
  EXPECT_NEAR(driven.E / passive.E, predicted, 0.01 * predicted);
  std::printf("[ measured ] E(0.5)/E(0) = %.4f, 1 + nu^o^2 = %.4f\n", driven.E / passive.E,
              predicted);
}

TEST(OddRatio, OddRatioIsLinearAtSmallKappaAAndFollowsTheCubicFit) {
  // Small r = kappa_a / kappa: nu^o / r constant to 1e-4 (the cubic term is O(r^2)).
  const double slope_small = os::odd_ratio_of({}, material(0.01)) / 0.01;
  const double slope_smaller = os::odd_ratio_of({}, material(0.005)) / 0.005;
  EXPECT_NEAR(slope_small, slope_smaller, 1e-4 * slope_small);
  // The paper's fit over r in [-1, 1].
  std::vector<double> r, nu_o;
  for (int k = -8; k <= 8; ++k) {
    r.push_back(k / 8.0);
    nu_o.push_back(os::odd_ratio_of({}, material(k / 8.0)));
  }
  const CubicFit fit = odd_cubic(r, nu_o);
  EXPECT_NEAR(fit.c1, slope_small, 1e-2 * slope_small);  // the fit's linear term: the slope
  EXPECT_LT(fit.c3, 0.0);                                // saturating, as the paper's -0.03
  EXPECT_LT(fit.rms, 1e-3 * nu_o.back());                // the cubic describes the map
  std::printf(
      "[ measured ] nu^o = %.4f r %+.4f r^3 (paper: 0.58 r - 0.03 r^3), rms residual "
      "%.2e; small-r slope %.4f\n",
      fit.c1, fit.c3, fit.rms, slope_small);
}

TEST(OddRatio, ThePapersFitDiffersByLessThanTheSpreadOfFiniteWalls) {
  // The paper's calibration (Fig. S3C, a published value): nu^o = 0.58 r - 0.03 r^3. This wall's
  // cubic (the fit of OddRatioIsLinearAtSmallKappaAAndFollowsTheCubicFit) lies above it: the gap
  // the project explains (docs/physics/odd-wall.md#paper-fit) by the odd ratio of a finite wall
  // depending on its size, strongly on its column count modulo 3 (the period of the active
  // colour class), by more than the gap; the paper's wall (17 active hexagons) is not this one.
  constexpr double kPaperSlope = 0.58, kPaperCubic = -0.03;
  std::vector<double> r, nu_o;
  for (int k = -8; k <= 8; ++k) {
    r.push_back(k / 8.0);
    nu_o.push_back(os::odd_ratio_of({}, material(k / 8.0)));
  }
  const CubicFit fit = odd_cubic(r, nu_o);
  // Regression pins of this project's wall: the slope 7 % above the paper's, the cubic term
  // about half of it, and nu^o above the paper's curve over the whole calibrated range.
  EXPECT_NEAR(fit.c1 / kPaperSlope - 1, 0.0706, 5e-3);
  EXPECT_NEAR(fit.c3, -0.0157, 2e-3);
  EXPECT_GT(fit.c3, kPaperCubic);
  for (std::size_t k = 0; k < r.size(); ++k) {
    const double paper = kPaperSlope * r[k] + kPaperCubic * r[k] * r[k] * r[k];
    if (r[k] > 0) {
      EXPECT_GT(nu_o[k], paper) << "r = " << r[k];
    }
    EXPECT_LE(std::abs(nu_o[k] - paper), 0.06 * std::abs(r[k]) + 1e-12) << "r = " << r[k];
  }
  // The explanation: walls of the same rows and material, one column narrower and wider, give
  // small-r slopes on both sides of the paper's, spread by more than twice the gap.
  std::vector<double> slopes;
  for (int columns : {9, 10, 11}) {
    os::WallShape shape;
    shape.columns = columns;
    slopes.push_back(os::odd_ratio_of(shape, material(0.01)) / 0.01);
  }
  const auto [lowest, highest] = std::minmax_element(slopes.begin(), slopes.end());
  EXPECT_LT(*lowest, kPaperSlope);
  EXPECT_GT(*highest, kPaperSlope);
  EXPECT_GT(*highest - *lowest, 2 * std::abs(fit.c1 - kPaperSlope));
  // docs/physics/odd-wall.md#odd-ratio's 0.53, 0.62, 0.53 (regression pins)
  EXPECT_NEAR(slopes[0], 0.53, 5e-3);
  EXPECT_NEAR(slopes[1], 0.62, 5e-3);
  EXPECT_NEAR(slopes[2], 0.53, 5e-3);
  std::printf(
      "[ measured ] nu^o = %.4f r %+.4f r^3 against the paper's 0.58 r - 0.03 r^3 "
      "(slope %+.1f %%); small-r slope with 9, 10, 11 columns: %.4f, %.4f, %.4f\n",
      fit.c1, fit.c3, 100 * (fit.c1 / kPaperSlope - 1), slopes[0], slopes[1], slopes[2]);
}

TEST(OddRatio, OverdampedRelaxationOfThePaperConvergesOverTheCalibratedRange) {
  for (double r : {-1.0, -0.5, 0.0, 0.5, 1.0}) {
    const double lambda =
        os::QuasistaticWall({}, material(r), os::RowConstraint::sliding).relaxation_eigenvalue();
    EXPECT_LT(lambda, 0.0) << "kappa_a/kappa = " << r;
  }
}

TEST(OddRatio, SlopeAtZeroOfExactPolynomials) {
  const std::vector<double> x{-0.02, -0.01, 0.0, 0.005, 0.01, 0.03};
  std::vector<double> y;
  for (double v : x) y.push_back(0.5 - 2.0 * v + 3.0 * v * v - 7.0 * v * v * v);
  const os::PolynomialSlope p = os::slope_at_zero(x, y, 3);
  EXPECT_NEAR(p.slope, -2.0, 1e-12);
  EXPECT_LT(p.residual, 1e-15);
  EXPECT_THROW(os::slope_at_zero({0.0, 1.0}, {0.0, 1.0}, 3), oddsweep::ModelError);
}

TEST(OddRatio, RegisteredModelReportsTheCalibration) {
  const oddsweep::ModelInfo info = os::odd_ratio_info();
  // Closed form: finish() solves.
  const std::vector<double> out =
      os::test_support::closed_form_observables(info, {{"kappa_a", 0.3 * 48e-3}});
  const os::Calibration c = os::calibrate({}, material(0.3), {});
  EXPECT_EQ(out[info.observable_index("nu_o")], c.nu_o);
  EXPECT_EQ(out[info.observable_index("K_o")], c.K_o);
  EXPECT_LE(out[info.observable_index("max_force_residual")], 1e-10);
  EXPECT_LT(out[info.observable_index("relaxation_eigenvalue")], 0.0);
}

// ---- the bulk limit --------------------------------------------------------------------------

namespace {

/// The self-similar walls of configs/odd_ratio_sizes.yaml: (6 n - 1) x (12 n - 2) hexagons.
os::WallShape self_similar(int n) {
  os::WallShape s;
  s.rows = 6 * n - 1;
  s.columns = 12 * n - 2;
  return s;
}

os::WallTangents wall_tangents(const os::WallShape& shape, const os::WallMaterial& m) {
  return os::tangents(os::QuasistaticWall(shape, m, os::RowConstraint::sliding),
                      os::QuasistaticWall(shape, m, os::RowConstraint::clamped));
}

}  // namespace

TEST(OddRatioBulk, ADilationBendsNoHingeSoTheBulkModulusIsTheBondsAlone) {
  // Under u_xx = u_yy = e every bond stretches by a e and no angle changes: the energy per
  // area 3 (k/2)(a e)^2 / (3 sqrt 3 a^2 / 2) = 2 B e^2 gives B = k / (2 sqrt 3), whatever
  // kappa_a (the motors see no angle change).
  for (const double r : {0.0, 0.5, -1.0}) {
    const os::BulkResponse b = os::bulk_response(material(r));
    EXPECT_NEAR(b.bulk_modulus, 1e5 / (2 * std::sqrt(3.0)), 1e-9 * b.bulk_modulus) << r;
    EXPECT_LT(b.force_residual, 1e-9);
  }
}

TEST(OddRatioBulk, TheCellIsIsotropicAndItsOddResponseIsOddInKappaA) {
  // Three-fold symmetry makes a 2D elastic tensor isotropic: C has the form of B, mu, K^o
  // to rounding, and the clamped K_o is the shear block's K^o exactly. kappa_a -> -kappa_a is
  // the mirror image: nu^o, K^o odd; nu, E, B, mu even. The passive bulk has no odd response.
  const os::BulkResponse passive = os::bulk_response(material(0.0));
  EXPECT_LT(std::abs(passive.nu_o), 1e-12);
  EXPECT_LT(std::abs(passive.K_o), 1e-9);
  for (const double r : {0.2, 0.7, 1.0}) {
    const os::BulkResponse plus = os::bulk_response(material(r));
    const os::BulkResponse minus = os::bulk_response(material(-r));
    EXPECT_LT(plus.anisotropy, 1e-13) << r;
    EXPECT_NEAR(plus.K_o, plus.odd_shear_modulus, 1e-10 * std::abs(plus.K_o)) << r;
    EXPECT_NEAR(minus.nu_o, -plus.nu_o, 1e-12) << r;
    EXPECT_NEAR(minus.K_o, -plus.K_o, 1e-10) << r;
    EXPECT_NEAR(minus.nu, plus.nu, 1e-12) << r;
    EXPECT_NEAR(minus.E, plus.E, 1e-9) << r;
    EXPECT_GT(plus.nu_o, 0.0) << r;  // the walls' sign
  }
  // Uniaxial stress in an isotropic odd solid: sigma_xx = sigma_xy = 0 at u_yy = 1 solved
  // from B, mu, K^o (s0 = B e0, (s1, s2) = [[mu, K], [-K, mu]] (e1, e2)).
  const os::BulkResponse b = os::bulk_response(material(0.6));
  Eigen::Matrix2d lateral;  // unknowns u_xx, u_xy; rows sigma_xx = s0 + s1, sigma_xy = s2
  lateral << b.bulk_modulus + b.shear_modulus, 2 * b.odd_shear_modulus, -b.odd_shear_modulus,
      2 * b.shear_modulus;
  const Eigen::Vector2d u = lateral.fullPivLu().solve(
      Eigen::Vector2d(-(b.bulk_modulus - b.shear_modulus), -b.odd_shear_modulus));
  EXPECT_NEAR(b.nu, -u[0], 1e-12);
  EXPECT_NEAR(b.nu_o, -u[1], 1e-12);
}

TEST(OddRatioBulk, SlidingWallsOfGrowingSizeApproachTheBulk) {
  // The sliding test is uniaxial stress for a uniform solid whatever the wall's size, so the
  // self-similar walls' nu^o, nu and E approach the bulk's monotonically (boundary layers of
  // a few hexagons). Measured slopes nu^o / r at r = 0.01: 0.6222, 0.5930, 0.5864, 0.5835,
  // bulk 0.5765 (the paper: 0.58).
  const os::WallMaterial m = material(0.01);
  const os::BulkResponse bulk = os::bulk_response(m);
  EXPECT_NEAR(bulk.nu_o / 0.01, 0.57647, 1e-5);       // regression pin of the bulk
  EXPECT_NEAR(bulk.nu_o / 0.01, 0.58, 0.007 * 0.58);  // the paper's slope: 0.61 % below
  double previous_gap = std::numeric_limits<double>::infinity();
  std::vector<double> slopes;
  for (int n = 1; n <= 3; ++n) {
    const os::WallTangents t = wall_tangents(self_similar(n), m);
    const double gap = t.nu_o - bulk.nu_o;
    EXPECT_GT(gap, 0.0) << n;
    EXPECT_LT(gap, previous_gap) << n;
    previous_gap = gap;
    EXPECT_GT(t.nu, bulk.nu) << n;
    EXPECT_LT(t.E, bulk.E) << n;
    slopes.push_back(t.nu_o / 0.01);
  }
  EXPECT_NEAR(slopes[0], 0.62222, 1e-4);  // the steering wall, 5 x 10 (configs/odd_ratio.yaml)
  EXPECT_NEAR(slopes[1], 0.5930, 1e-4);   // 11 x 22 (docs/physics/odd-wall.md)
  EXPECT_NEAR(slopes[2], 0.58640, 1e-4);
  EXPECT_LT(slopes[2] - bulk.nu_o / 0.01, 0.02 * bulk.nu_o / 0.01);
  std::printf("[ measured ] nu^o / r at r = 0.01: walls %.5f %.5f %.5f, bulk %.5f\n", slopes[0],
              slopes[1], slopes[2], bulk.nu_o / 0.01);
}

/// The resolved parameters of every job of configs/<name> (the registry outlives them).
std::vector<oddsweep::ParameterValues> config_jobs(const std::string& name) {
  static const oddsweep::ModelRegistry models = os::test_support::all_models();
  const oddsweep::Study study = oddsweep::parse_study(os::test_support::config_path(name), models);
  const oddsweep::ModelInfo& info = models.find(study.model);
  const oddsweep::Plan plan(study, info);
  oddsweep::ParameterResolver resolver(study, info);
  std::vector<oddsweep::ParameterValues> jobs;
  for (std::uint64_t job = 0; job < plan.job_count(); ++job) {
    jobs.emplace_back(info.parameters, resolver.resolve(plan.axis_values(job)));
  }
  return jobs;
}

TEST(OddRatioBulk, TheStudiesHaveTheirKnownAnswers) {
  // configs/odd_ratio_bulk.yaml: the cubic fit of nu^o over its 41 values of r and the
  // passive job; configs/odd_ratio_sizes.yaml: its walls are the self-similar sequence and its
  // jobs run the tangents alone.
  const std::vector<oddsweep::ParameterValues> bulk_jobs = config_jobs("odd_ratio_bulk.yaml");
  ASSERT_EQ(bulk_jobs.size(), 41u);
  std::vector<double> r, nu_o;
  for (const oddsweep::ParameterValues& p : bulk_jobs) {
    os::WallMaterial m = os::hardware_wall();
    m.kappa_a = p("kappa_a");
    r.push_back(p("kappa_a") / p("kappa"));
    nu_o.push_back(os::bulk_response(m).nu_o);
  }
  const CubicFit fit = odd_cubic(r, nu_o);
  EXPECT_NEAR(fit.c1, 0.57647, 1e-4);
  EXPECT_NEAR(fit.c3, -0.0003, 2e-4);
  const os::BulkResponse passive = os::bulk_response(material(0.0));
  EXPECT_NEAR(passive.nu, 0.99796, 1e-5);
  EXPECT_NEAR(passive.E, 118.06, 0.01);
  EXPECT_NEAR(passive.shear_modulus, 29.545, 1e-3);
  EXPECT_NEAR(os::bulk_response(material(1.0)).K_o, 17.049, 1e-3);

  const std::vector<oddsweep::ParameterValues> size_jobs = config_jobs("odd_ratio_sizes.yaml");
  ASSERT_EQ(size_jobs.size(), 44u);
  for (std::size_t job : {6u, 17u, 28u, 39u}) {  // kappa_ratio = 0.2 of each size
    const oddsweep::ParameterValues& p = size_jobs[job];
    const int n = static_cast<int>(job / 11) + 1;
    EXPECT_EQ(p("rows"), self_similar(n).rows);
    EXPECT_EQ(p("columns"), self_similar(n).columns);
    EXPECT_NEAR(p("kappa_a") / p("kappa"), 0.2, 1e-15);
    EXPECT_EQ(p("tangent_only"), 1.0);
  }
  const oddsweep::ModelInfo info = os::odd_ratio_info();
  const std::vector<double> out = os::test_support::closed_form_observables(
      info, {{"kappa_a", 0.2 * 48e-3}, {"tangent_only", 1}});
  const os::WallTangents t = wall_tangents({}, material(0.2));
  EXPECT_EQ(out[info.observable_index("nu_o_linear")], t.nu_o);
  EXPECT_EQ(out[info.observable_index("K_o_linear")], t.K_o);
  EXPECT_TRUE(std::isnan(out[info.observable_index("nu_o")]));  // no compression was run
}
