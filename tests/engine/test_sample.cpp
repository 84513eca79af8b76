// Sampled designs and their statistics against known answers: the published sequences point
// for point (Joe & Kuo's Sobol' points, Halton's radical inverses), the properties each
// construction guarantees (a scrambled Sobol' net's strata, a Latin hypercube's, the prefix
// of a growable design), the inverse distribution functions against their distribution
// functions and closed-form moments, the Ishigami function's Sobol' indices within their
// bootstrap intervals and converging at the estimators' rate, a linear form of normal inputs,
// and the study block's refusals with their place.
#include "error.hpp"
#include "evaluate.hpp"
#include "plan.hpp"
#include "register.hpp"
#include "sample.hpp"
#include "sample_statistics.hpp"
#include "study.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <set>
#include <string>
#include <vector>

namespace oddsweep {
namespace {

ModelRegistry study_models() {
  ModelRegistry registry;
  studies::register_models(registry);
  return registry;
}

const ModelRegistry& models() {
  static const ModelRegistry registry = study_models();
  return registry;
}

constexpr double kPi = std::numbers::pi;

std::string ishigami_study(const std::string& method, std::uint64_t size, std::uint64_t seed,
                           const std::string& design = "saltelli") {
  const std::string law = "{uniform: [-3.141592653589793, 3.141592653589793]}";
  return "study: ishigami\nmodel: ishigami\nsample:\n  method: " + method +
         "\n  design: " + design + "\n  size: " + std::to_string(size) +
         "\n  seed: " + std::to_string(seed) + "\n  bootstrap: 300\n  inputs:\n    x1: " + law +
         "\n    x2: " + law + "\n    x3: " + law + "\n";
}

/// The study's first observable at every job, evaluated as the sweep does.
std::vector<double> outputs(const Study& study) {
  const ModelInfo& model = models().find(study.model);
  const Plan plan(study, model);
  Evaluator evaluator(study, model);
  const std::vector<int> stored = stored_observable_indices(study, model);
  SolverStats stats;
  std::vector<double> y;
  for (std::uint64_t j = 0; j < plan.job_count(); ++j) {
    y.push_back(evaluator.job(j, plan, stored, false, &stats).observables[0]);
  }
  return y;
}

// Ishigami (a = 7, b = 0.1): the closed forms of sensitivity_models.cpp.
struct IshigamiIndices {
  std::array<double, 3> first, total;
};
IshigamiIndices ishigami_indices(double a, double b) {
  const double pi4 = std::pow(kPi, 4), pi8 = std::pow(kPi, 8);
  const double v = a * a / 8 + b * pi4 / 5 + b * b * pi8 / 18 + 0.5;
  const double v1 = 0.5 * (1 + b * pi4 / 5) * (1 + b * pi4 / 5), v2 = a * a / 8;
  const double v13 = 8 * b * b * pi8 / 225;
  return {{v1 / v, v2 / v, 0}, {(v1 + v13) / v, v2 / v, v13 / v}};
}

// ---- the sequences -------------------------------------------------------------------------

TEST(SampleSequences, SobolPointsAreJoeAndKuos) {
  // The first ten points of Joe & Kuo's program with new-joe-kuo-6.21201 in three dimensions.
  const double expected[10][3] = {{0, 0, 0},
                                  {0.5, 0.5, 0.5},
                                  {0.75, 0.25, 0.25},
                                  {0.25, 0.75, 0.75},
                                  {0.375, 0.375, 0.625},
                                  {0.875, 0.875, 0.125},
                                  {0.625, 0.125, 0.875},
                                  {0.125, 0.625, 0.375},
                                  {0.1875, 0.3125, 0.9375},
                                  {0.6875, 0.8125, 0.4375}};
  for (std::uint64_t n = 0; n < 10; ++n) {
    for (std::size_t k = 0; k < 3; ++k) {
      EXPECT_EQ(sobol_integer(n, k) * 0x1p-32, expected[n][k]) << "point " << n << ", dim " << k;
    }
  }
}

TEST(SampleSequences, EverySobolCoordinateIsAOneDimensionalNet) {
  // 2^m consecutive points from 0 put one point in each interval [i/2^m, (i+1)/2^m) of
  // every coordinate: the direction numbers of each dimension are independent over GF(2).
  constexpr int m = 10;
  for (std::size_t k = 0; k < kMaxSampleDimension; ++k) {
    std::set<std::uint32_t> cells;
    for (std::uint64_t n = 0; n < (1U << m); ++n) cells.insert(sobol_integer(n, k) >> (32 - m));
    EXPECT_EQ(cells.size(), 1U << m) << "dimension " << k;
  }
}

TEST(SampleSequences, ScrambledSobolKeepsTheNetsStrata) {
  // The first two Sobol' coordinates form a (0, m, 2)-net: every elementary box of area 2^-m
  // (2^-a by 2^-(m-a)) holds one point. Linear scrambling and a digital shift keep that.
  constexpr int m = 8;
  constexpr std::uint64_t n = 1U << m;
  for (const std::uint64_t seed : {1ULL, 77ULL}) {
    const std::vector<double> u = unit_design(SampleMethod::sobol, n, 2, seed);
    for (int a = 0; a <= m; ++a) {
      std::set<std::pair<long, long>> boxes;
      for (std::uint64_t i = 0; i < n; ++i) {
        ASSERT_GT(u[2 * i], 0.0);
        ASSERT_LT(u[2 * i], 1.0);
        boxes.emplace(static_cast<long>(std::floor(u[2 * i] * std::ldexp(1.0, a))),
                      static_cast<long>(std::floor(u[2 * i + 1] * std::ldexp(1.0, m - a))));
      }
      EXPECT_EQ(boxes.size(), n) << "boxes 2^-" << a << " x 2^-" << m - a << ", seed " << seed;
    }
  }
  EXPECT_NE(unit_design(SampleMethod::sobol, 4, 2, 1), unit_design(SampleMethod::sobol, 4, 2, 2));
}

TEST(SampleSequences, HaltonIsTheRadicalInverseFromOne) {
  const std::vector<double> u = unit_design(SampleMethod::halton, 4, 3, 0);
  const std::vector<double> expected = {0.5,  1.0 / 3, 0.2, 0.25,  2.0 / 3, 0.4,
                                        0.75, 1.0 / 9, 0.6, 0.125, 4.0 / 9, 0.8};
  ASSERT_EQ(u.size(), expected.size());
  for (std::size_t i = 0; i < u.size(); ++i) EXPECT_DOUBLE_EQ(u[i], expected[i]) << i;
  EXPECT_EQ(prime(31), 131u);
}

TEST(SampleSequences, LatinHypercubeHasOnePointInEveryStratum) {
  constexpr std::uint64_t n = 500;
  const std::vector<double> u = unit_design(SampleMethod::lhs, n, 4, 9);
  for (std::size_t k = 0; k < 4; ++k) {
    std::set<long> strata;
    for (std::uint64_t i = 0; i < n; ++i) {
      strata.insert(static_cast<long>(std::floor(u[i * 4 + k] * static_cast<double>(n))));
    }
    EXPECT_EQ(strata.size(), n) << "dimension " << k;
  }
}

TEST(SampleSequences, GrowableDesignsBeginWithTheSmallerOne) {
  for (const SampleMethod method :
       {SampleMethod::random, SampleMethod::sobol, SampleMethod::halton}) {
    const std::vector<double> small = unit_design(method, 64, 6, 5);
    const std::vector<double> large = unit_design(method, 128, 6, 5);
    EXPECT_TRUE(std::equal(small.begin(), small.end(), large.begin()))
        << sample_method_name(method);
  }
  // A Latin hypercube of 2N points is another design.
  const std::vector<double> small = unit_design(SampleMethod::lhs, 64, 2, 5);
  const std::vector<double> large = unit_design(SampleMethod::lhs, 128, 2, 5);
  EXPECT_FALSE(std::equal(small.begin(), small.end(), large.begin()));
}

// ---- the laws ------------------------------------------------------------------------------

double normal_cdf(double z) { return 0.5 * std::erfc(-z / std::sqrt(2.0)); }

TEST(SampleLaws, InverseDistributionFunctionsInvertTheirDistributions) {
  for (const double u : {1e-12, 0.01, 0.3, 0.5, 0.77, 0.999, 1 - 1e-9}) {
    const double x = inverse_cdf({DistributionKind::normal, {2, 0.5}}, u);
    EXPECT_NEAR(normal_cdf((x - 2) / 0.5), u, 1e-15 + 1e-13 * u) << u;
    const double y = inverse_cdf({DistributionKind::lognormal, {0.1, 0.3}}, u);
    EXPECT_NEAR(normal_cdf((std::log(y) - 0.1) / 0.3), u, 1e-15 + 1e-13 * u) << u;
    // truncated to [1.5, 4] (the mean 2 inside) and to [3, 4] (the upper tail only)
    for (const double lower : {1.5, 3.0}) {
      const Distribution law{DistributionKind::truncated_normal, {2, 0.5, lower, 4}};
      const double t = inverse_cdf(law, u);
      EXPECT_GE(t, lower);
      EXPECT_LE(t, 4);
      const double a = normal_cdf((lower - 2) / 0.5), b = normal_cdf((4 - 2) / 0.5);
      EXPECT_NEAR((normal_cdf((t - 2) / 0.5) - a) / (b - a), u, 1e-9) << u << " " << lower;
    }
    EXPECT_DOUBLE_EQ(inverse_cdf({DistributionKind::uniform, {-1, 3}}, u), -1 + 4 * u);
  }
}

TEST(SampleLaws, DrawnMomentsMeetTheClosedForms) {
  // 2^14 scrambled Sobol' points: the mean within 3 standard errors, the variance within 3%.
  const std::vector<Distribution> laws = {{DistributionKind::uniform, {-1, 3}},
                                          {DistributionKind::normal, {2, 0.5}},
                                          {DistributionKind::truncated_normal, {2, 0.5, 1.8, 3}},
                                          {DistributionKind::lognormal, {0.1, 0.3}}};
  constexpr std::uint64_t n = 1U << 14;
  const std::vector<double> u = unit_design(SampleMethod::sobol, n, laws.size(), 3);
  for (std::size_t k = 0; k < laws.size(); ++k) {
    std::vector<double> x;
    for (std::uint64_t i = 0; i < n; ++i) x.push_back(inverse_cdf(laws[k], u[i * laws.size() + k]));
    const SummaryStatistics s = summarize(x, std::vector<double>{0.5}, 10, 1);
    const auto [mean, variance] = distribution_moments(laws[k]);
    EXPECT_NEAR(s.mean, mean, 3 * s.mean_se) << distribution_name(laws[k].kind);
    EXPECT_NEAR(s.std * s.std, variance, 0.03 * variance) << distribution_name(laws[k].kind);
  }
}

TEST(SampleStatistics, QuantilesAreNumpysTypeSeven) {
  // numpy.quantile([3, 1, 4, 1, 5, 9, 2, 6], [0.1, 0.5, 0.9]) = [1, 3.5, 6.9]
  const std::vector<double> values = {3, 1, 4, 1, 5, 9, 2, 6};
  const SummaryStatistics s = summarize(values, std::vector<double>{0.1, 0.5, 0.9}, 50, 4);
  EXPECT_DOUBLE_EQ(s.quantiles[0], 1.0);
  EXPECT_DOUBLE_EQ(s.quantiles[1], 3.5);
  EXPECT_NEAR(s.quantiles[2], 6.9, 1e-14);
  EXPECT_DOUBLE_EQ(s.mean, 31.0 / 8);
  EXPECT_EQ(s.count, 8u);
}

// ---- known answers of the indices --------------------------------------------------------

TEST(SampleIndices, IshigamiIndicesLieWithinTheirBootstrapIntervals) {
  const Study study = parse_study_text(ishigami_study("sobol", 1U << 12, 2026), "i.yaml", models());
  const SobolIndices s = sobol_indices(outputs(study), 3, 300, 0.95, 11);
  const IshigamiIndices exact = ishigami_indices(7, 0.1);
  EXPECT_NEAR(exact.first[0], 0.3139, 5e-5);
  EXPECT_NEAR(exact.first[1], 0.4424, 5e-5);
  EXPECT_NEAR(exact.total[0], 0.5576, 5e-5);
  EXPECT_NEAR(exact.total[2], 0.2437, 5e-5);
  EXPECT_EQ(s.count, 1U << 12);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_LE(s.first_low[i], exact.first[i]) << "S" << i + 1 << " = " << s.first[i];
    EXPECT_GE(s.first_high[i], exact.first[i]) << "S" << i + 1 << " = " << s.first[i];
    EXPECT_LE(s.total_low[i], exact.total[i]) << "ST" << i + 1 << " = " << s.total[i];
    EXPECT_GE(s.total_high[i], exact.total[i]) << "ST" << i + 1 << " = " << s.total[i];
    EXPECT_LT(s.first_high[i] - s.first_low[i], 0.1);
  }
}

/// The root-mean-square error of the six Ishigami indices over `seeds` independent designs
/// of `method` at N = 2^m.
double ishigami_rms_error(const std::string& method, int m, int seeds) {
  const IshigamiIndices exact = ishigami_indices(7, 0.1);
  double squares = 0;
  for (int seed = 1; seed <= seeds; ++seed) {
    const Study study = parse_study_text(
        ishigami_study(method, 1U << m, static_cast<std::uint64_t>(seed)), "i.yaml", models());
    const SobolIndices s = sobol_indices(outputs(study), 3, 10, 0.95, 1);
    for (std::size_t i = 0; i < 3; ++i) {
      squares +=
          std::pow(s.first[i] - exact.first[i], 2) + std::pow(s.total[i] - exact.total[i], 2);
    }
  }
  return std::sqrt(squares / (6.0 * seeds));
}

/// Least-squares slope of log error against log N over N = 2^8 .. 2^14 (printed), each error
/// the table's of docs/physics/sensitivity.md#ishigami to its two printed digits.
double convergence_slope(const std::string& method, const std::vector<double>& table) {
  std::vector<double> x, y;
  for (int m = 8; m <= 14; ++m) {
    const double rms = ishigami_rms_error(method, m, 6);
    const double printed = table[static_cast<std::size_t>(m - 8)];
    EXPECT_NEAR(rms, printed, 0.051 * printed) << method << " at N = 2^" << m;
    std::printf("%s N = 2^%d: rms error of S1, ST %.3e\n", method.c_str(), m, rms);
    x.push_back(m * std::log(2.0));
    y.push_back(std::log(rms));
  }
  const double k = static_cast<double>(x.size());
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    sx += x[i];
    sy += y[i];
    sxx += x[i] * x[i];
    sxy += x[i] * y[i];
  }
  const double slope = (k * sxy - sx * sy) / (k * sxx - sx * sx);
  std::printf("%s: slope of log error against log N %.3f\n", method.c_str(), slope);
  return slope;
}

TEST(SampleIndices, IshigamiErrorShrinksAtTheEstimatorsRate) {
  // Saltelli's and Jansen's estimators are means over the base points: over independent
  // draws their error falls as N^-1/2 (the central limit theorem); over a scrambled Sobol'
  // net of a smooth integrand as N^-3/2 up to logarithms (Owen 1997). Six designs a size.
  const double random =
      convergence_slope("random", {5.7e-2, 5.0e-2, 3.8e-2, 2.7e-2, 2.1e-2, 1.2e-2, 8.0e-3});
  EXPECT_GT(random, -0.75);
  EXPECT_LT(random, -0.3);
  const double sobol =
      convergence_slope("sobol", {3.0e-2, 2.4e-2, 5.3e-3, 4.7e-3, 2.1e-3, 6.4e-4, 8.5e-5});
  EXPECT_GT(sobol, -1.7);
  EXPECT_LT(sobol, -0.9);
}

TEST(SampleIndices, LinearFormOfNormalInputsHasClosedFormMomentsAndIndices) {
  // y = 1 + 2 x1 - x2 + 0.5 x3, x ~ N(1, 0.5), N(-2, 1), N(0, 2): E y = 5, V = 1 + 1 + 1 = 3,
  // S_i = ST_i = 1/3 each, and y is normal: its quantiles are E y + sqrt(V) z_p.
  const Study study = parse_study_text(
      "study: linear\nmodel: linear_form\nparameters: {c0: 1, c1: 2, c2: -1, c3: 0.5}\n"
      "sample:\n  method: sobol\n  design: saltelli\n  size: 4096\n  seed: 8\n  bootstrap: 300\n"
      "  quantiles: [0.1, 0.5, 0.9]\n  inputs:\n    x1: {normal: [1, 0.5]}\n"
      "    x2: {normal: [-2, 1]}\n    x3: {normal: [0, 2]}\n",
      "linear.yaml", models());
  const std::vector<double> y = outputs(study);
  const SobolIndices s = sobol_indices(y, 3, 300, 0.95, 2);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_LE(s.first_low[i], 1.0 / 3) << i;
    EXPECT_GE(s.first_high[i], 1.0 / 3) << i;
    EXPECT_LE(s.total_low[i], 1.0 / 3) << i;
    EXPECT_GE(s.total_high[i], 1.0 / 3) << i;
  }
  // the moments over the A and B points, as the /sensitivity group takes them
  std::vector<double> ab;
  for (std::size_t j = 0; j < y.size(); ++j) {
    if (j % 5 <= 1) ab.push_back(y[j]);
  }
  const std::vector<double> p = {0.1, 0.5, 0.9};
  const SummaryStatistics m = summarize(ab, p, 300, 3);
  EXPECT_NEAR(m.mean, 5.0, 3 * m.mean_se);
  EXPECT_NEAR(m.std, std::sqrt(3.0), 3 * m.std_se);
  const double z90 = 1.2815515655446004;
  EXPECT_NEAR(m.quantiles[0], 5 - std::sqrt(3.0) * z90, 3 * m.quantiles_se[0]);
  EXPECT_NEAR(m.quantiles[1], 5.0, 3 * m.quantiles_se[1]);
  EXPECT_NEAR(m.quantiles[2], 5 + std::sqrt(3.0) * z90, 3 * m.quantiles_se[2]);
}

// ---- the study block -----------------------------------------------------------------------

std::string refusal(const std::string& text) {
  try {
    parse_study_text(text, "s.yaml", models());
  } catch (const StudyError& e) {
    return e.what();
  }
  return "";
}

TEST(SampleBlock, PlanCrossesTheGridWithTheSample) {
  const Study study = parse_study_text(
      "study: s\nmodel: linear_form\nsweep:\n  c0: [0, 10]\n"
      "sample:\n  method: halton\n  size: 3\n  seed: 0\n  inputs:\n    x1: {uniform: [0, 1]}\n",
      "s.yaml", models());
  const Plan plan(study, models().find("linear_form"));
  EXPECT_EQ(plan.job_count(), 6u);
  EXPECT_EQ(plan.grid_point_count(), 2u);
  EXPECT_EQ(plan.shape(), (std::vector<std::size_t>{2, 3}));
  EXPECT_EQ(plan.axis_values(4), (std::vector<double>{10, 0.25}));  // c0 = 10, Halton point 1
  EXPECT_EQ(plan.axis_values(2), (std::vector<double>{0, 0.75}));
}

TEST(SampleBlock, RefusesALawOutsideTheParametersBounds) {
  const std::string head = "study: s\nmodel: ishigami\nsample:\n  size: 8\n  seed: 1\n  inputs:\n";
  EXPECT_EQ(refusal(head + "    x1: {normal: [0, 1]}\n"),
            "s.yaml:7:18: sample.inputs.x1.normal: normal draws values in (-inf, inf), outside "
            "the bounds [-3.141592653589793, 3.141592653589793] of x1 (truncated_normal or "
            "uniform draws within chosen bounds)");
  EXPECT_EQ(refusal(head + "    x2: {uniform: [-4, 0]}\n"),
            "s.yaml:7:19: sample.inputs.x2.uniform: uniform draws values in [-4, 0], outside the "
            "bounds [-3.141592653589793, 3.141592653589793] of x2 (truncated_normal or uniform "
            "draws within chosen bounds)");
  EXPECT_EQ(refusal(head + "    x3: {truncated_normal: [0, 1, -1, 1]}\n"), "");
  EXPECT_EQ(refusal(head + "    x3: {gamma: [1, 1]}\n"),
            "s.yaml:7:10: sample.inputs.x3.gamma: unknown key (allowed: uniform, normal, "
            "truncated_normal, lognormal)");
  EXPECT_EQ(refusal("study: s\nmodel: ishigami\nparameters: {x1: 0}\nsample:\n  size: 8\n"
                    "  seed: 1\n  inputs:\n    x1: {uniform: [0, 1]}\n"),
            "s.yaml:8:5: sample.inputs.x1: is also fixed under parameters (line 3): a symbol is "
            "fixed, swept or sampled");
  EXPECT_EQ(refusal(head + "    q: {uniform: [0, 1]}\n"),
            "s.yaml:7:5: sample.inputs.q: is neither a parameter of model 'ishigami' nor used by "
            "a derived expression (parameters: x1, x2, x3, a, b)");
}

}  // namespace
}  // namespace oddsweep
