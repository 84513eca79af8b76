// The scheduler: runs every job of a plan on OpenMP threads and hands the results to the
// single writer.
//
// Each thread owns an Integrator (SUNDIALS memory reused across its jobs) and a
// ParameterResolver; jobs are taken dynamically (costs differ by orders of magnitude near a
// bifurcation). Jobs are processed in blocks of `block_size` indices: the threads compute a
// block, then the calling thread writes it, so memory is bounded by the block and not by the
// number of jobs, and HDF5 is only ever called from one thread. A job's result depends only on
// its parameters, never on the thread that ran it: results are bit-identical for any thread
// count.
#pragma once

#include "integrate.hpp"
#include "plan.hpp"
#include "registry.hpp"
#include "store.hpp"
#include "study.hpp"

#include <cstdint>
#include <span>
#include <string>

namespace oddsweep {

struct SweepOptions {
  int threads = 1;
  bool progress = false;          ///< print done/total, rate and ETA to stderr
  std::uint64_t block_size = 0;   ///< jobs per write block (0: 256 per thread, at least 1024)
};

struct SweepSummary {
  std::uint64_t jobs = 0;
  std::uint64_t ok = 0;
  std::uint64_t failed = 0;
  double seconds = 0;        ///< wall time of the sweep
  double write_seconds = 0;  ///< of which spent writing results
  SolverStats totals;        ///< summed over jobs
};

/// Computes one job: resolves its parameters, builds the model, integrates it, and selects
/// the study's observables. Never throws: failures become the job's status and message.
/// `stored` maps the study's observables to the model's table (stored_observable_indices).
JobResult run_job(std::uint64_t index, const Study& study, const ModelInfo& model,
                  const Plan& plan, std::span<const int> stored, ParameterResolver& resolver,
                  Integrator& integrator, bool record_series, SolverStats* stats = nullptr);
std::vector<int> stored_observable_indices(const Study& study, const ModelInfo& model);

/// Runs every job of the plan, writing through `writer`.
SweepSummary run_sweep(const Study& study, const ModelInfo& model, const Plan& plan,
                       ResultWriter& writer, const SweepOptions& options);

}  // namespace oddsweep
