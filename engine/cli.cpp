// `oddsweep` subcommands. Every error is reported once, on stderr, as
//     oddsweep: <what went wrong> (<what to do>)
// and mapped to the exit codes of cli.hpp.
#include "cli.hpp"

#include "distribute.hpp"
#include "error.hpp"
#include "integrate.hpp"
#include "journal.hpp"
#include "plan.hpp"
#include "schedule.hpp"
#include "slurm.hpp"
#include "search.hpp"
#include "store.hpp"
#include "study.hpp"

#include <CLI/CLI.hpp>
#include <omp.h>
#include <unistd.h>

#include <csignal>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <sstream>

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

std::string format_value(double v) {
  std::ostringstream os;
  os << std::setprecision(10) << v;
  return os.str();
}

/// The plan as `--dry-run` prints it: job count, axes, the first jobs' parameter values.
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

void print_models(const ModelRegistry& registry) {
  for (const auto& name : registry.names()) {
    const ModelInfo& m = registry.find(name);
    std::cout << m.name << ": " << m.summary << "\n  parameters:\n";
    for (const auto& p : m.parameters) {
      std::cout << "    " << std::left << std::setw(14) << p.name << " = " << std::setw(12)
                << format_value(p.default_value) << " [" << p.unit << "]";
      if (std::isfinite(p.lower) || std::isfinite(p.upper)) {
        std::cout << " in [" << format_value(p.lower) << ", " << format_value(p.upper) << "]";
      }
      std::cout << "  " << p.doc << "\n";
    }
    std::cout << "  observables:\n";
    for (const auto& q : m.observables) {
      std::cout << "    " << std::left << std::setw(22) << q.name << " [" << q.unit << "]  "
                << q.doc << "\n";
    }
    if (!m.series.empty()) {
      std::cout << "  series:\n";
      for (const auto& q : m.series) {
        std::cout << "    " << std::left << std::setw(22) << q.name << " [" << q.unit << "] x"
                  << q.width << "  " << q.doc << "\n";
      }
    }
    std::cout << "  default integrator: " << method_name(m.integrator.method) << ", rtol "
              << m.integrator.rtol << ", t_end " << m.integrator.t_end << " s\n\n";
  }
}

struct RunOptions {
  std::string study_path;
  std::string output;
  int threads = 0;
  std::string shard;  ///< "i/n", 0-based i
  bool dry_run = false;
  bool resume = false;
  bool progress = false;
  bool quiet = false;
  double grace_seconds = 5.0;
};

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

int default_threads() {
  if (const char* cpus = std::getenv("SLURM_CPUS_PER_TASK")) {
    const int n = std::atoi(cpus);
    if (n > 0) return n;
  }
  return omp_get_max_threads();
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

int run_study(const RunOptions& o, const ModelRegistry& registry, const std::string& command,
              const MpiSession& mpi) {
  const Study study = parse_study(o.study_path, registry);
  const ModelInfo& model = registry.find(study.model);
  const Plan plan(study, model);
  const Shard shard = choose_shard(o.shard);
  const std::string output = o.output.empty() ? study.output : o.output;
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
    SweepOptions worker;
    worker.threads = threads;
    run_distributed_sweep(study, model, plan, {}, worker, mpi);
    return exit_ok;
  }
  const bool progress = !o.quiet && (o.progress || isatty(STDERR_FILENO));

  const auto parent = std::filesystem::path(output).parent_path();
  if (!parent.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(parent, ec);
    if (ec) throw StoreError("cannot create the directory " + parent.string() + ": " + ec.message());
  }
  RunProvenance provenance;
  provenance.host = host_name();
  if (const char* user = std::getenv("USER")) provenance.user = user;
  provenance.started = utc_now();
  provenance.threads = threads;
  provenance.command_line = command;

  const OutputLock lock(output);
  const std::string journal_path = output + ".journal";
  JournalHeader header;
  header.study_sha256 = study.sha256;
  header.job_count = plan.job_count();
  header.observable_count = static_cast<std::uint32_t>(study.observables.size());
  header.shard_index = shard.index;
  header.shard_count = shard.count;
  header.started = static_cast<std::int64_t>(std::time(nullptr));

  // Jobs already in the journal of an interrupted run are not run again.
  std::vector<bool> done(plan.job_count(), false);
  std::uint64_t already = 0;
  if (o.resume) {
    if (!std::filesystem::exists(journal_path)) {
      throw StoreError("nothing to resume: no journal " + journal_path +
                       (std::filesystem::exists(output) ? " (the run finished: " + output +
                                                              " is complete)"
                                                        : " (start the run without --resume)"));
    }
    read_journal(journal_path, [&](JobResult&& r) {
      if (!done[r.index]) ++already;
      done[r.index] = true;
    });
  }
  std::uint64_t to_run = 0;
  for (std::uint64_t i = 0; i < plan.job_count(); ++i) to_run += shard.selects(i) && !done[i];

  SweepSummary summary;
  {
    JournalWriter journal(journal_path, header, o.resume);
    std::uint64_t journaled = 0;
    fault_point("after_records", journaled);
    const StopSignals signals(o.grace_seconds);
    SweepOptions sweep_options;
    sweep_options.threads = threads;
    sweep_options.progress = progress;
    sweep_options.selected = [&](std::uint64_t i) { return shard.selects(i) && !done[i]; };
    sweep_options.selected_count = to_run;
    summary = run_distributed_sweep(
        study, model, plan,
        [&](std::span<const JobResult> results) {
          for (const auto& r : results) {
            journal.append(r);
            fault_point("after_records", ++journaled);
          }
        },
        sweep_options, mpi);
    journal.sync();
  }
  if (!o.quiet) {
    std::fprintf(stderr,
                 "oddsweep: %llu jobs in %.3f s on %d threads x %d ranks (%llu resumed from the "
                 "journal): "
                 "%llu ok, %llu failed; solver: %ld steps, %ld rhs, %ld Jacobians, "
                 "%ld error-test failures; journal %.3f s\n",
                 static_cast<unsigned long long>(summary.jobs), summary.seconds, threads,
                 mpi.size(), static_cast<unsigned long long>(already),
                 static_cast<unsigned long long>(summary.ok),
                 static_cast<unsigned long long>(summary.failed), summary.totals.steps,
                 summary.totals.rhs_evaluations, summary.totals.jacobian_evaluations,
                 summary.totals.error_test_failures, summary.sink_seconds);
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

  // The results file is built from the journal, then renamed into place.
  ResultWriter writer(output, study, model, plan);
  std::uint64_t failed = 0;
  {
    std::vector<JobStatus> status(plan.job_count(), JobStatus::not_run);
    std::vector<JobResult> batch;
    const auto flush = [&] {
      writer.write(batch);
      batch.clear();
    };
    std::uint64_t rows = 0;
    read_journal(journal_path, [&](JobResult&& r) {
      status[r.index] = r.status;
      batch.push_back(std::move(r));
      if (++rows == plan.job_count() / 2) {
        flush();
        fault_point("while_writing");
      }
      if (batch.size() >= 4096) flush();
    });
    flush();
    for (auto s : status) failed += s != JobStatus::ok && s != JobStatus::not_run;
  }
  if (study.threshold && shard.index == 0) {
    const auto t0 = std::chrono::steady_clock::now();
    const ThresholdResult threshold = locate_threshold(study, model, plan, threads);
    writer.write_threshold(threshold);
    if (!o.quiet) {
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
  provenance.finished = utc_now();
  writer.write_provenance(provenance);
  fault_point("before_rename");
  writer.commit();
  fault_point("after_rename");
  std::filesystem::remove(journal_path);
  if (!o.quiet) std::fprintf(stderr, "oddsweep: wrote %s\n", output.c_str());
  return failed == 0 ? exit_ok : exit_jobs_failed;
}

/// `oddsweep status OUT`: a running or interrupted run from its journal and lock; a finished
/// one from its results file.
int print_status(const std::string& output) {
  const std::string journal_path = output + ".journal";
  if (!std::filesystem::exists(journal_path)) {
    if (std::filesystem::exists(output)) {
      std::cout << output << ": finished\n" << summarize_results(output);
      return exit_ok;
    }
    throw StoreError("no run at " + output + " (neither " + journal_path + " nor the results file)");
  }
  std::uint64_t records = 0;
  std::uint64_t failed = 0;
  std::vector<bool> seen;
  const JournalHeader h = read_journal(journal_path, [&](JobResult&& r) {
    if (seen.empty()) seen.assign(r.index + 1, false);
    if (r.index >= seen.size()) seen.resize(r.index + 1, false);
    if (!seen[r.index]) ++records;
    seen[r.index] = true;
    failed += r.status != JobStatus::ok;
  });
  const Shard shard{h.shard_index, h.shard_count};
  const std::uint64_t total = shard.size(h.job_count);
  const std::string holder = lock_holder(output);
  const auto modified = std::filesystem::last_write_time(journal_path);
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

}  // namespace

int run_cli(int argc, char** argv, const ModelRegistry& registry) {
  CLI::App app{"oddsweep: parameter sweeps of odd active matter"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string(ODDSWEEP_VERSION) + " (" ODDSWEEP_GIT_COMMIT ")");

  RunOptions run;
  auto* run_cmd = app.add_subcommand("run", "run a study and write its HDF5 results");
  run_cmd->add_option("study", run.study_path, "study file (YAML)")->required();
  run_cmd->add_option("-o,--output", run.output, "results file (default: the study's output)");
  run_cmd->add_option("--threads", run.threads, "threads (default: OMP_NUM_THREADS or all cores)")
      ->check(CLI::PositiveNumber);
  run_cmd->add_flag("--dry-run", run.dry_run, "print the expanded plan and write nothing");
  run_cmd->add_flag("--resume", run.resume, "continue an interrupted run from its journal");
  run_cmd->add_option("--shard", run.shard,
                      "run only share i of n (0-based; job j belongs to shard j mod n); "
                      "default inside a Slurm array: the task's share");
  run_cmd->add_option("--grace", run.grace_seconds,
                      "seconds running jobs may take to finish after SIGTERM/SIGINT (default 5)")
      ->check(CLI::NonNegativeNumber);
  run_cmd->add_flag("--progress", run.progress, "show progress even when stderr is not a terminal");
  run_cmd->add_flag("--quiet", run.quiet, "print nothing but errors");

  std::string validate_path;
  auto* validate_cmd = app.add_subcommand("validate", "check a study file and report problems");
  validate_cmd->add_option("study", validate_path, "study file (YAML)")->required();

  auto* models_cmd = app.add_subcommand("models", "list the models with their parameters");

  std::string info_path;
  auto* info_cmd = app.add_subcommand("info", "summarise a results file");
  info_cmd->add_option("results", info_path, "results file (HDF5)")->required();

  std::string status_path;
  auto* status_cmd = app.add_subcommand("status", "report a running, interrupted or finished run");
  status_cmd->add_option("output", status_path, "the run's results file (OUT.h5)")->required();

  SlurmOptions slurm;
  std::string slurm_study;
  std::string slurm_output;
  std::string slurm_directory = "slurm";
  auto* slurm_cmd = app.add_subcommand("slurm", "write sbatch scripts for a job array and its merge");
  slurm_cmd->add_option("study", slurm_study, "study file (YAML)")->required();
  slurm_cmd->add_option("--tasks", slurm.tasks, "array tasks = shards")->required();
  slurm_cmd->add_option("--cpus-per-task", slurm.cpus_per_task, "threads per task")->required();
  slurm_cmd->add_option("--time", slurm.time, "wall-time limit per task (e.g. 02:00:00)")->required();
  slurm_cmd->add_option("--throttle", slurm.throttle, "at most this many tasks at once (%M)");
  slurm_cmd->add_option("--partition", slurm.partition, "Slurm partition");
  slurm_cmd->add_option("--account", slurm.account, "Slurm account");
  slurm_cmd->add_option("-o,--output", slurm_output, "merged results file (default: the study's output)");
  slurm_cmd->add_option("--dir", slurm_directory, "folder for scripts, logs/ and shards/ (default: slurm)");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? exit_ok : exit_invalid;
  }

  std::string command;
  for (int i = 0; i < argc; ++i) command += (i ? " " : "") + std::string(argv[i]);

  try {
    if (*run_cmd) {
      const MpiSession mpi;
      if (mpi.size() == 1) return run_study(run, registry, command, mpi);
      try {
        return run_study(run, registry, command, mpi);
      } catch (const std::exception& e) {
        std::cerr << "oddsweep: rank " << mpi.rank() << ": " << e.what() << "\n";
        mpi.abort_all(exit_internal);
      }
    }
    if (*validate_cmd) {
      const Study study = parse_study(validate_path, registry);
      const Plan plan(study, registry.find(study.model));
      std::cout << validate_path << ": ok: study " << study.name << ", model " << study.model
                << ", " << plan.job_count() << " jobs\n";
      return exit_ok;
    }
    if (*models_cmd) {
      print_models(registry);
      return exit_ok;
    }
    if (*status_cmd) return print_status(status_path);
    if (*slurm_cmd) {
      const Study study = parse_study(slurm_study, registry);
      namespace fs = std::filesystem;
      slurm.study_path = fs::absolute(slurm_study).string();
      slurm.study_name = study.name;
      slurm.oddsweep = fs::canonical("/proc/self/exe").string();
      slurm.output = fs::absolute(slurm_output.empty() ? study.output : slurm_output).string();
      slurm.directory = fs::absolute(slurm_directory).string();
      const SlurmScripts scripts = write_slurm_scripts(slurm);
      std::cout << "wrote " << scripts.array_script << "\n      " << scripts.merge_script
                << "\n      " << scripts.submit_script << "\nsubmit with: "
                << scripts.submit_script << "\n";
      return exit_ok;
    }
    if (*info_cmd) {
      std::cout << summarize_results(info_path);
      return exit_ok;
    }
  } catch (const StudyError& e) {
    std::cerr << "oddsweep: " << e.what() << "\n(fix the study file; nothing was written)\n";
    return exit_invalid;
  } catch (const ModelError& e) {
    std::cerr << "oddsweep: " << e.what() << "\n(see `oddsweep models`)\n";
    return exit_invalid;
  } catch (const StoreError& e) {
    std::cerr << "oddsweep: " << e.what() << "\n";
    return exit_io;
  } catch (const std::exception& e) {
    std::cerr << "oddsweep: internal error: " << e.what() << "\n";
    return exit_internal;
  }
  return exit_invalid;
}

}  // namespace oddsweep
