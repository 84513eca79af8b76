// Sweep expansion and parameter resolution: job order (row-major product, zip), generated axis
// values bit for bit against numpy, and the layers defaults -> fixed -> axes -> override ->
// derived, with derived values equal to the same expression evaluated in C++.
#include "error.hpp"
#include "plan.hpp"
#include "study.hpp"
#include "study_test_models.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

namespace oddsweep {
namespace {

class PlanTest : public ::testing::Test {
 protected:
  Study parse(const std::string& body) {
    return parse_study_text("study: plan\nmodel: toy\n" + body, "plan.yaml", registry_);
  }
  const ModelInfo& toy() const { return registry_.find("toy"); }

  /// The message of the ModelError that resolve() raises.
  static std::string resolve_error(ParameterResolver& resolver, const std::vector<double>& axes,
                                   const std::string& name = {}, double value = 0.0) {
    try {
      resolver.resolve(axes, name, value);
    } catch (const ModelError& error) {
      return error.what();
    }
    return "";
  }

  ModelRegistry registry_ = test_models::registry();
};

TEST_F(PlanTest, ProductIsRowMajorWithTheLastAxisFastest) {
  const Study study = parse("sweep:\n  kappa: [1, 2]\n  Gamma: [0.1, 0.2, 0.3]\n  I: [5, 7]\n");
  const Plan plan(study, toy());
  EXPECT_EQ(plan.job_count(), 12u);
  EXPECT_EQ(plan.shape(), (std::vector<std::size_t>{2, 3, 2}));
  EXPECT_EQ(plan.combine(), Combine::product);
  for (std::uint64_t job = 0; job < 12; ++job) {
    const std::size_t i = job / 6, j = (job / 2) % 3, k = job % 2;
    EXPECT_EQ(plan.axis_indices(job), (std::vector<std::size_t>{i, j, k}));
    EXPECT_EQ(plan.axis_values(job),
              (std::vector<double>{study.axes[0].values[i], study.axes[1].values[j],
                                   study.axes[2].values[k]}));
  }
  EXPECT_EQ(plan.axis_values(7), (std::vector<double>{2.0, 0.1, 7.0}));
}

TEST_F(PlanTest, ZipWalksTheAxesTogether) {
  const Study study = parse(
      "sweep:\n  kappa: [3, 1, 2]\n  Gamma: {linspace: [0, 1, 3]}\n"
      "combine: zip\n");
  const Plan plan(study, toy());
  EXPECT_EQ(plan.job_count(), 3u);
  EXPECT_EQ(plan.shape(), (std::vector<std::size_t>{3}));
  EXPECT_EQ(plan.axis_indices(2), (std::vector<std::size_t>{2, 2}));
  EXPECT_EQ(plan.axis_values(0), (std::vector<double>{3.0, 0.0}));
  EXPECT_EQ(plan.axis_values(1), (std::vector<double>{1.0, 0.5}));
  EXPECT_EQ(plan.axis_values(2), (std::vector<double>{2.0, 1.0}));
}

TEST_F(PlanTest, NoAxesIsOneJob) {
  const Plan plan(parse(""), toy());
  EXPECT_EQ(plan.job_count(), 1u);
  EXPECT_EQ(plan.shape(), (std::vector<std::size_t>{1}));
  EXPECT_TRUE(plan.axis_values(0).empty());
  EXPECT_THROW(plan.axis_values(1), Error);
}

TEST_F(PlanTest, JobOutsideThePlan) {
  const Plan plan(parse("sweep:\n  kappa: [1, 2]\n"), toy());
  try {
    plan.axis_indices(2);
    FAIL() << "job 2 of 2 accepted";
  } catch (const Error& error) {
    EXPECT_STREQ(error.what(), "plan: job 2 does not exist (the plan has 2 jobs)");
  }
}

// Expected values printed by numpy 1.24 (repr of numpy.linspace / numpy.arange elements).
TEST_F(PlanTest, LinspaceMatchesNumpyBitForBitWithExactEnds) {
  const Study study = parse(
      "sweep:\n  kappa_a: {linspace: [-0.17, 0.31, 13]}\n"
      "  I: {linspace: [0.1, 0.7, 7]}\n");
  const std::vector<double> numpy_kappa_a = {-0.17,
                                             -0.13,
                                             -0.09000000000000001,
                                             -0.05000000000000002,
                                             -0.010000000000000009,
                                             0.03,
                                             0.06999999999999998,
                                             0.11000000000000001,
                                             0.15,
                                             0.18999999999999997,
                                             0.23,
                                             0.27,
                                             0.31};
  const std::vector<double> numpy_i = {0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7};
  EXPECT_EQ(study.axes[0].values, numpy_kappa_a);
  EXPECT_EQ(study.axes[1].values, numpy_i);
  EXPECT_EQ(study.axes[0].values.front(), -0.17);
  EXPECT_EQ(study.axes[0].values.back(), 0.31);
}

TEST_F(PlanTest, RangeMatchesNumpyArange) {
  const Study study = parse(
      "sweep:\n  I: {range: [0.1, 0.75, 0.1]}\n"
      "  kappa: {range: [1.7, 6.5, 0.37]}\n");
  EXPECT_EQ(study.axes[0].values, (std::vector<double>{0.1, 0.2, 0.30000000000000004, 0.4, 0.5, 0.6,
                                                       0.7000000000000001}));
  EXPECT_EQ(study.axes[1].values,
            (std::vector<double>{1.7, 2.07, 2.4399999999999995, 2.8099999999999996,
                                 3.1799999999999997, 3.5499999999999994, 3.919999999999999,
                                 4.289999999999999, 4.659999999999999, 5.029999999999999,
                                 5.399999999999999, 5.769999999999999, 6.139999999999999}));
}

TEST_F(PlanTest, LogspaceIsTenToTheLinspace) {
  const Study study = parse(
      "sweep:\n  kappa: {logspace: [-3, 1, 5]}\n"
      "  I: {logspace: [0, 1, 4]}\n");
  // Powers of ten at integer exponents are exact (the C library's pow is correctly rounded
  // there; numpy's own pow gives 0.09999999999999999 for 10^-1).
  EXPECT_EQ(study.axes[0].values, (std::vector<double>{1e-3, 1e-2, 1e-1, 1.0, 10.0}));
  EXPECT_EQ(study.axes[1].values,
            (std::vector<double>{1.0, 2.154434690031884, 4.641588833612778, 10.0}));
}

TEST_F(PlanTest, LayersDefaultsFixedAxesDerived) {
  const Study study = parse(
      "parameters:\n  kappa: 1.5\n  N: 8\n"
      "sweep:\n  xi: {linspace: [0, 2, 5]}\n  Gamma: [0.3, 0.1]\n"
      "derived:\n  kappa_a: \"xi * Gamma * sqrt(kappa / I)\"\n");
  const Plan plan(study, toy());
  ParameterResolver resolver(study, toy());
  for (std::uint64_t job = 0; job < plan.job_count(); ++job) {
    const std::vector<double> axes = plan.axis_values(job);
    const double xi = axes[0], gamma = axes[1], kappa = 1.5, inertia = 2.0;
    // Table order: kappa, Gamma, I, kappa_a, N.
    EXPECT_EQ(
        resolver.resolve(axes),
        (std::vector<double>{kappa, gamma, inertia, xi * gamma * std::sqrt(kappa / inertia), 8.0}))
        << "job " << job;
  }
}

TEST_F(PlanTest, DerivedSeeEarlierDerivedAndConstants) {
  const Study study = parse(
      "constants:\n  scale: 0.25\n"
      "sweep:\n  kappa: [1, 4]\n"
      "derived:\n  I: \"kappa / 2\"\n"
      "  kappa_a: \"scale * sqrt(kappa * I) + _pi / 100\"\n");
  ParameterResolver resolver(study, toy());
  const std::vector<double> values = resolver.resolve(std::vector<double>{4.0});
  const double inertia = 4.0 / 2;
  EXPECT_EQ(values[2], inertia);
  EXPECT_EQ(values[3], 0.25 * std::sqrt(4.0 * inertia) + std::numbers::pi / 100);
}

TEST_F(PlanTest, ExpressionConstantsAreTheNearestDoubles) {
  // muparser built with g++ has _pi = 3.141592653589; the resolver restores pi.
  const Study study = parse("derived:\n  kappa: \"_pi\"\n  I: \"_e\"\n");
  ParameterResolver resolver(study, toy());
  const std::vector<double> values = resolver.resolve({});
  EXPECT_EQ(values[0], std::numbers::pi);
  EXPECT_EQ(values[2], std::numbers::e);
}

TEST_F(PlanTest, OverrideTakesPrecedenceBeforeDerived) {
  const Study study = parse(
      "parameters:\n  Gamma: 0.2\n"
      "sweep:\n  xi: [0.5, 1.5]\n"
      "derived:\n  kappa_a: \"xi * Gamma * sqrt(kappa / I)\"\n");
  ParameterResolver resolver(study, toy());
  const std::vector<double> axes = {0.5};
  const double root = std::sqrt(1.0 / 2.0);
  EXPECT_EQ(resolver.resolve(axes, "xi", 0.9)[3], 0.9 * 0.2 * root);     // an axis
  EXPECT_EQ(resolver.resolve(axes, "Gamma", 0.4)[3], 0.5 * 0.4 * root);  // a fixed parameter
  EXPECT_EQ(resolver.resolve(axes, "Gamma", 0.4)[1], 0.4);
  EXPECT_EQ(resolver.resolve(axes, "kappa", 3.0)[3], 0.5 * 0.2 * std::sqrt(3.0 / 2.0));
  EXPECT_EQ(resolver.resolve(axes)[3], 0.5 * 0.2 * root);  // no override: nothing left over
  EXPECT_EQ(resolve_error(resolver, axes, "kappa_a", 0.1),
            "cannot override 'kappa_a': it is not an axis, a constant or a non-derived "
            "parameter of model 'toy'");
  EXPECT_EQ(resolve_error(resolver, axes, "zeta", 0.1),
            "cannot override 'zeta': it is not an axis, a constant or a non-derived parameter "
            "of model 'toy'");
}

TEST_F(PlanTest, SeveralOverridesApplyInOrderBeforeDerived) {
  const Study study = parse(
      "constants:\n  scale: 0.5\nparameters:\n  Gamma: 0.2\n"
      "sweep:\n  xi: [0.5, 1.5]\n"
      "derived:\n  kappa_a: \"scale * xi * Gamma * sqrt(kappa / I)\"\n");
  ParameterResolver resolver(study, toy());
  const std::vector<double> axes = {0.5};
  using Overrides = std::vector<std::pair<std::string, double>>;
  const Overrides overrides = {{"scale", 0.25}, {"xi", 1.5}, {"kappa", 3.0}, {"Gamma", 0.4}};
  const std::vector<double> values = resolver.resolve(axes, overrides);
  EXPECT_EQ(values[0], 3.0);
  EXPECT_EQ(values[1], 0.4);
  EXPECT_EQ(values[3], 0.25 * 1.5 * 0.4 * std::sqrt(3.0 / 2.0));
  const Overrides twice = {{"Gamma", 0.4}, {"Gamma", 0.1}};  // the later one wins
  EXPECT_EQ(resolver.resolve(axes, twice)[1], 0.1);
  EXPECT_EQ(resolver.resolve(axes, Overrides{}), resolver.resolve(axes));
  EXPECT_EQ(resolver.resolve(axes)[3], 0.5 * 0.5 * 0.2 * std::sqrt(1.0 / 2.0));  // nothing left
  EXPECT_THROW(resolver.resolve(axes, Overrides{{"kappa_a", 0.1}}), ModelError);
}

TEST_F(PlanTest, ResolvedValuesAreCheckedAgainstTheTable) {
  // The resolver meets values outside the sweep too (a threshold search's trial values); the
  // sweep's own extremes are checked when the study is read.
  const Study study = parse(
      "sweep:\n  xi: [0.5, 1]\n"
      "derived:\n  kappa_a: \"xi / 2\"\n  N: \"2 * xi\"\n");
  ParameterResolver resolver(study, toy());
  EXPECT_EQ(resolver.resolve(std::vector<double>{0.5}),
            (std::vector<double>{1.0, 0.5, 2.0, 0.25, 1.0}));
  EXPECT_EQ(resolve_error(resolver, {3.0}),
            "parameter kappa_a = 1.5 is outside the bounds [-1, 1] (derived: kappa_a = xi / 2)");
  EXPECT_EQ(resolve_error(resolver, {0.75}),
            "parameter N = 1.5 is not an integer (derived: N = 2 * xi)");
  EXPECT_EQ(resolve_error(resolver, {0.5}, "Gamma", -1.0),
            "parameter Gamma = -1 is outside the bounds [0, inf)");
  EXPECT_EQ(resolve_error(resolver, {0.5, 1.0}), "resolve: got 2 axis values for a plan of 1 axes");
}

TEST_F(PlanTest, NonFiniteDerivedValue) {
  const Study study = parse("sweep:\n  xi: [0, 0.5]\nderived:\n  kappa_a: \"xi / (xi - 1)\"\n");
  ParameterResolver resolver(study, toy());
  EXPECT_EQ(resolver.resolve(std::vector<double>{0.0})[3], 0.0);
  EXPECT_EQ(resolve_error(resolver, {1.0}),
            "parameter kappa_a = inf is not finite (derived: kappa_a = xi / (xi - 1))");
}

TEST(ParameterValueProblem, NamesWhatIsWrong) {
  const ParameterSpec count{"N", 4, "1", 1, 64, "hinges", true};
  EXPECT_EQ(parameter_value_problem(count, 4.0), "");
  EXPECT_EQ(parameter_value_problem(count, 64.0), "");  // bounds are inclusive
  EXPECT_EQ(parameter_value_problem(count, 65.0), "is outside the bounds [1, 64]");
  EXPECT_EQ(parameter_value_problem(count, 2.5), "is not an integer");
  EXPECT_EQ(parameter_value_problem(count, kInfinity), "is not finite");
  // an unbounded integer parameter still fills an int (a study the fuzzer wrote: n = 6.9e62)
  const ParameterSpec mode{"n", 2, "1", 0, kInfinity, "mode", true};
  EXPECT_EQ(parameter_value_problem(mode, 2147483647.0), "");
  EXPECT_EQ(parameter_value_problem(mode, 6.9e62),
            "is beyond the largest integer a model takes (2147483647)");
  ParameterSpec mass{"m", 1, "kg", 0, kInfinity, "mass"};
  EXPECT_EQ(parameter_value_problem(mass, 0.0), "");
  mass.lower_open = true;  // a positive mass: 0 itself is excluded, and the bounds say so
  EXPECT_EQ(parameter_value_problem(mass, 0.0), "is outside the bounds (0, inf)");
  EXPECT_EQ(parameter_value_problem(mass, 1e-300), "");
}

}  // namespace
}  // namespace oddsweep
