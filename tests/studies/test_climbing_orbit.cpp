// The climbing wheel's rolling gait as a relative periodic orbit (studies/climbing_wheel.cpp,
// "Rolling as a symmetry"; configs/climbing_wheel_orbit.yaml; engine/orbit/orbit.hpp):
//   - rolling is a symmetry of the equations: f(G x) = DG f(x) for the roll by a face G (each
//     power) and for the translation along the incline, and G^k G^-k is the identity;
//   - the config's orbit on the level at kappa_a = 0.06 converges (one face per period, G^1);
//     its exact speed s / T lies within the standard error (batch means) of a long
//     transient's speed from the same rolling start, and the model's own observables on the
//     orbit's periodic continuation give that speed again;
//   - the mirror image, (kappa_a, disc_arm) -> (-kappa_a, -disc_arm) on the level, seeded
//     with the orbit's mirror image, converges and rolls the other way (G^-1) at the same
//     speed, with the same period and multipliers.
#include "climbing_wheel.hpp"
#include "evaluate.hpp"
#include "integrate.hpp"
#include "job_orbits.hpp"
#include "model_run.hpp"
#include "orbit.hpp"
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

const ModelInfo& climb_info() {
  static const ModelInfo info = climbing_wheel_info();
  return info;
}

const Study& orbit_study() {
  static const ModelRegistry models = test_support::all_models();
  static const Study study =
      parse_study(test_support::config_path("climbing_wheel_orbit.yaml"), models);
  return study;
}

/// The config's wheel at job `job` with some parameters replaced.
std::unique_ptr<Model> config_wheel(std::uint64_t job, const std::vector<Override>& overrides) {
  const Plan plan(orbit_study(), climb_info());
  Evaluator evaluator(orbit_study(), climb_info());
  return evaluator.build(plan.axis_values(job), overrides);
}

/// The study's stored observable `name` in a row of them.
double observable(const std::vector<double>& values, const std::string& name) {
  for (std::size_t k = 0; k < orbit_study().observables.size(); ++k) {
    if (orbit_study().observables[k] == name) return values[k];
  }
  return kNaN;
}

/// The mirror image x -> -x of a state of the level wheel, as a state of the mirrored wheel
/// (-kappa_a, -disc_arm): vertex v's image is vertex 1 - v (the labels keep their
/// counter-clockwise order and the bottom bond (0, 1) its place), x and the velocity's x
/// negated, disc angles and spins negated (polar angles phi -> pi - phi), quadratures kept.
Eigen::VectorXd mirrored_state(const ClimbingWheel& wheel, const Eigen::VectorXd& x) {
  Eigen::VectorXd out = x;
  const Lattice& l = wheel.lattice();
  const std::size_t P = l.coordinates();
  for (int v = 0; v < 6; ++v) {
    const int image = (7 - v) % 6;
    for (int axis = 0; axis < 2; ++axis) {
      const double sign = axis == 0 ? -1.0 : 1.0;
      const auto from = static_cast<std::size_t>(l.coordinate(v, axis));
      const auto into = static_cast<std::size_t>(l.coordinate(image, axis));
      out(static_cast<Eigen::Index>(into)) = sign * x(static_cast<Eigen::Index>(from));
      out(static_cast<Eigen::Index>(P + into)) = sign * x(static_cast<Eigen::Index>(P + from));
    }
    if (wheel.disc_count() > 0) {
      out(static_cast<Eigen::Index>(wheel.disc_angle(image))) =
          -x(static_cast<Eigen::Index>(wheel.disc_angle(v)));
      out(static_cast<Eigen::Index>(wheel.disc_spin(image))) =
          -x(static_cast<Eigen::Index>(wheel.disc_spin(v)));
    }
  }
  return out;
}

TEST(ClimbingOrbit, RollingIsASymmetryOfTheEquations) {
  for (const double disc_inertia : {0.0, 6.25e-5}) {
    const std::unique_ptr<Model> wheel =
        config_wheel(1, {{"disc_inertia", disc_inertia}, {"start_speed", 0.1}});
    const std::size_t n = wheel->state_size();
    Eigen::VectorXd x(static_cast<Eigen::Index>(n)), f(x.size()), gx(x.size()), fg(x.size());
    wheel->initial_state({x.data(), n});
    std::mt19937 random(7);
    std::normal_distribution<double> noise(0.0, 1.0);
    for (Eigen::Index i = 0; i < x.size(); ++i) x(i) += 1e-4 * noise(random);  // off symmetric
    wheel->rhs(0, {x.data(), n}, {f.data(), n});
    const auto linear_part = [&](const auto& map, const Eigen::VectorXd& v) {
      Eigen::VectorXd a(x.size()), b(x.size()), xv = x + v;
      map(x, a);
      map(xv, b);
      return Eigen::VectorXd(b - a);
    };
    for (const int power : {1, 2, -1, 5}) {
      const auto roll = [&](const Eigen::VectorXd& in, Eigen::VectorXd& out) {
        wheel->apply_discrete_symmetry(power, {in.data(), n}, {out.data(), n});
      };
      roll(x, gx);
      wheel->rhs(0, {gx.data(), n}, {fg.data(), n});
      const Eigen::VectorXd dg_f = linear_part(roll, f);
      const auto m = static_cast<Eigen::Index>(n - wheel->quadratures());
      EXPECT_LT((fg - dg_f).head(m).lpNorm<Eigen::Infinity>(),
                1e-9 * f.head(m).lpNorm<Eigen::Infinity>())
          << "power " << power << ", disc_inertia " << disc_inertia;
      Eigen::VectorXd back(x.size());
      wheel->apply_discrete_symmetry(-power, {gx.data(), n}, {back.data(), n});
      EXPECT_LT((back - x).lpNorm<Eigen::Infinity>(), 1e-15) << power;
    }
    wheel->apply_symmetry(0, 0.3, {x.data(), n}, {gx.data(), n});
    wheel->rhs(0, {gx.data(), n}, {fg.data(), n});
    EXPECT_LT((fg - f).lpNorm<Eigen::Infinity>(), 1e-9 * f.lpNorm<Eigen::Infinity>());
  }
}

TEST(ClimbingOrbit, LevelRollingOrbitHasTheTransientsSpeedAndItsMirrorRollsBack) {
  const Study& study = orbit_study();
  const std::unique_ptr<Model> wheel = config_wheel(0, {});
  const JobOrbit rolling = job_orbit(study, climb_info(), *wheel);
  ASSERT_TRUE(rolling.orbit.converged()) << rolling.orbit.reason;
  ASSERT_EQ(rolling.orbit.shifts.size(), 1u);
  const double speed = rolling.orbit.shifts[0] / rolling.orbit.period;
  // A long transient from the same rolling start: its speed and batch-means standard error.
  const std::unique_ptr<Model> transient = config_wheel(0, {{"window", 20.0}});
  IntegratorSettings settings = study.integrator;
  settings.t_end = 30;
  Integrator integrator(settings);
  const RunResult run = integrator.run(*transient, climb_info(), false);
  ASSERT_EQ(run.status, JobStatus::ok) << run.message;
  const auto index = [](const char* name) {
    return static_cast<std::size_t>(climb_info().observable_index(name));
  };
  const double mean = run.observables[index("speed")];
  const double error = run.observables[index("speed_error")];
  std::printf(
      "[ measured ] level, kappa_a = 0.06: orbit T = %.6f s, s = %.6f m, speed %.6f m/s "
      "(%s, largest nontrivial |mu| %.4f, %d iterations); transient %.6f +- %.2g m/s; "
      "observable on the orbit %.6f\n",
      rolling.orbit.period, rolling.orbit.shifts[0], speed, stability_name(rolling.orbit.stability),
      rolling.orbit.largest_nontrivial, rolling.orbit.iterations, mean, error,
      observable(rolling.observables, "speed"));
  EXPECT_GT(speed, 0.05);  // rolls right, uphill of nothing: the level
  // One face per period: more than the side a, less than a rounded hexagon rolling without
  // slip (a + r_v pi/3); the values of docs/physics/climbing-wheel.md#the-rolling-orbit.
  EXPECT_GT(rolling.orbit.shifts[0], 0.075);
  EXPECT_LT(rolling.orbit.shifts[0], 0.075 + 0.025 * std::numbers::pi / 3);
  EXPECT_NEAR(rolling.orbit.period, 0.7643, 5e-5);
  EXPECT_NEAR(rolling.orbit.shifts[0], 0.09123, 5e-6);
  EXPECT_NEAR(rolling.orbit.largest_nontrivial, 0.603, 5e-4);
  EXPECT_NEAR(speed, mean, error);
  EXPECT_EQ(rolling.orbit.stability, Stability::stable);
  EXPECT_LT(rolling.orbit.trivial_deviation, 1e-4);  // time shift and translation along
  // The model's own speed over the orbit's continuation (a least-squares slope over a window
  // of whole and part faces) is s / T up to the part face's bounce.
  EXPECT_NEAR(observable(rolling.observables, "speed"), speed, 2e-3 * speed);

  // Mirror image on the level, x -> -x with (kappa_a, disc_arm) -> (-kappa_a, -disc_arm):
  // seeded with the orbit's mirror image, Newton stays on it; it rolls the other way round
  // (G^-1) at the same speed, with the same period and multipliers.
  const auto mirror_wheel = config_wheel(0, {{"kappa_a", -0.06}, {"disc_arm", -1}});
  const auto& mirror = dynamic_cast<const ClimbingWheel&>(*mirror_wheel);
  OrbitSeed seed{mirrored_state(mirror, rolling.orbit.state),
                 rolling.orbit.period,
                 {-rolling.orbit.shifts[0]},
                 "mirror"};
  const OrbitSettings orbit = orbit_settings(*study.orbit);
  const std::vector<OrbitSymmetry> along = orbit_symmetries(*study.orbit, climb_info(), mirror);
  Study backwards = study;
  backwards.orbit->rolls = -1;
  const Orbit back = converge_orbit(mirror, seed, orbit, along, 2, {},
                                    orbit_discrete(*backwards.orbit, climb_info(), mirror));
  ASSERT_TRUE(back.converged()) << back.reason;
  EXPECT_NEAR(back.period, rolling.orbit.period, 1e-6 * rolling.orbit.period);
  EXPECT_NEAR(back.shifts[0], -rolling.orbit.shifts[0], 1e-6 * rolling.orbit.shifts[0]);
  EXPECT_NEAR(back.largest_nontrivial, rolling.orbit.largest_nontrivial, 1e-4);
  EXPECT_EQ(back.stability, Stability::stable);
}

}  // namespace
}  // namespace oddsweep::studies
