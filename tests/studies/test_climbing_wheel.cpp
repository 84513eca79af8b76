// The climbing odd wheel against exact facts (studies/climbing_wheel.cpp,
// docs/physics/climbing-wheel.md, configs/climbing_wheel.yaml, configs/climbing_terrain.yaml):
//   - the profile's contact geometry and the model's analytic Jacobian against central
//     differences, sparse = dense, the pattern exact;
//   - a passive wheel, and one driven below the free wheel's Hopf threshold, creeps down at
//     the regularised friction's closed form v_s atanh(tan alpha / mu);
//   - without friction the centre of mass slides down at exactly g_eff sin alpha, whatever
//     the motors do (the profile pushes only along its normal);
//   - mirror symmetry: (kappa_a, alpha) -> (-kappa_a, -alpha) gives the mirrored path;
//   - the energy balance over a climb: motor work = dissipation + potential gained + kinetic
//     and elastic change;
//   - a vertex disc on an incline: rolling at g sin alpha / (1 + I / (m r^2)) with the
//     regularised friction's steady slip, slipping at g (sin alpha - mu cos alpha) above the
//     friction limit, the energy balance, the mirror image; the discs' analytic Jacobian;
//   - the configs' known answers: direction against cycle sense, the 5 deg profile not
//     climbed at calibrated values, the terrain at 5 deg not crossed.
#include "climbing_wheel.hpp"
#include "hexagon_wheel.hpp"
#include "integrate.hpp"
#include "model_run.hpp"
#include "plan.hpp"
#include "study.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>
#include <string>
#include <vector>

namespace oddsweep::studies {
namespace {

using test_support::Overrides;
using Vec2 = Eigen::Vector2d;

constexpr double kDegree = std::numbers::pi / 180.0;
/// The free odd wheel's Hopf threshold at the default (calibrated) damping, N m/rad
/// (docs/physics/lattice.md#wheel-threshold).
constexpr double kFreeWheelThreshold = 21.843e-3;

const ModelInfo& climb_info() {
  static const ModelInfo info = climbing_wheel_info();
  return info;
}

/// One run of the climbing wheel with the model's integrator defaults (t_end, rtol replaced
/// where > 0); it must succeed.
struct Climb : test_support::ModelRun<ClimbingWheel> {
  Climb(const Overrides& overrides, double t_end, double rtol = 0.0, bool record = false)
      : ModelRun(climb_info(), overrides, settings(t_end, rtol), record) {
    EXPECT_EQ(result().status, JobStatus::ok) << result().message;
  }
  static IntegratorSettings settings(double t_end, double rtol) {
    IntegratorSettings s = test_support::integrator_until(climb_info(), t_end);
    if (rtol > 0.0) s.rtol = rtol;
    return s;
  }
  /// Recorded column `column` of the series (centre x 0, y 1, S1 2, S2 3, phase 4,
  /// orientation 5) at sample k.
  double recorded(std::size_t k, std::size_t column) const {
    return result().series[6 * k + column];
  }
};

double creep_speed(double alpha_degrees, double mu) {
  return -1e-3 * std::atanh(std::tan(alpha_degrees * kDegree) / mu);  // v_s = 1e-3 m/s
}

// ---- geometry and Jacobian --------------------------------------------------------------------

TEST(ClimbingWheel, ProfileGeometryIsTheNearestFeatureWithExactDerivatives) {
  // A concave corner at (1, 0) between a level segment and one rising at 30 deg, and a
  // convex one at (2, tan 30 deg) where the profile turns down.
  const std::vector<Vec2> profile = {{0, 0}, {1, 0}, {2, std::tan(std::numbers::pi / 6)}, {3, 0.5}};
  const double rv = 0.025;
  const ContactGeometry level = profile_geometry(profile, Vec2(0.5, 0.02), rv);
  EXPECT_NEAR(level.gap, 0.02 - rv, 1e-15);
  EXPECT_EQ(level.normal, Vec2(0, 1));
  // Above the convex corner, along the bisector of the two normals (outside both segments'
  // slabs): the distance to the corner, along the bisector.
  const Vec2 crest = profile[2];
  const Vec2 bisector =
      (Vec2(-0.5, std::sqrt(0.75)) + Vec2(crest.y() - 0.5, 1.0).normalized()).normalized();
  const Vec2 r = crest + 0.03 * bisector;
  const ContactGeometry tip = profile_geometry(profile, r, rv);
  EXPECT_NEAR(tip.gap, 0.03 - rv, 1e-15);
  EXPECT_NEAR((tip.normal - bisector).norm(), 0.0, 1e-14);
  for (const Vec2& at : {Vec2(0.5, 0.02), r, Vec2(1.5, 0.3), Vec2(2.4, 0.6)}) {
    const ContactGeometry g = profile_geometry(profile, at, rv);
    for (int axis = 0; axis < 2; ++axis) {
      Vec2 step = Vec2::Zero();
      step[axis] = 1e-7;
      const ContactGeometry plus = profile_geometry(profile, at + step, rv);
      const ContactGeometry minus = profile_geometry(profile, at - step, rv);
      EXPECT_NEAR(g.dgap(axis), (plus.gap - minus.gap) / 2e-7, 1e-7);
      EXPECT_NEAR((g.dnormal.col(axis) - (plus.normal - minus.normal) / 2e-7).norm(), 0, 1e-6);
    }
    EXPECT_EQ(g.dgap.tail<3>().norm(), 0.0);
  }
}

TEST(ClimbingWheel, AnalyticJacobianMatchesCentralDifferencesInContact) {
  // Point vertices: the lattice's pattern (the discs' entries: below).
  const ClimbingWheel wheel(
      test_support::with_overrides(climb_info(), {{"kappa_a", 0.03}, {"disc_inertia", 0.0}}));
  const Lattice& l = wheel.lattice();
  const std::size_t P = l.coordinates();
  std::vector<double> y(wheel.state_size());
  wheel.initial_state(y);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> jitter(-1.0, 1.0);
  for (std::size_t i = 0; i < P; ++i) {
    y[i] += 2e-3 * jitter(rng);
    y[P + i] = 0.05 * jitter(rng);
  }
  // Vertex 0 pressed beyond the smoothing length (linear spring), vertex 1 within it.
  const Vec2 n(-std::sin(5 * kDegree), std::cos(5 * kDegree));
  const double depth[2] = {3e-4, 5e-5};
  for (int v = 0; v < 2; ++v) {
    const double gap = profile_geometry(wheel.profile(), l.position(v, y), 0.025).gap;
    for (int axis = 0; axis < 2; ++axis) {
      y[static_cast<std::size_t>(l.coordinate(v, axis))] -= (gap + depth[v]) * n[axis];
    }
  }
  ASSERT_TRUE(wheel.contact(0, y, false).touching);
  ASSERT_TRUE(wheel.contact(1, y, false).touching);
  // Only the lattice block: the quadratures' rows are left zero (a simplified Newton matrix).
  const double worst = test_support::jacobian_error(wheel, y, P, 2 * P);
  std::printf("[ measured ] Jacobian vs central differences (two vertices in contact): %.3g\n",
              worst);
  EXPECT_LT(worst, 1e-5);
}

TEST(ClimbingWheel, AnalyticJacobianWithDiscsMatchesCentralDifferences) {
  // The default wheel: discs locked to their arms, two vertices pressed on the profile, the
  // locks twisted and the discs spinning. The sparse Jacobian equals the dense one, and no
  // central difference lies outside its pattern (disc.hpp), which stays sparse.
  const ClimbingWheel wheel(test_support::with_overrides(climb_info(), {{"kappa_a", 0.03}}));
  ASSERT_EQ(wheel.disc_count(), 6u);
  const Lattice& l = wheel.lattice();
  const std::size_t P = l.coordinates(), n = wheel.state_size();
  std::vector<double> y(n);
  wheel.initial_state(y);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> jitter(-1.0, 1.0);
  for (std::size_t i = 0; i < P; ++i) {
    y[i] += 2e-3 * jitter(rng);
    y[P + i] = 0.05 * jitter(rng);
  }
  for (int v = 0; v < 6; ++v) {
    y[wheel.disc_angle(v)] = 0.01 * jitter(rng);
    y[wheel.disc_spin(v)] = 2.0 * jitter(rng);
  }
  const Vec2 normal(-std::sin(5 * kDegree), std::cos(5 * kDegree));
  const double depth[2] = {3e-4, 5e-5};
  for (int v = 0; v < 2; ++v) {
    const double gap = profile_geometry(wheel.profile(), l.position(v, y), 0.025).gap;
    for (int axis = 0; axis < 2; ++axis) {
      y[static_cast<std::size_t>(l.coordinate(v, axis))] -= (gap + depth[v]) * normal[axis];
    }
  }
  ASSERT_TRUE(wheel.contact(0, y, false).touching);
  ASSERT_NE(wheel.contact(1, y, false).torque, 0.0);
  Eigen::MatrixXd jac(n, n);
  wheel.dense_jacobian(0.0, y, jac);
  const std::size_t checked = n - kClimbQuadratures;  // the quadratures' rows are left zero
  std::vector<double> yp = y, ym = y, fp(n), fm(n);
  double worst = 0.0;
  for (std::size_t c = 0; c < checked; ++c) {
    const bool position = c < P || (c >= 2 * P && c < 2 * P + 6);
    const double h = position ? 1e-8 : 1e-5;
    yp[c] = y[c] + h;
    ym[c] = y[c] - h;
    wheel.rhs(0.0, yp, fp);
    wheel.rhs(0.0, ym, fm);
    yp[c] = ym[c] = y[c];
    for (std::size_t r = 0; r < checked; ++r) {
      const double fd = (fp[r] - fm[r]) / (2 * h);
      worst = std::max(worst, std::abs(jac(r, c) - fd) / (1.0 + std::abs(fd)));
    }
  }
  std::printf("[ measured ] Jacobian with discs vs central differences: %.3g\n", worst);
  EXPECT_LT(worst, 1e-4);
  const double sparse_worst = test_support::jacobian_error(wheel, y, P, checked);
  const SparsityPattern pattern = *wheel.sparsity();
  std::printf("[ measured ] sparse Jacobian with discs: %.3g; %zu of %zu entries\n", sparse_worst,
              pattern.nonzeros(), n * n);
  EXPECT_LT(sparse_worst, 1e-4);
  EXPECT_EQ(pattern.nonzeros(), 390u);  // of 1600: sparse (docs/physics/climbing-wheel.md)
}

// ---- a vertex disc on an incline: the rim's friction and torque (contact.hpp) ------------------

/// A disc of mass m, moment of inertia I = m r^2 / 2 and radius r on the wall through the
/// origin inclined by alpha, gravity g along -y; state (x, y, psi, vx, vy, omega, dissipated
/// energy), classical Runge-Kutta at a fixed step (~1/30 of the friction's relaxation time).
class DiscOnIncline {
 public:
  static constexpr double m = 0.2, r = 0.025, I = 0.5 * m * r * r, g = 1.0;
  DiscOnIncline(double alpha_degrees, double mu) : alpha_(alpha_degrees * kDegree) {
    law_.stiffness = 5e3;
    law_.damping = 10.0;
    law_.friction = mu;
    law_.slip_velocity = 1e-3;
    wall_.nx = -std::sin(alpha_);
    wall_.ny = std::cos(alpha_);
    state_ = {r * wall_.nx, r * wall_.ny, 0, 0, 0, 0, 0};  // touching, at rest
  }
  void run(double T) {
    constexpr double dt = 2e-5;
    for (double t = 0.0; t < T - 0.5 * dt; t += dt) {
      State k1, k2, k3, k4, s;
      rate(state_, k1);
      for (std::size_t i = 0; i < 7; ++i) s[i] = state_[i] + 0.5 * dt * k1[i];
      rate(s, k2);
      for (std::size_t i = 0; i < 7; ++i) s[i] = state_[i] + 0.5 * dt * k2[i];
      rate(s, k3);
      for (std::size_t i = 0; i < 7; ++i) s[i] = state_[i] + dt * k3[i];
      rate(s, k4);
      for (std::size_t i = 0; i < 7; ++i) {
        state_[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
      }
    }
  }
  /// Velocity along the incline's rising direction u = (cos alpha, sin alpha).
  double along() const { return state_[3] * std::cos(alpha_) + state_[4] * std::sin(alpha_); }
  double spin() const { return state_[5]; }
  double x() const { return state_[0]; }
  double y() const { return state_[1]; }
  /// Slip of the rim on the wall, t.v - r omega (t = z x n = -u).
  double slip() const { return -along() - r * spin(); }
  double energy() const {
    const double gap = wall_geometry(wall_, Vec2(state_[0], state_[1]), r).gap;
    return 0.5 * m * (state_[3] * state_[3] + state_[4] * state_[4]) +
           0.5 * I * state_[5] * state_[5] + m * g * state_[1] + contact_energy(law_, gap);
  }
  double dissipated() const { return state_[6]; }

 private:
  using State = std::array<double, 7>;
  void rate(const State& s, State& d) const {
    ContactMotion motion;
    motion.r = Vec2(s[0], s[1]);
    motion.v = Vec2(s[3], s[4]);
    motion.X = motion.V = Vec2::Zero();
    motion.disc_radius = r;
    motion.disc_spin = s[5];
    const ContactGeometry geometry = wall_geometry(wall_, motion.r, r);
    ContactResponse response;
    contact_response(law_, geometry, motion, false, response);
    const Vec2 F = response.force.head<2>();
    d = {s[3], s[4], s[5], F.x() / m, F.y() / m - g, response.disc_torque / I, 0.0};
    if (response.touching) {  // (N - k_c f) delta' + F_t v_t (contact.hpp)
      const Vec2 n = geometry.normal, t(-n.y(), n.x());
      d[6] = -(F.dot(n) - contact_load(law_, geometry.gap)) * n.dot(motion.v) -
             F.dot(t) * t.dot(motion.v) - response.disc_torque * s[5];
    }
  }
  double alpha_;
  ContactLaw law_;
  Wall wall_;
  State state_{};
};

TEST(VertexDisc, RollsDownAnInclineWithoutSlipAtGSinAlphaOverOnePlusIOverMR2) {
  // mu = 1 > tan alpha I / (I + m r^2): the disc rolls; the rim creeps at the steady slip
  // v_s atanh(tan alpha I / ((I + m r^2) mu)) that carries the friction m g sin alpha
  // I / (I + m r^2), so the centre accelerates at exactly g sin alpha / (1 + I / (m r^2)).
  const double alpha = 10.0, mu = 1.0, m = DiscOnIncline::m, r = DiscOnIncline::r;
  const double I = DiscOnIncline::I, g = DiscOnIncline::g;
  DiscOnIncline disc(alpha, mu);
  disc.run(1.0);  // the contact settles (its dashpot damps the start's bounce)
  const double v1 = disc.along(), e0 = disc.energy() + disc.dissipated();
  disc.run(1.0);
  const double a = disc.along() - v1;
  const double expected = -g * std::sin(alpha * kDegree) / (1.0 + I / (m * r * r));
  const double creep = 1e-3 * std::atanh(std::tan(alpha * kDegree) * I / ((I + m * r * r) * mu));
  std::printf(
      "[ measured ] rolling disc: a = %.8g m/s^2 (closed form %.8g), slip %.6g m/s "
      "(%.6g)\n",
      a, expected, disc.slip(), creep);
  EXPECT_NEAR(a, expected, 1e-6 * std::abs(expected));
  EXPECT_NEAR(disc.slip(), creep, 1e-6 * creep);
  EXPECT_GT(disc.spin(), 0.0);  // rolling down to the left: counter-clockwise
  // Energy: what the contact dissipates is what the disc loses (RK4's error far below).
  EXPECT_NEAR(disc.energy() + disc.dissipated(), e0, 1e-10);
}

TEST(VertexDisc, SlipsAboveTheFrictionLimit) {
  // mu = 0.1 < tan 30 deg I / (I + m r^2) = 0.192: the rim slips, friction is mu N, the centre
  // accelerates at g (sin alpha - mu cos alpha) and the spin at r mu m g cos alpha / I.
  const double alpha = 30.0 * kDegree, mu = 0.1, m = DiscOnIncline::m, r = DiscOnIncline::r;
  const double I = DiscOnIncline::I, g = DiscOnIncline::g;
  DiscOnIncline disc(30.0, mu);
  disc.run(1.0);
  const double v1 = disc.along(), w1 = disc.spin(), e0 = disc.energy() + disc.dissipated();
  disc.run(1.0);
  EXPECT_GT(disc.slip(), 0.1);  // tanh(slip / v_s) = 1 to rounding
  EXPECT_NEAR(disc.along() - v1, -g * (std::sin(alpha) - mu * std::cos(alpha)), 1e-9);
  EXPECT_NEAR(disc.spin() - w1, r * mu * m * g * std::cos(alpha) / I, 1e-7);
  EXPECT_NEAR(disc.energy() + disc.dissipated(), e0, 1e-10);
}

TEST(VertexDisc, MirrorImageRollsTheMirroredWay) {
  // x -> -x maps the incline at alpha onto the one at -alpha and reverses the spin.
  DiscOnIncline right(10.0, 1.0), left(-10.0, 1.0);
  right.run(1.0);
  left.run(1.0);
  EXPECT_NEAR(right.x(), -left.x(), 1e-15);
  EXPECT_NEAR(right.y(), left.y(), 1e-15);
  EXPECT_NEAR(right.spin(), -left.spin(), 1e-12);
}

// ---- known answers ----------------------------------------------------------------------------

TEST(ClimbingWheel, PassiveWheelCreepsDownAtTheRegularisedFrictionSpeed) {
  // Steady sliding of the rigidly held wheel: mu tanh(v / v_s) M g cos alpha = M g sin alpha.
  for (const double mu : {1.0, 0.5}) {
    // 50 s: the sag's and the locks' settling leaves 0.2% at 30 s, 5e-6 at 50 s.
    const Climb run({{"kappa_a", 0.0}, {"friction", mu}, {"window", 10.0}}, 50.0);
    EXPECT_NEAR(run["speed"], creep_speed(5.0, mu), 1e-4 * std::abs(creep_speed(5.0, mu)));
    // Along the incline, up to the contacts' last settling normal to it.
    EXPECT_NEAR(run["height_rate"], run["speed"] * std::sin(5 * kDegree),
                1e-3 * std::abs(run["height_rate"]));
    EXPECT_EQ(run["rotation_sense"], 0.0);
    EXPECT_EQ(run["motor_work"], 0.0);
    std::printf("[ measured ] passive creep, mu = %g: %.6g m/s (closed form %.6g)\n", mu,
                run["speed"], creep_speed(5.0, mu));
  }
}

TEST(ClimbingWheel, BelowTheHopfThresholdTheWheelDoesNotClimb) {
  // 0.8 x the free wheel's threshold (its amplified shear wave decays there): the loaded wheel
  // does not cycle either, and creeps down like the passive one.
  const double kappa_a = 0.8 * kFreeWheelThreshold;
  const Overrides drive = {{"kappa_a", kappa_a}};
  const HexagonWheel free(test_support::with_overrides(hexagon_wheel_info(), drive));
  ASSERT_LT(free.shear_eigenvalue().real(), 0.0);
  Overrides climb = drive;
  climb.push_back({"window", 20.0});
  // The least damped mode decays slowly this close to the threshold: a long run.
  const Climb run(climb, 60.0);
  EXPECT_NEAR(run["speed"], creep_speed(5.0, 1.0), 2e-3 * std::abs(creep_speed(5.0, 1.0)));
  EXPECT_EQ(run["rotation_sense"], 0.0);
}

TEST(ClimbingWheel, WithoutFrictionTheWheelSlidesDownAtGSinAlpha) {
  // The profile's force is normal to it, bonds, hinges and motors are internal: the centre
  // of mass accelerates down the incline at exactly g_eff sin alpha from rest, so its mean
  // speed over [0, T] is -g_eff sin alpha T / 2, whatever kappa_a.
  const double T = 3.0;
  for (const double kappa_a : {0.0, 0.06, -0.06}) {
    const Climb run({{"friction", 0.0}, {"kappa_a", kappa_a}, {"window", T}}, T);
    const double expected = -0.5 * std::sin(5 * kDegree) * T;
    EXPECT_NEAR(run["speed"], expected, 1e-5 * std::abs(expected)) << kappa_a;
    EXPECT_LT(std::abs(run["friction_work"]), 1e-15);  // rounding of force . t
  }
}

TEST(ClimbingWheel, MirrorImageOfTheMotionIsTheMotionOfTheMirroredWheel) {
  // Reflection x -> -x maps the profile at alpha onto the one at -alpha and reverses the
  // sense of the motors' waves and the side on which each disc is fixed to an arm:
  // (kappa_a, alpha, disc_arm) -> (-kappa_a, -alpha, -disc_arm), the same start (the hexagon
  // is mirror symmetric), the mirrored path.
  const Overrides base = {{"profile_behind", 2.0}, {"profile_ahead", 2.0}};
  Overrides right = base, left = base;
  right.insert(right.end(), {{"kappa_a", 0.1}, {"profile_angle", 5.0}, {"disc_arm", 1.0}});
  left.insert(left.end(), {{"kappa_a", -0.1}, {"profile_angle", -5.0}, {"disc_arm", -1.0}});
  const Climb a(right, 3.0, 1e-10, true), b(left, 3.0, 1e-10, true);
  ASSERT_EQ(a.result().series_times.size(), b.result().series_times.size());
  double worst = 0.0;
  for (std::size_t k = 0; k < a.result().series_times.size(); ++k) {
    worst = std::max({worst, std::abs(a.recorded(k, 0) + b.recorded(k, 0)),
                      std::abs(a.recorded(k, 1) - b.recorded(k, 1))});
  }
  std::printf("[ measured ] mirror: largest |x + x'|, |y - y'| over 3 s: %.3g m\n", worst);
  EXPECT_LT(worst, 1e-5);
  EXPECT_NEAR(a["speed"], -b["speed"], 1e-4 * std::abs(a["speed"]));
  EXPECT_EQ(a["rotation_sense"], -b["rotation_sense"]);
}

TEST(ClimbingWheel, EnergyBalanceOverAClimb) {
  const double T = 6.0;
  const Climb run({{"kappa_a", 0.1}, {"profile_angle", 2.5}, {"window", T}}, T);
  const double dissipated = run["damper_work"] + run["contact_work"] + run["friction_work"];
  std::printf(
      "[ measured ] climb over %g s: W_m %.6g J = dissipated %.6g + potential %.6g + "
      "kinetic %.3g + elastic %.3g, residual %.3g J\n",
      T, run["motor_work"], dissipated, run["potential_gain"], run["kinetic_change"],
      run["elastic_change"], run["energy_residual"]);
  EXPECT_GT(run["potential_gain"], 0.0);  // it climbs
  EXPECT_GT(run["damper_work"], 0.0);
  EXPECT_GT(run["contact_work"], 0.0);
  EXPECT_GT(run["friction_work"], 0.0);
  EXPECT_LT(std::abs(run["energy_residual"]), 1e-6 * run["motor_work"]);
}

// ---- the configs ------------------------------------------------------------------------------

/// Job `job` of a config, with the study's resolved parameters and integrator.
RunResult config_job(const Study& study, std::uint64_t job, bool record = false) {
  const Plan plan(study, climb_info());
  ParameterResolver resolver(study, climb_info());
  const ClimbingWheel wheel(
      ParameterValues(climb_info().parameters, resolver.resolve(plan.axis_values(job))));
  Integrator integrator(study.integrator);
  RunResult result = integrator.run(wheel, climb_info(), record);
  EXPECT_EQ(result.status, JobStatus::ok) << result.message;
  return result;
}

double observable(const RunResult& result, const std::string& name) {
  return result.observables[static_cast<std::size_t>(climb_info().observable_index(name))];
}

TEST(ClimbingWheel, ConfigDirectionOfTravelFollowsTheCycleSenseAndFiveDegreesIsNotClimbed) {
  const ModelRegistry models = test_support::all_models();
  const Study study = parse_study(test_support::config_path("climbing_wheel.yaml"), models);
  const Plan plan(study, climb_info());
  ASSERT_EQ(plan.job_count(), 28u);  // profile_angle (4) x kappa_a (7)
  const auto job = [](int angle, int kappa) {
    return static_cast<std::uint64_t>(7 * angle + kappa);
  };
  // Level profile, kappa_a = +-0.1: travelling right for kappa_a > 0, where (S1, S2) and the
  // hexagon both turn clockwise, and left for kappa_a < 0 (not an exact mirror image: each
  // disc is fixed to its arm on the same side).
  const RunResult right = config_job(study, job(0, 5)), left = config_job(study, job(0, 0));
  EXPECT_GT(observable(right, "speed"), 0.05);
  EXPECT_LT(observable(left, "speed"), -0.05);
  EXPECT_EQ(observable(right, "rotation_sense"), -1.0);
  EXPECT_EQ(observable(left, "rotation_sense"), 1.0);
  EXPECT_LT(observable(right, "roll_rate"), 0.0);
  EXPECT_GT(observable(left, "roll_rate"), 0.0);
  EXPECT_LT(observable(right, "speed_error"), 0.01 * observable(right, "speed"));
  // 5 deg at the calibrated values: at rest for kappa_a = 0, and at 0.1, past the onset on
  // the level and at 2.5 deg, the wheel cycles and goes down (docs/physics/
  // climbing-wheel.md#results: the contact damping decides, configs/climbing_band.yaml).
  const RunResult rests = config_job(study, job(2, 1)), strong = config_job(study, job(2, 5));
  EXPECT_LT(std::abs(observable(rests, "speed")), 1e-3);
  EXPECT_EQ(observable(rests, "rotation_sense"), 0.0);
  EXPECT_EQ(observable(strong, "rotation_sense"), -1.0);
  EXPECT_LT(observable(strong, "speed") + 3.0 * observable(strong, "speed_error"), 0.0);
  EXPECT_LT(observable(strong, "altitude_rate"), 0.0);
  std::printf(
      "[ measured ] config: speed 0 deg %.4g / %.4g m/s (kappa_a = +-0.1), 5 deg %.4g +- %.2g "
      "m/s (0.1), %.3g (passive)\n",
      observable(right, "speed"), observable(left, "speed"), observable(strong, "speed"),
      observable(strong, "speed_error"), observable(rests, "speed"));
}

TEST(ClimbingWheel, ConfigTerrainAtFiveDegreesIsNotClimbed) {
  const ModelRegistry models = test_support::all_models();
  const Study study = parse_study(test_support::config_path("climbing_terrain.yaml"), models);
  const RunResult result = config_job(study, 0, true);
  const std::size_t samples = result.series_times.size();
  ASSERT_GT(samples, 1u);
  const Vec2 uphill(std::cos(5 * kDegree), std::sin(5 * kDegree));
  double furthest = 0.0;
  for (std::size_t k = 0; k < samples; ++k) {
    furthest = std::max(furthest, Vec2(result.series[6 * k], result.series[6 * k + 1]).dot(uphill));
  }
  const Vec2 end(result.series[6 * (samples - 1)], result.series[6 * (samples - 1) + 1]);
  // The first crest is at terrain_start + lambda / 2 = 0.40 m along the incline.
  EXPECT_LT(furthest, 0.4);
  EXPECT_LT(end.dot(uphill), 0.0);
  EXPECT_EQ(observable(result, "rotation_sense"), -1.0);
  EXPECT_LT(std::abs(observable(result, "energy_residual")),
            1e-6 * observable(result, "motor_work"));
  std::printf("[ measured ] terrain at 5 deg: furthest %.4g m, end %.4g m along the incline\n",
              furthest, end.dot(uphill));
}

}  // namespace
}  // namespace oddsweep::studies
