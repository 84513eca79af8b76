// Calibration (engine/search/calibrate.cpp) on problems with known answers, with the model of this
// file (a local registry; no physics of studies/):
//
//   oscillator  x'' = -omega^2 x, x(0) = A, x'(0) = 0, ended by a terminal event where x first
//               falls through 0: observables quarter_period = pi / (2 omega) (the event time,
//               located by SUNDIALS' root finding) and speed = A omega (|x'| at the event);
//               NaN when the run ends before the event.
//
// Known answers: quarter_period = 0.25 s gives omega = 2 pi; adding speed = 3 m/s gives A =
// 3 / (2 pi); a frequency f with omega derived as 2 pi f gives f = 1 Hz. Least squares over
// rows (A_i, v_i, sigma_i) of speed = v_i has omega = sum(A v / sigma^2) / sum(A^2 / sigma^2);
// the absolute loss has the weighted median of v_i / A_i with weights A_i / sigma_i.
#include "calibrate.hpp"
#include "error.hpp"
#include "integrate.hpp"
#include "plan.hpp"
#include "registry.hpp"
#include "study.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

namespace oddsweep {
namespace {

constexpr double kTwoPi = 2 * std::numbers::pi;

class Oscillator final : public Model {
 public:
  Oscillator(double omega, double amplitude) : omega_(omega), amplitude_(amplitude) {}
  std::size_t state_size() const override { return 2; }
  void initial_state(std::span<double> y) const override {
    y[0] = amplitude_;
    y[1] = 0.0;
  }
  void rhs(double, std::span<const double> y, std::span<double> dydt) const override {
    dydt[0] = y[1];
    dydt[1] = -omega_ * omega_ * y[0];
  }
  void events(double, std::span<const double> y, std::span<double> g) const override {
    g[0] = y[0];
  }
  std::unique_ptr<Observer> observer() const override { return std::make_unique<Crossing>(); }

 private:
  struct Crossing final : Observer {
    double time = std::numeric_limits<double>::quiet_NaN();
    double speed = std::numeric_limits<double>::quiet_NaN();
    bool sample(double, std::span<const double>) override { return true; }
    void event(std::size_t, double t, std::span<const double> y) override {
      time = t;
      speed = std::abs(y[1]);
    }
    void finish(std::span<double> values) override {
      values[0] = time;
      values[1] = speed;
    }
  };
  double omega_, amplitude_;
};

ModelInfo oscillator_info() {
  ModelInfo info;
  info.name = "oscillator";
  info.summary = "harmonic oscillator released from rest at x = A";
  info.parameters = {{"omega", 1.0, "rad/s", 0.0, kInfinity, "angular frequency"},
                     {"A", 1.0, "m", 0.0, kInfinity, "initial displacement"}};
  info.observables = {{"quarter_period", "s", "first time x = 0"},
                      {"speed", "m/s", "|x'| when x first reaches 0"}};
  info.events = {{"crossing", -1, true, "x falls through 0"}};
  info.integrator.method = Method::arkode_erk;
  info.integrator.rtol = 1e-12;
  info.integrator.atol = 1e-14;
  info.integrator.t_end = 20.0;
  info.integrator.sample_dt = 1.0;
  info.create = [](const ParameterValues& p) {
    return std::make_unique<Oscillator>(p("omega"), p("A"));
  };
  return info;
}

class CalibrateTest : public ::testing::Test {
 protected:
  CalibrateTest() { registry_.add(oscillator_info()); }

  /// A study of the oscillator; `path` decides where a relative data file is looked for.
  Study parse(const std::string& body, const std::string& path = "fit.yaml") const {
    return parse_study_text("study: fit\nmodel: oscillator\n" + body, path, registry_);
  }
  const ModelInfo& oscillator() const { return registry_.find("oscillator"); }
  CalibrationResult fit(const Study& study, int threads = 1) const {
    return fit_calibration(study, oscillator(), threads);
  }

  /// Writes `text` to a file of this test's own folder and returns its path.
  std::string write_file(const std::string& name, const std::string& text) const {
    std::filesystem::create_directories(folder_);
    const std::string path = folder_ + "/" + name;
    std::ofstream(path, std::ios::binary) << text;
    return path;
  }

  ModelRegistry registry_;
  std::string folder_ = ::testing::TempDir() + "oddsweep_calibrate_" +
                        ::testing::UnitTest::GetInstance()->current_test_info()->name();
};

/// The (A, v, sigma) rows of the least-squares and absolute-loss problems.
struct Row {
  double amplitude, speed, sigma;
};
const Row kRows[] = {{1.0, 6.0, 1.0}, {2.0, 13.0, 1.0}, {3.0, 18.5, 0.5}};

std::string rows_csv() {
  std::string csv = "# speeds measured at three amplitudes\nA, observable, value, sigma\n";
  for (const Row& r : kRows) {
    csv += std::to_string(r.amplitude) + ", speed, " + std::to_string(r.speed) + ", " +
           std::to_string(r.sigma) + "\n";
  }
  return csv;
}

TEST_F(CalibrateTest, OneFrequencyFromAQuarterPeriod) {
  const CalibrationResult result =
      fit(parse("calibrate:\n  parameters:\n    omega: {bounds: [1, 20], start: 3}\n"
                "  targets: [{observable: quarter_period, value: 0.25}]\n"
                "  xtol_rel: 1e-10\n"));
  ASSERT_EQ(result.parameters.size(), 1u);
  const CalibratedValue& omega = result.parameters[0];
  EXPECT_EQ(omega.name, "omega");
  EXPECT_EQ(omega.units, "rad/s");
  EXPECT_EQ(omega.start, 3.0);
  EXPECT_EQ(omega.lower, 1.0);
  EXPECT_EQ(omega.upper, 20.0);
  EXPECT_NEAR(omega.value, kTwoPi, 1e-9 * kTwoPi);
  EXPECT_EQ(omega.at_bound, 0);
  EXPECT_EQ(result.algorithm, "NLOPT_LN_BOBYQA");
  EXPECT_TRUE(result.converged) << result.nlopt_result;
  EXPECT_FALSE(result.bound_active);
  EXPECT_TRUE(result.usable());
  EXPECT_EQ(result.message, "");
  EXPECT_LT(result.loss, 1e-20);
  ASSERT_EQ(result.targets.size(), 1u);
  EXPECT_NEAR(result.targets[0].value, 0.25, 1e-10);
  EXPECT_EQ(result.targets[0].residual, result.targets[0].value - 0.25);
  // Every evaluation is kept, and the fit is the best of them.
  EXPECT_EQ(result.history_loss.size(), static_cast<std::size_t>(result.evaluations));
  EXPECT_EQ(result.history_values.size(), result.history_loss.size());
  EXPECT_EQ(result.history_values.front(), std::vector<double>{3.0});  // the start, as given
  EXPECT_EQ(result.history_values.front(), std::vector<double>{3.0});
  EXPECT_EQ(*std::min_element(result.history_loss.begin(), result.history_loss.end()), result.loss);
  EXPECT_LT(result.evaluations, 60);
}

TEST_F(CalibrateTest, FrequencyAndAmplitudeWithEveryAlgorithm) {
  for (const std::string& algorithm : calibration_algorithms()) {
    const CalibrationResult result =
        fit(parse("calibrate:\n  parameters:\n    omega: {bounds: [1, 20], start: 4}\n"
                  "    A: {bounds: [0.1, 2], start: 1}\n"
                  "  targets:\n    - {observable: quarter_period, value: 0.25}\n"
                  "    - {observable: speed, value: 3}\n"
                  "  algorithm: " +
                  algorithm + "\n  xtol_rel: 1e-9\n  max_evaluations: 2000\n"));
    EXPECT_TRUE(result.converged) << algorithm << ": " << result.nlopt_result;
    EXPECT_EQ(result.algorithm, "NLOPT_" + algorithm);
    EXPECT_NEAR(result.parameters[0].value, kTwoPi, 1e-6 * kTwoPi) << algorithm;
    EXPECT_NEAR(result.parameters[1].value, 3 / kTwoPi, 1e-6) << algorithm;
    EXPECT_NEAR(result.targets[1].value, 3.0, 1e-5) << algorithm;
  }
}

TEST_F(CalibrateTest, ConstantBehindADerivedParameter) {
  // omega = 2 pi f: the fit moves the constant f and the derived omega follows.
  const CalibrationResult result =
      fit(parse("constants:\n  f: 0.5\nderived:\n  omega: \"2 * _pi * f\"\n"
                "calibrate:\n  parameters: {f: [0.1, 3]}\n"
                "  targets: [{observable: quarter_period, value: 0.25}]\n  xtol_rel: 1e-10\n"));
  EXPECT_EQ(result.parameters[0].units, "1");
  EXPECT_EQ(result.parameters[0].start, 0.5);
  EXPECT_NEAR(result.parameters[0].value, 1.0, 1e-9);
}

TEST_F(CalibrateTest, LeastSquaresOverADataFile) {
  write_file("speeds.csv", rows_csv());
  const Study study = parse(
      "calibrate:\n  parameters: {omega: [1, 20]}\n  data: speeds.csv\n"
      "  xtol_rel: 1e-12\n",
      folder_ + "/fit.yaml");
  double numerator = 0, denominator = 0;
  for (const Row& r : kRows) {
    numerator += r.amplitude * r.speed / (r.sigma * r.sigma);
    denominator += r.amplitude * r.amplitude / (r.sigma * r.sigma);
  }
  const double omega = numerator / denominator;  // 254/41 rad/s
  const CalibrationResult result = fit(study);
  // The residuals do not vanish, so the loss carries the observables' integration error
  // times 2|r| (~1e-11 here) and its minimum is located only to sqrt(1e-11 / curvature 41),
  // about 5e-7: the integrator's rtol, not xtol_rel, limits this fit.
  EXPECT_NEAR(result.parameters[0].value, omega, 1e-6 * omega);
  double loss = 0;
  ASSERT_EQ(result.targets.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    const Row& r = kRows[i];
    EXPECT_NEAR(result.targets[i].value, r.amplitude * omega, 1e-5);
    EXPECT_NEAR(result.targets[i].residual, (r.amplitude * omega - r.speed) / r.sigma, 1e-5);
    loss += std::pow((r.amplitude * omega - r.speed) / r.sigma, 2);
  }
  EXPECT_NEAR(result.loss, loss, 1e-10);  // quadratic at its minimum: second order
  // The conditions each row's run used.
  EXPECT_EQ(result.condition_names, std::vector<std::string>{"A"});
  ASSERT_EQ(result.conditions.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(result.conditions[i], std::vector<double>{kRows[i].amplitude});
  }
}

TEST_F(CalibrateTest, AbsoluteLossGivesTheWeightedMedian) {
  // |r_i| = w_i |omega - v_i/A_i| with w_i = A_i/sigma_i: v/A = 6, 6.5, 37/6 with weights 1,
  // 2, 6. The weight below 37/6 is 1 and above it 2, so the loss falls until 37/6 and rises
  // after: omega = 37/6, where the loss is 1 (37/6 - 6) + 2 (6.5 - 37/6) = 5/6.
  write_file("speeds.csv", rows_csv());
  const CalibrationResult result =
      fit(parse("calibrate:\n  parameters: {omega: {bounds: [1, 20], start: 5}}\n"
                "  data: speeds.csv\n  loss: absolute\n  algorithm: LN_NELDERMEAD\n"
                "  xtol_rel: 1e-12\n  max_evaluations: 1000\n",
                folder_ + "/fit.yaml"));
  EXPECT_TRUE(result.converged) << result.nlopt_result;
  EXPECT_NEAR(result.parameters[0].value, 37.0 / 6.0, 1e-9);
  EXPECT_NEAR(result.loss, 5.0 / 6.0, 1e-9);
  EXPECT_NEAR(result.targets[2].residual, 0.0, 1e-8);
}

TEST_F(CalibrateTest, TargetsSetTheSweptAxisAndTheFitIsApplied) {
  // A is swept, so every target sets it; omega is fitted to speed = A omega = 2 pi A.
  const Study study = parse(
      "parameters:\n  omega: 3\nsweep:\n  A: [1, 2, 3]\n"
      "calibrate:\n  parameters: {omega: [1, 20]}\n  targets:\n"
      "    - {observable: speed, value: 6.283185307179586, at: {A: 1}}\n"
      "    - {observable: speed, value: 12.566370614359172, at: {A: 2}}\n"
      "  xtol_rel: 1e-12\n  apply: true\n");
  CalibrationResult result = fit(study);
  EXPECT_NEAR(result.parameters[0].value, kTwoPi, 1e-9 * kTwoPi);
  EXPECT_EQ(result.parameters[0].start, 3.0);  // its fixed value
  EXPECT_EQ(result.condition_names, std::vector<std::string>{"A"});
  EXPECT_EQ(result.conditions, (std::vector<std::vector<double>>{{1.0}, {2.0}}));
  EXPECT_FALSE(result.applied);

  // The fitted value replaces the fixed one; every job of the sweep resolves to it.
  const Study applied = apply_calibration(study, result);
  EXPECT_TRUE(result.applied);
  EXPECT_EQ(applied.parameters,
            (std::vector<std::pair<std::string, double>>{{"omega", result.parameters[0].value}}));
  const Plan plan(applied, oscillator());
  ParameterResolver resolver(applied, oscillator());
  for (std::uint64_t job = 0; job < plan.job_count(); ++job) {
    const std::vector<double> values = resolver.resolve(plan.axis_values(job));
    EXPECT_EQ(values[0], result.parameters[0].value);
    EXPECT_EQ(values[1], plan.axis_values(job)[0]);
  }
}

TEST_F(CalibrateTest, ApplyAddsAFixedParameterAndSetsAConstant) {
  // quarter_period = 1/(4 f) = 0.25 s gives f = 1 Hz; speed = 2 pi f A = 3 m/s then A = 3/(2 pi).
  const Study study = parse(
      "constants:\n  f: 0.5\nderived:\n  omega: \"2 * _pi * f\"\n"
      "calibrate:\n  parameters: {f: [0.1, 3], A: [0.1, 5]}\n  targets:\n"
      "    - {observable: quarter_period, value: 0.25}\n"
      "    - {observable: speed, value: 3}\n"
      "  xtol_rel: 1e-12\n  apply: true\n");
  CalibrationResult result = fit(study);
  ASSERT_TRUE(result.usable()) << result.message;
  const double f = result.parameters[0].value, amplitude = result.parameters[1].value;
  EXPECT_NEAR(f, 1.0, 1e-9);
  EXPECT_NEAR(amplitude, 3 / kTwoPi, 1e-9);
  EXPECT_TRUE(result.condition_names.empty());
  const Study applied = apply_calibration(study, result);
  EXPECT_EQ(applied.constants, (std::vector<std::pair<std::string, double>>{{"f", f}}));
  EXPECT_EQ(applied.parameters, (std::vector<std::pair<std::string, double>>{{"A", amplitude}}));
  EXPECT_EQ(applied.text, study.text);  // the study as written stays the record
  EXPECT_EQ(applied.sha256, study.sha256);
}

TEST_F(CalibrateTest, ConditionsRecordTheValueOfEveryRun) {
  // The first target runs at A = 2, the second at the model's default A = 1.
  const CalibrationResult result =
      fit(parse("calibrate:\n  parameters: {omega: [1, 20]}\n  targets:\n"
                "    - {observable: speed, value: 12.566370614359172, at: {A: 2}}\n"
                "    - {observable: quarter_period, value: 0.25}\n  xtol_rel: 1e-12\n"));
  EXPECT_NEAR(result.parameters[0].value, kTwoPi, 1e-9 * kTwoPi);
  EXPECT_EQ(result.condition_names, std::vector<std::string>{"A"});
  EXPECT_EQ(result.conditions, (std::vector<std::vector<double>>{{2.0}, {1.0}}));
  EXPECT_NEAR(result.targets[0].value, 4 * std::numbers::pi, 1e-8);
}

TEST_F(CalibrateTest, TheFitIsBitIdenticalOnRerunsAndThreadCounts) {
  // Twelve targets at six amplitudes, so that the threads share every evaluation.
  std::string csv = "A, observable, value\n";
  for (int k = 1; k <= 6; ++k) {
    csv += std::to_string(0.5 * k) + ", speed, " + std::to_string(0.5 * k * 5.0 + 0.01 * k * k) +
           "\n" + std::to_string(0.5 * k) + ", quarter_period, 0.3\n";
  }
  write_file("targets.csv", csv);
  const Study study = parse(
      "calibrate:\n  parameters: {omega: [1, 20]}\n"
      "  data: targets.csv\n",
      folder_ + "/fit.yaml");
  ASSERT_EQ(study.calibration->targets.size(), 12u);
  const CalibrationResult reference = fit(study, 1);
  for (int threads : {1, 2, 3, 4}) {
    // Every run shared among the threads, however short (parallel_run_seconds = 0).
    const CalibrationResult again = fit_calibration(study, oscillator(), threads, 0.0);
    EXPECT_EQ(again.evaluations, reference.evaluations) << threads;
    EXPECT_EQ(again.history_values, reference.history_values) << threads;
    EXPECT_EQ(again.history_loss, reference.history_loss) << threads;
    EXPECT_EQ(again.loss, reference.loss) << threads;
    EXPECT_EQ(again.parameters[0].value, reference.parameters[0].value) << threads;
    for (std::size_t i = 0; i < again.targets.size(); ++i) {
      EXPECT_EQ(again.targets[i].value, reference.targets[i].value) << threads;
    }
  }
  EXPECT_TRUE(reference.converged);
  EXPECT_GT(reference.loss, 0.0);  // the targets disagree: a least-squares compromise
}

TEST_F(CalibrateTest, AFitOnItsBoundIsFlaggedAndNotApplied) {
  // omega = 2 pi lies above the bounds [1, 5]: the fit ends on the upper bound.
  const Study study = parse(
      "calibrate:\n  parameters: {omega: [1, 5]}\n"
      "  targets: [{observable: quarter_period, value: 0.25}]\n"
      "  apply: true\n");
  CalibrationResult result = fit(study);
  EXPECT_EQ(result.parameters[0].value, 5.0);
  EXPECT_EQ(result.parameters[0].at_bound, 1);
  EXPECT_TRUE(result.bound_active);
  EXPECT_TRUE(result.converged);
  EXPECT_FALSE(result.usable());
  EXPECT_EQ(result.message,
            "omega = 5 is on its upper bound 5: the best fit may lie beyond it (widen "
            "calibrate.parameters.omega.bounds, or check the targets)");
  try {
    apply_calibration(study, result);
    FAIL() << "expected a SearchError";
  } catch (const SearchError& e) {
    EXPECT_EQ(std::string(e.what()), "calibration of study 'fit' not applied (apply: true): " +
                                         result.message + "; the sweep was not run");
  }
  EXPECT_FALSE(result.applied);
}

TEST_F(CalibrateTest, AFitOutOfEvaluationsIsNotConverged) {
  CalibrationResult result =
      fit(parse("calibrate:\n  parameters: {omega: {bounds: [1, 20], start: 2}}\n"
                "  targets: [{observable: quarter_period, value: 0.25}]\n"
                "  max_evaluations: 3\n"));
  EXPECT_EQ(result.evaluations, 3);
  EXPECT_EQ(result.nlopt_result, "NLOPT_MAXEVAL_REACHED");
  EXPECT_FALSE(result.converged);
  EXPECT_FALSE(result.usable());
  EXPECT_EQ(result.message,
            "not converged: NLopt stopped with NLOPT_MAXEVAL_REACHED after 3 evaluations "
            "(raise calibrate.max_evaluations or loosen xtol_rel/ftol_abs)");
  EXPECT_THROW(apply_calibration(parse("sweep:\n  A: [1]\n"), result), SearchError);
}

TEST_F(CalibrateTest, ARunThatFailsStopsTheFitWithItsReason) {
  const auto failure = [&](const std::string& body) -> std::string {
    try {
      fit(parse(body));
    } catch (const SearchError& e) {
      return e.what();
    }
    return "no SearchError";
  };
  // t_end = 0.2 s ends the first run (omega = 1, quarter period 1.57 s) before the event.
  EXPECT_EQ(failure("integrator:\n  t_end: 0.2\n  sample_dt: 0.1\n"
                    "calibrate:\n  parameters: {omega: [0.5, 20]}\n"
                    "  targets: [{observable: quarter_period, value: 0.25}]\n"),
            "calibration: target quarter_period = 0.25 (study line 8, column 13) at omega = 1: "
            "the observable is nan (the model leaves it undefined there; narrow the bounds)");
  // A trial value the model refuses names the parameter (here through a derived one); the
  // study's own value f = 3 is valid, the start f = 1 is not.
  EXPECT_EQ(failure("constants:\n  f: 3\nderived:\n  omega: \"f - 2\"\n"
                    "calibrate:\n  parameters: {f: {bounds: [0, 3], start: 1}}\n"
                    "  targets: [{observable: quarter_period, value: 0.25}]\n"),
            "calibration: target quarter_period = 0.25 (study line 9, column 13) at f = 1: "
            "parameter omega = -1 is outside the bounds [0, inf) (derived: omega = f - 2)");
}

}  // namespace
}  // namespace oddsweep
