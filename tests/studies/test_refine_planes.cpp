// Adaptive refinement on the two threshold planes of the paper's models, through the engine's
// own path (the scheduler runs the grid, refine_stage the levels): configs/hopf_xi_refine.yaml,
// the odd block's (Q, xi) plane, and configs/hexagon_refine.yaml, the odd wheel's
// (Q, kappa_a) plane, both refined on the sign of the simulated growth rate. On every line of
// constant Q that the refinement made (the grid's and the refined ones), the boundary between
// decaying and growing jobs is bracketed within the final cell size, and that bracket lies
// within one final cell of the threshold the engine's search locates on the same line (the
// linearisation's: xi_c = 1 for the block, docs/physics/odd-block.md; kappa_a,c ~ 1/Q for the
// wheel, docs/physics/lattice.md#odd-wheel). Every plane takes at least 10x fewer jobs than
// the uniform grid of the final resolution; the counts are printed.
#include "model_run.hpp"
#include "plan.hpp"
#include "refine.hpp"
#include "schedule.hpp"
#include "search.hpp"
#include "stages.hpp"
#include "study.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <string>
#include <vector>

namespace oddsweep::studies {
namespace {

using test_support::all_models;
using test_support::config_path;

struct Plane {
  std::uint64_t jobs = 0;     ///< grid and refined
  std::uint64_t uniform = 0;  ///< the uniform grid of the final cell size
  std::size_t lines = 0;      ///< lines of constant Q checked
};

/// Runs the config's grid and refinement (2 threads), then checks, on every line of constant
/// `across` (the first axis), the sign boundary of the refined observable along the second
/// axis against the threshold search on that line.
Plane refine_and_check(const std::string& config) {
  const ModelRegistry registry = all_models();
  const Study study = parse_study(config_path(config), registry);
  const ModelInfo& model = registry.find(study.model);
  Plan plan(study, model);
  const auto k = static_cast<std::size_t>(
      std::find(study.observables.begin(), study.observables.end(), study.refine->observable) -
      study.observables.begin());
  std::vector<double> values(plan.job_capacity(), std::numeric_limits<double>::quiet_NaN());
  const ResultSink sink = [&](std::span<const JobResult> rows) {
    for (const auto& r : rows) {
      EXPECT_EQ(r.status, JobStatus::ok) << "job " << r.index << ": " << r.message;
      values[r.index] = r.observables[k];
    }
  };
  SweepOptions options;
  options.threads = 2;
  run_sweep(study, model, plan, sink, options);
  Refinement refinement(*study.refine, plan.axes());
  const std::vector<bool> done(plan.job_capacity(), false);
  const MpiSession mpi;
  refine_stage(
      refinement, plan, study, model, [&](std::uint64_t job) { return values[job]; }, done, {},
      sink, options, mpi, true);
  EXPECT_EQ(refinement.levels(), study.refine->depth) << refinement.stop_reason();

  // Per line of constant Q: the largest value of the searched axis that decays, the
  // smallest that grows.
  std::map<double, std::pair<double, double>> bracket;
  for (std::uint64_t job = 0; job < plan.job_count(); ++job) {
    const std::vector<double> at = plan.axis_values(job);
    auto [it, fresh] = bracket.try_emplace(at[0], -std::numeric_limits<double>::infinity(),
                                           std::numeric_limits<double>::infinity());
    (void)fresh;
    if (values[job] < 0) it->second.first = std::max(it->second.first, at[1]);
    if (values[job] > 0) it->second.second = std::min(it->second.second, at[1]);
  }
  // The located threshold on every one of those lines.
  Study lines = study;
  lines.axes[0].values.clear();
  for (const auto& [q, ends] : bracket) lines.axes[0].values.push_back(q);
  const ThresholdResult threshold = search_threshold(lines, model, Plan(lines, model), 2);
  const std::vector<double>& grid = study.axes[1].values;
  const double cell = (grid[1] - grid[0]) / std::ldexp(1.0, study.refine->depth);
  std::size_t line = 0;
  for (const auto& [q, ends] : bracket) {
    const ThresholdPoint& located = threshold.points.at(line++);
    EXPECT_TRUE(located.found) << located.message;
    const auto [below, above] = ends;
    EXPECT_LE(above - below, cell * (1 + 1e-9)) << "Q " << q;
    EXPECT_GE(located.value, below - cell) << "Q " << q;
    EXPECT_LE(located.value, above + cell) << "Q " << q;
  }
  Plane plane;
  plane.jobs = plan.job_count();
  plane.lines = bracket.size();
  plane.uniform = 1;
  for (const Axis& axis : study.axes) {
    plane.uniform *= (axis.values.size() - 1) * (std::uint64_t{1} << study.refine->depth) + 1;
  }
  std::printf(
      "%s: %llu jobs (grid %llu + refined %llu), uniform grid of the final cell %llu "
      "(%.1fx), %zu lines of constant Q checked\n",
      config.c_str(), static_cast<unsigned long long>(plane.jobs),
      static_cast<unsigned long long>(plan.grid_job_count()),
      static_cast<unsigned long long>(refinement.refined_jobs()),
      static_cast<unsigned long long>(plane.uniform),
      static_cast<double>(plane.uniform) / static_cast<double>(plane.jobs), plane.lines);
  return plane;
}

TEST(RefinePlanes, OddBlockBoundaryIsTheHopfThresholdAtEveryQ) {
  const Plane plane = refine_and_check("hopf_xi_refine.yaml");
  EXPECT_EQ(plane.lines, 4u * 64u + 1u);  // every Q line of the final resolution is reached
  EXPECT_LE(10 * plane.jobs, plane.uniform);
}

TEST(RefinePlanes, HexagonBoundaryIsTheLocatedThresholdCurve) {
  const Plane plane = refine_and_check("hexagon_refine.yaml");
  EXPECT_EQ(plane.lines, 2u * 64u + 1u);
  EXPECT_LE(10 * plane.jobs, plane.uniform);
}

}  // namespace
}  // namespace oddsweep::studies
