// The stages of a run (calibrate -> take over -> sweep -> refine -> write -> search -> commit;
// run.cpp drives them) and the pieces the orchestration shares with them: the shard a process
// runs, the jobs its journal holds, provenance, the fault points of the crash-safety tests.
#pragma once

#include "calibrate.hpp"
#include "distribute.hpp"
#include "job_result.hpp"
#include "refine.hpp"
#include "search.hpp"
#include "store.hpp"

#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace oddsweep {

class JournalWriter;
class Plan;
class ReusableRows;
struct Study;

/// Fault injection for the crash-safety and signal tests (tests/engine/test_resume.cpp,
/// test_signals.cpp): with ODDSWEEP_FAULT=<point>[:<n>] the process kills itself with SIGKILL
/// at that point, exactly as a node failure or `kill -9` would; with ODDSWEEP_FAULT_SIGNAL=TERM
/// (or INT) it sends itself that signal instead, a stop request arriving in that stage.
/// Points: while_calibrating (the fit starts), after_records:<n> (n rows journaled),
/// while_writing (half the rows in the partial HDF5 file), while_searching (the threshold
/// search starts), before_rename, after_rename.
void fault_point(const char* point, std::uint64_t count = 0);

/// The study text the journal's run started from, next to the journal: a resume with a
/// changed study then says what changed, and `status` what the jobs are.
std::string journal_study_path(const std::string& journal_path);

/// The index range of a run's journal (its header's job count): the grid's jobs and, where
/// the run refines (not in a shard, which runs the grid only), refine.max_jobs more.
std::uint64_t journal_job_count(const Plan& plan, const Shard& shard);

/// Things that change every run, as a run, merge or search starts.
RunProvenance start_provenance(int threads, int ranks, const std::string& command);

/// Feeds rows (JobResults) to a consumer, e.g. from a journal or from shard files.
using RowSource = std::function<void(const std::function<void(JobResult&&)>&)>;

/// What the write stage put into a results file.
struct RowsWritten {
  std::uint64_t rows = 0;
  std::uint64_t failed = 0;  ///< jobs whose final row is not ok
  /// The latest rows of refined jobs (after the grid's), for the /refined group.
  std::map<std::uint64_t, JobResult> refined;
  /// Sampling studies: every job's observables, job-major (NaN where the job has no ok row),
  /// for the /sensitivity group.
  std::vector<double> sampled;
};

/// A sampling study's row into `sampled` (job-major over `jobs`, NaN where no ok row): the
/// latest row of a job replaces an earlier one. Every writer of a sampling study's rows (the
/// write stage, the merge) keeps them so, for the /sensitivity group.
void keep_sampled(std::vector<double>& sampled, const JobResult& r, std::uint64_t jobs);

/// Stage "write": the rows into the results file being built (a later row of a job replaces an
/// earlier one, as a retried job's does); the file stays partial until commit_results. Rows
/// of refined jobs are kept for write_refined_table.
RowsWritten write_rows(ResultWriter& writer, const Plan& plan, const RowSource& rows, bool quiet);

/// Stage "refine": the levels of the study's refine block (engine/study/refine.hpp) after the
/// grid, on rank 0. Each level's points are appended to `plan`, handed to the other ranks
/// (share_points), offered to `take_over(first, end)` (jobs first..end-1: it marks `done`
/// those whose rows it has, from a --reuse file) and run as one sweep of the jobs not `done`
/// (those of a resumed run are in the journal already); `value(job)` is the refined
/// observable of a finished job (NaN when it failed), `sink` takes the rows (the journal)
/// and must keep `value` current. Stops at the refinement's end or an interrupted level.
/// Returns the sweeps' sum.
SweepSummary refine_stage(Refinement& refinement, Plan& plan, const Study& study,
                          const ModelInfo& model, const std::function<double(std::uint64_t)>& value,
                          const std::vector<bool>& done,
                          const std::function<void(std::uint64_t, std::uint64_t)>& take_over,
                          const ResultSink& sink, const SweepOptions& options,
                          const MpiSession& mpi, bool quiet);

/// The other ranks' side of refine_stage: compute the jobs of each level rank 0 shares.
void refine_worker(Plan& plan, const Study& study, const ModelInfo& model,
                   const SweepOptions& options, const MpiSession& mpi);

/// The jobs of a run whose rows are safe in its journal (an interrupted run's, the ok rows of
/// a file retried, rows taken over from a --reuse file), which are not run again, and the
/// refined observable's value at every job whose row reached the journal: a refinement's
/// levels follow from them, this run's rows and an earlier one's alike.
class JournaledJobs {
 public:
  /// No job done yet, of a journal of `job_count` jobs (its header's).
  JournaledJobs(const Study& study, std::uint64_t job_count);
  /// A row that is safe before the job runs: its job is done.
  void mark_done(const JobResult& r);
  /// A row that reached the journal: its refined observable (NaN when it failed).
  void note_value(const JobResult& r);
  const std::vector<bool>& done() const { return done_; }
  /// Jobs marked done, i.e. not run by this run's sweeps.
  std::uint64_t already() const { return already_; }
  /// The refined observable at `job` (NaN when it failed or has no row yet).
  double value(std::uint64_t job) const { return values_[job]; }

 private:
  std::vector<bool> done_;
  std::uint64_t already_ = 0;
  int refined_observable_;  ///< position in the study's observables; -1: the study refines not
  std::vector<double> values_;
};

/// What a run took over from a --reuse file ("reused N rows of OLD.h5"), next to its journal:
/// a resumed run's results file still says which of its rows it reused.
std::string journal_history_path(const std::string& journal_path);

/// Stage "take over" (--reuse): the rows of the earlier file (`reusable`, read from `file`)
/// for the grid's jobs of `shard` not done, into the journal and marked done. Says how many
/// of its rows were taken over (and how many ran with a retry's settings). Returns how many.
std::uint64_t take_over_stage(ReusableRows& reusable, const std::string& file, const Plan& plan,
                              const Shard& shard, JournalWriter& journal, JournaledJobs& jobs,
                              bool quiet);

/// What the sweep stage ran.
struct SweptJobs {
  SweepSummary summary;      ///< the grid's sweep and the refinement's levels
  std::uint64_t to_run = 0;  ///< jobs that were to run: the grid's not done, the levels' not done
  /// Refined jobs' rows taken over from the --reuse file; nullopt without one, or when the
  /// refinement did not run (interrupted in the grid).
  std::optional<std::uint64_t> reused_refined;
};

/// Stage "sweep", then "refine" where `refinement` is given (not in a shard): the jobs of
/// `shard` not done in `jobs`, each finished row into `journal` (fault point after_records:<n>)
/// and its value into `jobs`; then the refinement's levels (refine_stage), each level's rows
/// that `reusable` holds taken over first. `options` gives the threads and the progress line.
SweptJobs sweep_stage(const Study& study, const ModelInfo& model, Plan& plan, const Shard& shard,
                      Refinement* refinement, JournalWriter& journal, JournaledJobs& jobs,
                      ReusableRows* reusable, SweepOptions options, const MpiSession& mpi,
                      bool quiet);

/// The /refined group of the file being built from the refinement's jobs and their rows;
/// `refinement` null: the refinement did not run (a shard, a merge of shards; `why` says
/// what runs it).
void write_refined_table(ResultWriter& writer, const Study& study, const Plan& plan,
                         const Refinement* refinement,
                         const std::map<std::uint64_t, JobResult>& rows, const std::string& why);

/// Stage "search": the study's threshold, located over the same models as the jobs (it reads
/// no row), as the /threshold group of the file being built. A threshold not found is stored
/// too (found = 0 and why): the jobs are never lost to it. A shard has no threshold: the
/// merge of the shards searches, once. Returns why it was not found ("" when it was, or
/// when there is nothing to search).
std::string search_stage(ResultWriter& writer, const Study& study, const ModelInfo& model,
                         const Plan& plan, const Shard& shard, int threads, bool quiet,
                         ThresholdResult* searched = nullptr);

/// Stage "sensitivity" of a sampling study (not in a shard, whose rows are a share of the
/// sample: the merge computes it): per observable, and per threshold of a search run per draw
/// (`threshold`, null without), the statistics over the design at each grid point
/// (sample_statistics.hpp), as the /sensitivity group.
void sensitivity_stage(ResultWriter& writer, const Study& study, const ModelInfo& model,
                       const Plan& plan, const Shard& shard, const RowsWritten& written,
                       const ThresholdResult* threshold, bool quiet);

/// Stage "orbit": the study's `orbit:` block over the grid's jobs, as the /orbit group (a
/// shard has none; its merge computes them).
void orbit_stage(ResultWriter& writer, const Study& study, const ModelInfo& model, const Plan& plan,
                 const Shard& shard, int threads, bool quiet);

/// Stage "lyapunov": the study's `lyapunov:` block over the grid's jobs, as the /lyapunov
/// group (a shard has none; its merge computes them).
void lyapunov_stage(ResultWriter& writer, const Study& study, const ModelInfo& model,
                    const Plan& plan, const Shard& shard, int threads, bool quiet);

/// The last step of a results file: its provenance, then the fsync and the rename into place.
void commit_results(ResultWriter& writer, const std::string& output, const Study& study,
                    RunProvenance provenance, bool quiet);

/// Stage "calibrate": the study's calibration, where it is needed: always with apply: true
/// (the sweep needs the fit; every rank and shard fits for itself, and since the fit is
/// deterministic they agree), else only where a file gets its /calibration group (`record`:
/// shards too, so that `merge` copies it instead of fitting again). With apply the fit becomes
/// the study's values before any job runs (SearchError when it did not converge or ends on a
/// bound); without, such a fit is a warning and the file says so.
std::optional<CalibrationResult> calibration_stage(Study& study, const ModelInfo& model,
                                                   int threads, bool record, bool quiet);

}  // namespace oddsweep
