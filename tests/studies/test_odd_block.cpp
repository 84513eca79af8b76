// The odd block against its theory (docs/physics/odd-block.md; studies/odd_block.cpp):
//   - the force law of Eq. (1) and its saturation, the analytic Jacobian (finite differences);
//   - linear theory: the closed-form leading root of I s^2 + Gamma s + kappa - i kappa_a equals
//     the engine's leading mode of the linearisation, and the simulated linear motion decays
//     or grows at that rate;
//   - the threshold xi_c = 1 (growth-rate criterion through the real config), the observable
//     criterion within 1e-2 with its finite-time bias predicted, threshold curves over Q and in
//     physical units (kappa_a,c = Gamma sqrt(kappa/I));
//   - the limit cycle of Eq. (3) for xi >= 1.1 whatever the initial perturbation, rest for
//     xi <= 0.9, and the mirror symmetry kappa_a -> -kappa_a.
#include "integrate.hpp"
#include "model_run.hpp"
#include "odd_block.hpp"
#include "plan.hpp"
#include "search.hpp"
#include "study.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

namespace oddsweep::studies {
namespace {

using test_support::all_models;
using test_support::config_path;
using test_support::Overrides;
using test_support::read_text;
using test_support::threshold_of;

const ModelInfo& block_info() {
  static const ModelInfo info = odd_block_info();
  return info;
}

/// The calibrated defaults with some parameters replaced.
ParameterValues parameters(const Overrides& overrides) {
  return test_support::with_overrides(block_info(), overrides);
}

double default_value(const std::string& name) {
  return block_info()
      .parameters[static_cast<std::size_t>(block_info().parameter_index(name))]
      .default_value;
}

/// kappa_a for a drive ratio xi at the calibrated kappa, I and Gamma.
double kappa_a_of(double xi) {
  return xi * default_value("Gamma") * std::sqrt(default_value("kappa") / default_value("I"));
}

double z_lim() {
  return default_value("tau_max") / default_value("Gamma") *
         std::sqrt(default_value("I") / default_value("kappa"));
}

double omega_0() { return std::sqrt(default_value("kappa") / default_value("I")); }

/// Runs the block with the model's integrator defaults (or `settings`); it must succeed.
struct Simulation : test_support::ModelRun<OddBlock> {
  explicit Simulation(const Overrides& overrides,
                      const IntegratorSettings& settings = block_info().integrator)
      : ModelRun(block_info(), overrides, settings) {
    EXPECT_EQ(result().status, JobStatus::ok) << result().message;
  }
};

// ---- parameters and force law ---------------------------------------------------------------

TEST(OddBlock, DefaultsAreTheCalibratedHardware) {
  EXPECT_EQ(default_value("kappa"), 48e-3);
  EXPECT_EQ(default_value("tau_max"), 12e-3);
  EXPECT_DOUBLE_EQ(default_value("I"), 0.2 * 0.075 * 0.075);
  EXPECT_DOUBLE_EQ(default_value("Gamma"), std::sqrt(default_value("I") * 48e-3) / 2.6);
  EXPECT_NEAR(z_lim(), 0.65, 1e-12);  // 12e-3 * 2.6 / 48e-3: Q tau_max / kappa
  EXPECT_NEAR(OddBlock(parameters({})).limit_cycle_radius(), z_lim(), 1e-15);
  EXPECT_NEAR(OddBlock(parameters({})).natural_frequency(), omega_0(), 1e-15);
  EXPECT_TRUE(all_models().contains("odd_block"));
}

TEST(OddBlock, MotorTorqueIsOddStiffnessTimesTheOtherAngleUntilItSaturates) {
  const double kappa_a = 0.02;
  const OddBlock block(parameters({{"kappa_a", kappa_a}}));
  // Eq. (1): tau_1 = -kappa_a dtheta2, tau_2 = +kappa_a dtheta1.
  const std::complex<double> z{0.1, -0.2};
  const std::complex<double> f = block.motor_torque(z);
  EXPECT_DOUBLE_EQ(f.real(), -kappa_a * z.imag());
  EXPECT_DOUBLE_EQ(f.imag(), kappa_a * z.real());
  // Saturated: |f| = tau_max, still at +90 degrees to z for kappa_a > 0.
  const std::complex<double> far{1.0, 2.0};
  EXPECT_TRUE(block.saturated(far));
  EXPECT_NEAR(std::abs(block.motor_torque(far)), 12e-3, 1e-16);
  EXPECT_NEAR(std::arg(block.motor_torque(far) / far), std::numbers::pi / 2, 1e-15);
  const OddBlock mirrored(parameters({{"kappa_a", -kappa_a}}));
  EXPECT_NEAR(std::arg(mirrored.motor_torque(far) / far), -std::numbers::pi / 2, 1e-15);
  // Continuous where the motor saturates, |z| = tau_max / kappa_a.
  const std::complex<double> edge = std::polar(12e-3 / kappa_a, 0.7);
  const std::complex<double> inside = edge * (1 - 1e-12), outside = edge * (1 + 1e-12);
  EXPECT_FALSE(block.saturated(inside));
  EXPECT_TRUE(block.saturated(outside));
  EXPECT_NEAR(std::abs(block.motor_torque(inside) - block.motor_torque(outside)), 0.0, 1e-13);
}

TEST(OddBlock, AnalyticJacobianEqualsFiniteDifferences) {
  for (const double kappa_a : {0.02, -0.02, 0.0}) {
    const OddBlock block(parameters({{"kappa_a", kappa_a}, {"Gamma", 3e-3}}));
    // Linear (|z| < 0.6) and saturated (|z| > 0.6) states in every quadrant.
    const std::vector<std::vector<double>> states = {{0.1, -0.2, 0.3, 0.4},
                                                     {-0.05, 0.01, -1.0, 2.0},
                                                     {0.9, 0.4, -0.3, 0.1},
                                                     {-1.2, -2.0, 0.5, -0.7},
                                                     {0.3, -1.5, 0.0, 0.0}};
    for (const auto& y : states) {
      Eigen::MatrixXd jac(4, 4);
      block.dense_jacobian(0.0, y, jac);
      for (int c = 0; c < 4; ++c) {
        const double h = 1e-6;
        std::vector<double> up = y, down = y, f_up(4), f_down(4);
        up[static_cast<std::size_t>(c)] += h;
        down[static_cast<std::size_t>(c)] -= h;
        block.rhs(0.0, up, f_up);
        block.rhs(0.0, down, f_down);
        for (int r = 0; r < 4; ++r) {
          const auto row = static_cast<std::size_t>(r);
          const double fd = (f_up[row] - f_down[row]) / (2 * h);
          EXPECT_NEAR(jac(r, c), fd, 1e-6 * (1 + std::abs(fd)))
              << "kappa_a " << kappa_a << " state " << y[0] << "," << y[1] << " entry " << r << ","
              << c;
        }
      }
    }
  }
}

// ---- linear theory ----------------------------------------------------------------------------

TEST(OddBlock, ClosedFormGrowthRateIsTheLeadingModeOfTheLinearisation) {
  for (const double xi : {-2.0, -1.0, -0.3, 0.0, 0.5, 0.9, 1.0, 1.1, 2.0}) {
    for (const double q : {0.8, 2.6, 10.0}) {
      const double gamma = std::sqrt(default_value("I") * default_value("kappa")) / q;
      const double kappa_a = xi * gamma * omega_0();
      const OddBlock block(parameters({{"kappa_a", kappa_a}, {"Gamma", gamma}}));
      const LeadingMode mode = leading_mode(*block.linearisation());
      const std::complex<double> s = block.leading_root();
      // s solves I s^2 + Gamma s + kappa - i kappa_a = 0 ...
      const std::complex<double> residual = default_value("I") * s * s + gamma * s +
                                            default_value("kappa") -
                                            std::complex<double>(0, kappa_a);
      EXPECT_LT(std::abs(residual), 1e-15);
      // ... and leads the 4 x 4 Jacobian's spectrum.
      EXPECT_NEAR(mode.growth_rate, s.real(), 1e-12) << "xi " << xi << " Q " << q;
      EXPECT_NEAR(mode.frequency, std::abs(s.imag()), 1e-12);
      EXPECT_TRUE(mode.complex_pair);
      EXPECT_EQ(mode.excluded, 0);
      EXPECT_GE(s.real(), block.trailing_root().real());
      // Re s_+ = -Gamma/(2I) (1 - |xi|) to first order in 1/Q; exactly 0 at |xi| = 1.
      if (std::abs(xi) == 1.0) {
        EXPECT_NEAR(s.real(), 0.0, 1e-12);
      }
      EXPECT_EQ(s.real() > 1e-12, std::abs(xi) > 1.0);
    }
  }
}

TEST(OddBlock, DecayBelowThresholdAtTheLinearRate) {
  // Several perturbations, each a mixture of the two modes s_+ and s_- of z.
  const Overrides perturbations[] = {{{"z0", 0.05}},
                                     {{"z0", 0.2}, {"z0_angle", 2.0}, {"v0", 0.3}},
                                     {{"z0", 0.0}, {"v0", 0.5}, {"v0_angle", -1.0}}};
  for (const double xi : {0.0, 0.1, 0.3, 0.6, 0.9}) {
    for (const auto& perturbation : perturbations) {
      Overrides overrides = perturbation;
      overrides.emplace_back("kappa_a", kappa_a_of(xi));
      const Simulation run(overrides);
      const double rate = run["linear_growth_rate"];
      EXPECT_LT(rate, 0);
      EXPECT_EQ(run["regime"], 0) << "xi " << xi;
      EXPECT_EQ(run["rotation_sense"], 0);
      EXPECT_TRUE(std::isnan(run["frequency"]));
      EXPECT_LT(run["amplitude"], 1e-6) << "xi " << xi;  // from |z(0)|, |z'(0)|/omega_0 ~ 0.1
      EXPECT_NEAR(run["fitted_growth_rate"], rate, 0.01 * std::abs(rate)) << "xi " << xi;
      EXPECT_NEAR(run["fitted_frequency"], run["linear_frequency"], 0.01 * run["linear_frequency"]);
    }
  }
}

TEST(OddBlock, GrowthAboveThresholdAtTheLinearRateUntilTheMotorSaturates) {
  for (const double xi : {1.1, 1.5, 2.0}) {
    const Simulation run({{"kappa_a", kappa_a_of(xi)}, {"z0", 1e-3}});
    const double rate = run["linear_growth_rate"];
    EXPECT_GT(rate, 0);
    EXPECT_NEAR(run["fitted_growth_rate"], rate, 0.01 * rate) << "xi " << xi;
  }
}

// ---- the limit cycle ----------------------------------------------------------------------------

TEST(OddBlock, EveryPerturbationEndsOnTheSaturatedCycleAtTheNaturalFrequency) {
  const Overrides perturbations[] = {
      {{"z0", 1e-3}},                                  // tiny kick
      {{"z0", 0.05}, {"z0_angle", 1.0}},               // the study's kick
      {{"z0", 0.3}, {"v0", 2.0}, {"v0_angle", -2.0}},  // against the sense
      {{"z0", 1.5}, {"z0_angle", 2.5}},                // outside the cycle
      {{"z0", 0.0}, {"v0", 0.5}, {"v0_angle", 0.4}},   // a push from rest
      {{"z0", 0.65}, {"v0", 0.65 * 6.531972647421808}, {"v0_angle", -std::numbers::pi / 2}},
  };
  for (const double xi : {1.1, 1.3, 2.0}) {
    for (const auto& perturbation : perturbations) {
      Overrides overrides = perturbation;
      overrides.emplace_back("kappa_a", kappa_a_of(xi));
      const Simulation run(overrides);
      EXPECT_NEAR(run["amplitude"], z_lim(), 0.005 * z_lim()) << "xi " << xi;
      EXPECT_NEAR(run["frequency"], omega_0(), 0.005 * omega_0()) << "xi " << xi;
      EXPECT_EQ(run["rotation_sense"], 1);
      EXPECT_EQ(run["regime"], 1) << "xi " << xi;
    }
  }
}

TEST(OddBlock, BothExplicitMethodsCopeWithTheSaturationKink) {
  // At xi = 1.1 the motion crosses |kappa_a z| = tau_max, where f has a kink, many times while
  // it settles; Dormand-Prince and Adams must both end on the same cycle.
  IntegratorSettings settings = block_info().integrator;
  const Overrides overrides = {{"kappa_a", kappa_a_of(1.1)}, {"z0", 0.5}, {"v0", 1.0}};
  const Simulation erk(overrides, settings);
  settings.method = Method::cvode_adams;
  const Simulation adams(overrides, settings);
  for (const char* name : {"amplitude", "frequency"}) {
    EXPECT_NEAR(adams[name], erk[name], 1e-7 * erk[name]) << name;
  }
  EXPECT_NEAR(erk["amplitude"], z_lim(), 1e-8 * z_lim());
  EXPECT_EQ(adams["regime"], 1);
  // Error-test failures stay a small fraction of the steps.
  EXPECT_LT(erk.result().stats.error_test_failures, erk.result().stats.steps / 10);
}

TEST(OddBlock, MirrorKappaAFlipsTheSenseAndKeepsTheAmplitude) {
  for (const double xi : {0.5, 1.2, 2.0}) {
    // z -> conj(z) maps a solution for kappa_a onto one for -kappa_a exactly.
    const Simulation forward(
        {{"kappa_a", kappa_a_of(xi)}, {"z0_angle", 0.3}, {"v0", 0.1}, {"v0_angle", 1.0}});
    const Simulation mirrored(
        {{"kappa_a", -kappa_a_of(xi)}, {"z0_angle", -0.3}, {"v0", 0.1}, {"v0_angle", -1.0}});
    EXPECT_NEAR(mirrored["amplitude"], forward["amplitude"], 1e-9 * z_lim());
    EXPECT_EQ(mirrored["rotation_sense"], -forward["rotation_sense"]);
    EXPECT_EQ(mirrored["regime"], forward["regime"]);
    EXPECT_EQ(mirrored["linear_growth_rate"], forward["linear_growth_rate"]);
    EXPECT_NEAR(mirrored["fitted_growth_rate"], forward["fitted_growth_rate"],
                1e-6 * std::abs(forward["linear_growth_rate"]));
    if (xi > 1) {
      EXPECT_EQ(forward["rotation_sense"], 1);
      EXPECT_NEAR(mirrored["frequency"], forward["frequency"], 1e-9 * omega_0());
    }
    // The same perturbation for both signs: the same cycle, opposite senses.
    const Simulation unmirrored(
        {{"kappa_a", -kappa_a_of(xi)}, {"z0_angle", 0.3}, {"v0", 0.1}, {"v0_angle", 1.0}});
    EXPECT_NEAR(unmirrored["amplitude"], forward["amplitude"], xi > 1 ? 0.005 * z_lim() : 1e-6);
    EXPECT_EQ(unmirrored["rotation_sense"], -forward["rotation_sense"]);
  }
}

TEST(OddBlock, TheStudyShowsTheBifurcationInXi) {
  // Every fifth job of configs/hopf_xi.yaml (xi in steps of 0.025), resolved as `oddsweep run`
  // resolves them.
  const ModelRegistry models = all_models();
  const Study study = parse_study(config_path("hopf_xi.yaml"), models);
  const ModelInfo& info = models.find(study.model);
  const Plan plan(study, info);
  ASSERT_EQ(plan.job_count(), 401u);
  ParameterResolver resolver(study, info);
  Integrator integrator(study.integrator);
  int above = 0, below = 0;
  for (std::uint64_t job = 0; job < plan.job_count(); job += 5) {
    const double xi = plan.axis_values(job)[0];
    const OddBlock block(ParameterValues(info.parameters, resolver.resolve(plan.axis_values(job))));
    const RunResult run = integrator.run(block, info, false);
    ASSERT_EQ(run.status, JobStatus::ok) << run.message;
    const auto value = [&](const char* name) {
      return run.observables[static_cast<std::size_t>(info.observable_index(name))];
    };
    if (xi >= 1.1 - 1e-12) {
      ++above;
      EXPECT_NEAR(value("amplitude"), z_lim(), 0.005 * z_lim()) << "xi " << xi;
      EXPECT_NEAR(value("frequency"), omega_0(), 0.005 * omega_0()) << "xi " << xi;
      EXPECT_EQ(value("rotation_sense"), 1) << "xi " << xi;
      EXPECT_EQ(value("regime"), 1) << "xi " << xi;
    } else if (xi <= 0.9 + 1e-12) {
      ++below;
      EXPECT_EQ(value("regime"), 0) << "xi " << xi;
      EXPECT_LT(value("amplitude"), 1e-3 * 0.05) << "xi " << xi;
      const double rate = value("linear_growth_rate");
      EXPECT_NEAR(value("fitted_growth_rate"), rate, 0.01 * std::abs(rate)) << "xi " << xi;
    }
  }
  EXPECT_EQ(above, 37);  // 1.1, 1.125, ..., 2
  EXPECT_EQ(below, 37);  // 0, 0.025, ..., 0.9
  ASSERT_TRUE(study.record.has_value());
  EXPECT_EQ(plan.axis_values(study.record->jobs[0])[0], 0.8);
  EXPECT_EQ(plan.axis_values(study.record->jobs[1])[0], 1.2);
}

// ---- thresholds ---------------------------------------------------------------------------------

TEST(OddBlock, GrowthRateThresholdOfTheStudyIsXiOne) {
  const Study study = parse_study(config_path("hopf_xi.yaml"), all_models());
  const ThresholdResult result = threshold_of(study, 2);
  ASSERT_EQ(result.points.size(), 1u);
  EXPECT_TRUE(result.curve_axes.empty());
  const ThresholdPoint& point = result.points.front();
  ASSERT_TRUE(point.found) << point.message;
  EXPECT_NEAR(point.value, 1.0, 1e-8);
  EXPECT_LE(point.bracket_lower, point.value);
  EXPECT_GE(point.bracket_upper, point.value);
  EXPECT_TRUE(point.hopf);
  EXPECT_NEAR(point.frequency, omega_0(), 1e-8 * omega_0());
  EXPECT_NEAR(point.period, 2 * std::numbers::pi / omega_0(), 1e-8);
  // dRe(s_+)/dxi at xi = 1: (2 I s + Gamma) ds = i dkappa_a at s = i omega_0, and
  // dkappa_a/dxi = Gamma omega_0, so the speed is
  // 2 I Gamma omega_0^2 / (Gamma^2 + 4 I^2 omega_0^2).
  const double inertia = default_value("I"), gamma = default_value("Gamma");
  const double speed = 2 * inertia * gamma * omega_0() * omega_0() /
                       (gamma * gamma + 4 * inertia * inertia * omega_0() * omega_0());
  EXPECT_NEAR(point.crossing_speed, speed, 1e-6 * speed);
  EXPECT_EQ(result.algorithm, "NLOPT_LN_COBYLA");
  // The motor law is linear up to saturation (|kappa_a z| < tau_max, a disc of radius 0.65 rad
  // at xi = 1), so the rhs has no quadratic or cubic terms at rest: l1 = 0 exactly, a
  // degenerate Hopf point (the cycle is born at the finite radius tau_max/Gamma sqrt(I/kappa),
  // not as sqrt(mu)), and no amplitude law is predicted.
  EXPECT_EQ(point.criticality, Criticality::degenerate) << point.message;
  EXPECT_EQ(point.lyapunov_coefficient, 0.0);
  EXPECT_TRUE(std::isnan(point.radius_squared_slope));
}

TEST(OddBlock, ObservableThresholdAgreesWithItsFiniteTimeBias) {
  // The same study, located by the simulated amplitude crossing the initial kick z0 = 0.05:
  // "neither grew nor decayed by t_end".
  std::string text = read_text(config_path("hopf_xi.yaml"));
  const std::string growth = "criterion: growth_rate";
  text.replace(text.find(growth), growth.size(),
               "criterion: observable\n  observable: amplitude\n  level: 0.05");
  const Study study = parse_study_text(text, "hopf_xi_observable.yaml", all_models());
  const ThresholdResult result = threshold_of(study, 2);
  const ThresholdPoint& point = result.points.front();
  ASSERT_TRUE(point.found) << point.message;
  EXPECT_NEAR(point.value, 1.0, 1e-2);
  // The bias: z(0) = z0 from rest splits into the modes s_+ and s_-; the leading one starts
  // at |c_+| = |s_-| z0 / |s_+ - s_-| < z0 and needs Re(s_+) t = ln(z0/|c_+|) to be back at z0
  // at the middle t of the late window. With Re(s_+) ~ speed (xi - 1):
  const OddBlock critical(parameters({{"kappa_a", kappa_a_of(1.0)}}));
  const std::complex<double> sp = critical.leading_root(), sm = critical.trailing_root();
  const double share = std::abs(sm) / std::abs(sp - sm);
  const double t_mid = study.integrator.t_end - 2.5 * 2 * std::numbers::pi / omega_0();
  const double inertia = default_value("I"), gamma = default_value("Gamma");
  const double speed = 2 * inertia * gamma * omega_0() * omega_0() /
                       (gamma * gamma + 4 * inertia * inertia * omega_0() * omega_0());
  const double predicted_bias = std::log(1 / share) / (speed * t_mid);
  EXPECT_NEAR(point.value - 1, predicted_bias, 0.05 * predicted_bias);
  EXPECT_NE(result.note.find("critical slowing down"), std::string::npos);
  EXPECT_TRUE(std::isnan(point.crossing_speed));
  // Simulations reuse each thread's integrator: the answer is the same on one thread.
  const ThresholdPoint serial = threshold_of(study, 1).points.front();
  EXPECT_EQ(serial.value, point.value);
  EXPECT_EQ(serial.criterion, point.criterion);
  EXPECT_EQ(serial.evaluations, point.evaluations);
}

TEST(OddBlock, ThresholdCurveOverQStaysAtXiOne) {
  const Study study = parse_study(config_path("hopf_xi_curve.yaml"), all_models());
  const ThresholdResult result = threshold_of(study, 2);
  ASSERT_EQ(result.curve_axes.size(), 1u);
  EXPECT_EQ(result.curve_axes[0].name, "Q");
  ASSERT_EQ(result.points.size(), result.curve_axes[0].values.size());
  for (std::size_t i = 0; i < result.points.size(); ++i) {
    const ThresholdPoint& point = result.points[i];
    ASSERT_TRUE(point.found) << point.message;
    EXPECT_EQ(point.axis_values, std::vector<double>{result.curve_axes[0].values[i]});
    EXPECT_NEAR(point.value, 1.0, 1e-8) << "Q " << point.axis_values[0];
    EXPECT_TRUE(point.hopf);
    EXPECT_NEAR(point.frequency, omega_0(), 1e-7 * omega_0());
  }
  // The same curve on one thread, bit for bit.
  const ThresholdResult serial = threshold_of(study, 1);
  for (std::size_t i = 0; i < result.points.size(); ++i) {
    EXPECT_EQ(serial.points[i].value, result.points[i].value);
    EXPECT_EQ(serial.points[i].crossing_speed, result.points[i].crossing_speed);
  }
}

TEST(OddBlock, CriticalOddStiffnessInPhysicalUnits) {
  const Study study = parse_study(config_path("hopf_kappa_a.yaml"), all_models());
  const ThresholdResult result = threshold_of(study, 2);
  ASSERT_EQ(result.curve_axes.size(), 2u);
  ASSERT_EQ(result.points.size(), 9u);
  const double kappa = 48e-3;
  for (std::size_t i = 0; i < 9; ++i) {
    const ThresholdPoint& point = result.points[i];
    ASSERT_TRUE(point.found) << point.message;
    // Row-major over (Gamma, I).
    const double gamma = result.curve_axes[0].values[i / 3];
    const double inertia = result.curve_axes[1].values[i % 3];
    EXPECT_EQ(point.axis_values, (std::vector<double>{gamma, inertia}));
    const double critical = gamma * std::sqrt(kappa / inertia);
    EXPECT_NEAR(point.value, critical, 1e-9 * critical);
    EXPECT_NEAR(point.frequency, std::sqrt(kappa / inertia), 1e-7 * std::sqrt(kappa / inertia));
  }
}

}  // namespace
}  // namespace oddsweep::studies
