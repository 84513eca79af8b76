// The shear-box model of the rebound against its theory (docs/physics/shear-box.md;
// studies/shear_box.cpp):
//   - the force law of Eq. (M20) and its analytic Jacobian (finite differences);
//   - the integration with its terminal event against the closed form (contact time and both
//     momentum ratios), with every integrator: the root of g = y at the contact itself, t = 0,
//     is never reported;
//   - the ratios depend on theta and Sigma only (w, M, p_y,in change nothing to 1e-10);
//     p_y,out/p_y,in = Sigma and p_x,out = 0 at kappa_a = 0; p_y even and p_x odd in kappa_a;
//   - the small-theta expansion (and the paper's leading order, which holds for p_y only);
//   - the handedness: theta = -arctan(8 pi kappa_a/(N kappa)), so p_x,out has the sign of
//     kappa_a, as the lattice's (configs/rebound_momenta.yaml);
//   - a run too short for the contact fails with a message;
//   - configs/rebound_box.yaml: its known answers, job by job;
//   - calibration through the engine: Sigma and kappa_a fitted to a rebound, known from the
//     closed form.
#include "calibrate.hpp"
#include "error.hpp"
#include "integrate.hpp"
#include "model_run.hpp"
#include "plan.hpp"
#include "shear_box.hpp"
#include "study.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

namespace oddsweep::studies {
namespace {

using test_support::ModelRun;
using test_support::Overrides;
constexpr double kPi = std::numbers::pi;

const ModelInfo& box_info() {
  static const ModelInfo info = shear_box_info();
  return info;
}

ParameterValues parameters(const Overrides& overrides) {
  return test_support::with_overrides(box_info(), overrides);
}

/// One contact, integrated with the model's defaults (or `settings`).
struct Contact : ModelRun<ShearBox> {
  explicit Contact(const Overrides& overrides,
                   const IntegratorSettings& settings = box_info().integrator)
      : ModelRun(box_info(), overrides, settings) {}
  const ShearBox& box() const { return model(); }
};

/// kappa_a for a given theta = -arctan(8 pi kappa_a / (N kappa)) at the default kappa and N.
double kappa_a_of(double theta) { return -std::tan(theta) * 12 * 20e-3 / (8 * kPi); }

const std::vector<double> kOddStiffnesses = {-1.0, -0.022, -0.01, -1e-3, 0.0,
                                             1e-4, 2e-3,   0.015, 0.022, 1.0};

// ---- parameters and force law ----------------------------------------------------------------

TEST(ShearBox, DefaultsAreTheRingOfTheMethods) {
  const ShearBox box(parameters({}));
  EXPECT_EQ(parameters({})("kappa"), 20e-3);
  EXPECT_EQ(parameters({})("N"), 12.0);
  EXPECT_EQ(parameters({})("Sigma"), 0.42);
  EXPECT_EQ(box.theta(), 0.0);
  EXPECT_DOUBLE_EQ(box.incoming_speed(), 0.42 * 0.18);  // Sigma p_y,in / M, M = 12 x 0.2 kg
  const ShearBox odd(parameters({{"kappa_a", 22e-3}}));
  EXPECT_DOUBLE_EQ(odd.theta(), -std::atan(8 * kPi * 1.1 / 12));
  EXPECT_NEAR(odd.theta(), -1.161278, 1e-6);
}

TEST(ShearBox, ForceIsMinusWSquaredTimesTheRotatedPosition) {
  const double theta = 0.7, w = 3.0;
  const ShearBox box(parameters({{"kappa_a", kappa_a_of(theta)}, {"w", w}}));
  const std::vector<double> y = {0.01, -0.02, 0.3, -0.4};
  std::vector<double> dydt(4);
  box.rhs(0.0, y, dydt);
  EXPECT_EQ(dydt[0], 0.3);
  EXPECT_EQ(dydt[1], -0.4);
  EXPECT_NEAR(dydt[2], -w * w * (std::cos(theta) * 0.01 + std::sin(theta) * 0.02), 1e-15);
  EXPECT_NEAR(dydt[3], -w * w * (std::sin(theta) * 0.01 - std::cos(theta) * 0.02), 1e-15);
}

TEST(ShearBox, AnalyticJacobianEqualsFiniteDifferences) {
  const ShearBox box(parameters({{"kappa_a", 0.013}, {"w", 5.0}}));
  const std::vector<double> y = {0.003, -0.01, 0.05, -0.07};
  Eigen::MatrixXd jacobian(4, 4);
  box.dense_jacobian(0.0, y, jacobian);
  const double h = 1e-6;
  for (int c = 0; c < 4; ++c) {
    std::vector<double> up = y, down = y, f_up(4), f_down(4);
    up[static_cast<std::size_t>(c)] += h;
    down[static_cast<std::size_t>(c)] -= h;
    box.rhs(0.0, up, f_up);
    box.rhs(0.0, down, f_down);
    for (int r = 0; r < 4; ++r) {
      const auto i = static_cast<std::size_t>(r);
      EXPECT_NEAR(jacobian(r, c), (f_up[i] - f_down[i]) / (2 * h), 1e-8) << r << ", " << c;
    }
  }
}

TEST(ShearBox, NonPositiveParametersAreRefused) {
  for (const char* name : {"Sigma", "w", "M", "p_y_in"}) {
    EXPECT_THROW(ShearBox(parameters({{name, 0.0}})), ModelError) << name;
  }
}

// ---- the contact against the closed form ------------------------------------------------------

TEST(ShearBox, IntegrationMatchesTheClosedForm) {
  for (double kappa_a : kOddStiffnesses) {
    const Contact contact({{"kappa_a", kappa_a}});
    ASSERT_EQ(contact.result().status, JobStatus::ok) << contact.result().message;
    const ShearBoxRebound exact = contact.box().exact_rebound();
    EXPECT_NEAR(contact["px_out_over_py_in"], exact.px_out_over_py_in, 1e-11) << kappa_a;
    EXPECT_NEAR(contact["py_out_over_py_in"], exact.py_out_over_py_in, 1e-11) << kappa_a;
    EXPECT_NEAR(contact["contact_time"], exact.contact_time, 1e-11 * exact.contact_time) << kappa_a;
    // the same angle up to the rounding of the two divisions by p_y,in
    EXPECT_DOUBLE_EQ(contact["outgoing_angle"],
                     std::atan2(contact["px_out_over_py_in"], contact["py_out_over_py_in"]));
    EXPECT_EQ(contact["theta"], contact.box().theta());
    EXPECT_GT(contact["py_out_over_py_in"], 0.0) << "a rebound, away from the floor";
    EXPECT_LT(contact["contact_time"], std::sqrt(2.0) * kPi / 4.0);  // the bound at w = 4
    EXPECT_EQ(contact.result().t_final, contact["contact_time"]);    // the event ended it
  }
}

TEST(ShearBox, EveryIntegratorIgnoresTheRootAtTheContact) {
  // y(0) = 0 exactly: SUNDIALS switches g off at t0 and on again a small step later (odeint's
  // stepper finds only a sign change from g < 0), and the event only fires for y rising. With each
  // method the contact lasts its closed-form time.
  for (Method method :
       {Method::cvode_bdf, Method::cvode_adams, Method::arkode_erk, Method::odeint_dopri5}) {
    IntegratorSettings settings = box_info().integrator;
    settings.method = method;
    settings.rtol = 1e-10;
    settings.atol = 1e-14;
    for (double kappa_a : {0.0, 0.01, -0.022}) {
      const Contact contact({{"kappa_a", kappa_a}}, settings);
      ASSERT_EQ(contact.result().status, JobStatus::ok) << method_name(method);
      const ShearBoxRebound exact = contact.box().exact_rebound();
      EXPECT_NEAR(contact["contact_time"], exact.contact_time, 1e-8) << method_name(method);
      EXPECT_NEAR(contact["py_out_over_py_in"], exact.py_out_over_py_in, 1e-7)
          << method_name(method);
      EXPECT_GT(contact.result().stats.root_evaluations, 0) << method_name(method);
    }
  }
}

TEST(ShearBox, RatiosDependOnThetaAndSigmaOnly) {
  for (double kappa_a : kOddStiffnesses) {
    const Contact reference({{"kappa_a", kappa_a}});
    const Overrides changes[] = {{{"w", 0.5}},
                                 {{"w", 40.0}},
                                 {{"M", 0.7}},
                                 {{"p_y_in", 3.0}},
                                 {{"w", 11.0}, {"M", 5.0}, {"p_y_in", 0.01}}};
    for (Overrides overrides : changes) {
      overrides.emplace_back("kappa_a", kappa_a);
      const Contact changed(overrides);
      ASSERT_EQ(changed.result().status, JobStatus::ok) << changed.result().message;
      EXPECT_NEAR(changed["px_out_over_py_in"], reference["px_out_over_py_in"], 1e-10);
      EXPECT_NEAR(changed["py_out_over_py_in"], reference["py_out_over_py_in"], 1e-10);
      // The contact time scales as 1/w: T w = phi* / cos(theta/2) depends on theta only.
      EXPECT_NEAR(changed["contact_time"] * parameters(overrides)("w"),
                  reference["contact_time"] * 4.0, 1e-10);
    }
  }
}

TEST(ShearBox, PassiveBoxReboundsWithSigma) {
  for (double sigma : {0.1, 0.42, 1.0, 1.5}) {
    const Contact contact({{"Sigma", sigma}});
    EXPECT_NEAR(contact["py_out_over_py_in"], sigma, 1e-9) << sigma;
    EXPECT_EQ(contact["px_out_over_py_in"], 0.0) << sigma;  // x stays exactly 0
    EXPECT_EQ(contact["outgoing_angle"], 0.0) << sigma;
    EXPECT_NEAR(contact["contact_time"], kPi / 4.0, 1e-11) << sigma;  // half a period at w = 4
  }
}

TEST(ShearBox, MirrorKappaAKeepsPyAndFlipsPx) {
  for (double kappa_a : kOddStiffnesses) {
    const Contact forward({{"kappa_a", kappa_a}});
    const Contact mirrored({{"kappa_a", -kappa_a}});
    EXPECT_NEAR(mirrored["py_out_over_py_in"], forward["py_out_over_py_in"], 1e-10) << kappa_a;
    EXPECT_NEAR(mirrored["px_out_over_py_in"], -forward["px_out_over_py_in"], 1e-10) << kappa_a;
    EXPECT_NEAR(mirrored["contact_time"], forward["contact_time"], 1e-12) << kappa_a;
  }
}

TEST(ShearBox, SmallThetaExpansionAndThePapersLeadingOrder) {
  // p_y/Sigma = 1 + pi^2 theta^2/8 - 0.466 theta^4 + ..., p_x/Sigma = -pi^2 theta^3/8 +
  // 0.816 theta^5 + ... (coefficients of the closed form, measured for theta <= 0.1). The
  // paper's p_y,out/p_y,in = Sigma + O(theta^2) holds; its p_x,out/p_y,in = Sigma theta +
  // O(theta^2) does not: the model has no term linear in theta (studies/shear_box.cpp).
  const double sigma = 0.42;
  for (double theta : {0.01, 0.03, 0.1}) {
    const Contact contact({{"kappa_a", kappa_a_of(theta)}});
    ASSERT_NEAR(contact["theta"], theta, 1e-15);
    const double py = contact["py_out_over_py_in"] / sigma;
    const double px = contact["px_out_over_py_in"] / sigma;
    EXPECT_NEAR(py, 1 + kPi * kPi * theta * theta / 8, 0.5 * std::pow(theta, 4) + 1e-10);
    EXPECT_NEAR(px, -kPi * kPi * std::pow(theta, 3) / 8, 0.85 * std::pow(theta, 5) + 1e-10);
    EXPECT_NEAR(py, 1.0, 1.3 * theta * theta);  // the paper: Sigma + O(theta^2)
    EXPECT_LT(std::abs(px), 0.02 * theta);      // the paper's Sigma theta would be 50x larger
  }
}

TEST(ShearBox, TheBoxTurnsWithTheRingsHandedness) {
  // theta = -arctan(8 pi kappa_a/(N kappa)): for kappa_a > 0 the box's p_x,out is positive, the
  // sign of the lattice's (configs/rebound_momenta.yaml), and to leading order
  // +Sigma pi^2 theta_0^3/8 with theta_0 = arctan(8 pi kappa_a/(N kappa)) (shear_box.cpp).
  const double sigma = 0.42;
  for (double kappa_a : {1e-4, 1e-3, 2e-3}) {
    const Contact contact({{"kappa_a", kappa_a}});
    const double theta_0 = std::atan(8 * kPi * kappa_a / (12 * 20e-3));
    EXPECT_EQ(contact["theta"], -theta_0) << kappa_a;
    EXPECT_GT(contact["px_out_over_py_in"], 0.0) << kappa_a;
    EXPECT_GT(contact["outgoing_angle"], 0.0) << kappa_a;  // leaves towards +x
    EXPECT_NEAR(contact["px_out_over_py_in"], sigma * kPi * kPi * std::pow(theta_0, 3) / 8,
                sigma * 0.85 * std::pow(theta_0, 5) + 1e-10)
        << kappa_a;
  }
}

TEST(ShearBox, ARunEndingOnTheFloorSaysWhy) {
  IntegratorSettings settings = box_info().integrator;
  settings.t_end = 0.5;  // the contact lasts pi/4 = 0.785 s at w = 4
  const Contact contact({}, settings);
  EXPECT_EQ(contact.result().status, JobStatus::model_failure);
  EXPECT_EQ(contact.result().message,
            "shear_box: the box has not left the floor by t = 0.500000 s (theta = 0.000000 rad; "
            "the contact lasts at most sqrt(2) pi / w = 1.110721 s): raise integrator.t_end");
  EXPECT_TRUE(std::isnan(contact["py_out_over_py_in"]));
}

// ---- the study
// ------------------------------------------------------------------------------------

TEST(ShearBox, TheReboundStudyHasItsKnownAnswers) {
  const ModelRegistry models = test_support::all_models();
  const Study study = parse_study(test_support::config_path("rebound_box.yaml"), models);
  const ModelInfo& info = models.find(study.model);
  const Plan plan(study, info);
  ASSERT_GE(plan.job_count(), 41u);
  EXPECT_EQ(study_value(study, info, "kappa"), 20e-3);
  EXPECT_EQ(study_value(study, info, "N"), 12.0);
  EXPECT_EQ(study_value(study, info, "Sigma"), 0.42);
  ParameterResolver resolver(study, info);
  Integrator integrator(study.integrator);
  const int kappa_a = info.parameter_index("kappa_a");
  const auto resolved = [&](std::uint64_t job) { return resolver.resolve(plan.axis_values(job)); };
  EXPECT_NEAR(resolved(0)[static_cast<std::size_t>(kappa_a)], -22e-3, 1e-17);
  EXPECT_NEAR(resolved(plan.job_count() - 1)[static_cast<std::size_t>(kappa_a)], 22e-3, 1e-17);

  std::vector<double> py, px, ka;
  for (std::uint64_t job = 0; job < plan.job_count(); ++job) {
    const ShearBox box(ParameterValues(info.parameters, resolved(job)));
    const RunResult run = integrator.run(box, info, false);
    ASSERT_EQ(run.status, JobStatus::ok) << "job " << job << ": " << run.message;
    const ShearBoxRebound exact = box.exact_rebound();
    px.push_back(
        run.observables[static_cast<std::size_t>(info.observable_index("px_out_over_py_in"))]);
    py.push_back(
        run.observables[static_cast<std::size_t>(info.observable_index("py_out_over_py_in"))]);
    ka.push_back(resolved(job)[static_cast<std::size_t>(kappa_a)]);
    EXPECT_NEAR(px.back(), exact.px_out_over_py_in, 1e-11) << "job " << job;
    EXPECT_NEAR(py.back(), exact.py_out_over_py_in, 1e-11) << "job " << job;
    // The mirror image, integrated at exactly -kappa_a (the grid is not exactly symmetric).
    const Contact mirrored({{"kappa_a", -ka.back()}});
    EXPECT_NEAR(mirrored["py_out_over_py_in"], py.back(), 1e-10) << "job " << job;
    EXPECT_NEAR(mirrored["px_out_over_py_in"], -px.back(), 1e-10) << "job " << job;
  }
  const std::size_t middle = plan.job_count() / 2;
  ASSERT_EQ(ka[middle], 0.0);
  EXPECT_NEAR(py[middle], 0.42, 1e-9);
  EXPECT_EQ(px[middle], 0.0);
  // The rebound grows with |kappa_a| on both sides; p_x has the sign of kappa_a, the lattice's.
  for (std::size_t j = middle + 1; j < ka.size(); ++j) {
    EXPECT_GT(py[j], py[j - 1]) << "kappa_a " << ka[j];
    EXPECT_GT(px[j], 0.0) << "kappa_a " << ka[j];
  }
  for (std::size_t j = middle; j-- > 0;) {
    EXPECT_GT(py[j], py[j + 1]) << "kappa_a " << ka[j];
    EXPECT_LT(px[j], 0.0) << "kappa_a " << ka[j];
  }
  // Closed form at theta = -arctan(8 pi 1.1/12) (regression pin of exact_rebound's bisection).
  EXPECT_NEAR(py.back(), 1.012447, 1e-6);
  EXPECT_NEAR(px.back(), 0.581212, 1e-6);
}

// ---- calibration through the engine ---------------------------------------------------------

/// theta where p_x,out/p_y,out = ratio (decreasing in theta on (-pi/2, pi/2)), by bisection on
/// the closed form.
double theta_for_ratio(double ratio) {
  double lo = -1.5, hi = 1.5;
  const auto ratio_at = [](double theta) {
    const ShearBoxRebound r =
        ShearBox(parameters({{"kappa_a", kappa_a_of(theta)}})).exact_rebound();
    return r.px_out_over_py_in / r.py_out_over_py_in;
  };
  for (int k = 0; k < 200; ++k) {
    const double mid = 0.5 * (lo + hi);
    (ratio_at(mid) > ratio ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

TEST(ShearBox, CalibrationFindsSigmaAndTheOddStiffnessOfARebound) {
  // p_y,out/p_y,in = 0.7 and p_x,out/p_y,in = 0.2: their ratio fixes theta, then Sigma; p_x > 0
  // needs kappa_a > 0 (the ring's handedness), inside the bounds.
  const ModelRegistry models = test_support::all_models();
  const Study study = parse_study_text(
      "study: box_fit\nmodel: shear_box\n"
      "calibrate:\n  parameters:\n    Sigma: {bounds: [0.1, 1], start: 0.42}\n"
      "    kappa_a: {bounds: [0, 0.05], start: 0.005}\n"
      "  targets:\n    - {observable: py_out_over_py_in, value: 0.7}\n"
      "    - {observable: px_out_over_py_in, value: 0.2}\n  xtol_rel: 1e-10\n",
      "box_fit.yaml", models);
  const CalibrationResult result = fit_calibration(study, models.find("shear_box"), 2);
  ASSERT_TRUE(result.usable()) << result.message;
  const double theta = theta_for_ratio(0.2 / 0.7);
  const ShearBoxRebound unit =
      ShearBox(parameters({{"kappa_a", kappa_a_of(theta)}, {"Sigma", 1.0}})).exact_rebound();
  EXPECT_NEAR(result.parameters[0].value, 0.7 / unit.py_out_over_py_in, 1e-8);
  EXPECT_NEAR(result.parameters[1].value, kappa_a_of(theta), 1e-10);
  EXPECT_NEAR(result.targets[0].value, 0.7, 1e-9);
  EXPECT_NEAR(result.targets[1].value, 0.2, 1e-9);
}

}  // namespace
}  // namespace oddsweep::studies
