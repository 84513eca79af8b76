// The `orbit:` block of a study, run: at every job of the grid the model is built at the
// job's point, a transient seeds the shooting, the orbit converges (or says why not), and its
// Floquet multipliers and the model's observables on it are the job's orbit row. A stage after
// the sweep, like the threshold search: it reads no row of the jobs and changes none.
#pragma once

#include "branch.hpp"
#include "orbit.hpp"
#include "plan.hpp"
#include "registry.hpp"
#include "study.hpp"

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace oddsweep {

/// One job's orbit: its status and reason (converged or not), period, multipliers, stability
/// and the study's stored observables on the orbit (NaN where not converged).
struct JobOrbit {
  std::uint64_t job = 0;
  Orbit orbit;
  std::vector<double> observables;
  /// A recorded job's (record.jobs) series over one period of its orbit: times and rows
  /// (orbit_series); empty otherwise or where not converged.
  std::vector<double> series_times, series;
};

/// One branch of the study's continuation, at one point of the threshold's curve, with the
/// study's observables on each of its cycles.
struct StudyBranch {
  std::vector<double> axis_values;  ///< of the curve's axes
  Branch branch;
  std::vector<std::vector<double>> observables;  ///< per branch point, the study's order
};

struct OrbitTable {
  OrbitSpec spec;
  std::vector<std::string> symmetries;      ///< as the study names them
  std::vector<std::string> symmetry_units;  ///< of each (ModelInfo::symmetries: m, rad)
  std::vector<std::string> observables;     ///< the study's stored observables
  std::size_t multipliers = 0;              ///< per job: the motion's size
  int trivial = 1;                          ///< the trivial multipliers per orbit
  std::vector<JobOrbit> jobs;               ///< the grid's, in job order (empty with jobs: false)
  /// With `continuation`: one branch per point of the threshold's curve (search.hpp), each
  /// started at that point's Hopf point; the curve's axes and each branch's values of them.
  std::vector<std::string> branch_axes;
  std::vector<StudyBranch> branches;
};

/// The orbit settings of the block (tolerances, iterations, monodromy, margin).
OrbitSettings orbit_settings(const OrbitSpec& spec);

/// The symmetries a study's orbit block names, acting through `model`'s apply_symmetry.
std::vector<OrbitSymmetry> orbit_symmetries(const OrbitSpec& spec, const ModelInfo& info,
                                            const Model& model);

/// The discrete part of the closing the block asks for (`rolls`), acting through `model`'s
/// apply_discrete_symmetry; power 0 without rolls. Throws StudyError for a model without one.
DiscreteSymmetry orbit_discrete(const OrbitSpec& spec, const ModelInfo& info, const Model& model);

/// The trivial multipliers: the block's `trivial`, else 1 (the time shift) plus the zero
/// modes of the model's linearisation on its motion (rigid motions and their momenta), else
/// 1 plus the symmetries named.
int trivial_multipliers(const OrbitSpec& spec, const Model& model);

/// The orbit of one model instance from the block's transient seed, with the observables.
JobOrbit job_orbit(const Study& study, const ModelInfo& info, const Model& model);

/// Every grid job's orbit, on `threads` threads (deterministic: each job's result depends on
/// its point alone), and with `continuation` the branches: the threshold located again (as
/// the search stage does; it reads no row) and one branch per curve point, each a task of
/// its own. A job whose model cannot be built is a row with that reason; a branch that cannot
/// start says why in its `end`.
/// A branch's progress (BranchSettings::on_point): its index in OrbitTable::branches, its points
/// so far and the last one's parameter; called from the branches' threads.
using BranchProgress = std::function<void(std::size_t branch, std::size_t points, double p)>;

OrbitTable job_orbits(const Study& study, const ModelInfo& info, const Plan& plan, int threads,
                      const BranchProgress& progress = {});

/// "orbit: 118 of 123 jobs converged (41 stable, 77 unstable); ..." for the run's messages.
std::string orbit_summary(const OrbitTable& table);

/// One line per branch for the run's messages: "branch 1 of 3 (Q = 2.6): 29 points, kappa_a
/// 0.0218 .. 0.04 (29 stable), fold at 0.02295; ends: left [0, 0.04]", or why it did not start.
std::vector<std::string> branch_summaries(const OrbitTable& table);

}  // namespace oddsweep
