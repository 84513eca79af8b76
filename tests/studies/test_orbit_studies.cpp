// Periodic orbits of the studies' models (engine/orbit) against their closed forms:
//   - the odd block above xi = 1 (docs/physics/odd-block.md#limit-cycle): radius
//     z_lim = tau_max/Gamma sqrt(I/kappa) and period 2 pi sqrt(I/kappa) to 1e-8, the trivial
//     multiplier within 1e-8 of 1, a stable cycle, mirrored by kappa_a -> -kappa_a (same
//     period, radius and multipliers); configs/odd_block_orbit.yaml's jobs, the one below
//     xi = 1 recorded as not converged with its reason; the same cycle from the Hopf mode
//     (seed: hopf), with one shot or four segments;
//   - the hexagon (configs/hexagon_cycle.yaml, Q = 2.6): the relative periodic orbit (closing
//     up to the wheel's rotation) against the settled transient of the same job, and by four
//     segments against one shot.
#include "evaluate.hpp"
#include "hexagon_wheel.hpp"
#include "hopf_seed.hpp"
#include "job_orbits.hpp"
#include "model_run.hpp"
#include "odd_block.hpp"
#include "orbit.hpp"
#include "plan.hpp"
#include "study.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>

namespace oddsweep::studies {
namespace {

using test_support::all_models;
using test_support::config_path;

constexpr double kPi = std::numbers::pi;

const ModelInfo& block_info() {
  static const ModelInfo info = odd_block_info();
  return info;
}

double value_of(const std::string& name) {
  return block_info()
      .parameters[static_cast<std::size_t>(block_info().parameter_index(name))]
      .default_value;
}

double z_lim() {
  return value_of("tau_max") / value_of("Gamma") * std::sqrt(value_of("I") / value_of("kappa"));
}
double natural_period() { return 2 * kPi * std::sqrt(value_of("I") / value_of("kappa")); }

Orbit block_orbit(double xi) {
  const double kappa_a = xi * value_of("Gamma") * std::sqrt(value_of("kappa") / value_of("I"));
  const OddBlock block(
      test_support::with_overrides(block_info(), {{"kappa_a", kappa_a}, {"z0", 0.6}}));
  std::string why;
  const OrbitSeed seed = transient_seed(block, FlowSettings{}, 30.0, 3.0, why);
  EXPECT_TRUE(why.empty()) << why;
  OrbitSettings settings;
  settings.tolerance = 1e-10;
  return converge_orbit(block, seed, settings, {}, 1);
}

TEST(OrbitStudies, OddBlockCycleIsTheClosedFormOfEq3) {
  for (const double xi : {1.05, 1.5, 2.0}) {
    const Orbit orbit = block_orbit(xi);
    ASSERT_TRUE(orbit.converged()) << "xi " << xi << ": " << orbit.reason;
    std::printf(
        "odd block xi %.2f: radius error %.2e, period error %.2e, trivial off circle %.2e\n", xi,
        std::hypot(orbit.state(0), orbit.state(1)) - z_lim(), orbit.period - natural_period(),
        orbit.trivial_deviation);
    EXPECT_NEAR(std::hypot(orbit.state(0), orbit.state(1)), z_lim(), 1e-8) << "xi " << xi;
    EXPECT_NEAR(orbit.period, natural_period(), 1e-8) << "xi " << xi;
    EXPECT_LT(orbit.trivial_deviation, 1e-8) << "xi " << xi;
    EXPECT_EQ(orbit.stability, Stability::stable) << "xi " << xi;
    // Mirrored drive: the same cycle turning the other way.
    const Orbit mirror = block_orbit(-xi);
    ASSERT_TRUE(mirror.converged()) << mirror.reason;
    EXPECT_NEAR(mirror.period, orbit.period, 1e-9);
    EXPECT_NEAR(std::hypot(mirror.state(0), mirror.state(1)), z_lim(), 1e-8);
    for (Eigen::Index i = 0; i < orbit.multipliers.size(); ++i) {
      EXPECT_NEAR(std::abs(mirror.multipliers(i)), std::abs(orbit.multipliers(i)), 1e-7);
    }
  }
}

TEST(OrbitStudies, OddBlockConfigRecordsEveryJobsOrbit) {
  const ModelRegistry models = all_models();
  const Study study = parse_study(config_path("odd_block_orbit.yaml"), models);
  const ModelInfo& info = models.find(study.model);
  const Plan plan(study, info);
  const OrbitTable table = job_orbits(study, info, plan, 1);
  ASSERT_EQ(table.jobs.size(), 4u);
  EXPECT_EQ(table.trivial, 1);
  const auto amplitude = static_cast<std::size_t>(
      std::find(study.observables.begin(), study.observables.end(), "amplitude") -
      study.observables.begin());
  for (const JobOrbit& row : table.jobs) {
    const double xi = plan.axis_values(row.job)[0];
    if (xi < 1) {
      EXPECT_FALSE(row.orbit.converged()) << "xi " << xi;
      EXPECT_FALSE(row.orbit.reason.empty());
      EXPECT_TRUE(std::isnan(row.observables[amplitude]));
      continue;
    }
    ASSERT_TRUE(row.orbit.converged()) << "xi " << xi << ": " << row.orbit.reason;
    EXPECT_NEAR(row.orbit.period, natural_period(), 1e-8) << "xi " << xi;
    EXPECT_EQ(row.orbit.stability, Stability::stable);
    // the observable on the orbit: |z| is z_lim at every sample
    EXPECT_NEAR(row.observables[amplitude], z_lim(), 1e-8) << "xi " << xi;
  }
}

TEST(OrbitStudies, OddBlockCycleFromItsHopfModeWithOneAndFourSegments) {
  // seed: hopf. The motor law is linear up to saturation, so l1 = 0 (degenerate): the radius
  // is where the mode's growth over a period changes sign (hopf_seed.hpp), then Newton. The
  // config's jobs with the Hopf seed and 4 segments: the same cycle; below xi = 1 the mode
  // decays at every amplitude, no seed, and why.
  for (const double xi : {1.05, 1.5, 2.0}) {
    const double kappa_a = xi * value_of("Gamma") * std::sqrt(value_of("kappa") / value_of("I"));
    const OddBlock block(test_support::with_overrides(block_info(), {{"kappa_a", kappa_a}}));
    std::string why;
    const OrbitSeed seed = job_hopf_seed(block, FlowSettings{}, 0, why);
    ASSERT_TRUE(why.empty()) << "xi " << xi << ": " << why;
    OrbitSettings settings;
    settings.tolerance = 1e-10;
    for (const int m : {1, 4}) {
      settings.segments = m;
      const Orbit orbit = converge_orbit(block, seed, settings, {}, 1);
      ASSERT_TRUE(orbit.converged()) << "xi " << xi << ", " << m << ": " << orbit.reason;
      std::printf(
          "odd block from the Hopf mode, xi %.2f, %d segments: radius error %.2e, period "
          "error %.2e (seed radius %.4f)\n",
          xi, m, std::hypot(orbit.state(0), orbit.state(1)) - z_lim(),
          orbit.period - natural_period(), std::hypot(seed.state(0), seed.state(1)));
      EXPECT_NEAR(std::hypot(orbit.state(0), orbit.state(1)), z_lim(), 1e-8) << xi << ", " << m;
      EXPECT_NEAR(orbit.period, natural_period(), 1e-8) << xi << ", " << m;
      EXPECT_LT(orbit.trivial_deviation, 1e-8) << xi << ", " << m;
      EXPECT_EQ(orbit.stability, Stability::stable) << xi << ", " << m;
    }
  }
  const ModelRegistry models = all_models();
  Study study = parse_study(config_path("odd_block_orbit.yaml"), models);
  study.orbit->hopf_seed = true;
  study.orbit->segments = 4;
  const ModelInfo& info = models.find(study.model);
  const Plan plan(study, info);
  const OrbitTable table = job_orbits(study, info, plan, 1);
  for (const JobOrbit& row : table.jobs) {
    const double xi = plan.axis_values(row.job)[0];
    EXPECT_EQ(row.orbit.source, "hopf");
    if (xi < 1) {
      EXPECT_EQ(row.orbit.status, OrbitStatus::no_seed) << orbit_status_name(row.orbit.status);
      EXPECT_NE(row.orbit.reason.find("decaying"), std::string::npos) << row.orbit.reason;
      continue;
    }
    ASSERT_TRUE(row.orbit.converged()) << "xi " << xi << ": " << row.orbit.reason;
    EXPECT_NEAR(row.orbit.period, natural_period(), 1e-8) << "xi " << xi;
  }
}

/// The hexagon's observable `name` of a run of job `job` of `study`, until t_end.
double transient_value(const Study& study, const ModelInfo& info, const Plan& plan,
                       std::uint64_t job, double t_end, const std::string& name) {
  Study until = study;
  until.integrator.t_end = t_end;
  Evaluator evaluator(until, info);
  const RunResult run = evaluator.run(plan.axis_values(job), {}, false);
  EXPECT_EQ(run.status, JobStatus::ok) << run.message;
  return run.observables[static_cast<std::size_t>(info.observable_index(name))];
}

TEST(OrbitStudies, HexagonOrbitIsTheSettledTransientOfHexagonCycle) {
  const ModelRegistry models = all_models();
  Study orbits = parse_study(config_path("hexagon_orbit.yaml"), models);
  orbits.orbit->continuation.reset();
  const Study cycle = parse_study(config_path("hexagon_cycle.yaml"), models);
  const ModelInfo& info = models.find(cycle.model);
  const Plan orbit_plan(orbits, info), cycle_plan(cycle, info);
  // hexagon_cycle's jobs 65 and 71: Q = 2.6 at kappa_a = 24e-3 and 30e-3, orbit jobs 0 and 1
  const std::pair<std::uint64_t, std::uint64_t> jobs[] = {{0, 65}, {1, 71}};
  for (const auto& [orbit_job, cycle_job] : jobs) {
    const double kappa_a = orbit_plan.axis_values(orbit_job)[0];
    ASSERT_EQ(cycle_plan.axis_values(cycle_job), (std::vector<double>{2.6, kappa_a}));
    Evaluator evaluator(orbits, info);
    const std::unique_ptr<Model> model = evaluator.build(orbit_plan.axis_values(orbit_job));
    const JobOrbit row = job_orbit(orbits, info, *model);
    ASSERT_TRUE(row.orbit.converged()) << row.orbit.reason;
    EXPECT_EQ(row.orbit.stability, Stability::stable);
    EXPECT_EQ(trivial_multipliers(*orbits.orbit, *model), 7);  // time, 3 rigid motions, momenta
    EXPECT_LT(row.orbit.trivial_deviation, 1e-4);  // Jordan blocks split by sqrt(rtol 1e-9)
    const auto on_orbit = [&](const std::string& name) {
      return row.observables[static_cast<std::size_t>(
          std::find(orbits.observables.begin(), orbits.observables.end(), name) -
          orbits.observables.begin())];
    };
    // The transient's own convergence: how much its settled value moves between windows
    // ending 5 s apart (the drift along the conserved quantities that rtol 1e-8 allows).
    const double settled = transient_value(cycle, info, cycle_plan, cycle_job, 15, "amplitude");
    const double earlier = transient_value(cycle, info, cycle_plan, cycle_job, 10, "amplitude");
    const double convergence = std::abs(settled - earlier);
    std::printf(
        "hexagon kappa_a %.3f: orbit A %.9f, transient A %.9f (t_end 15), %.9f (10): "
        "|orbit - transient| %.2e, transient's change %.2e; T %.9f vs %.9f\n",
        kappa_a, on_orbit("amplitude"), settled, earlier, std::abs(on_orbit("amplitude") - settled),
        convergence, row.orbit.period,
        transient_value(cycle, info, cycle_plan, cycle_job, 15, "period"));
    EXPECT_LE(std::abs(on_orbit("amplitude") - settled), 2 * convergence + 1e-9);
    EXPECT_NEAR(on_orbit("period"), row.orbit.period, 1e-9);  // crossings one period apart
  }
}

TEST(OrbitStudies, HexagonOrbitByFourSegmentsIsTheSingleShotsOrbit) {
  // The hexagon's relative periodic orbit (closing up to its rotation, its three momenta held)
  // by multiple shooting: the same period, turn and amplitude as one shot, its trivial
  // multipliers as near the circle (the Jordan blocks' split, sqrt(rtol 1e-9)).
  const ModelRegistry models = all_models();
  Study study = parse_study(config_path("hexagon_orbit.yaml"), models);
  study.orbit->continuation.reset();
  const ModelInfo& info = models.find(study.model);
  const Plan plan(study, info);
  Evaluator evaluator(study, info);
  const std::unique_ptr<Model> model = evaluator.build(plan.axis_values(0));
  const JobOrbit one = job_orbit(study, info, *model);
  study.orbit->segments = 4;
  const JobOrbit four = job_orbit(study, info, *model);
  ASSERT_TRUE(one.orbit.converged()) << one.orbit.reason;
  ASSERT_TRUE(four.orbit.converged()) << four.orbit.reason;
  std::printf(
      "hexagon, 4 segments against one shot: period %.2e, shift %.2e, amplitude %.2e; "
      "trivial off circle %.2e (one shot %.2e), largest nontrivial %.6f (%.6f)\n",
      four.orbit.period - one.orbit.period, four.orbit.shifts[0] - one.orbit.shifts[0],
      four.observables[0] - one.observables[0], four.orbit.trivial_deviation,
      one.orbit.trivial_deviation, four.orbit.largest_nontrivial, one.orbit.largest_nontrivial);
  EXPECT_NEAR(four.orbit.period, one.orbit.period, 1e-8);
  EXPECT_NEAR(four.orbit.shifts[0], one.orbit.shifts[0], 1e-8);
  for (std::size_t k = 0; k < one.observables.size(); ++k) {
    // (a transient's fitted growth rate and frequency are NaN on an orbit, either way)
    if (std::isnan(one.observables[k]) && std::isnan(four.observables[k])) continue;
    EXPECT_NEAR(four.observables[k], one.observables[k], 1e-7 * std::max(1.0, one.observables[k]))
        << study.observables[k];
  }
  EXPECT_LT(four.orbit.trivial_deviation, 1e-4);
  EXPECT_NEAR(four.orbit.largest_nontrivial, one.orbit.largest_nontrivial, 1e-6);
  EXPECT_EQ(four.orbit.stability, Stability::stable);
}

TEST(OrbitStudies, HexagonBranchNearThresholdGrowsAtTheL1Slope) {
  // The first points of configs/hexagon_orbit.yaml's branch: A^2 / (kappa_a - kappa_a,c) of
  // the converged cycles against l1's prediction, 336.7 rad^2/(N m/rad) for the observable
  // `amplitude` (configs/README.md, "Hopf criticality"; tests/studies/test_hexagon_wheel.cpp).
  const ModelRegistry models = all_models();
  Study study = parse_study(config_path("hexagon_orbit.yaml"), models);
  study.orbit->jobs = false;
  study.orbit->continuation->max_points = 4;
  const ModelInfo& info = models.find(study.model);
  const Plan plan(study, info);
  const OrbitTable table = job_orbits(study, info, plan, 1);
  ASSERT_EQ(table.branches.size(), 1u);
  const StudyBranch& b = table.branches[0];
  ASSERT_EQ(b.branch.points.size(), 4u) << b.branch.end;
  EXPECT_NEAR(b.branch.hopf_parameter, 21.843e-3, 1e-6);
  const auto amplitude = static_cast<std::size_t>(
      std::find(study.observables.begin(), study.observables.end(), "amplitude") -
      study.observables.begin());
  for (std::size_t k = 0; k < b.branch.points.size(); ++k) {
    const double excess = b.branch.points[k].parameter - b.branch.hopf_parameter;
    const double a = b.observables[k][amplitude];
    std::printf("hexagon branch: kappa_a,c + %.3g: A = %.6f, A^2/excess = %.4f\n", excess, a,
                a * a / excess);
    EXPECT_NEAR(a * a / excess, 336.7, 0.005 * 336.7);  // the O(A^4) term: 0.1 % at A = 0.08
    EXPECT_EQ(b.branch.points[k].orbit.stability, Stability::stable);
  }
}

}  // namespace
}  // namespace oddsweep::studies
