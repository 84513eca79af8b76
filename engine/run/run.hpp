// What `oddsweep run`, `merge` and `status` do, behind the command line: the orchestration of
// study -> plan -> (journal <- scheduler) -> results file, with locks, signals, resume,
// retries, shards and MPI ranks. cli.cpp only parses arguments and maps errors to exit codes.
#pragma once

#include "distribute.hpp"
#include "registry.hpp"

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace oddsweep {

struct RunOptions {
  std::string study_path;
  std::string output;      ///< default: the study's `output`; a folder gets <study>.h5
  bool overwrite = false;  ///< replace an existing file that is not this run's results
  int threads = 0;         ///< 0: SLURM_CPUS_PER_TASK, OMP_NUM_THREADS or all cores
  std::string shard;       ///< "i/n", 0-based i; default: a Slurm array task's share
  bool dry_run = false;
  bool dry_run_all = false;      ///< --all: --dry-run lists every job, not the first five
  int estimate_jobs = 0;         ///< --estimate N: --dry-run times N pilot jobs (nothing written)
  double progress_interval = 0;  ///< --progress-interval; 0: schedule.hpp's defaults
  bool resume = false;           ///< continue from the journal of an interrupted run
  bool retry_failed = false;     ///< rerun only the failed jobs of a finished run
  std::string reuse;             ///< an earlier results file whose repeated jobs are taken over
  bool progress = false;
  bool quiet = false;
  double grace_seconds = 5.0;  ///< after SIGTERM/SIGINT, before running jobs are abandoned
  std::string command_line;    ///< recorded in the provenance
  // Integrator settings that replace the study's for --retry-failed (recorded in provenance).
  std::optional<double> rtol, atol;
  std::optional<long> max_steps;
};

/// Runs a study; returns the exit code of cli.hpp (0, 1 some jobs failed, 5 interrupted).
/// Throws oddsweep errors for the CLI to report.
int run_study(const RunOptions& options, const ModelRegistry& registry, const MpiSession& mpi);

/// The memory a merge's block of rows may take (merge_shards): 64 MiB, held by columns
/// (RowBlock::slot_bytes: 56 bytes a row and 8 an observable), 700,000 rows of a study of 5
/// observables, so that 10^6 rows are merged in two blocks.
inline constexpr std::size_t kMergeMemoryBudget = std::size_t{64} << 20;

/// Builds one results file from the shard files of a sharded run: the same values in every
/// dataset as a single-process run. Refuses shards of different studies or shard counts and
/// reports missing or duplicated shards and jobs by index. Its output is checked as every
/// command's (output_check.hpp): another study's results or any other file only with
/// `overwrite`, a run's own files and the shards never. Merges by blocks of whole chunks of
/// the merged file, each block's rows read from every shard, checked and written once:
/// memory is one block of at most `memory_budget` bytes of rows (and the failed jobs'
/// messages) plus one open shard, whatever the number of rows and shards.
///
/// With MergeKind::virtual_datasets (`merge --virtual`) nothing is copied: the merged file's
/// per-job datasets are HDF5 virtual datasets over the shards' rows (store.hpp), which must
/// stay in place; every shard's rows are still read once and checked as the copying merge
/// checks them, and the groups computed after the sweep (threshold, orbit, sensitivity, the
/// refinement's "not run") are written into the file as real datasets.
enum class MergeKind { copy, virtual_datasets };
int merge_shards(const std::vector<std::string>& shards, const std::string& output, bool overwrite,
                 const ModelRegistry& registry, int threads, bool quiet,
                 const std::string& command_line, std::size_t memory_budget = kMergeMemoryBudget,
                 MergeKind kind = MergeKind::copy);

/// `oddsweep search RESULTS [--study S] [-o OUT]`: locates the threshold again over the jobs of
/// a finished results file, with the threshold block of S (default: the file's own study),
/// without running a job. S must agree with the file's study in everything but its threshold
/// (and what else leaves the jobs unchanged: engine/study/identity.hpp). Writes OUT (default: the
/// file itself, replaced atomically; another OUT is checked as every command's output:
/// output_check.hpp). Returns 0, or 6 when the threshold is not found (the file
/// is written with found = 0).
int search_results(const std::string& results, const std::string& study_path,
                   const std::string& output, bool overwrite, const ModelRegistry& registry,
                   int threads, bool quiet, const std::string& command_line);

/// `oddsweep status OUT`: a running or interrupted run from its journal and lock, a finished
/// one from its results file. The registry reads the study beside the journal (a refining
/// run's journal spans its refined jobs' indices too).
/// With `json`, one JSON object (docs/json.md).
int print_status(const std::string& output, const ModelRegistry& registry, bool json = false);

/// `oddsweep clean OUT`: removes the journal (with its study and repair copies), the partial
/// file and the lock that a run which is not running left beside OUT; OUT itself stays.
/// StateError while a process holds the lock (a live run). Returns 0.
int clean_run(const std::string& output, bool quiet);

/// The expanded plan as `--dry-run` prints it: its first kShownJobs jobs and how many follow,
/// or every job with `all`.
void print_plan(const Study& study, const ModelInfo& model, const Plan& plan,
                const std::string& output, bool all = false);
constexpr std::uint64_t kShownJobs = 5;

/// Numbers in messages: up to 10 significant digits, no trailing zeros.
std::string format_value(double v);

}  // namespace oddsweep
