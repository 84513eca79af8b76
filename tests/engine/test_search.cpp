// Linear stability and threshold location (engine/search/search.cpp) on problems with known
// answers.
//
// leading_mode: matrices with known spectra (diagonal, rotation blocks, similarity transforms),
// zero modes given by a defective eigenvalue 0 (a free coordinate: x' = v, v' = 0), modes
// filtered by observed functionals.
//
// locate_threshold, with the models of this file (a local registry; no physics of studies/):
//   drift_hopf   J = [[0 1 0 0], [0 0 0 0], [0 0 a -w], [0 0 w a]], a = mu - c: a free
//                coordinate (zero modes) and an oscillator crossing as a complex pair at
//                mu* = c with frequency w and dRe/dmu = 1;
//   real_cross   J = diag(sign (p^2 - 2), -1): a real eigenvalue crossing at p* = sqrt 2,
//                rising (sign = +1, speed 2 sqrt 2) or falling (sign = -1);
//   closed_form  no state: observable e^p, so "e^p crosses 3" at p* = ln 3;
//   growth       y' = p y, y(0) = 1 integrated to t_end = 1: "y(1) crosses 2" at p* = ln 2.
#include "error.hpp"
#include "integrate.hpp"
#include "plan.hpp"
#include "registry.hpp"
#include "search.hpp"
#include "study.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>
#include <vector>

namespace oddsweep {
namespace {

// ---- leading_mode --------------------------------------------------------------------------

Linearisation of(const Eigen::MatrixXd& jacobian) {
  Linearisation lin;
  lin.jacobian = jacobian;
  return lin;
}

TEST(LeadingMode, RealSpectrum) {
  const LeadingMode mode = leading_mode(of(Eigen::Vector3d(-1.0, 0.5, -2.0).asDiagonal()));
  EXPECT_EQ(mode.growth_rate, 0.5);
  EXPECT_EQ(mode.frequency, 0.0);
  EXPECT_FALSE(mode.complex_pair);
  EXPECT_EQ(mode.excluded, 0);
}

TEST(LeadingMode, ComplexPairUnderASimilarityTransform) {
  // Eigenvalues -0.3 +- 2i, -1 +- 0.5i, -0.1: the leader is the real -0.1 ...
  Eigen::MatrixXd d = Eigen::MatrixXd::Zero(5, 5);
  d.block<2, 2>(0, 0) << -0.3, -2.0, 2.0, -0.3;
  d.block<2, 2>(2, 2) << -1.0, -0.5, 0.5, -1.0;
  d(4, 4) = -0.1;
  Eigen::MatrixXd s(5, 5);
  s << 2, 1, 0, 0, 1, 0, 1, 3, 0, 0, 1, 0, 1, 2, 0, 0, 0, 1, 1, 1, 1, 1, 0, 0, 4;
  const Eigen::MatrixXd j = s * d * s.inverse();
  LeadingMode mode = leading_mode(of(j));
  EXPECT_NEAR(mode.growth_rate, -0.1, 1e-13);
  EXPECT_FALSE(mode.complex_pair);
  // ... until it is made the most stable: then the pair at -0.3 +- 2i leads.
  d(4, 4) = -5.0;
  mode = leading_mode(of(s * d * s.inverse()));
  EXPECT_NEAR(mode.growth_rate, -0.3, 1e-13);
  EXPECT_NEAR(mode.frequency, 2.0, 1e-13);
  EXPECT_TRUE(mode.complex_pair);
}

/// A free coordinate (x, v): x' = v, v' = 0, a Jordan block at eigenvalue 0, beside a damped
/// oscillator at -0.2 +- 3i, all mixed by an orthogonal change of basis q.
Linearisation drift_and_oscillator(const Eigen::MatrixXd& q) {
  Eigen::MatrixXd j = Eigen::MatrixXd::Zero(4, 4);
  j(0, 1) = 1.0;
  j.block<2, 2>(2, 2) << -0.2, -3.0, 3.0, -0.2;
  Linearisation lin = of(q * j * q.transpose());
  lin.zero_modes = q.leftCols(1);  // the translation x; its velocity v is no eigenvector
  return lin;
}

TEST(LeadingMode, ExcludesTheZeroModesOfADefectiveEigenvalue) {
  const Eigen::MatrixXd q =
      Eigen::HouseholderQR<Eigen::MatrixXd>(Eigen::MatrixXd::Random(4, 4)).householderQ();
  Linearisation lin = drift_and_oscillator(q);
  const LeadingMode mode = leading_mode(lin);
  EXPECT_EQ(mode.excluded, 2);  // the Jordan block gives the eigenvector x twice
  EXPECT_NEAR(mode.growth_rate, -0.2, 1e-12);
  EXPECT_NEAR(mode.frequency, 3.0, 1e-12);
  EXPECT_TRUE(mode.complex_pair);
  // Without the declaration the drift's eigenvalue 0 (computed as about +-1e-8) leads.
  lin.zero_modes.resize(4, 0);
  const LeadingMode undeclared = leading_mode(lin);
  EXPECT_EQ(undeclared.excluded, 0);
  EXPECT_NEAR(undeclared.growth_rate, 0.0, 1e-7);
  EXPECT_FALSE(undeclared.complex_pair);
}

TEST(LeadingMode, ObservedFunctionalsFilterModes) {
  Linearisation lin = of(Eigen::Vector3d(1.0, -1.0, -2.0).asDiagonal());
  lin.observed = Eigen::RowVector3d(0.0, 3.0, 4.0);  // sees modes 2 and 3 with weights 3/5, 4/5
  EXPECT_EQ(leading_mode(lin).growth_rate, -1.0);
  EXPECT_EQ(leading_mode(lin).excluded, 1);
  lin.min_projection = 0.7;  // the projection is normalised: 0.6 for mode 2, 0.8 for mode 3
  EXPECT_EQ(leading_mode(lin).growth_rate, -2.0);
  EXPECT_EQ(leading_mode(lin).excluded, 2);
  lin.min_projection = 0.9;
  EXPECT_THROW(leading_mode(lin), SearchError);
}

TEST(LeadingMode, RejectsMalformedLinearisations) {
  EXPECT_THROW(leading_mode(of(Eigen::MatrixXd(2, 3))), SearchError);
  EXPECT_THROW(leading_mode(of(Eigen::MatrixXd())), SearchError);
  Linearisation lin = of(Eigen::Matrix2d::Identity());
  lin.zero_modes = Eigen::MatrixXd::Ones(3, 1);
  EXPECT_THROW(leading_mode(lin), SearchError);
  lin = of(Eigen::Matrix2d::Identity() * std::nan(""));
  EXPECT_THROW(leading_mode(lin), SearchError);
}

// ---- threshold models ----------------------------------------------------------------------

/// Linear model y' = J y with the given Jacobian and rest state y = 0; no observables.
class LinearModel final : public Model {
 public:
  LinearModel(Eigen::MatrixXd jacobian, Eigen::MatrixXd zero_modes)
      : jacobian_(std::move(jacobian)), zero_modes_(std::move(zero_modes)) {}
  std::size_t state_size() const override { return static_cast<std::size_t>(jacobian_.rows()); }
  void initial_state(std::span<double> y) const override { std::fill(y.begin(), y.end(), 1.0); }
  void rhs(double, std::span<const double> y, std::span<double> dydt) const override {
    Eigen::Map<Eigen::VectorXd>(dydt.data(), jacobian_.rows()) =
        jacobian_ * Eigen::Map<const Eigen::VectorXd>(y.data(), jacobian_.rows());
  }
  std::unique_ptr<Observer> observer() const override { return std::make_unique<Final>(); }
  std::optional<Linearisation> linearisation() const override {
    Linearisation lin;
    lin.jacobian = jacobian_;
    lin.zero_modes = zero_modes_;
    return lin;
  }

  /// Keeps y_0 at the last sample (the growth model's observable).
  struct Final final : Observer {
    double last = std::nan("");
    bool sample(double, std::span<const double> y) override {
      last = y[0];
      return true;
    }
    void finish(std::span<double> values) override {
      std::fill(values.begin(), values.end(), last);
    }
  };

 private:
  Eigen::MatrixXd jacobian_, zero_modes_;
};

ModelInfo base_info(const std::string& name, std::vector<ParameterSpec> parameters) {
  ModelInfo info;
  info.name = name;
  info.summary = "threshold test model";
  info.parameters = std::move(parameters);
  info.integrator.method = Method::cvode_bdf;
  info.integrator.rtol = 1e-10;
  info.integrator.atol = 1e-12;
  info.integrator.t_end = 1.0;
  info.integrator.sample_dt = 0.25;
  return info;
}

ModelRegistry test_models() {
  ModelRegistry registry;
  ModelInfo drift =
      base_info("drift_hopf", {{"mu", 0.0, "1/s", -10, 10, "drive"},
                               {"c", 1.0, "1/s", -10, 10, "threshold of mu"},
                               {"w", 2.0, "rad/s", 0, 100, "frequency"},
                               {"declare", 1.0, "1", 0, 1, "declare zero modes", true}});
  drift.create = [](const ParameterValues& p) {
    Eigen::MatrixXd j = Eigen::MatrixXd::Zero(4, 4);
    j(0, 1) = 1.0;
    const double a = p("mu") - p("c");
    j.block<2, 2>(2, 2) << a, -p("w"), p("w"), a;
    Eigen::MatrixXd zero = Eigen::MatrixXd::Zero(4, p("declare") == 1 ? 1 : 0);
    if (zero.cols() == 1) zero(0, 0) = 1.0;
    return std::make_unique<LinearModel>(j, zero);
  };
  registry.add(drift);

  ModelInfo real = base_info("real_cross", {{"p", 0.0, "1", -10, 10, "parameter"},
                                            {"sign", 1.0, "1", -1, 1, "+1 rising, -1 falling"}});
  real.create = [](const ParameterValues& p) {
    const Eigen::Vector2d d(p("sign") * (p("p") * p("p") - 2.0), -1.0);
    return std::make_unique<LinearModel>(d.asDiagonal(), Eigen::MatrixXd(2, 0));
  };
  registry.add(real);

  struct ClosedForm final : Model {
    double p;
    explicit ClosedForm(double value) : p(value) {}
    std::size_t state_size() const override { return 0; }
    void initial_state(std::span<double>) const override {}
    void rhs(double, std::span<const double>, std::span<double>) const override {}
    std::unique_ptr<Observer> observer() const override {
      struct Exp final : Observer {
        double p;
        explicit Exp(double value) : p(value) {}
        bool sample(double, std::span<const double>) override { return false; }
        void finish(std::span<double> values) override { values[0] = std::exp(p); }
      };
      return std::make_unique<Exp>(p);
    }
  };
  ModelInfo closed = base_info("closed_form", {{"p", 0.0, "1", -10, 10, "parameter"}});
  closed.observables = {{"value", "1", "e^p"}};
  closed.create = [](const ParameterValues& p) { return std::make_unique<ClosedForm>(p("p")); };
  registry.add(closed);

  // A criterion flat on one side of a jump, as a simulated speed that is ~0 until the motion
  // starts: COBYLA's linear model of it is poor, and it may stop at its evaluation limit on a
  // point with g < 0.
  struct Step final : Model {
    double value;
    explicit Step(double v) : value(v) {}
    std::size_t state_size() const override { return 0; }
    void initial_state(std::span<double>) const override {}
    void rhs(double, std::span<const double>, std::span<double>) const override {}
    std::unique_ptr<Observer> observer() const override {
      struct Constant final : Observer {
        double value;
        explicit Constant(double v) : value(v) {}
        bool sample(double, std::span<const double>) override { return false; }
        void finish(std::span<double> values) override { values[0] = value; }
      };
      return std::make_unique<Constant>(value);
    }
  };
  ModelInfo step = base_info("step", {{"p", 0.0, "1", -10, 10, "parameter"},
                                      {"c", 0.0397, "1", -10, 10, "where the value jumps"},
                                      {"below", 2e-4, "1", -10, 10, "value for p < c"},
                                      {"above", 0.079, "1", -10, 10, "value for p >= c"}});
  step.observables = {{"value", "1", "below, or above from p = c on"}};
  step.create = [](const ParameterValues& p) {
    return std::make_unique<Step>(p("p") >= p("c") ? p("above") : p("below"));
  };
  registry.add(step);

  ModelInfo growth = base_info("growth", {{"p", 0.0, "1/s", -10, 10, "growth rate"}});
  growth.observables = {{"final", "1", "y(t_end)"}};
  growth.create = [](const ParameterValues& p) {
    return std::make_unique<LinearModel>(Eigen::MatrixXd::Constant(1, 1, p("p")),
                                         Eigen::MatrixXd(1, 0));
  };
  registry.add(growth);
  return registry;
}

ThresholdResult locate(const std::string& yaml, int threads) {
  const ModelRegistry registry = test_models();
  const Study study = parse_study_text(yaml, "test.yaml", registry);
  const ModelInfo& info = registry.find(study.model);
  return locate_threshold(study, info, Plan(study, info), threads);
}

/// search_threshold: the result whether or not any point was found.
ThresholdResult search(const std::string& yaml, int threads) {
  const ModelRegistry registry = test_models();
  const Study study = parse_study_text(yaml, "test.yaml", registry);
  const ModelInfo& info = registry.find(study.model);
  return search_threshold(study, info, Plan(study, info), threads);
}

// ---- thresholds ----------------------------------------------------------------------------

TEST(Threshold, HopfCrossingWithZeroModesExcluded) {
  const ThresholdResult result = locate(R"(study: t
model: drift_hopf
parameters: {c: 0.7071, w: 3.0}
threshold: {parameter: mu, bracket: [-1, 3], criterion: growth_rate, xtol: 1.0e-12}
)",
                                        2);
  EXPECT_EQ(result.algorithm, "NLOPT_LN_COBYLA");
  ASSERT_EQ(result.points.size(), 1u);
  const ThresholdPoint& p = result.points[0];
  ASSERT_TRUE(p.found) << p.message;
  EXPECT_NEAR(p.value, 0.7071, 1e-12);
  EXPECT_NEAR(p.criterion, 0.0, 1e-12);
  EXPECT_TRUE(p.hopf);
  EXPECT_NEAR(p.frequency, 3.0, 1e-12);
  EXPECT_NEAR(p.period, 2 * std::numbers::pi / 3.0, 1e-12);
  EXPECT_NEAR(p.crossing_speed, 1.0, 1e-9);
  EXPECT_LE(p.bracket_lower, p.value);
  EXPECT_GE(p.bracket_upper, p.value);
  EXPECT_LT(p.bracket_upper - p.bracket_lower, 1e-11);
  EXPECT_EQ(p.nlopt_result, "NLOPT_XTOL_REACHED");
  EXPECT_FALSE(p.roundoff_limited);
  EXPECT_GT(p.evaluations, 0);
  EXPECT_LE(p.evaluations, result.spec.max_evaluations);
}

TEST(Threshold, UndeclaredZeroModesHideTheCrossing) {
  // Undeclared, the drift's eigenvalue 0 leads wherever mu < c: g = max(0, mu - c) is never
  // negative and there is no crossing to find.
  const std::string yaml = R"(study: t
model: drift_hopf
parameters: {declare: DECLARE}
threshold: {parameter: mu, bracket: [-1, 3], criterion: growth_rate}
)";
  const auto with = [&](const char* declare) {
    std::string text = yaml;
    text.replace(text.find("DECLARE"), 7, declare);
    return text;
  };
  EXPECT_NEAR(locate(with("1"), 1).points[0].value, 1.0, 1e-9);
  EXPECT_THROW(locate(with("0"), 1), SearchError);
}

TEST(Threshold, RealEigenvalueRisingAndFalling) {
  for (const int sign : {1, -1}) {
    const ThresholdResult result = locate(R"(study: t
model: real_cross
parameters: {sign: )" + std::to_string(sign) + R"(}
threshold: {parameter: p, bracket: [0, 3], criterion: growth_rate, xtol: 1.0e-12, scan_points: 7}
)",
                                          2);
    const ThresholdPoint& p = result.points[0];
    ASSERT_TRUE(p.found) << p.message;
    EXPECT_NEAR(p.value, std::numbers::sqrt2, 2e-12) << "sign " << sign;
    EXPECT_FALSE(p.hopf);
    EXPECT_EQ(p.frequency, 0.0);
    EXPECT_TRUE(std::isnan(p.period));
    EXPECT_NEAR(p.crossing_speed, sign * 2 * std::numbers::sqrt2, 1e-7);
    // COBYLA keeps to the feasible side {g >= 0} up to its tolerance.
    EXPECT_GE(p.criterion, -1e-11);
    EXPECT_LT(p.bracket_upper - p.bracket_lower, 1e-11);
  }
}

TEST(Threshold, ObservableCriterionOfAClosedFormModel) {
  const ThresholdResult result = locate(R"(study: t
model: closed_form
threshold: {parameter: p, bracket: [-2, 4], criterion: observable, observable: value, level: 3,
            xtol: 1.0e-13}
)",
                                        2);
  const ThresholdPoint& p = result.points[0];
  ASSERT_TRUE(p.found) << p.message;
  EXPECT_NEAR(p.value, std::log(3.0), 1e-12);
  EXPECT_TRUE(std::isnan(p.crossing_speed));
  EXPECT_FALSE(p.hopf);
  EXPECT_NE(result.note.find("critical slowing down"), std::string::npos);
}

TEST(Threshold, ObservableCriterionOfASimulation) {
  // y(1) = e^p = 2 at p* = ln 2, up to the integration error (rtol 1e-10).
  const ThresholdResult result = locate(R"(study: t
model: growth
threshold: {parameter: p, bracket: [-1, 2], criterion: observable, observable: final, level: 2}
)",
                                        2);
  const ThresholdPoint& p = result.points[0];
  ASSERT_TRUE(p.found) << p.message;
  EXPECT_NEAR(p.value, std::numbers::ln2, 1e-8);
}

TEST(Threshold, CurveOverTheOtherAxesRowMajorAndThreadInvariant) {
  const std::string yaml = R"(study: t
model: drift_hopf
sweep:
  c: [0.3, -0.45, 1.1]
  mu: [0.0, 1.0]
  w: [1.0, 2.5]
threshold: {parameter: mu, bracket: [-2, 2], criterion: growth_rate, xtol: 1.0e-12}
)";
  const ThresholdResult result = locate(yaml, 2);
  ASSERT_EQ(result.curve_axes.size(), 2u);  // the searched axis mu is not a curve axis
  EXPECT_EQ(result.curve_axes[0].name, "c");
  EXPECT_EQ(result.curve_axes[1].name, "w");
  ASSERT_EQ(result.points.size(), 6u);
  for (std::size_t i = 0; i < 6; ++i) {
    const ThresholdPoint& p = result.points[i];
    const double c = result.curve_axes[0].values[i / 2];
    const double w = result.curve_axes[1].values[i % 2];
    ASSERT_TRUE(p.found) << p.message;
    EXPECT_EQ(p.axis_values, (std::vector<double>{c, w}));
    EXPECT_NEAR(p.value, c, 1e-12);
    EXPECT_NEAR(p.frequency, w, 1e-12);
  }
  for (const int threads : {1, 3}) {
    const ThresholdResult other = locate(yaml, threads);
    for (std::size_t i = 0; i < 6; ++i) {
      EXPECT_EQ(other.points[i].value, result.points[i].value) << threads << " threads";
      EXPECT_EQ(other.points[i].criterion, result.points[i].criterion);
      EXPECT_EQ(other.points[i].crossing_speed, result.points[i].crossing_speed);
      EXPECT_EQ(other.points[i].evaluations, result.points[i].evaluations);
      EXPECT_EQ(other.points[i].bracket_lower, result.points[i].bracket_lower);
    }
  }
}

TEST(Threshold, ZipCurveFollowsTheCommonIndex) {
  const ThresholdResult result = locate(R"(study: t
model: drift_hopf
sweep:
  c: [0.2, 0.4, 0.6]
  w: [1.0, 2.0, 3.0]
combine: zip
threshold: {parameter: mu, bracket: [-1, 1], criterion: growth_rate}
)",
                                        2);
  ASSERT_EQ(result.points.size(), 3u);
  ASSERT_EQ(result.curve_axes.size(), 1u);  // the zip's own dimension, as in the results file
  EXPECT_EQ(result.curve_axes[0].name, "job");
  EXPECT_EQ(result.curve_axes[0].values, (std::vector<double>{0, 1, 2}));
  const double c[] = {0.2, 0.4, 0.6};
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(result.points[i].axis_values,
              (std::vector<double>{c[i], static_cast<double>(i + 1)}));
    EXPECT_NEAR(result.points[i].value, c[i], 1e-9);
    EXPECT_NEAR(result.points[i].frequency, static_cast<double>(i + 1), 1e-9);
  }
}

TEST(Threshold, PointsWithoutACrossingAreReportedNotFound) {
  // The crossing mu* = c lies in the bracket [-1, 1] for c = 0.5 only.
  const ThresholdResult result = locate(R"(study: t
model: drift_hopf
sweep:
  c: [0.5, 3.0]
threshold: {parameter: mu, bracket: [-1, 1], criterion: growth_rate}
)",
                                        2);
  EXPECT_TRUE(result.points[0].found);
  EXPECT_FALSE(result.points[1].found);
  EXPECT_NE(result.points[1].message.find("no sign change"), std::string::npos);
  // With no crossing anywhere, the search fails.
  EXPECT_THROW(locate(R"(study: t
model: drift_hopf
parameters: {c: 3}
threshold: {parameter: mu, bracket: [-1, 1], criterion: growth_rate}
)",
                      1),
               SearchError);
}

TEST(Threshold, AFoundThresholdLiesInItsFinalBracket) {
  // The climbing wheel's speed at 0 deg (configs/climbing_wheel.yaml): ~0 up to the jump at
  // c = 0.0397, 79 mm/s from there, against the level 5 mm/s. COBYLA stopped at its
  // evaluation limit leaves its iterate where g < 0, below the final bracket (with all 12
  // evaluations: 0.0320, bracket [0.035, 0.04]). The answer is the bracket's: bisection
  // brings it to xtol, and p* is its upper end, the evaluated point next to c with g >= 0.
  const ThresholdResult result = search(R"(study: t
model: step
threshold: {parameter: p, bracket: [0.03, 0.07], criterion: observable, observable: value,
            level: 0.005, xtol: 1.0e-3, scan_points: 5, max_evaluations: 12}
)",
                                        1);
  const ThresholdPoint& p = result.points[0];
  ASSERT_TRUE(p.found) << p.message;
  EXPECT_GE(p.value, p.bracket_lower);
  EXPECT_LE(p.value, p.bracket_upper);
  EXPECT_EQ(p.value, p.bracket_upper);  // rising: the end where g >= 0
  EXPECT_LE(p.bracket_upper - p.bracket_lower, 1e-3);
  EXPECT_LT(p.bracket_lower, 0.0397);
  EXPECT_GE(p.bracket_upper, 0.0397);
  EXPECT_EQ(p.criterion, 0.079 - 0.005);
  EXPECT_LE(p.evaluations, 12);
}

TEST(Threshold, FoundOnlyWhereTheBracketReachedXtol) {
  // Bisection of a scan bracket of 0.15 to xtol 1e-10 needs 32 evaluations: 3 cannot, and
  // the point is not found, its bracket (still containing sqrt 2) kept.
  const ThresholdResult result = search(R"(study: t
model: real_cross
threshold: {parameter: p, bracket: [0, 3], criterion: growth_rate, max_evaluations: 3}
)",
                                        1);
  const ThresholdPoint& p = result.points[0];
  ASSERT_FALSE(p.found);
  EXPECT_EQ(p.nlopt_result, "");  // the budget is bisection's: COBYLA did not run
  EXPECT_EQ(p.evaluations, 3);
  EXPECT_NE(p.message.find("max_evaluations = 3"), std::string::npos) << p.message;
  EXPECT_NE(p.message.find("needs 32"), std::string::npos) << p.message;
  EXPECT_TRUE(std::isnan(p.value));
  EXPECT_TRUE(std::isnan(p.frequency));
  EXPECT_LE(p.bracket_lower, std::numbers::sqrt2);
  EXPECT_GE(p.bracket_upper, std::numbers::sqrt2);
  EXPECT_NEAR(p.bracket_upper - p.bracket_lower, 0.15 / 8, 1e-15);  // three halvings
}

TEST(Threshold, AScanBracketAtXtolNeedsNoRefinement) {
  // Scan points 0.1 apart, xtol 0.2: the scan's bracket [1.4, 1.5] is the answer.
  const ThresholdResult result = search(R"(study: t
model: real_cross
threshold: {parameter: p, bracket: [0, 3], criterion: growth_rate, xtol: 0.2, scan_points: 31}
)",
                                        1);
  const ThresholdPoint& p = result.points[0];
  ASSERT_TRUE(p.found) << p.message;
  EXPECT_EQ(p.value, 1.5);
  EXPECT_EQ(p.bracket_upper, 1.5);
  EXPECT_EQ(p.evaluations, 0);
  EXPECT_EQ(p.nlopt_result, "");
  EXPECT_EQ(p.criterion, 1.5 * 1.5 - 2);
}

TEST(Threshold, EvaluationBudgetIsSharedWithBisection) {
  // 40 evaluations: COBYLA gets 40 - 32 = 8, bisection finishes the bracket within the rest.
  const ThresholdResult result = search(R"(study: t
model: real_cross
threshold: {parameter: p, bracket: [0, 3], criterion: growth_rate, max_evaluations: 40}
)",
                                        1);
  const ThresholdPoint& p = result.points[0];
  ASSERT_TRUE(p.found) << p.message;
  EXPECT_EQ(p.nlopt_result.rfind("NLOPT_", 0), 0u) << p.nlopt_result;
  EXPECT_LE(p.evaluations, 40);
  EXPECT_LE(p.bracket_upper - p.bracket_lower, 1e-10);
  EXPECT_EQ(p.value, p.bracket_upper);
  EXPECT_LE(p.bracket_lower, std::numbers::sqrt2);
  EXPECT_GE(p.bracket_upper, std::numbers::sqrt2);
  EXPECT_GE(p.criterion, 0.0);
}

TEST(Threshold, InvalidParametersInTheBracketAreReported) {
  // w = 2 - mu leaves its bounds [0, 100] for mu > 2: the scan of [-1, 3] meets it.
  try {
    locate(R"(study: t
model: drift_hopf
parameters: {c: 0.5}
derived: {w: "2 - mu"}
threshold: {parameter: mu, bracket: [-1, 3], criterion: growth_rate}
)",
           2);
    FAIL() << "expected a SearchError";
  } catch (const SearchError& e) {
    EXPECT_NE(std::string(e.what()).find("w"), std::string::npos) << e.what();
  }
  // The same inside the refinement only (no scan point lies in 0.4 < mu < 0.6): the error
  // raised in NLopt's callback comes out of the search intact.
  try {
    locate(R"yaml(study: t
model: drift_hopf
parameters: {c: 0.5}
derived: {w: "2 - 10 * (mu > 0.4) * (mu < 0.6)"}
threshold: {parameter: mu, bracket: [-1, 3], criterion: growth_rate, scan_points: 5}
)yaml",
           1);
    FAIL() << "expected a SearchError";
  } catch (const SearchError& e) {
    EXPECT_NE(std::string(e.what()).find("w"), std::string::npos) << e.what();
  }
  // A bracket outside the searched parameter's own bounds is a study error, before any search.
  EXPECT_THROW(locate(R"(study: t
model: drift_hopf
threshold: {parameter: mu, bracket: [-20, 1], criterion: growth_rate}
)",
                      1),
               StudyError);
}

}  // namespace
}  // namespace oddsweep
