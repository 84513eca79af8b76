#include "run.hpp"

#include "calibrate.hpp"
#include "error.hpp"
#include "evaluate.hpp"
#include "exit_codes.hpp"
#include "identity.hpp"
#include "integrate.hpp"
#include "journal.hpp"
#include "output_check.hpp"
#include "plan.hpp"
#include "safe_file.hpp"
#include "refine.hpp"
#include "reuse.hpp"
#include "schedule.hpp"
#include "stages.hpp"
#include "stop.hpp"
#include "search.hpp"
#include "store.hpp"
#include "study.hpp"
#include "threads.hpp"
#include "warnings.hpp"

#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <limits>
#include <map>
#include <optional>
#include <sstream>
#include <unordered_map>
#include <unordered_set>

namespace oddsweep {

namespace {

/// --shard i/n, else a Slurm array task's own share, else everything. A shard runs at least
/// one of the grid's `jobs` (shards run the grid only), so n is at most that.
Shard choose_shard(const std::string& option, std::uint64_t jobs) {
  // The results file keeps n as a 32-bit attribute (its reader: at most 2^31 - 1).
  static_assert(kMaxGridJobs <=
                static_cast<std::uint64_t>(std::numeric_limits<std::int32_t>::max()));
  // Digits only, read into 64 bits: a larger value is refused, never wrapped.
  const auto parse = [](const std::string& text, const std::string& what) {
    std::uint64_t v = 0;
    const char* end = text.data() + text.size();
    const auto [at, error] = std::from_chars(text.data(), end, v);
    if (text.empty() || at != end || error == std::errc::invalid_argument) {
      throw StudyError(what + ": '" + excerpt(text) + "' is not a non-negative integer");
    }
    if (error == std::errc::result_out_of_range) {
      throw StudyError(what + ": " + excerpt(text) + " is beyond the 64-bit integers");
    }
    return v;
  };
  std::uint64_t index = 0;
  std::uint64_t count = 1;
  std::string source = "--shard";
  if (!option.empty()) {
    const auto slash = option.find('/');
    if (slash == std::string::npos) throw StudyError("--shard: write it as i/n, e.g. 0/4");
    index = parse(option.substr(0, slash), "--shard");
    count = parse(option.substr(slash + 1), "--shard");
  } else if (const char* id = std::getenv("SLURM_ARRAY_TASK_ID")) {
    const char* count_text = std::getenv("SLURM_ARRAY_TASK_COUNT");
    const char* min_text = std::getenv("SLURM_ARRAY_TASK_MIN");
    if (!count_text) {
      throw StudyError("SLURM_ARRAY_TASK_ID is set but SLURM_ARRAY_TASK_COUNT is not");
    }
    const std::uint64_t task = parse(id, "SLURM_ARRAY_TASK_ID");
    const std::uint64_t min = min_text ? parse(min_text, "SLURM_ARRAY_TASK_MIN") : 0;
    if (task < min) {
      throw StudyError("SLURM_ARRAY_TASK_ID " + std::to_string(task) +
                       " is below SLURM_ARRAY_TASK_MIN " + std::to_string(min));
    }
    index = task - min;
    count = parse(count_text, "SLURM_ARRAY_TASK_COUNT");
    source = "the Slurm array task's shard (SLURM_ARRAY_TASK_ID - MIN of COUNT)";
  }
  const std::string shard = source + " " + std::to_string(index) + "/" + std::to_string(count);
  if (count == 0 || index >= count) throw StudyError(shard + ": need 0 <= i < n");
  if (count > jobs) {
    throw StudyError(shard + ": " + std::to_string(count) + " shards for the " +
                     std::to_string(jobs) +
                     " jobs of the study's grid; a shard runs at least "
                     "one job, so n is at most " +
                     std::to_string(jobs));
  }
  Shard chosen;
  chosen.index = static_cast<std::uint32_t>(index);
  chosen.count = static_cast<std::uint32_t>(count);
  return chosen;
}

double grace_seconds_for_signals = 5.0;
extern "C" void on_stop_signal(int) {
  request_stop(std::chrono::milliseconds(static_cast<long>(grace_seconds_for_signals * 1000)));
}

/// Turns SIGTERM and SIGINT into a stop request (engine/core/stop.hpp) while a command writes:
/// from before its lock is taken until its last stage ends, so that every stage ends as
/// interrupted (exit 5, its lock and partial file removed) instead of being killed.
class StopSignals {
 public:
  explicit StopSignals(double grace) {
    grace_seconds_for_signals = grace;
    clear_stop_request();
    struct sigaction sa {};
    sa.sa_handler = on_stop_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGTERM, &sa, &old_term_);
    sigaction(SIGINT, &sa, &old_int_);
  }
  ~StopSignals() {
    sigaction(SIGTERM, &old_term_, nullptr);
    sigaction(SIGINT, &old_int_, nullptr);
  }
  StopSignals(const StopSignals&) = delete;
  StopSignals& operator=(const StopSignals&) = delete;

 private:
  struct sigaction old_term_ {};
  struct sigaction old_int_ {};
};

}  // namespace

std::string format_value(double v) {
  std::ostringstream os;
  os << std::setprecision(10) << v;
  return os.str();
}

void print_plan(const Study& study, const ModelInfo& model, const Plan& plan,
                const std::string& output, bool all) {
  std::cout << "study " << study.name << " (model " << model.name << "), " << plan.job_count()
            << " jobs, " << (study.combine == Combine::zip ? "zip" : "product") << " of "
            << plan.axes().size() << " axes\n";
  for (const auto& axis : plan.axes()) {
    std::cout << "  axis " << axis.name << ": " << axis.values.size() << " values from "
              << format_value(axis.values.front()) << " to " << format_value(axis.values.back())
              << "\n";
  }
  const auto& s = study.integrator;
  std::cout << "  integrator " << method_name(s.method) << " ("
            << linear_solver_name(s.linear_solver) << "), rtol " << s.rtol << ", atol " << s.atol
            << ", t_end " << s.t_end << " s, sample_dt " << s.sample_dt << " s\n";
  if (study.threshold) {
    std::cout << "  threshold on " << study.threshold->parameter << " in ["
              << study.threshold->lower << ", " << study.threshold->upper << "]\n";
  }
  if (const auto& r = study.refine) {
    std::cout << "  refine on " << r->observable << " (" << refine_criterion_name(r->criterion)
              << (r->criterion == RefineCriterion::jump ? " > " + format_value(r->tolerance) : "")
              << ") along";
    for (const auto& axis : r->axes) std::cout << " " << axis;
    std::cout << ": up to " << r->depth << " levels and " << r->max_jobs
              << " refined jobs after the grid's, not in a dry run\n";
  }
  if (const auto& fit = study.calibration) {
    std::cout << "  calibrate";
    for (const auto& p : fit->parameters) {
      std::cout << " " << p.name << " in [" << format_value(p.lower) << ", "
                << format_value(p.upper) << "]";
    }
    std::cout << " to " << fit->targets.size() << " target(s) (" << fit->algorithm
              << (fit->apply ? "; the sweep runs at the fit" : "") << "): before the sweep, not "
              << "in a dry run\n";
  }
  std::cout << "  output " << output << "\n";
  ParameterResolver resolver(study, model);
  const std::uint64_t shown = all ? plan.job_count() : std::min(plan.job_count(), kShownJobs);
  for (std::uint64_t job = 0; job < shown; ++job) {
    std::cout << "  job " << job << ":";
    try {
      const auto values = resolver.resolve(plan.axis_values(job));
      for (std::size_t p = 0; p < values.size(); ++p) {
        std::cout << " " << model.parameters[p].name << "=" << format_value(values[p]);
      }
    } catch (const Error& e) {
      std::cout << " invalid: " << e.what();
    }
    std::cout << "\n";
  }
  if (plan.job_count() > shown) {
    std::cout << "  ... and " << plan.job_count() - shown << " more jobs (" << plan.job_count()
              << " in all; --all lists every one)\n";
  }
}
namespace {

void make_parent_directory(const std::string& output) {
  const auto parent = std::filesystem::path(output).parent_path();
  if (parent.empty()) return;
  std::error_code ec;
  std::filesystem::create_directories(parent, ec);
  if (ec) throw StoreError("cannot create the directory " + parent.string() + ": " + ec.message());
}

/// What --retry-failed gave on the command line, as its journal records it.
RetryOverrides retry_overrides(const RunOptions& o) {
  RetryOverrides retry;
  retry.retry = o.retry_failed;
  retry.rtol = o.rtol;
  retry.atol = o.atol;
  retry.max_steps = o.max_steps;
  return retry;
}

/// The study with the integrator settings of a --retry-failed (from its command line, or
/// from the journal of one that was interrupted); `history` says which.
Study with_retry_settings(Study study, const RetryOverrides& retry, std::string& history) {
  history = "retried the failed jobs";
  if (retry.rtol) {
    study.integrator.rtol = *retry.rtol;
    history += ", rtol " + format_value(*retry.rtol);
  }
  if (retry.atol) {
    study.integrator.atol = *retry.atol;
    history += ", atol " + format_value(*retry.atol);
  }
  if (retry.max_steps) {
    study.integrator.max_steps = *retry.max_steps;
    history += ", max_steps " + std::to_string(*retry.max_steps);
  }
  return study;
}

/// The study that wrote a results file, from its stored text, which must be the study its
/// identity (study_sha256) names: rows are checked against that text's points, so a file
/// whose study_text was edited is refused, not trusted.
Study study_of_results(const ResultsHeader& header, const std::string& path,
                       const ModelRegistry& registry) {
  Study study = parse_study_text(header.study_text, path, registry);
  if (study.sha256 != header.study_sha256) {
    throw StoreError(path + ": its study_text is not the study its study_sha256 names (" +
                     study.sha256.substr(0, 12) + "... against " +
                     header.study_sha256.substr(0, 12) +
                     "...): the file was edited or is "
                     "damaged; run the study again");
  }
  return study;
}

/// Where a run writes: --output, else the study's own output. An --output that ends in '/'
/// or names an existing directory gets <study>.h5 inside it.
std::string choose_output(const std::string& option, const Study& study) {
  std::string output = option.empty() ? study.output : option;
  std::error_code ec;
  if (!option.empty() && (option.back() == '/' || std::filesystem::is_directory(option, ec))) {
    output = (std::filesystem::path(option) / (study.name + ".h5")).string();
  }
  if (const std::string problem = output_path_problem(output); !problem.empty()) {
    throw StudyError("--output " + output + ": " + problem);
  }
  return output;
}

void write_journal_study(const std::string& journal_path, const Study& study) {
  const std::string path = journal_study_path(journal_path);
  const std::string why = replace_file_contents(path, study.text);
  if (!why.empty()) throw StoreError("cannot write " + path + " (" + why + ")");
}

/// The rows a run took over (`taken_over`, its history's first line) beside its journal, for
/// a resume of the run to say.
void write_journal_history(const std::string& journal_path, const std::string& taken_over) {
  const std::string path = journal_history_path(journal_path);
  const std::string why = replace_file_contents(path, taken_over);
  if (!why.empty()) throw StoreError("cannot write " + path + " (" + why + ")");
}

/// What write_journal_history kept beside the journal; "" when the run took over nothing (or
/// the file is gone: the history then lacks that line, the rows are in the journal).
std::string read_journal_history(const std::string& journal_path) {
  std::string text;
  if (!read_regular_file(journal_history_path(journal_path), kMaxInputFileBytes, text).empty()) {
    return {};
  }
  return text;
}

void remove_journal(const std::string& journal_path) {
  std::filesystem::remove(journal_path);
  std::error_code ignored;
  std::filesystem::remove(journal_study_path(journal_path), ignored);
  std::filesystem::remove(journal_history_path(journal_path), ignored);
}

/// Removes the journal a run created (and the study copy beside it, never a link put there)
/// when the run fails before its sweep starts: a refused or failed start leaves no journal
/// that `status` would call an interrupted run and that would refuse the next run.
class NewJournalCleanup {
 public:
  NewJournalCleanup(std::optional<JournalWriter>& journal, std::string path, bool armed)
      : journal_(journal), path_(std::move(path)), armed_(armed) {}
  ~NewJournalCleanup() {
    if (!armed_) return;
    if (!journal_) return;  // not made by this run
    journal_.reset();
    std::error_code ignored;
    std::filesystem::remove(path_, ignored);
    for (const std::string& beside : {journal_study_path(path_), journal_history_path(path_)}) {
      if (std::filesystem::is_regular_file(std::filesystem::symlink_status(beside, ignored))) {
        std::filesystem::remove(beside, ignored);
      }
    }
  }
  NewJournalCleanup(const NewJournalCleanup&) = delete;
  NewJournalCleanup& operator=(const NewJournalCleanup&) = delete;
  /// The sweep starts: from here the journal holds the run's rows.
  void keep() { armed_ = false; }

 private:
  std::optional<JournalWriter>& journal_;
  std::string path_;
  bool armed_;
};

/// Refuses to resume from a journal of another study, naming what changed and the way on:
/// where the edited study's jobs can be the interrupted run's (same model, integrator and
/// observables), a snapshot of the finished jobs and a run with --reuse of it; else a new start.
void check_resumed_study(const std::string& study_path, const std::string& output,
                         const std::string& journal_path, const JournalHeader& found,
                         const Study& study, const ModelRegistry& registry) {
  if (found.study_sha256 == study.sha256) return;
  std::string change;
  std::string not_reusable = "the interrupted run's study cannot be read";
  std::string text;
  if (read_regular_file(journal_study_path(journal_path), kMaxInputFileBytes, text).empty()) {
    try {
      const Study interrupted = parse_study_text(text, journal_study_path(journal_path), registry);
      change = describe_study_change(interrupted, study);
      not_reusable.clear();
      require_shareable_jobs(output, interrupted, study);
    } catch (const Error& e) {
      // A study text this build cannot read: say only that it differs. Jobs that cannot be
      // shared: say why no row can be reused.
      if (not_reusable.empty()) not_reusable = e.what();
    }
  }
  const std::string snapshot = output + ".snapshot.h5";
  const std::string way_on =
      not_reusable.empty()
          ? "Restore the study; or keep the finished jobs the edit leaves as they were: "
            "`oddsweep snapshot " +
                output + " -o " + snapshot + "`, `oddsweep clean " + output +
                "`, then `oddsweep run " + study_path + " -o " + output + " --reuse " + snapshot +
                "`"
          : "Restore the study, or start again with `oddsweep clean " + output +
                "` (no finished job can be reused: " + not_reusable + ")";
  throw StudyError("cannot resume from " + journal_path + ": the study changed in what its jobs " +
                   "compute since the interrupted run (" +
                   (change.empty() ? "identity " + found.study_sha256.substr(0, 12) + "..., now " +
                                         study.sha256.substr(0, 12) + "..."
                                   : change) +
                   "); comments, description, key order and output do not count. " + way_on);
}

/// Refuses the combinations of options a run cannot honour.
void check_run_options(const RunOptions& o) {
  if ((o.rtol || o.atol || o.max_steps) && !o.retry_failed) {
    throw StudyError(
        "--rtol, --atol and --max-steps change the settings of retried jobs only: "
        "use them with --retry-failed (or edit the study's integrator block)");
  }
  if (o.resume && o.retry_failed) {
    throw StudyError(
        "--resume and --retry-failed: finish the interrupted run with --resume "
        "first, then retry its failed jobs");
  }
  if (!o.reuse.empty() && (o.resume || o.retry_failed)) {
    throw StudyError(
        "--reuse starts a new run from an earlier file's rows: it cannot be "
        "combined with --resume or --retry-failed");
  }
  if ((o.dry_run_all || o.estimate_jobs > 0) && !o.dry_run) {
    throw StudyError("--all and --estimate show the plan of a dry run: use them with --dry-run");
  }
  if (o.overwrite && (o.resume || o.retry_failed)) {
    throw StudyError(
        "--overwrite starts a new run: it cannot be combined with --resume or "
        "--retry-failed");
  }
}

/// --estimate N of a dry run: N pilot jobs spread evenly over the job indices (the cost of a
/// job varies along the axes), run one after the other on one thread and timed, their
/// results discarded; the run's cost is their mean time a job times the jobs, shared by the
/// threads. Prints the estimate after the plan.
void print_estimate(const Study& study, const ModelInfo& model, const Plan& plan,
                    std::uint64_t jobs, int pilots, int threads) {
  const std::uint64_t total = plan.job_count();
  const std::uint64_t count = std::min<std::uint64_t>(static_cast<std::uint64_t>(pilots), total);
  std::vector<std::uint64_t> chosen;
  for (std::uint64_t k = 0; k < count; ++k) {
    chosen.push_back(count == 1 ? 0 : k * (total - 1) / (count - 1));
  }
  JobRunner runner(study, model, plan, 1, false, 0);
  std::vector<double> seconds;
  std::uint64_t failed = 0;
  for (const std::uint64_t job : chosen) {
    const auto t0 = std::chrono::steady_clock::now();
    failed += runner.run(std::span<const std::uint64_t>(&job, 1), [](auto) {}).failed;
    seconds.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  double sum = 0;
  for (const double s : seconds) sum += s;
  const double mean = sum / static_cast<double>(seconds.size());
  const auto [fastest, slowest] = std::minmax_element(seconds.begin(), seconds.end());
  const double core_seconds = mean * static_cast<double>(jobs);
  std::cout << std::setprecision(3) << "  estimate from " << count << " pilot jobs (";
  for (std::size_t k = 0; k < chosen.size() && k < kShownJobs; ++k) {
    std::cout << (k ? ", " : "") << chosen[k];
  }
  std::cout << (chosen.size() > kShownJobs ? ", ..." : "") << "; " << mean << " s a job, "
            << *fastest << " to " << *slowest << " s";
  if (failed > 0) std::cout << "; " << failed << " failed";
  std::cout << "): " << jobs << " jobs take about " << core_seconds << " s of one core, "
            << core_seconds / threads << " s on " << threads << " threads";
  if (study.refine) std::cout << ", before the refinement's jobs";
  if (study.calibration)
    std::cout << ", after the calibration (not timed; pilots at the study's values)";
  if (study.threshold) std::cout << ", then the threshold search (not timed)";
  std::cout << "\n";
}

/// --dry-run: the plan, the share of a shard, and with --estimate the pilots' estimate.
int print_dry_run(const RunOptions& o, const Study& study, const ModelInfo& model, const Plan& plan,
                  const Shard& shard, const std::string& output) {
  print_plan(study, model, plan, output, o.dry_run_all);
  if (shard.count > 1) {
    std::cout << "  shard " << shard.index << "/" << shard.count << ": "
              << shard.size(plan.job_count()) << " jobs (job i runs in shard i mod " << shard.count
              << ")\n";
  }
  if (o.estimate_jobs > 0) {
    const int threads = o.threads > 0 ? o.threads : default_threads();
    print_estimate(study, model, plan, shard.size(plan.job_count()), o.estimate_jobs, threads);
  }
  return exit_ok;
}

/// A worker rank (MPI): computes what rank 0 hands out, writes nothing.
int run_worker(const RunOptions& o, Study& study, const ModelInfo& model, Plan& plan,
               const Shard& shard, const std::string& journal_path, int threads,
               const MpiSession& mpi) {
  const StopSignals signals(o.grace_seconds);
  try {
    calibration_stage(study, model, threads, false, true);
  } catch (const Error&) {
    // A stop request ended the fit: the ranks still meet in the sweep, where none runs a job
    if (!stop_requested()) throw;
  }
  // A resumed retry runs with the settings its journal records (rank 0 checks the journal).
  // Without a readable journal --resume starts a new run, which no retry setting can reach
  // (they need --retry-failed): a journal rank 0 is making now is such a run's.
  RetryOverrides retry = retry_overrides(o);
  if (o.resume) {
    try {
      retry = read_journal_header(journal_path).retry;
    } catch (const StoreError&) {  // NOLINT(bugprone-empty-catch): the new run's settings
    }
  }
  std::string ignored;
  const Study run = retry.retry ? with_retry_settings(study, retry, ignored) : study;
  SweepOptions worker;
  worker.threads = threads;
  run_distributed_sweep(run, model, plan, {}, worker, mpi);
  if (study.refine && shard.count == 1) refine_worker(plan, run, model, worker, mpi);
  // a stop on any rank is one on every rank (distribute.hpp): all exit as interrupted
  return stop_requested() ? exit_resumable : exit_ok;
}

/// What the checks before a run found.
struct RunStart {
  bool resumes = false;         ///< --resume with a journal: an interrupted run goes on
  bool complete = false;        ///< --resume of a run that is complete: nothing to do
  std::string earlier_history;  ///< the history of the file retried
  /// A new run over this study's own finished results (not --resume, --retry-failed or an
  /// extension in place): they are replaced, which the run says before it starts.
  bool replaces_finished = false;
};

/// Stage "checks": everything that could refuse the run, before any file is made (the folder,
/// the lock, the journal) and before the calibration and the first job: the output, a live or
/// interrupted run at it, the journal resumed, the --reuse file (read whole into `reusable`:
/// every row's checksum), the results retried.
/// Refuses a virtual merge (`merge --virtual`) as the file a command reads rows from (search,
/// --reuse, --retry-failed), before any work: its rows stay in its shards.
void refuse_virtual_merge(const ResultsHeader& header, const std::string& path,
                          const std::string& command) {
  if (header.virtual_shards == 0) return;
  throw StudyError(command + ": " + path + " is a virtual merge of " +
                   std::to_string(header.virtual_shards) +
                   " shards (`merge --virtual`), whose rows stay in the shards: merge them "
                   "without --virtual for a file that holds its rows");
}

RunStart check_run(const RunOptions& o, const Study& study, const ModelInfo& model,
                   const Shard& shard, const std::string& output, const std::string& journal_path,
                   const ModelRegistry& registry, std::optional<ReusableRows>& reusable) {
  RunStart start;
  std::error_code no_journal;
  start.resumes = o.resume && std::filesystem::exists(
                                  std::filesystem::symlink_status(journal_path, no_journal));
  // The file an extension replaces is its own earlier results: --reuse OUT extends OUT.
  const bool extends_output = !o.reuse.empty() && same_file(output, o.reuse);
  OutputRequest request;
  request.command = "run";
  request.output = output;
  request.study = &study;
  request.shard = shard;
  request.inputs.emplace_back(o.study_path, "the study file itself");
  if (study.calibration && !study.calibration->data.empty()) {
    request.inputs.emplace_back(
        (std::filesystem::path(o.study_path).parent_path() / study.calibration->data).string(),
        "the calibration's data file");
  }
  request.named = !o.output.empty();
  request.overwrite = o.overwrite || extends_output;
  request.writing = start.resumes    ? Writing::resumed_run
                    : o.retry_failed ? Writing::retried_run
                                     : Writing::new_file;
  // A live run at the output is refused first: its journal may not have its header yet.
  const Existing existing = check_output(request, registry);
  if (start.resumes) {
    check_resumed_study(o.study_path, output, journal_path, read_journal_header(journal_path),
                        study, registry);
  }
  start.complete = o.resume && !start.resumes && existing == Existing::same_run;
  if (start.complete) return start;
  start.replaces_finished =
      existing == Existing::same_run && !o.resume && !o.retry_failed && !extends_output;
  // --resume with no journal starts the run: a script may pass it always.
  if (!o.reuse.empty()) {
    const ResultsHeader reused = read_results_header(o.reuse);
    refuse_virtual_merge(reused, o.reuse, "--reuse");
    const Study reused_study = study_of_results(reused, o.reuse, registry);
    reusable.emplace(o.reuse, reused_study, study, model);
  }
  if (o.retry_failed) {
    const ResultsHeader previous = read_results_header(output);
    refuse_virtual_merge(previous, output, "--retry-failed");
    if (previous.study_sha256 != study.sha256) {
      throw StudyError(output + " was written by another version of the study (" +
                       change_from(previous, study, registry) +
                       "): retry with the study that wrote it");
    }
    start.earlier_history = previous.history;
  }
  return start;
}

/// The header of the journal a run writes (a resumed run's must match it).
JournalHeader run_journal_header(const RunOptions& o, const Study& study, const Plan& plan,
                                 const Shard& shard) {
  JournalHeader header;
  header.study_sha256 = study.sha256;
  header.job_count = journal_job_count(plan, shard);  // a refinement's jobs follow the grid's
  header.observable_count = static_cast<std::uint32_t>(study.observables.size());
  header.shard_index = shard.index;
  header.shard_count = shard.count;
  header.started = static_cast<std::int64_t>(std::time(nullptr));
  header.retry = retry_overrides(o);
  return header;
}

/// Stage "journal": the run's journal in `journal`, with the jobs whose rows are already safe
/// marked done in `jobs` (they are not run again): a new run's (empty); an interrupted run's
/// (--resume: its rows, and its retry settings into `header`); or a retry's (the ok rows of
/// the file retried carry over, the failed ones are run again). Returns the run's history so
/// far; `earlier_history` is the history of the file whose rows a retry keeps.
std::string open_journal(std::optional<JournalWriter>& journal, JournalHeader& header,
                         JournaledJobs& jobs, const RunOptions& o, bool resumes,
                         const std::string& journal_path, const std::string& output,
                         const Study& study, const ModelInfo& model, std::string& earlier_history) {
  if (resumes) {
    const JournalHeader found =
        read_journal(journal_path, [&](JobResult&& r) { jobs.mark_done(r); });
    // An interrupted retry goes on with its own settings; the file it retries still holds
    // the history of the rows it came from.
    header.retry = found.retry;
    if (header.retry.retry) {
      try {
        earlier_history = read_results_header(output).history;
      } catch (const StoreError&) {
        earlier_history.clear();  // gone or damaged since: the rows keep their settings
      }
    }
    journal.emplace(journal_path, header, true);
    if (!journal->repair().empty())
      std::fprintf(stderr, "oddsweep: %s\n", journal->repair().c_str());
    write_journal_study(journal_path, study);
    const std::string taken_over = read_journal_history(journal_path);
    return (taken_over.empty() ? "" : taken_over + "; ") +
           "resumed from the journal of an interrupted run";
  }
  journal.emplace(journal_path, header, false);
  write_journal_study(journal_path, study);
  if (o.retry_failed) {
    read_results(output, study, model, [&](JobResult&& r) {
      if (r.status != JobStatus::ok) return;
      journal->append(r);  // the ok rows carry over; the failed ones are run again
      jobs.mark_done(r);
    });
  }
  return {};
}

/// Stage "calibrate" of rank 0. A stop request that ended the fit is the sweep's to report:
/// it starts no job (every rank meets it there) and the run ends as interrupted, its journal
/// kept for --resume. Any other failure: no job ran, and the caller's NewJournalCleanup
/// removes a journal this run made.
std::optional<CalibrationResult> calibrate_run(Study& study, const ModelInfo& model, int threads,
                                               bool quiet) {
  try {
    return calibration_stage(study, model, threads, true, quiet);
  } catch (...) {
    if (!stop_requested()) throw;
  }
  return std::nullopt;
}

/// A retry's study (a copy only when retrying: a study holds its axis values, 8 bytes a job of
/// a 1-D sweep) with the integrator settings of `retry`, and its line of the history: each
/// retry adds its line to the file's history; none replaces an earlier one.
std::optional<Study> retried_study(const Study& study, const RetryOverrides& retry, bool resumed,
                                   const std::string& earlier_history, std::string& history) {
  if (!retry.retry) return std::nullopt;
  std::string retry_history;
  std::optional<Study> retried = with_retry_settings(study, retry, retry_history);
  if (resumed) retry_history += " (" + history + ")";
  history = retry_history;
  if (!earlier_history.empty()) history = earlier_history + "; " + history;
  return retried;
}

/// The refinement a run makes after its grid. A shard sees only its own rows, from which no
/// level can be made: it runs the grid, and says what runs the refinement.
std::optional<Refinement> planned_refinement(const Study& study, const Plan& plan,
                                             const Shard& shard, const RunOptions& o) {
  if (!study.refine) return std::nullopt;
  if (shard.count > 1) {
    if (!o.quiet) {
      std::fprintf(stderr,
                   "oddsweep: refine: a shard runs the grid only; after `oddsweep merge`, "
                   "`oddsweep run %s --reuse MERGED.h5` runs the refinement (the grid's rows "
                   "are taken over)\n",
                   o.study_path.c_str());
    }
    return std::nullopt;
  }
  return Refinement(*study.refine, plan.axes());
}

void print_sweep_summary(const SweepSummary& summary, int threads, int ranks,
                         std::uint64_t already) {
  std::fprintf(stderr,
               "oddsweep: %llu jobs in %.3f s on %d threads x %d ranks (%llu already done): "
               "%llu ok, %llu failed; solver: %ld steps, %ld rhs, %ld Jacobians, "
               "%ld error-test failures, %.3f s in the linear solver (all threads); "
               "journal %.3f s\n",
               static_cast<unsigned long long>(summary.jobs), summary.seconds, threads, ranks,
               static_cast<unsigned long long>(already),
               static_cast<unsigned long long>(summary.ok),
               static_cast<unsigned long long>(summary.failed), summary.totals.steps,
               summary.totals.rhs_evaluations, summary.totals.jacobian_evaluations,
               summary.totals.error_test_failures, summary.totals.linear_solver_seconds,
               summary.sink_seconds);
}

/// The last words of a run a stop request ended: what is safe, and how to go on.
int run_interrupted(const RunOptions& o, const std::string& output, const std::string& journal_path,
                    std::uint64_t safe, std::uint64_t jobs) {
  std::fprintf(stderr,
               "oddsweep: interrupted; %llu of %llu jobs are safe in %s; continue with "
               "`oddsweep run %s -o %s --resume`\n",
               static_cast<unsigned long long>(safe), static_cast<unsigned long long>(jobs),
               journal_path.c_str(), o.study_path.c_str(), output.c_str());
  return exit_resumable;
}

/// Stages "write", "search" and "commit" of a run: the results file from the journal, which
/// goes once the file is in place. A stop request or a full disk keeps the journal, which
/// holds every job, for --resume (`interrupted` says so). Returns the run's exit code.
int write_run_results(const RunOptions& o, const std::string& output,
                      const std::string& journal_path, const Study& study, const ModelInfo& model,
                      const Plan& plan, const Shard& shard, const Refinement* refinement,
                      const std::optional<CalibrationResult>& calibration, int threads,
                      const RunProvenance& provenance, const std::function<int()>& interrupted) {
  RowsWritten written;
  std::string search_failure;
  try {
    ResultWriter writer(output, study, model, plan, shard);
    written = write_rows(
        writer, plan,
        [&](const std::function<void(JobResult &&)>& consume) {
          read_journal(journal_path, consume);
        },
        o.quiet);
    write_refined_table(writer, study, plan, refinement, written.refined,
                        "not run: a shard runs the grid only (`oddsweep run STUDY --reuse "
                        "MERGED.h5` runs the refinement after the merge)");
    ThresholdResult searched;
    search_failure = search_stage(writer, study, model, plan, shard, threads, o.quiet, &searched);
    sensitivity_stage(writer, study, model, plan, shard, written,
                      study.threshold && shard.count == 1 ? &searched : nullptr, o.quiet);
    orbit_stage(writer, study, model, plan, shard, threads, o.quiet);
    lyapunov_stage(writer, study, model, plan, shard, threads, o.quiet);
    if (calibration) writer.write_calibration(*calibration);
    commit_results(writer, output, study, provenance, o.quiet);
  } catch (const StoreError& e) {  // a full disk: the jobs are safe, say where and what next
    if (stop_requested()) return interrupted();
    throw StoreError(std::string(e.what()) + "\noddsweep: the journal " + journal_path +
                     " is intact and holds every finished job: make room, then build the "
                     "results file with `oddsweep run " +
                     o.study_path + " -o " + output + " --resume`");
  } catch (const Error&) {
    // Interrupted, or a search whose evaluations a stop request ended: the partial file is
    // gone with the writer, the journal holds every job, --resume builds the file again.
    if (stop_requested()) return interrupted();
    throw;
  }
  remove_journal(journal_path);
  if (!search_failure.empty()) {
    std::fprintf(stderr,
                 "oddsweep: %s\noddsweep: every job is in %s (/threshold says found = 0 and "
                 "why); change the study's threshold block and redo only the search with "
                 "`oddsweep search %s --study %s`\n",
                 search_failure.c_str(), output.c_str(), output.c_str(), o.study_path.c_str());
    return exit_search_failed;
  }
  return written.failed == 0 ? exit_ok : exit_jobs_failed;
}

}  // namespace

// A run goes through its stages in order: plan (first, as the journal's header needs the job
// count; a calibration changes parameters, never the axes) -> checks (everything that can
// refuse the run, before any file is made) -> lock and journal (new, resumed or retried) ->
// calibrate -> take over (--reuse) -> sweep -> refine -> write (from the journal) -> search
// -> commit. The MPI worker ranks run only the calibration and the sweeps.
int run_study(const RunOptions& o, const ModelRegistry& registry, const MpiSession& mpi) {
  Study study = parse_study(o.study_path, registry);
  const ModelInfo& model = registry.find(study.model);
  Plan plan(study, model);  // a calibration changes parameters, never the axes
  const Shard shard = choose_shard(o.shard, plan.grid_job_count());
  const std::string output = choose_output(o.output, study);
  const std::string journal_path = output + ".journal";
  check_run_options(o);
  if (mpi.rank() == 0 && !o.quiet) {
    for (const auto& warning : study_warnings(study, model)) {
      std::fprintf(stderr, "oddsweep: warning: %s\n", warning.c_str());
    }
  }
  if (o.dry_run) return print_dry_run(o, study, model, plan, shard, output);
  const int threads = o.threads > 0 ? o.threads : default_threads();
  if (mpi.rank() > 0) return run_worker(o, study, model, plan, shard, journal_path, threads, mpi);

  std::optional<ReusableRows> reusable;  // kept for the refined jobs, which follow
  RunStart start = check_run(o, study, model, shard, output, journal_path, registry, reusable);
  if (start.complete) {
    if (!o.quiet) {
      std::fprintf(stderr, "oddsweep: %s is complete: nothing to resume\n", output.c_str());
    }
    return exit_ok;
  }
  if (start.replaces_finished && !o.quiet) {
    std::fprintf(stderr,
                 "oddsweep: %s holds this study's finished results: every job is computed again "
                 "and the file replaced (`--resume` leaves a finished file as it is)\n",
                 output.c_str());
  }
  make_parent_directory(output);
  RunProvenance provenance = start_provenance(threads, mpi.size(), o.command_line);
  const StopSignals signals(o.grace_seconds);
  const OutputLock lock(output);  // also proves the folder writable
  JournalHeader header = run_journal_header(o, study, plan, shard);
  JournaledJobs jobs(study, header.job_count);
  std::optional<JournalWriter> journal;
  // A journal this run creates goes again when the run fails before its sweep (no job ran);
  // an interrupted run's stays, with its rows.
  NewJournalCleanup cleanup(journal, journal_path, !start.resumes);
  std::string history = open_journal(journal, header, jobs, o, start.resumes, journal_path, output,
                                     study, model, start.earlier_history);

  const std::optional<CalibrationResult> calibration =
      calibrate_run(study, model, threads, o.quiet);
  if (reusable) {
    const std::uint64_t reused =
        take_over_stage(*reusable, o.reuse, plan, shard, *journal, jobs, o.quiet);
    history = "reused " + std::to_string(reused) + " rows of " + o.reuse;
    write_journal_history(journal_path, history);
  }
  const std::optional<Study> retried =
      retried_study(study, header.retry, o.resume, start.earlier_history, history);
  const Study& run = retried ? *retried : study;
  std::optional<Refinement> refinement = planned_refinement(study, plan, shard, o);
  cleanup.keep();
  SweepOptions sweep_options;
  sweep_options.threads = threads;
  sweep_options.progress = !o.quiet && (o.progress || isatty(STDERR_FILENO));
  sweep_options.progress_interval = o.progress_interval;
  const SweptJobs swept =
      sweep_stage(run, model, plan, shard, refinement ? &*refinement : nullptr, *journal, jobs,
                  reusable ? &*reusable : nullptr, sweep_options, mpi, o.quiet);
  if (swept.reused_refined) {
    history += " and " + std::to_string(*swept.reused_refined) + " of its refined jobs' rows";
    write_journal_history(journal_path, history);
    if (!o.quiet) {
      std::fprintf(stderr, "oddsweep: reused %llu refined jobs' rows of %s\n",
                   static_cast<unsigned long long>(*swept.reused_refined), o.reuse.c_str());
    }
  }
  journal.reset();  // syncs and closes

  const SweepSummary& summary = swept.summary;
  if (!o.quiet) print_sweep_summary(summary, threads, mpi.size(), jobs.already());
  const auto interrupted = [&] {
    return run_interrupted(o, output, journal_path, jobs.already() + summary.jobs,
                           jobs.already() + swept.to_run);
  };
  if (summary.interrupted) return interrupted();
  provenance.history = history;
  return write_run_results(o, output, journal_path, study, model, plan, shard,
                           refinement ? &*refinement : nullptr, calibration, threads, provenance,
                           interrupted);
}

namespace {

/// The calibration of files built from other files (shards, a results file searched again):
/// every file carries the same fit in /calibration (checked), which is copied, not refitted.
/// With apply: true the fit becomes the study's values, as it did for the jobs. Returns the
/// file to copy /calibration from ("" when the study has no calibration).
std::string stored_calibration(const std::vector<std::string>& files, Study& study,
                               const char* what) {
  if (!study.calibration) return {};
  std::optional<StoredCalibration> first;
  for (const auto& path : files) {
    const std::optional<StoredCalibration> stored = read_stored_calibration(path);
    if (!stored) {
      throw StoreError(std::string(what) + ": " + path + " has no /calibration group although " +
                       "its study calibrates (written by an older oddsweep? run it again)");
    }
    if (!first) {
      first = stored;
    } else if (stored->names != first->names || stored->values != first->values ||
               stored->loss != first->loss) {
      throw StoreError(std::string(what) + ": the calibrations of " + files.front() + " and " +
                       path + " differ: they are not of one run; nothing was written");
    }
  }
  if (study.calibration->apply) {
    CalibrationResult fit;
    fit.converged = first->usable;
    for (std::size_t k = 0; k < first->names.size(); ++k) {
      CalibratedValue value;
      value.name = first->names[k];
      value.value = first->values[k];
      fit.parameters.push_back(value);
    }
    fit.message = "the stored fit is not usable";
    study = apply_calibration(study, fit);
  }
  return files.front();
}

/// A rebuild (merge, search) that a stop request ended: its output is as it was, the partial
/// file gone with the writer; nothing is kept, so the way on is the same command again.
int rebuild_interrupted(const std::string& output, const std::string& command_line) {
  std::fprintf(stderr,
               "oddsweep: interrupted; %s was not written (an earlier file of that name is as "
               "it was): run `%s` again\n",
               output.c_str(), command_line.c_str());
  return exit_resumable;
}

/// A complete results file built from the rows of other files (shards, a results file searched
/// again): write (`write` puts the rows in), search, the calibration copied from
/// `calibration_source` (never refitted), commit. The /refined group is copied from
/// `refined_source`; without one (a merge of shards, which ran the grid only) a refining study's
/// says it did not run. Returns the command's exit code: exit_resumable where a stop request
/// ended it (nothing written), exit_search_failed where the threshold was not found (said
/// why), else exit_ok, or exit_jobs_failed where `failed_rows_fail` (a merge: the rows are
/// new to this file) and some rows are of failed jobs.
int rebuild_results_file(const std::string& output, const Study& study, const ModelInfo& model,
                         const Plan& plan, const std::function<RowsWritten(ResultWriter&)>& write,
                         const std::string& calibration_source, const std::string& refined_source,
                         int threads, bool quiet, const RunProvenance& provenance,
                         const std::string& command_line, bool failed_rows_fail,
                         const VirtualShards* virtual_shards = nullptr) {
  RowsWritten written;
  std::string search_failure;
  try {
    std::optional<ResultWriter> made;  // a virtual merge's (`virtual_shards`) or a whole file
    if (virtual_shards) {
      made.emplace(output, study, model, plan, *virtual_shards);
    } else {
      made.emplace(output, study, model, plan);
    }
    ResultWriter& writer = *made;
    written = write(writer);
    if (!refined_source.empty()) {
      writer.copy_refined(refined_source);
    } else if (study.refine) {
      // A virtual merge cannot be reused (its rows stay in the shards): a copying one can.
      const std::string reused =
          virtual_shards ? "M.h5`, M.h5 a merge of the shards without --virtual," : "THIS.h5`";
      write_refined_table(writer, study, plan, nullptr, {},
                          "not run: merged from shards, which run the grid only (`oddsweep run "
                          "STUDY --reuse " +
                              reused + " runs the refinement)");
      if (!quiet) {
        std::fprintf(stderr,
                     "oddsweep: refine: the shards ran the grid only; `oddsweep run "
                     "STUDY --reuse %s` runs the refinement%s\n",
                     virtual_shards ? "M.h5" : output.c_str(),
                     virtual_shards ? " (M.h5: a merge of the shards without --virtual)" : "");
      }
    }
    ThresholdResult searched;
    search_failure = search_stage(writer, study, model, plan, Shard{}, threads, quiet, &searched);
    sensitivity_stage(writer, study, model, plan, Shard{}, written,
                      study.threshold ? &searched : nullptr, quiet);
    orbit_stage(writer, study, model, plan, Shard{}, threads, quiet);
    lyapunov_stage(writer, study, model, plan, Shard{}, threads, quiet);
    if (!calibration_source.empty()) writer.copy_calibration(calibration_source);
    commit_results(writer, output, study, provenance, quiet);
  } catch (const Error&) {
    if (stop_requested()) return rebuild_interrupted(output, command_line);
    throw;
  }
  if (!search_failure.empty()) {
    std::fprintf(stderr, "oddsweep: %s\n", search_failure.c_str());
    return exit_search_failed;
  }
  return failed_rows_fail && written.failed > 0 ? exit_jobs_failed : exit_ok;
}

/// Bytes one open shard's reader (RowReader) takes: HDF5's state of the open file (its
/// metadata cache alone is about 1 MiB) and the chunk caches of its datasets (up to 128 KiB
/// each, filled as a shard of 4096-row chunks is read), measured: merges of 10^6 jobs from 16
/// and from 2 shards kept open peaked at 122 and 95 MB with blocks of 48 and 62 MiB, 2.9 MiB
/// an open shard (at 256 shards, whose chunks are smaller, a shard's whole datasets fit in
/// 1.1 MiB).
constexpr std::size_t kOpenShardBytes = std::size_t{3} << 20;

/// Jobs listed in a message: the first ten of them and how many.
struct JobList {
  std::vector<std::uint64_t> first;
  std::uint64_t count = 0;
  void add(std::uint64_t job) {
    if (first.size() < 10) first.push_back(job);
    ++count;
  }
  std::string text() const {
    std::string out;
    for (std::size_t k = 0; k < first.size(); ++k)
      out += (k ? ", " : "") + std::to_string(first[k]);
    return out + (count > first.size() ? ", ... (" + std::to_string(count) + " jobs)" : "");
  }
};

/// A merge's last step once every shard is read: jobs that no shard held refuse it (nothing
/// was written); else its failed jobs are counted and reported.
RowsWritten merged_rows(RowsWritten written, const JobList& absent,
                        const std::unordered_map<std::uint64_t, std::string>& failure_messages,
                        bool quiet) {
  if (absent.count > 0) {
    throw StoreError("merge: job(s) " + absent.text() + " are in no shard; nothing was written");
  }
  written.failed = failure_messages.size();
  if (!quiet && !failure_messages.empty()) {
    std::fprintf(stderr, "oddsweep: %s", failure_report(failure_messages).c_str());
  }
  return written;
}

/// Stage "write" of a merge, by blocks: the merged file's jobs in blocks of whole chunks
/// (chunk_end), as many as `memory_budget` bytes of rows hold (RowBlock::slot_bytes, by
/// columns); for each block, the rows of every shard (`shards`, in shard order) in the
/// block's range, each checked by the reader (checksum, status, shape) and placed at its
/// job's slot; then the block written once, in one write per dataset, so each chunk of the
/// merged file is compressed once whatever the number of shards. Each shard is opened once
/// and read block after block where the open shards take at most half the budget
/// (kOpenShardBytes each: up to 10 shards at the default 64 MiB), else opened again for each
/// block: a shard's open costs about a millisecond (HDF5's metadata cache, each dataset's
/// object header), so the fewer the blocks, the less a merge of many shards pays for it.
/// Memory: at most `memory_budget`, the open shards and one block of rows, whatever the rows
/// and shards; the messages of failed jobs and the series of recorded ones come on top.
/// Every job must come from exactly one shard: the others are reported by index once every
/// block is read, and nothing is written.
RowsWritten merge_blocks(ResultWriter& writer, const std::vector<std::string>& shards,
                         const Study& study, const ModelInfo& model, const Plan& plan,
                         std::size_t memory_budget, bool quiet) {
  const std::uint64_t jobs = plan.grid_job_count();
  const std::size_t slot_bytes =
      RowBlock::slot_bytes(study.observables.size(), study.derived.size());
  // Every shard stays open between blocks where their readers take at most half the budget.
  const std::size_t open_bytes = shards.size() * kOpenShardBytes;
  std::vector<std::unique_ptr<RowReader>> open;
  if (open_bytes <= memory_budget / 2) {
    for (const auto& shard : shards)
      open.push_back(std::make_unique<RowReader>(shard, study, model));
  }
  const std::size_t rows_budget = memory_budget - (open.empty() ? 0 : open_bytes);
  const std::uint64_t budget_rows = std::max<std::uint64_t>(1, rows_budget / slot_bytes);
  RowsWritten written;
  std::unordered_map<std::uint64_t, std::string> failure_messages;
  JobList duplicated, absent;
  RowBlock block;
  bool faulted = false;
  const auto place = [&](JobResult&& r) {
    if (stop_requested()) throw Interrupted("stopped while the results file was written");
    if (r.status != JobStatus::ok) failure_messages[r.index] = r.message;
    if (plan.sample()) keep_sampled(written.sampled, r, plan.job_count());
    const std::uint64_t job = r.index;
    if (!block.place(std::move(r))) duplicated.add(job);
  };
  for (std::uint64_t first = 0; first < jobs;) {
    std::uint64_t end = chunk_end(plan, first);  // one chunk at least, more while they fit
    while (end < jobs && chunk_end(plan, end) - first <= budget_rows) end = chunk_end(plan, end);
    block.reset(first, end - first, study.observables.size());
    for (std::size_t k = 0; k < shards.size(); ++k) {
      if (open.empty()) {
        RowReader(shards[k], study, model).read(first, end, place);
      } else {
        open[k]->read(first, end, place);
      }
    }
    for (std::size_t k = 0; k < block.size; ++k) {
      if (!block.filled(k)) absent.add(first + k);
    }
    if (duplicated.count == 0 && absent.count == 0) {  // after a problem, only the checks go on
      writer.write(block);
      written.rows += block.size;
    }
    first = end;
    if (!faulted && written.rows >= jobs / 2) {
      faulted = true;
      fault_point("while_writing");
    }
  }
  if (duplicated.count > 0) {
    throw StoreError("merge: job(s) " + duplicated.text() +
                     " appear in more than one shard; nothing was written");
  }
  return merged_rows(written, absent, failure_messages, quiet);
}

/// Bytes one row takes in a virtual merge's block of whole rows: the JobResult, its
/// observables' allocation (with the allocator's 16 bytes), and the writer's columns and
/// selection while the block is checked (ten 8-byte values a row at most). Messages of failed
/// jobs and series of recorded jobs come on top.
std::size_t whole_row_bytes(std::size_t observables) {
  return sizeof(JobResult) + 8 * observables + 16 + 10 * 8;
}

/// Stage "write" of a virtual merge: no value is copied (the file's virtual datasets map the
/// shards' rows), but every row of every shard (`shards`, in shard order) is read once, shard
/// after shard, and checked by the reader as the copying merge's (checksum, status, shape, the
/// job its row says); each block goes to the writer, which checks it and writes the recorded
/// series. Failures, sampled values and counts are the copying merge's. Every job must have
/// run: the others are reported by index once every shard is read, and nothing is written.
/// Memory: one block of at most `memory_budget` bytes of rows and one open shard.
RowsWritten check_virtual_rows(ResultWriter& writer, const std::vector<std::string>& shards,
                               const Study& study, const ModelInfo& model, const Plan& plan,
                               std::size_t memory_budget, bool quiet) {
  const std::uint64_t jobs = plan.grid_job_count();
  const auto count = static_cast<std::uint32_t>(shards.size());
  const std::uint64_t budget_rows =
      std::max<std::uint64_t>(1, memory_budget / whole_row_bytes(study.observables.size()));
  RowsWritten written;
  std::unordered_map<std::uint64_t, std::string> failure_messages;
  JobList absent;
  std::vector<JobResult> block;
  for (std::uint32_t i = 0; i < count; ++i) {
    const RowReader reader(shards[i], study, model);
    std::uint64_t expected = i;  // the shard's next job
    for (std::uint64_t first = 0; first < jobs;) {
      const std::uint64_t end = std::min(jobs, first + budget_rows * count);
      block.clear();
      reader.read(first, end, [&](JobResult&& r) {
        if (stop_requested()) throw Interrupted("stopped while the shards' rows were checked");
        for (; expected < r.index; expected += count) absent.add(expected);
        expected = r.index + count;
        block.push_back(std::move(r));
      });
      if (absent.count == 0) {  // after a problem, only the checks go on
        writer.write(block);
        for (const JobResult& r : block) {
          if (r.status != JobStatus::ok) failure_messages[r.index] = r.message;
          if (plan.sample()) keep_sampled(written.sampled, r, plan.job_count());
        }
        written.rows += block.size();
      }
      first = end;
    }
    for (; expected < jobs; expected += count) absent.add(expected);
  }
  return merged_rows(written, absent, failure_messages, quiet);
}

}  // namespace

int merge_shards(const std::vector<std::string>& shards, const std::string& output, bool overwrite,
                 const ModelRegistry& registry, int threads, bool quiet,
                 const std::string& command_line, std::size_t memory_budget, MergeKind kind) {
  if (shards.empty()) throw StudyError("merge: give the shard files to merge");
  std::vector<ResultsHeader> headers;
  for (const auto& path : shards) headers.push_back(read_results_header(path));
  const ResultsHeader& first = headers.front();
  std::vector<std::string> holder(first.shard_count);
  for (std::size_t k = 0; k < shards.size(); ++k) {
    const ResultsHeader& h = headers[k];
    if (h.study_sha256 != first.study_sha256) {
      throw StoreError("merge: " + shards[k] + " belongs to study '" + h.study + "' (identity " +
                       h.study_sha256.substr(0, 12) + "...), " + shards.front() + " to '" +
                       first.study + "' (" + first.study_sha256.substr(0, 12) +
                       "...): merge only the shards of one run of one study");
    }
    if (h.shard_count != first.shard_count) {
      throw StoreError("merge: " + shards[k] + " is shard " + std::to_string(h.shard_index) +
                       " of " + std::to_string(h.shard_count) + ", " + shards.front() + " one of " +
                       std::to_string(first.shard_count));
    }
    if (!holder[h.shard_index].empty()) {
      throw StoreError("merge: shard " + std::to_string(h.shard_index) + " given twice (" +
                       holder[h.shard_index] + " and " + shards[k] + ")");
    }
    holder[h.shard_index] = shards[k];
  }
  std::string missing;
  for (std::uint32_t i = 0; i < first.shard_count; ++i) {
    if (holder[i].empty()) missing += (missing.empty() ? "" : ", ") + std::to_string(i);
  }
  if (!missing.empty()) {
    throw StateError("merge: missing shard(s) " + missing + " of " +
                     std::to_string(first.shard_count) + " (run them with --shard i/" +
                     std::to_string(first.shard_count) + ")");
  }
  Study study = study_of_results(first, shards.front(), registry);
  const ModelInfo& model = registry.find(study.model);
  OutputRequest request;
  request.command = "merge";
  request.output = output;
  request.study = &study;
  for (const auto& path : shards) request.inputs.emplace_back(path, "one of the shards merged");
  request.overwrite = overwrite;
  check_output(request, registry);
  const Plan plan(study, model);
  const std::string calibration_source = stored_calibration(shards, study, "merge");

  make_parent_directory(output);
  const StopSignals signals(RunOptions{}.grace_seconds);
  const OutputLock lock(output);
  RunProvenance provenance = start_provenance(threads, 1, command_line);
  provenance.history = kind == MergeKind::copy
                           ? "merged from " + std::to_string(shards.size()) + " shards"
                           : "merged virtually from " + std::to_string(shards.size()) +
                                 " shards, whose rows it maps in place";
  for (const ResultsHeader& h : headers) {  // how each shard's rows came to be is kept
    if (h.history.empty()) continue;
    provenance.history += "; shard " + std::to_string(h.shard_index) + ": " + h.history;
  }
  // The study's own threshold is located after the rows are in, exactly as in one process.
  const auto write = [&](ResultWriter& writer) {
    return kind == MergeKind::copy
               ? merge_blocks(writer, holder, study, model, plan, memory_budget, quiet)
               : check_virtual_rows(writer, holder, study, model, plan, memory_budget, quiet);
  };
  const VirtualShards virtual_shards{holder};
  return rebuild_results_file(output, study, model, plan, write, calibration_source, {}, threads,
                              quiet, provenance, command_line, true,
                              kind == MergeKind::copy ? nullptr : &virtual_shards);
}

int search_results(const std::string& results, const std::string& study_path,
                   const std::string& output_option, bool overwrite, const ModelRegistry& registry,
                   int threads, bool quiet, const std::string& command_line) {
  const ResultsHeader header = read_results_header(results);
  if (header.shard_count > 1) {
    throw StudyError("search: " + results + " is shard " + std::to_string(header.shard_index) +
                     "/" + std::to_string(header.shard_count) + ": merge the shards first");
  }
  refuse_virtual_merge(header, results, "search");
  Study study = study_path.empty() ? study_of_results(header, results, registry)
                                   : parse_study(study_path, registry);
  if (study.sha256 != header.study_sha256) {
    throw StudyError("search: " + results + " was written by a study that differs in what its " +
                     "jobs compute (" + change_from(header, study, registry) +
                     "): only the threshold block may change; run the changed study instead");
  }
  if (!study.threshold) {
    throw StudyError("search: study '" + study.name + "' has no threshold block to search");
  }
  const ModelInfo& model = registry.find(study.model);
  const Plan plan(study, model);
  const std::string output = output_option.empty() ? results : choose_output(output_option, study);
  OutputRequest request;
  request.command = "search";
  request.output = output;
  request.study = &study;
  // In place (the default) the search replaces the results it reads, which are this study's.
  if (!same_file(output, results)) request.inputs.emplace_back(results, "the results searched");
  if (!study_path.empty()) request.inputs.emplace_back(study_path, "the study file itself");
  request.overwrite = overwrite;
  check_output(request, registry);
  const std::string calibration_source = stored_calibration({results}, study, "search");
  make_parent_directory(output);
  const StopSignals signals(RunOptions{}.grace_seconds);
  const OutputLock lock(output);
  RunProvenance provenance = start_provenance(threads, 1, command_line);
  provenance.history = "threshold searched again over the jobs of " + results;
  const auto write = [&](ResultWriter& writer) {
    return write_rows(
        writer, plan,
        [&](const std::function<void(JobResult &&)>& consume) {
          read_results(results, study, model, consume);
        },
        quiet);
  };
  return rebuild_results_file(output, study, model, plan, write, calibration_source, results,
                              threads, quiet, provenance, command_line, false);
}

}  // namespace oddsweep
