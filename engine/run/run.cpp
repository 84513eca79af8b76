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
                     std::to_string(jobs) + " jobs of the study's grid; a shard runs at least "
                     "one job, so n is at most " + std::to_string(jobs));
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
                const std::string& output) {
  std::cout << "study " << study.name << " (model " << model.name << "), " << plan.job_count()
            << " jobs, " << (study.combine == Combine::zip ? "zip" : "product") << " of "
            << plan.axes().size() << " axes\n";
  for (const auto& axis : plan.axes()) {
    std::cout << "  axis " << axis.name << ": " << axis.values.size() << " values from "
              << format_value(axis.values.front()) << " to " << format_value(axis.values.back())
              << "\n";
  }
  const auto& s = study.integrator;
  std::cout << "  integrator " << method_name(s.method) << " (" << linear_solver_name(s.linear_solver)
            << "), rtol " << s.rtol << ", atol " << s.atol << ", t_end " << s.t_end
            << " s, sample_dt " << s.sample_dt << " s\n";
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
  const std::uint64_t shown = std::min<std::uint64_t>(plan.job_count(), 5);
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
  if (plan.job_count() > shown) std::cout << "  ...\n";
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
                     header.study_sha256.substr(0, 12) + "...): the file was edited or is "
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

void remove_journal(const std::string& journal_path) {
  std::filesystem::remove(journal_path);
  std::error_code ignored;
  std::filesystem::remove(journal_study_path(journal_path), ignored);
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
    const std::string copy = journal_study_path(path_);
    if (std::filesystem::is_regular_file(std::filesystem::symlink_status(copy, ignored))) {
      std::filesystem::remove(copy, ignored);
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

/// Refuses to resume from a journal of another study, naming what changed.
void check_resumed_study(const std::string& journal_path, const JournalHeader& found,
                         const Study& study, const ModelRegistry& registry) {
  if (found.study_sha256 == study.sha256) return;
  std::string change;
  std::string text;
  if (read_regular_file(journal_study_path(journal_path), kMaxInputFileBytes, text).empty()) {
    try {
      change = describe_study_change(
          parse_study_text(text, journal_study_path(journal_path), registry), study);
    } catch (const Error&) {
      // a study text this build cannot read: say only that it differs
    }
  }
  throw StudyError("cannot resume from " + journal_path + ": the study changed in what its jobs " +
                   "compute since the interrupted run (" +
                   (change.empty() ? "identity " + found.study_sha256.substr(0, 12) + "..., now " +
                                         study.sha256.substr(0, 12) + "..."
                                   : change) +
                   "); comments, description, key order and output do not count. Restore the "
                   "study, or start again: delete " + journal_path);
}

}  // namespace

// A run goes through its stages in order: plan (first, as the journal's header needs the job
// count; a calibration changes parameters, never the axes) -> calibrate (calibration_stage)
// -> sweep (run_distributed_sweep into the journal) -> write (write_rows, from the journal)
// -> search (search_stage) -> commit_results. Everything that can refuse the run is checked
// before the calibration.
int run_study(const RunOptions& o, const ModelRegistry& registry, const MpiSession& mpi) {
  Study study = parse_study(o.study_path, registry);
  const ModelInfo& model = registry.find(study.model);
  Plan plan(study, model);  // a calibration changes parameters, never the axes
  const Shard shard = choose_shard(o.shard, plan.grid_job_count());
  const std::string output = choose_output(o.output, study);
  if ((o.rtol || o.atol || o.max_steps) && !o.retry_failed) {
    throw StudyError("--rtol, --atol and --max-steps change the settings of retried jobs only: "
                     "use them with --retry-failed (or edit the study's integrator block)");
  }
  if (o.resume && o.retry_failed) {
    throw StudyError("--resume and --retry-failed: finish the interrupted run with --resume "
                     "first, then retry its failed jobs");
  }
  if (!o.reuse.empty() && (o.resume || o.retry_failed)) {
    throw StudyError("--reuse starts a new run from an earlier file's rows: it cannot be "
                     "combined with --resume or --retry-failed");
  }
  if (o.overwrite && (o.resume || o.retry_failed)) {
    throw StudyError("--overwrite starts a new run: it cannot be combined with --resume or "
                     "--retry-failed");
  }
  if (o.dry_run) {
    print_plan(study, model, plan, output);
    if (shard.count > 1) {
      std::cout << "  shard " << shard.index << "/" << shard.count << ": "
                << shard.size(plan.job_count()) << " jobs (job i runs in shard i mod "
                << shard.count << ")\n";
    }
    return exit_ok;
  }
  const int threads = o.threads > 0 ? o.threads : default_threads();
  if (mpi.rank() > 0) {  // a worker: compute what rank 0 hands out, write nothing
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
        retry = read_journal_header(output + ".journal").retry;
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
  const bool progress = !o.quiet && (o.progress || isatty(STDERR_FILENO));
  const std::string journal_path = output + ".journal";

  // Everything that could refuse the run is checked before any file is made (the folder,
  // the lock, the journal) and before the calibration and the first job: the output, a live or
  // interrupted run at it, the journal resumed, the --reuse file (read whole: every row's
  // checksum), the results retried.
  std::error_code no_journal;
  const bool resumes = o.resume && std::filesystem::exists(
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
  request.writing = resumes          ? Writing::resumed_run
                    : o.retry_failed ? Writing::retried_run
                                     : Writing::new_file;
  if (resumes) {
    check_resumed_study(journal_path, read_journal_header(journal_path), study, registry);
  }
  const Existing existing = check_output(request, registry);
  if (o.resume && !resumes && existing == Existing::same_run) {
    if (!o.quiet) {
      std::fprintf(stderr, "oddsweep: %s is complete: nothing to resume\n", output.c_str());
    }
    return exit_ok;
  }
  // --resume with no journal starts the run: a script may pass it always.
  std::optional<Study> reused_study;
  std::optional<ReusableRows> reusable;  // kept for the refined jobs, which follow
  if (!o.reuse.empty()) {
    reused_study = study_of_results(read_results_header(o.reuse), o.reuse, registry);
    reusable.emplace(o.reuse, *reused_study, study, model);
  }
  std::string earlier_history;  // the file's own, when retrying
  if (o.retry_failed) {
    const ResultsHeader previous = read_results_header(output);
    if (previous.study_sha256 != study.sha256) {
      throw StudyError(output + " was written by another version of the study (" +
                       change_from(previous, study, registry) +
                       "): retry with the study that wrote it");
    }
    earlier_history = previous.history;
  }
  make_parent_directory(output);
  RunProvenance provenance = start_provenance(threads, mpi.size(), o.command_line);
  const StopSignals signals(o.grace_seconds);
  const OutputLock lock(output);  // also proves the folder writable
  JournalHeader header;
  header.study_sha256 = study.sha256;
  header.job_count = journal_job_count(plan, shard);  // a refinement's jobs follow the grid's
  header.observable_count = static_cast<std::uint32_t>(study.observables.size());
  header.shard_index = shard.index;
  header.shard_count = shard.count;
  header.started = static_cast<std::int64_t>(std::time(nullptr));
  header.retry = retry_overrides(o);

  // Jobs whose rows are already safe (in the journal of an interrupted run, or ok in the
  // results file being retried) are not run again.
  std::vector<bool> done(header.job_count, false);
  std::uint64_t already = 0;
  // A refinement's levels follow from the values of its observable at the finished jobs:
  // those of every row that reaches the journal, this run's or an earlier one's.
  const int refined_observable =
      study.refine ? static_cast<int>(std::find(study.observables.begin(), study.observables.end(),
                                                study.refine->observable) -
                                      study.observables.begin())
                   : -1;
  std::vector<double> refine_values(refined_observable >= 0 ? header.job_count : 0,
                                    std::numeric_limits<double>::quiet_NaN());
  const auto note_value = [&](const JobResult& r) {
    if (refined_observable < 0) return;
    refine_values[r.index] = r.status == JobStatus::ok
                                 ? r.observables[static_cast<std::size_t>(refined_observable)]
                                 : std::numeric_limits<double>::quiet_NaN();
  };
  const auto mark_done = [&](const JobResult& r) {
    if (!done[r.index]) ++already;
    done[r.index] = true;
    note_value(r);
  };
  std::string history;
  std::optional<JournalWriter> journal;
  // A journal this run creates goes again when the run fails before its sweep (no job ran);
  // an interrupted run's stays, with its rows.
  NewJournalCleanup cleanup(journal, journal_path, !resumes);
  if (resumes) {
    const JournalHeader found =
        read_journal(journal_path, [&](JobResult&& r) { mark_done(r); });
    history = "resumed from the journal of an interrupted run";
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
    if (!journal->repair().empty()) std::fprintf(stderr, "oddsweep: %s\n", journal->repair().c_str());
    write_journal_study(journal_path, study);
  } else if (o.retry_failed) {
    journal.emplace(journal_path, header, false);
    write_journal_study(journal_path, study);
    read_results(output, study, model, [&](JobResult&& r) {
      if (r.status != JobStatus::ok) return;
      journal->append(r);  // the ok rows carry over; the failed ones are run again
      mark_done(r);
    });
  } else {
    journal.emplace(journal_path, header, false);
    write_journal_study(journal_path, study);
  }

  std::optional<CalibrationResult> calibration;
  try {
    calibration = calibration_stage(study, model, threads, true, o.quiet);
  } catch (...) {
    // A stop request that ended the fit is the sweep's to report: it starts no job (every
    // rank meets it there) and the run ends as interrupted, its journal kept for --resume.
    // Any other failure: no job ran, and `cleanup` removes a journal this run made.
    if (!stop_requested()) throw;
  }
  std::uint64_t reused = 0;
  if (reusable) {
    for (std::uint64_t i = 0; i < plan.job_count(); ++i) {
      if (!shard.selects(i) || done[i]) continue;
      if (auto row = reusable->take(i)) {
        journal->append(*row);
        mark_done(*row);
        ++reused;
      }
    }
    history = "reused " + std::to_string(reused) + " rows of " + o.reuse;
    if (!o.quiet) {
      std::fprintf(stderr, "oddsweep: reused %llu of the %llu rows of %s\n",
                   static_cast<unsigned long long>(reused),
                   static_cast<unsigned long long>(reusable->size()), o.reuse.c_str());
      if (reusable->other_settings() > 0) {
        std::fprintf(stderr, "oddsweep: %llu rows of %s ran with a retry's settings, not the "
                     "study's: they are computed again\n",
                     static_cast<unsigned long long>(reusable->other_settings()),
                     o.reuse.c_str());
      }
    }
  }
  // A copy only when retrying: a study holds its axis values, 8 bytes a job of a 1-D sweep.
  std::optional<Study> retried;
  if (header.retry.retry) {
    std::string retry_history;
    retried = with_retry_settings(study, header.retry, retry_history);
    if (o.resume) retry_history += " (" + history + ")";
    history = retry_history;
    // Each retry adds its line to the file's history; none replaces an earlier one.
    if (!earlier_history.empty()) history = earlier_history + "; " + history;
  }
  const Study& run = retried ? *retried : study;

  std::uint64_t to_run = 0;
  for (std::uint64_t i = 0; i < plan.job_count(); ++i) to_run += shard.selects(i) && !done[i];

  // A shard sees only its own rows, from which no level can be made: it runs the grid.
  const bool refines = study.refine && shard.count == 1;
  if (study.refine && !refines && !o.quiet) {
    std::fprintf(stderr, "oddsweep: refine: a shard runs the grid only; after `oddsweep merge`, "
                 "`oddsweep run %s --reuse MERGED.h5` runs the refinement (the grid's rows "
                 "are taken over)\n", o.study_path.c_str());
  }
  std::optional<Refinement> refinement;
  if (refines) refinement.emplace(*study.refine, plan.axes());
  SweepSummary summary;
  cleanup.keep();
  {
    std::uint64_t journaled = 0;
    fault_point("after_records", journaled);
    SweepOptions sweep_options;
    sweep_options.threads = threads;
    sweep_options.progress = progress;
    sweep_options.selected = [&](std::uint64_t i) { return shard.selects(i) && !done[i]; };
    sweep_options.selected_count = to_run;
    const ResultSink sink = [&](std::span<const JobResult> results) {
      for (const auto& r : results) {
        journal->append(r);
        note_value(r);
        fault_point("after_records", ++journaled);
      }
    };
    summary = run_distributed_sweep(run, model, plan, sink, sweep_options, mpi);
    if (refinement && summary.interrupted) {
      share_points({}, plan.axes().size(), mpi);  // the workers wait for a level
    } else if (refinement) {
      // The sink marks nothing done: a level's jobs are new, or done in the journal already.
      // A level's jobs that the --reuse file holds (a shallower refinement's) are taken over.
      std::uint64_t reused_refined = 0;
      const auto take_over = [&](std::uint64_t first, std::uint64_t end) {
        for (std::uint64_t i = first; reusable && i < end; ++i) {
          if (done[i]) continue;
          if (auto row = reusable->take_at(i, plan.axis_values(i))) {
            journal->append(*row);
            mark_done(*row);
            ++reused_refined;
          }
        }
      };
      const SweepSummary refined = refine_stage(
          *refinement, plan, run, model,
          [&](std::uint64_t job) { return refine_values[job]; }, done, take_over, sink,
          sweep_options, mpi, o.quiet);
      if (reusable) {
        history += " and " + std::to_string(reused_refined) + " of its refined jobs' rows";
        if (!o.quiet) {
          std::fprintf(stderr, "oddsweep: reused %llu refined jobs' rows of %s\n",
                       static_cast<unsigned long long>(reused_refined), o.reuse.c_str());
        }
      }
      std::uint64_t refined_to_run = 0;
      for (std::uint64_t i = plan.grid_job_count(); i < plan.job_count(); ++i) {
        refined_to_run += !done[i];
      }
      summary.jobs += refined.jobs;
      summary.ok += refined.ok;
      summary.failed += refined.failed;
      summary.sink_seconds += refined.sink_seconds;
      summary.seconds += refined.seconds;
      add_solver_stats(summary.totals, refined.totals);
      summary.interrupted = refined.interrupted;
      to_run += refined_to_run;
    }
    journal.reset();  // syncs and closes
  }
  if (!o.quiet) {
    std::fprintf(stderr,
                 "oddsweep: %llu jobs in %.3f s on %d threads x %d ranks (%llu already done): "
                 "%llu ok, %llu failed; solver: %ld steps, %ld rhs, %ld Jacobians, "
                 "%ld error-test failures, %.3f s in the linear solver (all threads); "
                 "journal %.3f s\n",
                 static_cast<unsigned long long>(summary.jobs), summary.seconds, threads,
                 mpi.size(), static_cast<unsigned long long>(already),
                 static_cast<unsigned long long>(summary.ok),
                 static_cast<unsigned long long>(summary.failed), summary.totals.steps,
                 summary.totals.rhs_evaluations, summary.totals.jacobian_evaluations,
                 summary.totals.error_test_failures, summary.totals.linear_solver_seconds,
                 summary.sink_seconds);
  }
  // The last words of a run a stop request ended: what is safe, and how to go on.
  const auto interrupted = [&] {
    std::fprintf(stderr,
                 "oddsweep: interrupted; %llu of %llu jobs are safe in %s; continue with "
                 "`oddsweep run %s -o %s --resume`\n",
                 static_cast<unsigned long long>(already + summary.jobs),
                 static_cast<unsigned long long>(already + to_run), journal_path.c_str(),
                 o.study_path.c_str(), output.c_str());
    return exit_resumable;
  };
  if (summary.interrupted) return interrupted();
  provenance.history = history;
  RowsWritten written;
  std::string search_failure;
  try {
    ResultWriter writer(output, study, model, plan);
    if (shard.count > 1) writer.write_shard(shard.index, shard.count);
    written = write_rows(
        writer, plan,
        [&](const std::function<void(JobResult&&)>& consume) { read_journal(journal_path, consume); },
        o.quiet);
    write_refined_table(writer, study, plan, refinement ? &*refinement : nullptr, written.refined,
                        "not run: a shard runs the grid only (`oddsweep run STUDY --reuse "
                        "MERGED.h5` runs the refinement after the merge)");
    search_failure = search_stage(writer, study, model, plan, shard, threads, o.quiet);
    if (calibration) writer.write_calibration(*calibration);
    commit_results(writer, output, study, provenance, o.quiet);
  } catch (const StoreError& e) {  // a full disk: the jobs are safe, say where and what next
    if (stop_requested()) return interrupted();
    throw StoreError(std::string(e.what()) + "\noddsweep: the journal " + journal_path +
                     " is intact and holds every finished job: make room, then build the "
                     "results file with `oddsweep run " + o.study_path + " -o " + output +
                     " --resume`");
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
                 search_failure.c_str(), output.c_str(), output.c_str(),
                 o.study_path.c_str());
    return exit_search_failed;
  }
  return written.failed == 0 ? exit_ok : exit_jobs_failed;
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

/// A complete results file built from the rows of other files (shards, a results file searched
/// again): write, search, the calibration copied from `calibration_source` (never refitted),
/// commit. The /refined group is copied from `refined_source`; without one (a merge of shards,
/// which ran the grid only) a refining study's says it did not run. Returns why the threshold
/// was not found in `search_failure`.
RowsWritten rebuild_results_file(const std::string& output, const Study& study,
                                 const ModelInfo& model, const Plan& plan, const RowSource& rows,
                                 const std::string& calibration_source,
                                 const std::string& refined_source, int threads, bool quiet,
                                 const RunProvenance& provenance, std::string& search_failure) {
  ResultWriter writer(output, study, model, plan);
  const RowsWritten written = write_rows(writer, plan, rows, quiet);
  if (!refined_source.empty()) {
    writer.copy_refined(refined_source);
  } else if (study.refine) {
    write_refined_table(writer, study, plan, nullptr, {},
                        "not run: merged from shards, which run the grid only (`oddsweep run "
                        "STUDY --reuse THIS.h5` runs the refinement)");
    if (!quiet) {
      std::fprintf(stderr, "oddsweep: refine: the shards ran the grid only; `oddsweep run "
                   "STUDY --reuse %s` runs the refinement\n", output.c_str());
    }
  }
  search_failure = search_stage(writer, study, model, plan, Shard{}, threads, quiet);
  if (!calibration_source.empty()) writer.copy_calibration(calibration_source);
  commit_results(writer, output, study, provenance, quiet);
  return written;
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

/// "0, 1, 2, ... (N jobs)": at most ten indices of a list.
std::string index_list(const std::vector<std::uint64_t>& jobs) {
  std::string text;
  for (std::size_t k = 0; k < std::min<std::size_t>(jobs.size(), 10); ++k) {
    text += (k ? ", " : "") + std::to_string(jobs[k]);
  }
  return text + (jobs.size() > 10 ? ", ... (" + std::to_string(jobs.size()) + " jobs)" : "");
}

}  // namespace

int merge_shards(const std::vector<std::string>& shards, const std::string& output,
                 bool overwrite, const ModelRegistry& registry, int threads, bool quiet,
                 const std::string& command_line) {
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
                       " of " + std::to_string(h.shard_count) + ", " + shards.front() +
                       " one of " + std::to_string(first.shard_count));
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

  // Every job must come from exactly one shard; report the others by index.
  std::vector<bool> seen(plan.job_count(), false);
  std::vector<std::uint64_t> duplicated;
  make_parent_directory(output);
  const StopSignals signals(RunOptions{}.grace_seconds);
  const OutputLock lock(output);
  RunProvenance provenance = start_provenance(threads, 1, command_line);
  provenance.history = "merged from " + std::to_string(shards.size()) + " shards";
  for (const ResultsHeader& h : headers) {  // how each shard's rows came to be is kept
    if (h.history.empty()) continue;
    provenance.history += "; shard " + std::to_string(h.shard_index) + ": " + h.history;
  }
  // The study's own threshold is located after the rows are in, exactly as in one process.
  const auto check_and_write = [&](const std::function<void(JobResult&&)>& consume) {
    for (const auto& path : shards) {
      read_results(path, study, model, [&](JobResult&& r) {
        if (seen[r.index]) {
          duplicated.push_back(r.index);
          return;
        }
        seen[r.index] = true;
        consume(std::move(r));
      });
    }
    std::vector<std::uint64_t> absent;
    for (std::uint64_t i = 0; i < plan.job_count(); ++i) {
      if (!seen[i]) absent.push_back(i);
    }
    if (!duplicated.empty()) {
      throw StoreError("merge: job(s) " + index_list(duplicated) +
                       " appear in more than one shard; nothing was written");
    }
    if (!absent.empty()) {
      throw StoreError("merge: job(s) " + index_list(absent) +
                       " are in no shard; nothing was written");
    }
  };
  std::string search_failure;
  RowsWritten written;
  try {
    written = rebuild_results_file(output, study, model, plan, check_and_write,
                                   calibration_source, {}, threads, quiet, provenance,
                                   search_failure);
  } catch (const Error&) {
    if (stop_requested()) return rebuild_interrupted(output, command_line);
    throw;
  }
  if (!search_failure.empty()) {
    std::fprintf(stderr, "oddsweep: %s\n", search_failure.c_str());
    return exit_search_failed;
  }
  return written.failed == 0 ? exit_ok : exit_jobs_failed;
}

int search_results(const std::string& results, const std::string& study_path,
                   const std::string& output_option, bool overwrite,
                   const ModelRegistry& registry, int threads, bool quiet,
                   const std::string& command_line) {
  const ResultsHeader header = read_results_header(results);
  if (header.shard_count > 1) {
    throw StudyError("search: " + results + " is shard " + std::to_string(header.shard_index) +
                     "/" + std::to_string(header.shard_count) + ": merge the shards first");
  }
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
  std::string search_failure;
  try {
    rebuild_results_file(
        output, study, model, plan,
        [&](const std::function<void(JobResult&&)>& consume) {
          read_results(results, study, model, consume);
        },
        calibration_source, results, threads, quiet, provenance, search_failure);
  } catch (const Error&) {
    if (stop_requested()) return rebuild_interrupted(output, command_line);
    throw;
  }
  if (!search_failure.empty()) {
    std::fprintf(stderr, "oddsweep: %s\n", search_failure.c_str());
    return exit_search_failed;
  }
  return exit_ok;
}

}  // namespace oddsweep
