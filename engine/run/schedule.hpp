// The scheduler: runs the jobs of a plan on OpenMP threads and hands the results to one sink.
//
// Each thread owns an Evaluator (evaluate.hpp: its Integrator, SUNDIALS memory reused across
// its jobs, and its ParameterResolver); jobs are taken dynamically (costs differ by orders of
// magnitude near a bifurcation). Each finished row goes to the sink (the journal, or an MPI buffer)
// at once, one row at a time under a mutex; HDF5 is written later, from the journal, on one thread.
// Job indices are handed out in blocks, so memory is bounded by the block and not by the
// number of jobs. A
// job's result depends only on its parameters, never on the thread that ran it: results are
// bit-identical for any thread count.
//
// Stopping (SIGTERM at a wall-time limit, SIGINT; engine/core/stop.hpp): a stop request makes
// the threads start no new job; running jobs may finish within the grace time, after which
// they are abandoned (status interrupted, never stored) so the process exits promptly and a
// resumed run redoes exactly them.
#pragma once

#include "job_result.hpp"
#include "parallel.hpp"
#include "plan.hpp"
#include "registry.hpp"
#include "stop.hpp"
#include "study.hpp"

#include <chrono>
#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <vector>

namespace oddsweep {

/// The progress's default interval: on a terminal (one line overwritten in place), and into a
/// file or a pipe (one line each time: a log of a day's run stays a few thousand lines).
constexpr double kProgressTerminalSeconds = 0.5;
constexpr double kProgressFileSeconds = 10.0;

struct SweepOptions {
  int threads = 1;
  bool progress = false;         ///< print done/total, rate and ETA to stderr
  double progress_interval = 0;  ///< seconds between progress lines; 0: kProgress*Seconds
  std::uint64_t block_size = 0;  ///< jobs per sink call (0: 256 per thread, at least 1024)
  /// Jobs to run; empty: every job. Jobs it rejects produce no result (done or other shards).
  std::function<bool(std::uint64_t)> selected;
  std::uint64_t selected_count = 0;  ///< how many jobs `selected` accepts (for progress)
};

struct SweepSummary {
  std::uint64_t jobs = 0;  ///< jobs run
  std::uint64_t ok = 0;
  std::uint64_t failed = 0;
  bool interrupted = false;  ///< a stop request ended the sweep early
  double seconds = 0;        ///< wall time of the sweep
  double sink_seconds = 0;   ///< of which spent in the sink (I/O)
  SolverStats totals;        ///< summed over jobs

  /// Adds the sweep after this one (a block of it, a refinement's level): counts, times and
  /// statistics sum; the whole is interrupted when either part is.
  SweepSummary& operator+=(const SweepSummary& next);
};

/// Receives each block of finished jobs (any order of indices), on the calling thread.
using ResultSink = std::function<void(std::span<const JobResult>)>;

/// The threads of one process and their per-thread solver state, kept across blocks.
class JobRunner {
 public:
  JobRunner(const Study& study, const ModelInfo& model, const Plan& plan, int threads,
            bool progress, std::uint64_t progress_total, double progress_interval = 0);
  ~JobRunner();
  JobRunner(const JobRunner&) = delete;
  JobRunner& operator=(const JobRunner&) = delete;

  /// Runs the given jobs (dynamic schedule), handing each finished row to `sink` as soon as it
  /// is finished (calls are serialised by a mutex; the sink does no HDF5). Jobs abandoned or
  /// not started on a stop request are not rows: a resumed run recomputes them. Throws
  /// StoreError when the sink fails (no new job starts after that). Returns the block's jobs,
  /// ok and failed, and its time in the sink; the sweep adds the rest.
  SweepSummary run(std::span<const std::uint64_t> jobs, const ResultSink& sink);
  SolverStats totals() const;
  int threads() const;
  /// Finishes the progress line.
  void finish_progress();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Runs the selected jobs of the plan in this process, passing their results to `sink`.
SweepSummary run_sweep(const Study& study, const ModelInfo& model, const Plan& plan,
                       const ResultSink& sink, const SweepOptions& options);

/// Blocks of selected job indices in index order, `block` at a time.
class JobBlocks {
 public:
  JobBlocks(std::uint64_t total, std::uint64_t block, std::function<bool(std::uint64_t)> selected)
      : total_(total), block_(block), selected_(std::move(selected)) {}
  /// The next block; empty when every job has been handed out.
  std::vector<std::uint64_t> next();

 private:
  std::uint64_t total_;
  std::uint64_t block_;
  std::function<bool(std::uint64_t)> selected_;
  std::uint64_t cursor_ = 0;
};

/// The default block size for `threads` threads.
std::uint64_t default_block_size(int threads);

}  // namespace oddsweep
