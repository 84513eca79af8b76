// The odd wheel against exact facts and its own linear theory (studies/hexagon_wheel.cpp,
// configs/hexagon_cycle.yaml, configs/hexagon_cycle_arm.yaml; docs/physics/lattice.md#odd-wheel,
// paper Fig. 2a-c):
//   - the hinge damping: the calibrating linkages' mode inertias (closed forms and the
//     lattice's own eigenvalues), the free block's slow mode has Q = 2.6 at the default
//     Gamma, and the threshold scales as sqrt(I_cal) between the two readings;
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

#include <Eigen/Eigenvalues>
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <complex>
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

constexpr double kRestAngle = 2 * std::numbers::pi / 3;
/// I_cal / (m a^2) of the free block's symmetric mode at the hexagon's rest angle: 7/8.
constexpr double kBlockInertiaRatio = 0.875;

/// The default: Q = 2.6 of the free block's symmetric mode (hexagon_wheel.cpp).
double hardware_damping() {
  return std::sqrt(kBlockInertiaRatio * kMass * kArm * kArm * kKappa) / kQuality;
}
/// The clamped-arm reading, I_cal = m a^2 (configs/hexagon_cycle_arm.yaml).
double arm_damping() { return std::sqrt(kMass * kArm * kArm * kKappa) / kQuality; }

/// The eigenvalues (Im > 0) of a lattice's hinge modes at rest,
/// below `ceiling` in modulus (the bond modes sit at sqrt(k/m) ~ 700 rad/s), ascending |lambda|.
std::vector<std::complex<double>> slow_modes(const Geometry& geometry, double gamma,
                                             double ceiling = 100.0) {
  LatticeParameters p;
  p.bond_stiffness = 1e5;
  p.hinge_stiffness = kKappa;
  p.hinge_damping = gamma;
  const Lattice lattice(geometry, p);
  const Eigen::EigenSolver<Eigen::MatrixXd> solver(lattice.linearisation()->jacobian);
  std::vector<std::complex<double>> modes;
  for (const std::complex<double>& lambda : solver.eigenvalues()) {
    // Rigid motions sit at 0 (split by rounding to |lambda| ~ 1e-5); hinge modes >= 6 rad/s.
    if (lambda.imag() > 0.0 && std::abs(lambda) > 0.1 && std::abs(lambda) < ceiling) {
      modes.push_back(lambda);
    }
  }
  std::sort(modes.begin(), modes.end(), [](auto x, auto y) { return std::abs(x) < std::abs(y); });
  return modes;
}

/// Quality factor |lambda| / (2 |Re lambda|) of a damped mode.
double quality(std::complex<double> lambda) {
  return std::abs(lambda) / (2 * std::abs(lambda.real()));
}

// ---- parameters and pokes -------------------------------------------------------------------

TEST(HexagonWheel, DefaultsAreTheCalibratedHardware) {
  const HexagonWheel wheel(parameters({}));
  const LatticeParameters& p = wheel.lattice().parameters();
  EXPECT_EQ(p.hinge_stiffness, kKappa);
  EXPECT_EQ(p.max_motor_torque, 12e-3);
  EXPECT_DOUBLE_EQ(p.hinge_damping, hardware_damping());
  EXPECT_NEAR(p.hinge_damping, 2.643794e-3, 1e-9);  // sqrt(7/8 m a^2 kappa) / Q, Q = 2.6 (Fig. S2C)
  EXPECT_EQ(p.bond_stiffness, 1e5);
  EXPECT_DOUBLE_EQ(p.bond_damping, std::sqrt(2 * 1e5 * kMass));  // critical, ratio 1
  EXPECT_EQ(wheel.lattice().geometry().vertices.size(), 6u);
  EXPECT_EQ(wheel.state_size(), 24u + kQuadratures);
  EXPECT_TRUE(all_models().contains("hexagon_wheel"));
  ASSERT_EQ(wheel_info().events.size(), 1u);
  EXPECT_EQ(wheel_info().events[0].direction, -1);
}

// ---- the hinge damping: which mode the calibration measured ----------------------------------

TEST(HexagonWheel, CalibrationLinkagesHaveTheirModeInertias) {
  const double ma2 = kMass * kArm * kArm;
  // Clamped arm: the free vertex swings on a circle of radius a about the hinge, I = m a^2.
  const Geometry arm =
      calibration_linkage(CalibrationLinkage::clamped_arm, kMass, kArm, kRestAngle);
  ASSERT_EQ(rigid_mode_inertias(arm).size(), 1u);
  EXPECT_NEAR(rigid_mode_inertias(arm)[0], ma2, 1e-15);
  // Free block, symmetric mode: the end arms turn by -alpha' and +alpha' (alpha = pi - theta0
  // their angle to the middle arm's line), the middle arm translates across itself by Y' with
  // zero momentum, 4 m Y' + 2 m a cos(alpha) alpha' = 0, so the kinetic energy is
  // m a^2 alpha'^2 (sin^2 alpha + cos^2 alpha / 2) = I q'^2 / 2 for the normalised mode
  // coordinate q = sqrt(2) alpha: I_s = m a^2 (sin^2 theta0 + cos^2 theta0 / 2), the larger
  // of the block's two inertias.
  for (const double theta0 : {std::numbers::pi / 2, kRestAngle, 5 * std::numbers::pi / 6}) {
    const std::vector<double> block = rigid_mode_inertias(
        calibration_linkage(CalibrationLinkage::free_block, kMass, kArm, theta0));
    ASSERT_EQ(block.size(), 2u);
    const double s = std::sin(theta0), c = std::cos(theta0);
    EXPECT_NEAR(block[1], ma2 * (s * s + c * c / 2), 1e-15) << theta0;
    EXPECT_EQ(calibration_inertia(CalibrationLinkage::free_block, kMass, kArm, theta0), block[1]);
  }
  EXPECT_NEAR(calibration_inertia(CalibrationLinkage::free_block, kMass, kArm, kRestAngle),
              kBlockInertiaRatio * ma2, 1e-16);  // 7/8, the config's inertia_ratio
  // The same inertias from the lattice's own Jacobian (finite k = 1e5 N/m, no damping):
  // every hinge mode oscillates at sqrt(kappa / I), to the bonds' O(kappa / (k a^2)).
  const Geometry block =
      calibration_linkage(CalibrationLinkage::free_block, kMass, kArm, kRestAngle);
  const Geometry hexagon = ring(6, kArm, kMass, false);
  for (const Geometry* g : {&arm, &block, &hexagon}) {
    const std::vector<double> inertias = rigid_mode_inertias(*g);
    const std::vector<std::complex<double>> modes = slow_modes(*g, 0.0);
    // The hexagon's shear pair is degenerate: one eigenvalue per mode, counted twice there.
    std::vector<double> from_lattice;
    for (const auto& lambda : modes) from_lattice.push_back(kKappa / std::norm(lambda));
    std::sort(from_lattice.begin(), from_lattice.end());
    ASSERT_EQ(from_lattice.size(), inertias.size());
    for (std::size_t i = 0; i < inertias.size(); ++i) {
      EXPECT_NEAR(from_lattice[i], inertias[i], 2e-4 * inertias[i]) << i;
    }
  }
  // The hexagon: breathing 1/12 and the shear pair 5/24 of m a^2 (the rigid mobility's values,
  // confirmed by the lattice's eigenvalues above; regression pins of their exact fractions).
  const std::vector<double> wheel = rigid_mode_inertias(hexagon);
  ASSERT_EQ(wheel.size(), 3u);
  EXPECT_NEAR(wheel[0], ma2 / 12, 1e-15);
  EXPECT_NEAR(wheel[1], 5 * ma2 / 24, 1e-15);
  EXPECT_NEAR(wheel[2], 5 * ma2 / 24, 1e-15);
}

TEST(HexagonWheel, TheBlocksSlowModeHasTheMeasuredQualityFactor) {
  // The default Gamma gives the free block's symmetric mode Q = 2.6 (the measurement); its
  // antisymmetric mode has Q = 2.6 sqrt(I_a / I_s) = 1.09 and decays 5.7 times faster, and
  // the hexagon's shear modes have Q = 2.6 sqrt((5/24) / (7/8)) = 1.27.
  const double gamma = parameters({})("Gamma");
  EXPECT_EQ(gamma, calibrated_hinge_damping(CalibrationLinkage::free_block, kMass, kArm, kKappa,
                                            kQuality, kRestAngle));
  const Geometry block =
      calibration_linkage(CalibrationLinkage::free_block, kMass, kArm, kRestAngle);
  const std::vector<std::complex<double>> modes = slow_modes(block, gamma);
  ASSERT_EQ(modes.size(), 2u);
  // To the bonds' compliance, kappa / (k a^2) = 8.5e-5 (measured: 2.60017 at k = 1e5 N/m).
  EXPECT_NEAR(quality(modes[0]), kQuality, 5e-4);
  const std::vector<double> inertias = rigid_mode_inertias(block);
  EXPECT_NEAR(quality(modes[1]), kQuality * std::sqrt(inertias[0] / inertias[1]), 5e-4);
  EXPECT_NEAR(quality(modes[1]), 1.090, 1e-3);
  EXPECT_NEAR(modes[1].real() / modes[0].real(), inertias[1] / inertias[0], 1e-4);
  const HexagonWheel wheel(parameters({{"kappa_a", 0.0}}));
  EXPECT_NEAR(quality(wheel.shear_eigenvalue()), kQuality * std::sqrt((5.0 / 24) / 0.875), 1e-3);
  // With the clamped arm's damping the arm has Q = 2.6 and the hexagon 1.19.
  const std::vector<std::complex<double>> swing = slow_modes(
      calibration_linkage(CalibrationLinkage::clamped_arm, kMass, kArm, kRestAngle), arm_damping());
  ASSERT_EQ(swing.size(), 1u);
  EXPECT_NEAR(quality(swing[0]), kQuality, 5e-4);
  const HexagonWheel arm_wheel(parameters({{"kappa_a", 0.0}, {"Gamma", arm_damping()}}));
  EXPECT_NEAR(quality(arm_wheel.shear_eigenvalue()), 1.19, 5e-3);
}

TEST(HexagonWheel, TheClampedArmReadingPutsTheThresholdAboveTheExperiments) {
  // configs/hexagon_cycle_arm.yaml: kappa_a,c ~ Gamma ~ sqrt(I_cal), so the arm's threshold is
  // sqrt(8/7) times the free block's (configs/hexagon_cycle.yaml), 23.3512e-3 against
  // 21.843e-3 N m/rad at Q = 2.6, on either side of the experiments' 22e-3.
  const ModelRegistry models = all_models();
  const std::string arm_text =
      test_support::read_text(test_support::config_path("hexagon_cycle_arm.yaml"));
  const ThresholdPoint arm = hardware_threshold(threshold_of(arm_text, 2));
  const ThresholdPoint block = hardware_threshold(threshold_of(config_text(), 2));
  ASSERT_TRUE(arm.found && block.found);
  EXPECT_NEAR(arm.value, 0.0233512, 2e-7);
  EXPECT_NEAR(block.value, 0.021843, 2e-7);
  EXPECT_NEAR(arm.value / block.value, std::sqrt(8.0 / 7.0), 1e-5);
  EXPECT_NEAR(arm.frequency, block.frequency, 1e-6 * block.frequency);
  EXPECT_GT(arm.value, 22e-3);
  EXPECT_LT(block.value, 22e-3);
  std::printf("[ measured ] kappa_a,c at Q = 2.6: free block %.10g, clamped arm %.10g N m/rad\n",
              block.value, arm.value);
  // The study's runs at kappa_a = 22e-3: rest at Q = 2 and 2.6, a cycle at Q = 3.5.
  const Study study = parse_study_text(arm_text, "hexagon_cycle_arm.yaml", models);
  const ModelInfo& info = models.find(study.model);
  const Plan plan(study, info);
  ASSERT_EQ(plan.job_count(), 3u);
  ParameterResolver resolver(study, info);
  Integrator integrator(study.integrator);
  const int regime = info.observable_index("regime");
  const double expected[] = {0, 0, 1};
  for (std::uint64_t job = 0; job < 3; ++job) {
    const HexagonWheel wheel(
        ParameterValues(info.parameters, resolver.resolve(plan.axis_values(job))));
    const RunResult run = integrator.run(wheel, info, false);
    ASSERT_EQ(run.status, JobStatus::ok) << run.message;
    EXPECT_EQ(run.observables[static_cast<std::size_t>(regime)], expected[job]) << "job " << job;
  }
  // The free block's damping at the same kappa_a: the rest state is unstable.
  const HexagonWheel experiment(parameters({{"kappa_a", 22e-3}}));
  EXPECT_GT(experiment.shear_eigenvalue().real(), 0.0);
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
       {0.3 * std::cos(0.7), 0.3 * std::sin(0.7), 0.0},
       0.0,
       0.7},
      {{{"poke_shape", 1}, {"poke_amplitude", 0.4}}, {0.4 / r2, 0.4 / r6, 0.4 / r3}, 0.0, 0.0},
      {{{"poke_shape", 2}, {"poke_amplitude", 0.2}, {"poke_rate", 1.5}, {"poke_angle", 2.0}},
       {0.0, 0.0, 0.2},
       1.5,
       2.0},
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
  // At kappa_a = 0 the two shear waves are degenerate: I s^2 + Gamma s + kappa = 0 with the
  // hexagon's own shear inertia I = 5/24 m a^2 (rigid_mode_inertias), so Re = -Gamma/(2 I),
  // |lambda|^2 = kappa / I, to the bonds' O(1/k): Q = 1.27, not the block's 2.6.
  const HexagonWheel passive(parameters({{"kappa_a", 0.0}}));
  const std::complex<double> shear = passive.shear_eigenvalue();
  const double inertia = 5 * kMass * kArm * kArm / 24;
  EXPECT_NEAR(shear.real(), -hardware_damping() / (2 * inertia), 1e-3);
  EXPECT_NEAR(std::norm(shear), kKappa / inertia, 1e-4 * kKappa / inertia);
  EXPECT_NEAR(shear.real(), -5.640, 1e-3);  // regression pins of this project's eigenvalue
  EXPECT_NEAR(shear.imag(), 13.153, 1e-3);
  // With undamped bonds a hinge-bending bond mode at -1.88 1/s leads far below the threshold
  // (lattice.hpp, measured at the clamped arm's damping, which these runs use); the shear
  // wave's eigenvalue is the same, and it leads from 0.016 N m/rad.
  for (const double kappa_a : {0.0, 0.01, 0.015}) {
    const HexagonWheel ringing(
        parameters({{"kappa_a", kappa_a}, {"bond_damping_ratio", 0.0}, {"Gamma", arm_damping()}}));
    EXPECT_NEAR(leading_mode(*ringing.linearisation()).growth_rate, -1.88, 0.05) << kappa_a;
    const HexagonWheel damped(parameters({{"kappa_a", kappa_a}, {"Gamma", arm_damping()}}));
    EXPECT_NEAR(ringing.shear_eigenvalue().real(), damped.shear_eigenvalue().real(), 1e-4);
    EXPECT_LT(ringing.shear_eigenvalue().real(), -1.9);
  }
  const HexagonWheel ringing(
      parameters({{"kappa_a", 0.017}, {"bond_damping_ratio", 0.0}, {"Gamma", arm_damping()}}));
  EXPECT_NEAR(leading_mode(*ringing.linearisation()).growth_rate, ringing.shear_eigenvalue().real(),
              1e-9);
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
    // The reported value may sit outside the refinement's final bracket by less than xtol
    // (engine/search/search.cpp reports COBYLA's last iterate; seen at Q = 2 and 2.6).
    EXPECT_LE(point.bracket_lower, point.value + xtol);
    EXPECT_GE(point.bracket_upper, point.value - xtol);
    // The crossing of leading_mode lies within xtol of the located value.
    const auto growth = [&](double kappa_a) {
      const std::vector<double> axes = {point.axis_values[0], kappa_a};  // (Q, kappa_a)
      const HexagonWheel wheel(ParameterValues(wheel_info().parameters, resolver.resolve(axes)));
      return leading_mode(*wheel.linearisation()).growth_rate;
    };
    EXPECT_LT(growth(point.value - xtol), 0.0) << "Q " << point.axis_values[0];
    EXPECT_GT(growth(point.value + xtol), 0.0) << "Q " << point.axis_values[0];
    EXPECT_EQ(growth(point.value), point.criterion);
    std::printf(
        "[ measured ] Q = %g: kappa_a,c = %.10g N m/rad, %.8g rad/s, dRe/dkappa_a = %.6g"
        " 1/s per N m/rad, %d evaluations\n",
        point.axis_values[0], point.value, point.frequency, point.crossing_speed,
        point.evaluations);
  }
  const ThresholdPoint hardware = hardware_threshold(result);
  // sqrt(7/8) of the clamped arm's 0.0233512 (TheClampedArmReadingPuts...), k = 1e5
  EXPECT_NEAR(hardware.value, 0.021843, 2e-7);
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
      std::string text =
          replace_line(config_text(), "  bond_stiffness: ", std::string("  bond_stiffness: ") + k);
      text = replace_line(text, "  poke_shape: ",
                          "  bond_damping_ratio: " + std::to_string(ratio) + "\n  poke_shape: 0");
      thresholds[ratio].push_back(hardware_threshold(threshold_of(text, 2)).value);
    }
    std::printf(
        "[ measured ] kappa_a,c (bond damping ratio %g): k = 1e3: %.9g, 1e4: %.9g, "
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
  // The lattice test's 0.0233511 (k = 1e5, clamped arm's damping) times sqrt(7/8).
  EXPECT_NEAR(bare[2], 0.0233511 * std::sqrt(kBlockInertiaRatio), 1e-7);
}

TEST(HexagonWheel, FittedGrowthRateMatchesTheEigenvalue) {
  // Small pokes: the fit sees A between fit_floor and fit_ceiling, 1e-5..1e-2 rad.
  // Decaying runs enter that range from above, growing ones leave it; the fit needs a stretch
  // of 2 fit spans there.
  const struct {
    double kappa_a, poke, fit_span, t_end;
  } cases[] = {{0.01, 0.05, 1.0, 4},
               {0.02, 0.05, 1.0, 14},
               {0.03, 1e-4, 1.0, 6},
               {0.04, 3e-5, 0.8, 4},
               {-0.03, 1e-4, 1.0, 6}};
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
  // cycle above shows, and its amplitude law A^2 = (A/r)^2 d r^2/dkappa_a (kappa_a - kappa_a,c),
  // r^2 = -mu/Re(c1), predicts the slope of the simulated A^2: to 5 % (the chord between the
  // two runs carries their O(A^4) term, measured 2.2 % above the slope at A = 0;
  // CubicCoefficientMatchesTheDecayAtThreshold checks Re(c1) itself to 1 %).
  ASSERT_EQ(threshold.criticality, Criticality::supercritical) << threshold.message;
  const HexagonWheel wheel(parameters({{"kappa_a", critical}, {"Gamma", hardware_damping()}}));
  const Linearisation lin = *wheel.linearisation();
  const LeadingMode mode = leading_mode(lin);
  const HopfNormalForm form = hopf_normal_form(wheel, lin, mode.eigenvalue, mode.eigenvector);
  ASSERT_EQ(form.criticality, Criticality::supercritical) << form.message;
  const double per_radius = amplitude_per_radius(wheel, form, lin.rest_state);
  const double predicted = per_radius * per_radius * threshold.radius_squared_slope;
  const double simulated = (squared[1] - squared[0]) / (excess[1] - excess[0]);
  std::printf(
      "[ measured ] l1 = %.6g +- %.2g, A^2 slope predicted %.6g, simulated %.6g "
      "rad^2/(N m/rad)\n",
      threshold.lyapunov_coefficient, threshold.lyapunov_error, predicted, simulated);
  EXPECT_GT(predicted, 0.0);
  EXPECT_NEAR(predicted, simulated, 0.05 * simulated);
}

TEST(HexagonWheel, CubicCoefficientMatchesTheDecayAtThreshold) {
  // At kappa_a = kappa_a,c (mu = 0) the normal form is r' = Re(c1) r^3, so the simulated
  // amplitude obeys d ln A / dt = -g A^2 with g = -Re(c1) / (A/r)^2 as A -> 0: the cubic
  // coefficient measured on the full nonlinear wheel, without the crossing speed or the
  // threshold's location (mu ~ 1e-8 1/s there, 1e-5 of g A^2 at the smallest A below). Each
  // A is the mean over ten periods of the linear wave; the window A^2 < 0.01 rad^2 keeps the
  // O(A^2) correction of g below 0.3 % (measured: g falls from 0.687 at A^2 = 0.021 to
  // 0.664 below 0.01).
  const ThresholdPoint threshold = hardware_threshold(threshold_of(config_text(), 2));
  const Overrides at_threshold = {{"kappa_a", threshold.value}, {"Gamma", hardware_damping()}};
  const HexagonWheel wheel(parameters(at_threshold));
  const Linearisation lin = *wheel.linearisation();
  const LeadingMode mode = leading_mode(lin);
  const HopfNormalForm form = hopf_normal_form(wheel, lin, mode.eigenvalue, mode.eigenvector);
  ASSERT_EQ(form.criticality, Criticality::supercritical) << form.message;
  const double per_radius = amplitude_per_radius(wheel, form, lin.rest_state);
  const double predicted = -form.c1.real() / (per_radius * per_radius);

  Overrides poked = at_threshold;
  poked.emplace_back("poke_amplitude", 0.3);
  const test_support::ModelRun<HexagonWheel> run(wheel_info(), poked, until(300), true);
  ASSERT_EQ(run.result().status, JobStatus::ok) << run.result().message;
  const std::vector<double>& series = run.result().series;
  const std::vector<double>& times = run.result().series_times;
  ASSERT_GT(times.size(), 2u);
  const std::size_t width = series.size() / times.size();
  const auto block = static_cast<std::size_t>(
      std::lround(10 * 2 * std::numbers::pi / form.eigenvalue.imag() / (times[1] - times[0])));
  std::vector<double> t, amplitude;
  for (std::size_t k = 0; k + block <= times.size(); k += block) {
    double sum = 0, time = 0;
    for (std::size_t j = k; j < k + block; ++j) {
      sum += std::hypot(series[j * width], series[j * width + 1]);
      time += times[j];
    }
    t.push_back(time / static_cast<double>(block));
    amplitude.push_back(sum / static_cast<double>(block));
  }
  int checked = 0;
  for (std::size_t k = 1; k + 1 < t.size(); ++k) {
    if (amplitude[k] * amplitude[k] > 0.01) continue;
    const double rate =
        (std::log(amplitude[k + 1]) - std::log(amplitude[k - 1])) / (t[k + 1] - t[k - 1]);
    const double g = -rate / (amplitude[k] * amplitude[k]);
    EXPECT_NEAR(g, predicted, 0.01 * predicted) << "t = " << t[k] << " s, A = " << amplitude[k];
    ++checked;
  }
  EXPECT_GT(checked, 20);
  std::printf(
      "[ measured ] at kappa_a,c: g = -dlnA/dt / A^2 -> %.6g (A = %.4f rad), normal form "
      "%.6g 1/(rad^2 s); Re(c1) = %.6g, A/r = %.6g\n",
      -(std::log(amplitude[amplitude.size() - 1]) - std::log(amplitude[amplitude.size() - 3])) /
          (t[t.size() - 1] - t[t.size() - 3]) / std::pow(amplitude[amplitude.size() - 2], 2),
      amplitude[amplitude.size() - 2], predicted, form.c1.real(), per_radius);
}

/// The wheel seen from the frame that turns with it: y = R(phi)^-1 x with phi' chosen to keep
/// the linearised orientation rot . (positions) / |rot|^2 fixed (rot: the rigid rotation about
/// the rest centre), so y' = F(y) - phi' L y, L the rotation's generator on positions about
/// the centre and on velocities; phi' = rot . F(y) / rot . L y. An exact reformulation of the
/// motion in which the wheel does not turn, so that no drift along the rotation enters its
/// normal form.
class CoRotatingWheel final : public Model {
 public:
  explicit CoRotatingWheel(const HexagonWheel& wheel)
      : wheel_(wheel), rotation_(wheel.lattice().rigid_rotation()) {
    const Lattice& lattice = wheel.lattice();
    std::vector<double> rest(lattice.state_size());
    lattice.rest_state(rest);
    const int vertices = static_cast<int>(lattice.geometry().vertices.size());
    for (int v = 0; v < vertices; ++v) {
      for (int axis = 0; axis < 2; ++axis)
        centre_[axis] += rest[lattice.coordinate(v, axis)] / vertices;
    }
  }
  std::size_t state_size() const override { return wheel_.state_size(); }
  void initial_state(std::span<double> y) const override { wheel_.initial_state(y); }
  void rhs(double t, std::span<const double> y, std::span<double> dydt) const override {
    wheel_.rhs(t, y, dydt);
    const Eigen::VectorXd turn = generator(y);
    const auto P = rotation_.size();
    double drive = 0, along = 0;
    for (Eigen::Index i = 0; i < P; ++i) {
      drive += rotation_[i] * dydt[static_cast<std::size_t>(i)];
      along += rotation_[i] * turn[i];
    }
    for (Eigen::Index i = 0; i < turn.size(); ++i)
      dydt[static_cast<std::size_t>(i)] -= drive / along * turn[i];
  }
  std::unique_ptr<Observer> observer() const override { return wheel_.observer(); }
  /// The co-rotating frame's Jacobian at rest: A - rot (rot^T A_positions) / |rot|^2, from the
  /// wheel's (L y is the rigid rotation there and phi' vanishes).
  Eigen::MatrixXd jacobian(const Eigen::MatrixXd& A) const {
    Eigen::VectorXd rot = Eigen::VectorXd::Zero(A.rows());
    rot.head(rotation_.size()) = rotation_;
    const Eigen::RowVectorXd drive =
        rotation_.transpose() * A.topRows(rotation_.size()) / rotation_.squaredNorm();
    return A - rot * drive;
  }

 private:
  Eigen::VectorXd generator(std::span<const double> y) const {
    const Lattice& lattice = wheel_.lattice();
    const auto P = static_cast<int>(lattice.coordinates());
    Eigen::VectorXd turn = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(y.size()));
    for (int v = 0; v < static_cast<int>(lattice.geometry().vertices.size()); ++v) {
      const int sx = lattice.coordinate(v, 0), sy = lattice.coordinate(v, 1);
      turn[sx] = -(y[static_cast<std::size_t>(sy)] - centre_[1]);
      turn[sy] = y[static_cast<std::size_t>(sx)] - centre_[0];
      turn[P + sx] = -y[static_cast<std::size_t>(P + sy)];
      turn[P + sy] = y[static_cast<std::size_t>(P + sx)];
    }
    return turn;
  }

  const HexagonWheel& wheel_;
  Eigen::VectorXd rotation_;
  double centre_[2] = {0, 0};
};

TEST(HexagonWheel, TheCycleDriftTermEqualsTheCoRotatingFrame) {
  // On its cycle the free wheel turns steadily (its angular momentum stays zero, its
  // orientation does not); the engine adds that drift's term to c1 from the rhs alone
  // (engine/search/hopf.cpp, "The drift"). In the frame turning with the wheel nothing drifts along
  // the rotation and the term is absent, so both must give the same Re(c1) (the criticality
  // and the amplitude law are frame-independent), to the differences' error (measured 1.6e-5
  // relative; without the drift term the inertial frame gives 18 % less).
  const ThresholdPoint threshold = hardware_threshold(threshold_of(config_text(), 2));
  const HexagonWheel wheel(
      parameters({{"kappa_a", threshold.value}, {"Gamma", hardware_damping()}}));
  const Linearisation lin = *wheel.linearisation();
  const LeadingMode mode = leading_mode(lin);
  const HopfNormalForm inertial = hopf_normal_form(wheel, lin, mode.eigenvalue, mode.eigenvector);
  const CoRotatingWheel turning(wheel);
  Linearisation turning_lin = lin;
  turning_lin.jacobian = turning.jacobian(lin.jacobian);
  const LeadingMode turning_mode = leading_mode(turning_lin);
  const HopfNormalForm co_rotating =
      hopf_normal_form(turning, turning_lin, turning_mode.eigenvalue, turning_mode.eigenvector);
  ASSERT_EQ(inertial.criticality, Criticality::supercritical) << inertial.message;
  ASSERT_EQ(co_rotating.criticality, Criticality::supercritical) << co_rotating.message;
  EXPECT_NEAR(turning_mode.eigenvalue.imag(), mode.eigenvalue.imag(),
              1e-9 * mode.eigenvalue.imag());
  EXPECT_NEAR(co_rotating.c1.real(), inertial.c1.real(), 1e-4 * std::abs(inertial.c1.real()));
  EXPECT_NEAR(co_rotating.l1, threshold.lyapunov_coefficient, 1e-4 * std::abs(co_rotating.l1));
  std::printf("[ measured ] Re(c1): inertial frame %.8g, co-rotating frame %.8g; l1 = %.6g\n",
              inertial.c1.real(), co_rotating.c1.real(), co_rotating.l1);
}

TEST(HexagonWheel, CycleAmplitudeDoesNotDependOnThePoke) {
  const Overrides pokes[] = {
      {{"poke_shape", 0}, {"poke_amplitude", 0.05}},  // small shear
      {{"poke_shape", 1}, {"poke_amplitude", 0.3}},   // one hinge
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
    EXPECT_NEAR(run["period"], 0.433605, 1e-5);  // regression pin (configs/hexagon_cycle.yaml)
    // The breathing mode is the q = 3 wave; the shear cycle (q = 2) and its harmonics
    // (q = 0, +-2 mod 6) never excite it, and what the poke gave it has decayed.
    EXPECT_LT(std::abs(run["breathing_mean"]), 1e-10);
    EXPECT_LT(run["breathing_amplitude"], 1e-10);
    amplitudes.push_back(run["amplitude"]);
  }
  std::printf("[ measured ] cycle amplitude at kappa_a = 0.03: %.9g, %.9g, %.9g rad\n",
              amplitudes[0], amplitudes[1], amplitudes[2]);
  for (const double a : amplitudes) EXPECT_NEAR(a, amplitudes[0], 1e-5 * amplitudes[0]);
  EXPECT_NEAR(amplitudes[0], 0.447549, 1e-4);  // regression pin (configs/hexagon_cycle.yaml)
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
      EXPECT_NEAR(work, 0.0972829, 1e-6);  // regression pin (configs/hexagon_cycle.yaml)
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
  text = replace_line(text, "  kappa_a: ", "  kappa_a: [0.015, 0.03, 0.04]");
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
    run_sweep(
        study, info, plan,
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
