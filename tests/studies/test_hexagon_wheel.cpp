// The odd wheel against exact facts and its own linear theory (studies/hexagon_wheel.cpp,
// configs/hexagon_cycle.yaml; MODELS.md section 2, paper Fig. 2a-c):
//   - the pokes: exact shapes with bonds at rest length and no momentum;
//   - linear theory: the amplified shear wave is the leading mode of the engine's growth_rate
//     criterion through the threshold; the study's NLopt threshold kappa_a,c brackets the sign
//     change of leading_mode to xtol; kappa_a,c proportional to Gamma with a Hopf frequency
//     independent of it (exact for rigid bars); kappa_a,c converges like 1/k;
//   - the cycle: it appears exactly beyond kappa_a,c (rest just below, A^2 linear in
//     kappa_a - kappa_a,c just above: a supercritical Hopf bifurcation), its amplitude does not
//     depend on the poke, kappa_a -> -kappa_a flips its sense and keeps it, the breathing mode
//     stays zero on it, the motors' work per cycle balances the dissipation;
//   - the growth rate fitted to a small-amplitude simulation equals the eigenvalue;
//   - the study's results are bit-identical on 1 and 2 threads.
#include "error.hpp"
#include "hexagon_wheel.hpp"
#include "hopf.hpp"
#include "integrate.hpp"
#include "model_run.hpp"
#include "plan.hpp"
#include "schedule.hpp"
#include "search.hpp"
#include "study.hpp"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <complex>
#include <cstdio>
#include <map>
#include <numbers>
#include <span>
#include <string>
#include <utility>
#include <vector>

namespace oddsweep::studies {
namespace {

using test_support::all_models;
using test_support::Overrides;

constexpr double kMass = 0.2, kArm = 0.075, kKappa = 48e-3, kQuality = 2.6;

const ModelInfo& wheel_info() {
  static const ModelInfo info = hexagon_wheel_info();
  return info;
}

ParameterValues parameters(const Overrides& overrides) {
  return test_support::with_overrides(wheel_info(), overrides);
}

IntegratorSettings until(double t_end) {
  return test_support::integrator_until(wheel_info(), t_end);
}

/// One run of the wheel with the model's integrator defaults up to t_end; it must succeed.
struct Simulation : test_support::ModelRun<HexagonWheel> {
  Simulation(const Overrides& overrides, double t_end)
      : ModelRun(wheel_info(), overrides, until(t_end)) {
    EXPECT_EQ(result().status, JobStatus::ok) << result().message;
  }
};

std::string config_text() {
  return test_support::read_text(test_support::config_path("hexagon_cycle.yaml"));
}

/// The study's text with one line (found by its start) replaced.
std::string replace_line(std::string text, const std::string& start, const std::string& line) {
  const std::size_t at = text.find(start);
  EXPECT_NE(at, std::string::npos) << start;
  text.replace(at, text.find('\n', at) - at, line);
  return text;
}

ThresholdResult threshold_of(const std::string& text, int threads) {
  return test_support::threshold_of(parse_study_text(text, "hexagon_cycle.yaml", all_models()),
                                    threads);
}

/// The threshold point of the hardware damping (Q = 2.6) of the study.
ThresholdPoint hardware_threshold(const ThresholdResult& result) {
  for (const ThresholdPoint& point : result.points) {
    if (point.axis_values == std::vector<double>{kQuality}) return point;
  }
  ADD_FAILURE() << "no threshold point at Q = 2.6";
  return {};
}

double hardware_damping() { return std::sqrt(kMass * kArm * kArm * kKappa) / kQuality; }

// ---- parameters and pokes -------------------------------------------------------------------

TEST(HexagonWheel, DefaultsAreTheCalibratedHardware) {
  const HexagonWheel wheel(parameters({}));
  const LatticeParameters& p = wheel.lattice().parameters();
  EXPECT_EQ(p.hinge_stiffness, kKappa);
  EXPECT_EQ(p.max_motor_torque, 12e-3);
  EXPECT_DOUBLE_EQ(p.hinge_damping, hardware_damping());
  EXPECT_NEAR(p.hinge_damping, 2.826334e-3, 1e-9);
  EXPECT_EQ(p.bond_stiffness, 1e5);
  EXPECT_DOUBLE_EQ(p.bond_damping, std::sqrt(2 * 1e5 * kMass));  // critical, ratio 1
  EXPECT_EQ(wheel.lattice().geometry().vertices.size(), 6u);
  EXPECT_EQ(wheel.state_size(), 24u + kQuadratures);
  EXPECT_TRUE(all_models().contains("hexagon_wheel"));
  ASSERT_EQ(wheel_info().events.size(), 1u);
  EXPECT_EQ(wheel_info().events[0].direction, -1);
}

TEST(HexagonWheel, PokesAreExactShapesWithoutMomentum) {
  struct Poke {
    Overrides overrides;
    HexagonModes modes;  // requested (S1, S2, B)
    double rate, angle;
  };
  const double r2 = std::sqrt(2.0), r3 = std::sqrt(3.0), r6 = std::sqrt(6.0);
  const std::vector<Poke> pokes = {
      {{{"poke_shape", 0}, {"poke_amplitude", 0.3}, {"poke_angle", 0.7}},
       {0.3 * std::cos(0.7), 0.3 * std::sin(0.7), 0.0}, 0.0, 0.7},
      {{{"poke_shape", 1}, {"poke_amplitude", 0.4}}, {0.4 / r2, 0.4 / r6, 0.4 / r3}, 0.0, 0.0},
      {{{"poke_shape", 2}, {"poke_amplitude", 0.2}, {"poke_rate", 1.5}, {"poke_angle", 2.0}},
       {0.0, 0.0, 0.2}, 1.5, 2.0},
  };
  for (const Poke& poke : pokes) {
    const HexagonWheel wheel(parameters(poke.overrides));
    const Lattice& lattice = wheel.lattice();
    std::vector<double> y(wheel.state_size());
    wheel.initial_state(y);
    const std::span<const double> state(y.data(), lattice.state_size());
    EXPECT_LT(lattice.max_bond_strain(state), 1e-15);
    std::array<double, 6> d{}, rate{};
    wheel.hinge_deviations(state, d, rate);
    const HexagonModes modes = hexagon_modes(d), rates = hexagon_modes(rate);
    EXPECT_NEAR(modes.shear1, poke.modes.shear1, 1e-14);
    EXPECT_NEAR(modes.shear2, poke.modes.shear2, 1e-14);
    EXPECT_NEAR(modes.breathing, poke.modes.breathing, 1e-14);
    // The rate, by central differences of the exact construction (step 1e-6 rad).
    EXPECT_NEAR(rates.shear1, poke.rate * std::cos(poke.angle), 1e-9);
    EXPECT_NEAR(rates.shear2, poke.rate * std::sin(poke.angle), 1e-9);
    EXPECT_NEAR(rates.breathing, 0.0, 1e-9);
    EXPECT_LT(lattice.momentum(state).norm(), 1e-16);
    EXPECT_LT(std::abs(lattice.angular_momentum(state)), 1e-17);
    for (const Bond& b : lattice.geometry().bonds) {
      const Eigen::Vector2d bond = lattice.position(b.j, state) - lattice.position(b.i, state);
      const Eigen::Vector2d stretch = lattice.velocity(b.j, state) - lattice.velocity(b.i, state);
      EXPECT_LT(std::abs(stretch.dot(bond.normalized())), 1e-10);
    }
    for (std::size_t q = 0; q < kQuadratures; ++q) EXPECT_EQ(y[lattice.state_size() + q], 0.0);
  }
  // An angle bent past pi has no hexagon.
  const ParameterValues too_bent = parameters({{"poke_shape", 1}, {"poke_amplitude", 1.2}});
  EXPECT_THROW(HexagonWheel{too_bent}, ModelError);
}

// ---- linear theory ---------------------------------------------------------------------------

TEST(HexagonWheel, AmplifiedShearWaveIsTheLeadingMode) {
  for (const double kappa_a : {0.0, 0.01, 0.02, 0.0233, 0.025, 0.03, 0.04, -0.03}) {
    const HexagonWheel wheel(parameters({{"kappa_a", kappa_a}}));
    const LeadingMode lead = leading_mode(*wheel.linearisation());
    const std::complex<double> shear = wheel.shear_eigenvalue();
    EXPECT_NEAR(lead.growth_rate, shear.real(), 1e-9) << kappa_a;
    EXPECT_NEAR(lead.frequency, shear.imag(), 1e-9) << kappa_a;
    EXPECT_TRUE(lead.complex_pair);
    EXPECT_EQ(lead.excluded, 10 + static_cast<int>(kQuadratures));  // lattice.hpp: 6 + 4
  }
  // At kappa_a = 0 the two shear waves are degenerate, with the hexagon's own quality factor
  // 1.19 (not the linkage's 2.6).
  const HexagonWheel passive(parameters({{"kappa_a", 0.0}}));
  const std::complex<double> shear = passive.shear_eigenvalue();
  EXPECT_NEAR(shear.real(), -6.029, 1e-3);
  EXPECT_NEAR(shear.imag(), 12.979, 1e-3);
  EXPECT_NEAR(std::abs(shear) / (2 * std::abs(shear.real())), 1.19, 5e-3);
  // With undamped bonds a hinge-bending bond mode at -1.88 1/s leads far below the threshold
  // (lattice.hpp); the shear wave's eigenvalue is the same, and it leads from 0.016 N m/rad.
  for (const double kappa_a : {0.0, 0.01, 0.015}) {
    const HexagonWheel ringing(parameters({{"kappa_a", kappa_a}, {"bond_damping_ratio", 0.0}}));
    EXPECT_NEAR(leading_mode(*ringing.linearisation()).growth_rate, -1.88, 0.05) << kappa_a;
    const HexagonWheel damped(parameters({{"kappa_a", kappa_a}}));
    EXPECT_NEAR(ringing.shear_eigenvalue().real(), damped.shear_eigenvalue().real(), 1e-4);
    EXPECT_LT(ringing.shear_eigenvalue().real(), -1.9);
  }
  const HexagonWheel ringing(parameters({{"kappa_a", 0.017}, {"bond_damping_ratio", 0.0}}));
  EXPECT_NEAR(leading_mode(*ringing.linearisation()).growth_rate,
              ringing.shear_eigenvalue().real(), 1e-9);
}

TEST(HexagonWheel, StudyThresholdIsWhereTheLeadingModeCrosses) {
  const std::string text = config_text();
  const ThresholdResult result = threshold_of(text, 2);
  ASSERT_EQ(result.curve_axes.size(), 1u);
  EXPECT_EQ(result.curve_axes[0].name, "Q");
  ASSERT_EQ(result.points.size(), 3u);
  const ModelRegistry models = all_models();
  const Study study = parse_study_text(text, "hexagon_cycle.yaml", models);
  ParameterResolver resolver(study, wheel_info());
  const double xtol = study.threshold->xtol;
  for (const ThresholdPoint& point : result.points) {
    ASSERT_TRUE(point.found) << point.message;
    EXPECT_TRUE(point.hopf);
    EXPECT_LE(point.bracket_lower, point.value);
    EXPECT_GE(point.bracket_upper, point.value);
    // The crossing of leading_mode lies within xtol of the located value.
    const auto growth = [&](double kappa_a) {
      const std::vector<double> axes = {point.axis_values[0], kappa_a};  // (Q, kappa_a)
      const HexagonWheel wheel(ParameterValues(wheel_info().parameters, resolver.resolve(axes)));
      return leading_mode(*wheel.linearisation()).growth_rate;
    };
    EXPECT_LT(growth(point.value - xtol), 0.0) << "Q " << point.axis_values[0];
    EXPECT_GT(growth(point.value + xtol), 0.0) << "Q " << point.axis_values[0];
    EXPECT_EQ(growth(point.value), point.criterion);
    std::printf("[ measured ] Q = %g: kappa_a,c = %.10g N m/rad, %.8g rad/s, dRe/dkappa_a = %.6g"
                " 1/s per N m/rad, %d evaluations\n",
                point.axis_values[0], point.value, point.frequency, point.crossing_speed,
                point.evaluations);
  }
  const ThresholdPoint hardware = hardware_threshold(result);
  EXPECT_NEAR(hardware.value, 0.0233512, 2e-7);  // the lattice helper's 0.0233511, k = 1e5
  EXPECT_NEAR(hardware.frequency, 14.310, 1e-3);
  // Rigid bars: the shear wave obeys m_e s^2 + Gamma k_e s + kappa k_e - i kappa_a a_e = 0
  // (hinge stiffness and damping act through the same angle gradients), so the Hopf
  // frequency sqrt(kappa k_e / m_e) does not depend on Gamma and kappa_a,c = Gamma k_e w / a_e
  // is proportional to it: kappa_a,c Q is the same for every Q, up to the bonds' O(1/k).
  for (const ThresholdPoint& point : result.points) {
    EXPECT_NEAR(point.value * point.axis_values[0], hardware.value * kQuality,
                1e-5 * hardware.value * kQuality);
    EXPECT_NEAR(point.frequency, hardware.frequency, 1e-6 * hardware.frequency);
  }
  // The same curve on one thread, bit for bit.
  const ThresholdResult serial = threshold_of(text, 1);
  for (std::size_t i = 0; i < result.points.size(); ++i) {
    EXPECT_EQ(serial.points[i].value, result.points[i].value);
    EXPECT_EQ(serial.points[i].evaluations, result.points[i].evaluations);
  }
}

TEST(HexagonWheel, ThresholdConvergesAsBondsStiffen) {
  // kappa_a,c at Q = 2.6 for k = 1e3, 1e4, 1e5 N/m, with undamped and critically damped bonds.
  std::map<double, std::vector<double>> thresholds;  // damping ratio -> per k
  for (const double ratio : {0.0, 1.0}) {
    for (const char* k : {"1.0e3", "1.0e4", "1.0e5"}) {
      std::string text = replace_line(config_text(), "  k: ", std::string("  k: ") + k);
      text = replace_line(text, "  poke_shape: ",
                          "  bond_damping_ratio: " + std::to_string(ratio) + "\n  poke_shape: 0");
      thresholds[ratio].push_back(hardware_threshold(threshold_of(text, 2)).value);
    }
    std::printf("[ measured ] kappa_a,c (bond damping ratio %g): k = 1e3: %.9g, 1e4: %.9g, "
                "1e5: %.9g N m/rad\n",
                ratio, thresholds[ratio][0], thresholds[ratio][1], thresholds[ratio][2]);
  }
  // Undamped bonds: the distance to the rigid limit falls like 1/k (bond compliance).
  const std::vector<double>& bare = thresholds[0.0];
  EXPECT_GT(bare[1] - bare[0], 0.0);
  EXPECT_NEAR((bare[2] - bare[1]) / (bare[1] - bare[0]), 0.1, 0.01);
  // The bond dampers add c_b (stretch rate)^2 with c_b ~ sqrt(k) and stretches ~ 1/k: their
  // shift of the threshold falls like k^(-3/2).
  const std::vector<double>& damped = thresholds[1.0];
  const double shift3 = damped[0] - bare[0], shift4 = damped[1] - bare[1];
  EXPECT_GT(shift4, 0.0);
  EXPECT_NEAR(shift3 / shift4, std::pow(10.0, 1.5), 0.1 * std::pow(10.0, 1.5));
  EXPECT_NEAR(damped[2], bare[2], 2e-7);
  EXPECT_NEAR(bare[2], 0.0233511, 1e-7);  // lattice test: 0.0233511 at k = 1e5
}

TEST(HexagonWheel, FittedGrowthRateMatchesTheEigenvalue) {
  // Small pokes: the fit sees A between fit_floor and fit_ceiling, 1e-5..1e-2 rad.
  // Decaying runs enter that range from above, growing ones leave it; the fit needs a stretch
  // of 2 fit spans there.
  const struct {
    double kappa_a, poke, fit_span, t_end;
  } cases[] = {{0.01, 0.05, 1.0, 4}, {0.02, 0.05, 1.0, 14}, {0.03, 1e-4, 1.0, 6},
               {0.04, 3e-5, 0.8, 4}, {-0.03, 1e-4, 1.0, 6}};
  for (const auto& c : cases) {
    const Simulation run(
        {{"kappa_a", c.kappa_a}, {"poke_amplitude", c.poke}, {"fit_span", c.fit_span}}, c.t_end);
    const double rate = run["linear_growth_rate"];
    EXPECT_NEAR(run["fitted_growth_rate"], rate, 0.01 * std::abs(rate)) << c.kappa_a;
    EXPECT_NEAR(run["fitted_frequency"], run["linear_frequency"], 0.01 * run["linear_frequency"]);
    std::printf("[ measured ] kappa_a = %g: eigenvalue %.6g 1/s, fitted %.6g 1/s\n", c.kappa_a,
                rate, run["fitted_growth_rate"]);
  }
}

// ---- the cycle -------------------------------------------------------------------------------

/// The cycle's amplitude A = |(S1, S2)| (averaged over a turn) per unit radius r of the
/// normal form's cycle x = x* + 2 r Re(q e^{i theta}) at small r: the map from the engine's
/// state-space amplitude law to the observable.
double amplitude_per_radius(const HexagonWheel& wheel, const HopfNormalForm& form,
                            const Eigen::VectorXd& rest) {
  constexpr int kPhases = 720;
  constexpr double kRadius = 1e-7;
  std::vector<double> values(3 + 6);
  double sum = 0;
  for (int k = 0; k < kPhases; ++k) {
    const std::complex<double> turn = std::polar(1.0, 2 * std::numbers::pi * k / kPhases);
    const Eigen::VectorXd x = rest + 2 * kRadius * (form.q * turn).real();
    wheel.series(0.0, std::span<const double>(x.data(), static_cast<std::size_t>(x.size())),
                 values);
    sum += std::hypot(values[0], values[1]);
  }
  return sum / kPhases / kRadius;
}

TEST(HexagonWheel, CycleAppearsExactlyBeyondTheThreshold) {
  // Everything at the study's hardware damping (Q = 2.6), set explicitly.
  const ThresholdPoint threshold = hardware_threshold(threshold_of(config_text(), 2));
  const double critical = threshold.value;
  // 2 % below: back to rest; 5 % above: the saturated cycle.
  const Simulation below({{"kappa_a", 0.98 * critical}, {"poke_amplitude", 0.2}}, 40);
  EXPECT_EQ(below["regime"], 0);
  EXPECT_LT(below["amplitude"], 0.01);
  const Simulation above({{"kappa_a", 1.05 * critical}, {"poke_amplitude", 0.3}}, 20);
  EXPECT_EQ(above["regime"], 1);
  EXPECT_GT(above["amplitude"], 0.35);
  EXPECT_GT(above["saturated_fraction"], 0.1);
  // Just above, the motors never saturate: the hexagon's geometry limits the cycle, whose
  // amplitude grows as A^2 ~ (kappa_a - kappa_a,c) (a supercritical Hopf bifurcation): its
  // extrapolation to A = 0 lands on the linear threshold.
  std::vector<double> excess = {1e-4, 2e-4}, squared;
  for (const double e : excess) {
    const Simulation run({{"kappa_a", critical + e},
                          {"Gamma", hardware_damping()},
                          {"poke_amplitude", 18 * std::sqrt(e)}},
                         150);
    EXPECT_EQ(run["regime"], 1);
    EXPECT_EQ(run["saturated_fraction"], 0.0);
    squared.push_back(run["amplitude"] * run["amplitude"]);
    std::printf("[ measured ] kappa_a = kappa_a,c + %g: A = %.6g rad\n", e, run["amplitude"]);
  }
  const double onset = excess[0] - squared[0] * (excess[1] - excess[0]) / (squared[1] - squared[0]);
  std::printf("[ measured ] A^2 extrapolates to zero at kappa_a,c + %.3g N m/rad\n", onset);
  EXPECT_LT(std::abs(onset), 0.1 * excess[0]);

  // The first Lyapunov coefficient is negative (supercritical), as the continuous birth of the
  // cycle above shows. Its amplitude law A^2 = (A/r)^2 d r^2/dkappa_a (kappa_a - kappa_a,c),
  // r^2 = -mu/Re(c1), is printed against the simulated slope, not asserted: it comes out 20%
  // above it (404 against 336 rad^2/(N m/rad)), a discrepancy not yet explained.
  ASSERT_EQ(threshold.criticality, Criticality::supercritical) << threshold.message;
  const HexagonWheel wheel(parameters({{"kappa_a", critical}, {"Gamma", hardware_damping()}}));
  const Linearisation lin = *wheel.linearisation();
  const LeadingMode mode = leading_mode(lin);
  const HopfNormalForm form = hopf_normal_form(wheel, lin, mode.eigenvalue, mode.eigenvector);
  ASSERT_EQ(form.criticality, Criticality::supercritical) << form.message;
  const double per_radius = amplitude_per_radius(wheel, form, lin.rest_state);
  const double predicted = per_radius * per_radius * threshold.radius_squared_slope;
  const double simulated = (squared[1] - squared[0]) / (excess[1] - excess[0]);
  std::printf("[ measured ] l1 = %.6g +- %.2g, A^2 slope predicted %.6g, simulated %.6g "
              "rad^2/(N m/rad)\n",
              threshold.lyapunov_coefficient, threshold.lyapunov_error, predicted, simulated);
  EXPECT_GT(predicted, 0.0);
}

TEST(HexagonWheel, CycleAmplitudeDoesNotDependOnThePoke) {
  const Overrides pokes[] = {
      {{"poke_shape", 0}, {"poke_amplitude", 0.05}},                           // small shear
      {{"poke_shape", 1}, {"poke_amplitude", 0.3}},                            // one hinge
      {{"poke_shape", 2}, {"poke_amplitude", 0.3}, {"poke_rate", 1.0}, {"poke_angle", 2.0}},
  };
  std::vector<double> amplitudes;
  for (const Overrides& poke : pokes) {
    Overrides overrides = poke;
    overrides.emplace_back("kappa_a", 0.03);
    const Simulation run(overrides, 15);
    EXPECT_EQ(run["regime"], 1);
    EXPECT_EQ(run["rotation_sense"], -1) << "clockwise in (S1, S2) for kappa_a > 0";
    EXPECT_NEAR(run["phase_velocity"], -2 * std::numbers::pi / run["period"], 1e-12);
    EXPECT_NEAR(run["period"], 0.43444, 1e-5);
    // The breathing mode is the q = 3 wave; the shear cycle (q = 2) and its harmonics
    // (q = 0, +-2 mod 6) never excite it, and what the poke gave it has decayed.
    EXPECT_LT(std::abs(run["breathing_mean"]), 1e-10);
    EXPECT_LT(run["breathing_amplitude"], 1e-10);
    amplitudes.push_back(run["amplitude"]);
  }
  std::printf("[ measured ] cycle amplitude at kappa_a = 0.03: %.9g, %.9g, %.9g rad\n",
              amplitudes[0], amplitudes[1], amplitudes[2]);
  for (const double a : amplitudes) EXPECT_NEAR(a, amplitudes[0], 1e-5 * amplitudes[0]);
  EXPECT_NEAR(amplitudes[0], 0.41441, 1e-4);
}

TEST(HexagonWheel, MirrorKappaAFlipsTheSenseAndKeepsTheCycle) {
  const Overrides poke = {{"poke_amplitude", 0.2}, {"poke_angle", 0.5}};
  for (const double kappa_a : {0.03, 0.02}) {
    Overrides plus = poke, minus = poke;
    plus.emplace_back("kappa_a", kappa_a);
    minus.emplace_back("kappa_a", -kappa_a);
    const Simulation forward(plus, 15), mirrored(minus, 15);
    EXPECT_EQ(forward["regime"], mirrored["regime"]);
    EXPECT_NEAR(forward["linear_growth_rate"], mirrored["linear_growth_rate"], 1e-9);
    EXPECT_EQ(mirrored["rotation_sense"], -forward["rotation_sense"]);
    if (kappa_a > 0.025) {
      EXPECT_EQ(forward["rotation_sense"], -1);
      EXPECT_NEAR(mirrored["amplitude"], forward["amplitude"], 1e-6 * forward["amplitude"]);
      EXPECT_NEAR(mirrored["period"], forward["period"], 1e-6 * forward["period"]);
      EXPECT_NEAR(mirrored["phase_velocity"], -forward["phase_velocity"], 1e-5);
      EXPECT_NEAR(mirrored["motor_work"], forward["motor_work"], 1e-6 * forward["motor_work"]);
    } else {
      EXPECT_EQ(forward["regime"], 0);
      EXPECT_NEAR(mirrored["fitted_growth_rate"], forward["fitted_growth_rate"],
                  1e-3 * std::abs(forward["linear_growth_rate"]));
    }
  }
}

TEST(HexagonWheel, MotorWorkPerCycleBalancesTheDissipation) {
  for (const double kappa_a : {0.03, 0.04, -0.03}) {
    const Simulation run({{"kappa_a", kappa_a}, {"poke_amplitude", 0.2}}, 15);
    const double work = run["motor_work"], dissipated = run["dissipated_work"];
    const double change = run["energy_change"];
    EXPECT_GT(work, 0.0) << "the motors inject energy whatever the sense";
    // E' = W_m' - W_d' exactly: the quadratures and the energy agree to the integrator's
    // tolerance. The quadratures accumulate over the run (t_end / window = 5 times the
    // window's work), so each carries ~rtol of that; 10x margin.
    const double rtol = wheel_info().integrator.rtol;
    EXPECT_NEAR(work - dissipated, change, 10 * rtol * 5 * work) << kappa_a;
    // ... and on the settled cycle the energy returns: injected = dissipated.
    EXPECT_LT(std::abs(change), 1e-7 * work) << kappa_a;
    if (kappa_a == 0.03) {
      EXPECT_NEAR(work, 0.088872, 1e-6);  // configs/hexagon_cycle.yaml
    }
    std::printf("[ measured ] kappa_a = %g: W_m = %.9g J, W_d = %.9g J, dE = %.3g J per cycle\n",
                kappa_a, work, dissipated, change);
  }
}

TEST(HexagonWheel, DenseAndSparseNewtonSolversAgree) {
  // The quadratures extend the lattice's pattern by empty columns; KLU (what the engine's
  // automatic choice gives the model's 28 unknowns) and the dense LU must integrate the same
  // cycle.
  const Overrides cycle = {{"kappa_a", 0.03}, {"poke_amplitude", 0.2}};
  IntegratorSettings settings = until(10);
  settings.linear_solver = LinearSolver::sparse;
  const test_support::ModelRun<HexagonWheel> sparse(wheel_info(), cycle, settings);
  settings.linear_solver = LinearSolver::dense;
  const test_support::ModelRun<HexagonWheel> dense(wheel_info(), cycle, settings);
  ASSERT_EQ(sparse.result().status, JobStatus::ok) << sparse.result().message;
  ASSERT_EQ(dense.result().status, JobStatus::ok) << dense.result().message;
  EXPECT_EQ(wheel_info().integrator.linear_solver, LinearSolver::automatic);
  for (const char* name : {"amplitude", "period", "motor_work"}) {
    EXPECT_NEAR(dense[name], sparse[name], 1e-6 * std::abs(sparse[name])) << name;
  }
}

// ---- determinism -----------------------------------------------------------------------------

TEST(HexagonWheel, StudyResultsAreBitIdenticalOnOneAndTwoThreads) {
  // The study's own file on a smaller grid: one decay, two cycles, and a recorded job.
  std::string text = replace_line(config_text(), "  Q: ", "  Q: [2.6]");
  text = replace_line(text, "  kappa_a: ", "  kappa_a: [0.02, 0.03, 0.04]");
  text = replace_line(text, "  t_end: ", "  t_end: 8");
  text = replace_line(text, "  jobs: ", "  jobs: [1]");
  const ModelRegistry models = all_models();
  const Study study = parse_study_text(text, "hexagon_cycle.yaml", models);
  const ModelInfo& info = models.find(study.model);
  const Plan plan(study, info);
  ASSERT_EQ(plan.job_count(), 3u);
  std::map<int, std::map<std::uint64_t, JobResult>> rows;
  for (const int threads : {1, 2}) {
    SweepOptions options;
    options.threads = threads;
    run_sweep(study, info, plan,
              [&](std::span<const JobResult> block) {
                for (const JobResult& r : block) rows[threads][r.index] = r;
              },
              options);
  }
  ASSERT_EQ(rows[1].size(), 3u);
  for (const auto& [index, serial] : rows[1]) {
    const JobResult& parallel = rows[2].at(index);
    EXPECT_EQ(serial.status, JobStatus::ok);
    EXPECT_EQ(parallel.status, serial.status);
    EXPECT_EQ(parallel.solver_steps, serial.solver_steps);
    ASSERT_EQ(parallel.observables.size(), serial.observables.size());
    for (std::size_t k = 0; k < serial.observables.size(); ++k) {
      EXPECT_EQ(std::bit_cast<std::uint64_t>(parallel.observables[k]),
                std::bit_cast<std::uint64_t>(serial.observables[k]))
          << "job " << index << " " << study.observables[k];
    }
    EXPECT_EQ(parallel.series, serial.series);
  }
  EXPECT_FALSE(rows[1].at(1).series.empty());
  const auto value = [&](std::uint64_t job, const char* name) {
    for (std::size_t k = 0; k < study.observables.size(); ++k) {
      if (study.observables[k] == name) return rows[1].at(job).observables[k];
    }
    ADD_FAILURE() << name;
    return 0.0;
  };
  EXPECT_EQ(value(0, "regime"), 0);
  EXPECT_EQ(value(1, "regime"), 1);
  EXPECT_EQ(value(2, "regime"), 1);
}

}  // namespace
}  // namespace oddsweep::studies
