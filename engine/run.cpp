#include "run.hpp"

#include "calibrate.hpp"
#include "cli.hpp"
#include "error.hpp"
#include "integrate.hpp"
#include "journal.hpp"
#include "plan.hpp"
#include "schedule.hpp"
#include "search.hpp"
#include "store.hpp"
#include "study.hpp"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <optional>
#include <sstream>
#include <unordered_set>

namespace oddsweep {

namespace {

std::string utc_now() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

std::string host_name() {
  char buf[256] = {0};
  if (gethostname(buf, sizeof buf - 1) != 0) return "unknown";
  return buf;
}


/// Fault injection for the crash-safety tests (tests/engine/test_resume.cpp): with
/// ODDSWEEP_FAULT=<point>[:<n>] the process kills itself with SIGKILL at that point, exactly
/// as a node failure or `kill -9` would. Points: after_records:<n> (n rows journaled),
/// while_writing (half the rows in the partial HDF5 file), before_rename, after_rename.
void fault_point(const char* point, std::uint64_t count = 0) {
  static const char* fault = std::getenv("ODDSWEEP_FAULT");
  if (!fault) return;
  const std::string want(fault);
  const auto colon = want.find(':');
  if (want.substr(0, colon) != point) return;
  if (colon != std::string::npos && std::stoull(want.substr(colon + 1)) != count) return;
  std::raise(SIGKILL);
}

/// Which share of the jobs this process runs: job i belongs to shard i mod count.
struct Shard {
  std::uint32_t index = 0;
  std::uint32_t count = 1;
  bool selects(std::uint64_t job) const { return job % count == index; }
  std::uint64_t size(std::uint64_t jobs) const {
    return jobs / count + (index < jobs % count ? 1 : 0);
  }
};

/// --shard i/n, else a Slurm array task's own share, else everything.
Shard choose_shard(const std::string& option) {
  Shard shard;
  auto parse = [](const std::string& text, const std::string& what) {
    try {
      std::size_t used = 0;
      const long v = std::stol(text, &used);
      if (used != text.size() || v < 0) throw std::invalid_argument(text);
      return static_cast<std::uint32_t>(v);
    } catch (const std::exception&) {
      throw StudyError(what + ": '" + text + "' is not a non-negative integer");
    }
  };
  if (!option.empty()) {
    const auto slash = option.find('/');
    if (slash == std::string::npos) throw StudyError("--shard: write it as i/n, e.g. 0/4");
    shard.index = parse(option.substr(0, slash), "--shard");
    shard.count = parse(option.substr(slash + 1), "--shard");
  } else if (const char* id = std::getenv("SLURM_ARRAY_TASK_ID")) {
    const char* count = std::getenv("SLURM_ARRAY_TASK_COUNT");
    const char* min = std::getenv("SLURM_ARRAY_TASK_MIN");
    if (!count) throw StudyError("SLURM_ARRAY_TASK_ID is set but SLURM_ARRAY_TASK_COUNT is not");
    shard.index = parse(id, "SLURM_ARRAY_TASK_ID") - (min ? parse(min, "SLURM_ARRAY_TASK_MIN") : 0);
    shard.count = parse(count, "SLURM_ARRAY_TASK_COUNT");
  }
  if (shard.count == 0 || shard.index >= shard.count) {
    throw StudyError("shard " + std::to_string(shard.index) + "/" + std::to_string(shard.count) +
                     ": need 0 <= i < n");
  }
  return shard;
}

double grace_seconds_for_signals = 5.0;
extern "C" void on_stop_signal(int) {
  request_stop(std::chrono::milliseconds(static_cast<long>(grace_seconds_for_signals * 1000)));
}

/// Installs SIGTERM/SIGINT handlers for the lifetime of a run.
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

RunProvenance start_provenance(int threads, int ranks, const std::string& command) {
  RunProvenance provenance;
  provenance.host = host_name();
  if (const char* user = std::getenv("USER")) provenance.user = user;
  provenance.started = utc_now();
  provenance.threads = threads;
  provenance.ranks = ranks;
  provenance.command_line = command;
  return provenance;
}

void make_parent_directory(const std::string& output) {
  const auto parent = std::filesystem::path(output).parent_path();
  if (parent.empty()) return;
  std::error_code ec;
  std::filesystem::create_directories(parent, ec);
  if (ec) throw StoreError("cannot create the directory " + parent.string() + ": " + ec.message());
}

/// Feeds rows (JobResults) to a consumer, e.g. from a journal or from shard files.
using RowSource = std::function<void(const std::function<void(JobResult&&)>&)>;

struct FileWritten {
  std::uint64_t rows = 0;
  std::uint64_t failed = 0;  ///< jobs whose final row is not ok
};

/// Builds the results file from `rows` (a later row of a job replaces an earlier one, as a
/// retried job's does), adds the threshold when the study asks for one and this file is not
/// a shard, the calibration likewise, the provenance, and renames it into place.
FileWritten write_results_file(const std::string& output, const Study& study,
                               const ModelInfo& model, const Plan& plan, const RowSource& rows,
                               const Shard& shard, int threads, bool quiet,
                               RunProvenance provenance,
                               const std::optional<CalibrationResult>& calibration) {
  ResultWriter writer(output, study, model, plan);
  if (shard.count > 1) writer.write_shard(shard.index, shard.count);
  FileWritten written;
  {
    // Whether each job's latest row failed: one bit a job is all the run keeps per job.
    std::vector<bool> failed(plan.job_count(), false);
    // A batch holds each job at most once: a job's second row starts a new batch.
    constexpr std::size_t kBatchRows = 1024;
    std::unordered_set<std::uint64_t> in_batch;
    in_batch.reserve(kBatchRows);
    std::vector<JobResult> batch;
    const auto flush = [&] {
      writer.write(batch);
      batch.clear();
      in_batch.clear();
    };
    rows([&](JobResult&& r) {
      if (in_batch.contains(r.index) || batch.size() >= kBatchRows) flush();
      in_batch.insert(r.index);
      failed[r.index] = r.status != JobStatus::ok && r.status != JobStatus::not_run;
      batch.push_back(std::move(r));
      if (++written.rows == plan.job_count() / 2) {
        flush();
        fault_point("while_writing");
      }
    });
    flush();
    written.failed = static_cast<std::uint64_t>(std::count(failed.begin(), failed.end(), true));
  }
  if (study.threshold && shard.count == 1) {
    const auto t0 = std::chrono::steady_clock::now();
    const ThresholdResult threshold = locate_threshold(study, model, plan, threads);
    writer.write_threshold(threshold);
    if (!quiet) {
      const double secs =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      for (const auto& p : threshold.points) {
        if (p.found) {
          std::fprintf(stderr, "oddsweep: threshold %s = %.12g (%s, %d evaluations%s)\n",
                       threshold.spec.parameter.c_str(), p.value, threshold.algorithm.c_str(),
                       p.evaluations, p.hopf ? ", Hopf" : "");
        } else {
          std::fprintf(stderr, "oddsweep: threshold not found: %s\n", p.message.c_str());
        }
      }
      std::fprintf(stderr, "oddsweep: threshold search %.3f s\n", secs);
    }
  }
  if (calibration && shard.count == 1) writer.write_calibration(*calibration);
  provenance.finished = utc_now();
  writer.write_provenance(provenance);
  fault_point("before_rename");
  writer.commit();
  fault_point("after_rename");
  if (!quiet) std::fprintf(stderr, "oddsweep: wrote %s\n", output.c_str());
  return written;
}

/// The study's calibration, where it is needed: always with apply: true (the sweep needs the
/// fit; every rank and shard fits for itself, and since the fit is deterministic they agree),
/// else only where the results file gets its /calibration group (`record`). With apply the
/// fit becomes the study's values before any job runs (SearchError when it did not converge
/// or ends on a bound); without, such a fit is a warning and the file says so.
std::optional<CalibrationResult> calibrate_study(Study& study, const ModelInfo& model,
                                                 int threads, bool record, bool quiet) {
  if (!study.calibration || !(study.calibration->apply || record)) return std::nullopt;
  const auto t0 = std::chrono::steady_clock::now();
  CalibrationResult result = calibrate(study, model, threads);
  if (!quiet) {
    std::string fitted;
    for (const auto& p : result.parameters) {
      char value[32];
      std::snprintf(value, sizeof value, "%.12g", p.value);
      fitted += (fitted.empty() ? "" : ", ") + p.name + " = " + value;
    }
    std::fprintf(stderr, "oddsweep: calibration %s (%s, %s, %d evaluations, loss %.3g) in %.3f s\n",
                 fitted.c_str(), result.algorithm.c_str(), result.nlopt_result.c_str(),
                 result.evaluations, result.loss,
                 std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  if (study.calibration->apply) {
    study = apply_calibration(study, result);
  } else if (!result.usable() && !quiet) {
    std::fprintf(stderr, "oddsweep: warning: calibration: %s\n", result.message.c_str());
  }
  return result;
}

/// The study with the integrator settings given on the command line for --retry-failed.
Study with_retry_settings(Study study, const RunOptions& o, std::string& history) {
  history = "retried the failed jobs";
  if (o.rtol) {
    study.integrator.rtol = *o.rtol;
    history += ", rtol " + format_value(*o.rtol);
  }
  if (o.atol) {
    study.integrator.atol = *o.atol;
    history += ", atol " + format_value(*o.atol);
  }
  if (o.max_steps) {
    study.integrator.max_steps = *o.max_steps;
    history += ", max_steps " + std::to_string(*o.max_steps);
  }
  return study;
}

}  // namespace

int run_study(const RunOptions& o, const ModelRegistry& registry, const MpiSession& mpi) {
  Study study = parse_study(o.study_path, registry);
  const ModelInfo& model = registry.find(study.model);
  const Plan plan(study, model);  // a calibration changes parameters, never the axes
  const Shard shard = choose_shard(o.shard);
  const std::string output = o.output.empty() ? study.output : o.output;
  if ((o.rtol || o.atol || o.max_steps) && !o.retry_failed) {
    throw StudyError("--rtol, --atol and --max-steps change the settings of retried jobs only: "
                     "use them with --retry-failed (or edit the study's integrator block)");
  }
  if (o.resume && o.retry_failed) {
    throw StudyError("--resume and --retry-failed: finish the interrupted run with --resume "
                     "first, then retry its failed jobs");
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
  const std::optional<CalibrationResult> calibration = calibrate_study(
      study, model, threads, shard.count == 1 && mpi.rank() == 0, o.quiet || mpi.rank() > 0);
  std::string history;
  // A copy only when retrying: a study holds its axis values, 8 bytes a job of a 1-D sweep.
  std::optional<Study> retried;
  if (o.retry_failed) retried = with_retry_settings(study, o, history);
  const Study& run = retried ? *retried : study;
  if (mpi.rank() > 0) {  // a worker: compute what rank 0 hands out, write nothing
    SweepOptions worker;
    worker.threads = threads;
    run_distributed_sweep(run, model, plan, {}, worker, mpi);
    return exit_ok;
  }
  const bool progress = !o.quiet && (o.progress || isatty(STDERR_FILENO));
  make_parent_directory(output);
  RunProvenance provenance = start_provenance(threads, mpi.size(), o.command_line);

  const OutputLock lock(output);
  const std::string journal_path = output + ".journal";
  JournalHeader header;
  header.study_sha256 = study.sha256;
  header.job_count = plan.job_count();
  header.observable_count = static_cast<std::uint32_t>(study.observables.size());
  header.shard_index = shard.index;
  header.shard_count = shard.count;
  header.started = static_cast<std::int64_t>(std::time(nullptr));

  // Jobs whose rows are already safe (in the journal of an interrupted run, or ok in the
  // results file being retried) are not run again.
  std::vector<bool> done(plan.job_count(), false);
  std::uint64_t already = 0;
  const auto mark_done = [&](std::uint64_t index) {
    if (!done[index]) ++already;
    done[index] = true;
  };
  if (o.resume) {
    if (!std::filesystem::exists(journal_path)) {
      throw StoreError("nothing to resume: no journal " + journal_path +
                       (std::filesystem::exists(output) ? " (the run finished: " + output +
                                                              " is complete)"
                                                        : " (start the run without --resume)"));
    }
    read_journal(journal_path, [&](JobResult&& r) { mark_done(r.index); });
    history = "resumed from the journal of an interrupted run";
  }
  std::optional<JournalWriter> journal;
  if (o.retry_failed) {
    if (std::filesystem::exists(journal_path)) {
      throw StoreError(output + " has an interrupted run (" + journal_path +
                       "): finish it with --resume before retrying failed jobs");
    }
    const ResultsHeader previous = read_results_header(output);
    if (previous.study_sha256 != study.sha256) {
      throw StoreError(output + " was written by another version of the study (SHA-256 " +
                       previous.study_sha256.substr(0, 12) + "..., now " +
                       study.sha256.substr(0, 12) + "...): retry with the study that wrote it");
    }
    // Each retry adds its line to the file's history; none replaces an earlier one.
    if (!previous.history.empty()) history = previous.history + "; " + history;
    journal.emplace(journal_path, header, false);
    read_results(output, study, model, [&](JobResult&& r) {
      if (r.status != JobStatus::ok) return;
      journal->append(r);  // the ok rows carry over; the failed ones are run again
      mark_done(r.index);
    });
  } else {
    journal.emplace(journal_path, header, o.resume);
    if (!journal->repair().empty()) std::fprintf(stderr, "oddsweep: %s\n", journal->repair().c_str());
  }
  std::uint64_t to_run = 0;
  for (std::uint64_t i = 0; i < plan.job_count(); ++i) to_run += shard.selects(i) && !done[i];

  SweepSummary summary;
  {
    std::uint64_t journaled = 0;
    fault_point("after_records", journaled);
    const StopSignals signals(o.grace_seconds);
    SweepOptions sweep_options;
    sweep_options.threads = threads;
    sweep_options.progress = progress;
    sweep_options.selected = [&](std::uint64_t i) { return shard.selects(i) && !done[i]; };
    sweep_options.selected_count = to_run;
    summary = run_distributed_sweep(
        run, model, plan,
        [&](std::span<const JobResult> results) {
          for (const auto& r : results) {
            journal->append(r);
            fault_point("after_records", ++journaled);
          }
        },
        sweep_options, mpi);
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
  if (summary.interrupted) {
    std::fprintf(stderr,
                 "oddsweep: interrupted; %llu of %llu jobs are safe in %s; continue with "
                 "`oddsweep run %s -o %s --resume`\n",
                 static_cast<unsigned long long>(already + summary.jobs),
                 static_cast<unsigned long long>(already + to_run), journal_path.c_str(),
                 o.study_path.c_str(), output.c_str());
    return exit_resumable;
  }
  provenance.history = history;
  FileWritten written;
  try {
    written = write_results_file(
        output, study, model, plan,
        [&](const std::function<void(JobResult&&)>& consume) { read_journal(journal_path, consume); },
        shard, threads, o.quiet, provenance, calibration);
  } catch (const StoreError& e) {  // a full disk: the jobs are safe, say where and what next
    throw StoreError(std::string(e.what()) + "\noddsweep: the journal " + journal_path +
                     " is intact and holds every finished job: make room, then build the "
                     "results file with `oddsweep run " + o.study_path + " -o " + output +
                     " --resume`");
  }
  std::filesystem::remove(journal_path);
  return written.failed == 0 ? exit_ok : exit_jobs_failed;
}

int merge_shards(const std::vector<std::string>& shards, const std::string& output,
                 const ModelRegistry& registry, int threads, bool quiet,
                 const std::string& command_line) {
  if (shards.empty()) throw StudyError("merge: give the shard files to merge");
  std::vector<ResultsHeader> headers;
  for (const auto& path : shards) headers.push_back(read_results_header(path));
  const ResultsHeader& first = headers.front();
  std::vector<std::string> holder(first.shard_count);
  for (std::size_t k = 0; k < shards.size(); ++k) {
    const ResultsHeader& h = headers[k];
    if (h.study_sha256 != first.study_sha256) {
      throw StoreError("merge: " + shards[k] + " belongs to study '" + h.study + "' (SHA-256 " +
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
    throw StoreError("merge: missing shard(s) " + missing + " of " +
                     std::to_string(first.shard_count) + " (run them with --shard i/" +
                     std::to_string(first.shard_count) + ")");
  }
  Study study = parse_study_text(first.study_text, shards.front(), registry);
  const ModelInfo& model = registry.find(study.model);
  const Plan plan(study, model);
  // Located again, as the threshold is: shard files hold no /calibration group.
  const std::optional<CalibrationResult> calibration =
      calibrate_study(study, model, threads, true, quiet);

  // Every job must come from exactly one shard; report the others by index.
  std::vector<bool> seen(plan.job_count(), false);
  std::vector<std::uint64_t> duplicated;
  make_parent_directory(output);
  const OutputLock lock(output);
  RunProvenance provenance = start_provenance(threads, 1, command_line);
  provenance.history = "merged from " + std::to_string(shards.size()) + " shards";
  const auto index_list = [](const std::vector<std::uint64_t>& jobs) {
    std::string text;
    for (std::size_t k = 0; k < std::min<std::size_t>(jobs.size(), 10); ++k) {
      text += (k ? ", " : "") + std::to_string(jobs[k]);
    }
    return text + (jobs.size() > 10 ? ", ... (" + std::to_string(jobs.size()) + " jobs)" : "");
  };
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
  const FileWritten written = write_results_file(output, study, model, plan, check_and_write,
                                                 Shard{}, threads, quiet, provenance,
                                                 calibration);
  return written.failed == 0 ? exit_ok : exit_jobs_failed;
}

int print_status(const std::string& output) {
  const std::string journal_path = output + ".journal";
  std::error_code ec;  // a symbolic-link loop or an unreadable folder is "not there"
  if (!std::filesystem::exists(journal_path, ec)) {
    if (std::filesystem::exists(output, ec)) {
      const std::string summary = summarize_results(output);  // throws before a word is out
      std::cout << output << ": finished\n" << summary;
      return exit_ok;
    }
    throw StoreError("no run at " + output + " (neither " + journal_path + " nor the results file)");
  }
  const JournalSummary journaled = summarize_journal(journal_path);
  const JournalHeader& h = journaled.header;
  const std::uint64_t records = journaled.jobs;
  const std::uint64_t failed = journaled.failed;
  const Shard shard{h.shard_index, h.shard_count};
  const std::uint64_t total = shard.size(h.job_count);
  const std::string holder = lock_holder(output);
  const auto modified = std::filesystem::last_write_time(journal_path, ec);
  const auto modified_unix = std::chrono::duration_cast<std::chrono::seconds>(
      (modified - std::filesystem::file_time_type::clock::now()) +
      std::chrono::system_clock::now().time_since_epoch()).count();
  const double elapsed = static_cast<double>(modified_unix - h.started);
  const double rate = elapsed > 0 ? static_cast<double>(records) / elapsed : 0.0;
  std::cout << output << ": " << (holder.empty() ? "interrupted (resume with --resume)"
                                                 : "running, " + holder)
            << "\n  jobs: " << records << " done (" << failed << " failed), "
            << (total - std::min(total, records)) << " left of " << total;
  if (h.shard_count > 1) std::cout << " in shard " << h.shard_index << "/" << h.shard_count;
  std::cout << "\n";
  if (journaled.damage.stretches > 0) std::cout << "  " << journaled.damage.describe(journal_path) << "\n";
  if (rate > 0) {
    std::cout << "  rate: " << format_value(rate) << " jobs/s";
    if (!holder.empty()) {
      std::cout << ", ETA " << format_value(static_cast<double>(total - std::min(total, records)) / rate)
                << " s";
    }
    std::cout << "\n";
  }
  return exit_ok;
}

}  // namespace oddsweep
