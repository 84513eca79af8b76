// `oddsweep` subcommands. Every error is reported once, on stderr, as
//     oddsweep: <what went wrong> (<what to do>)
// and mapped to the exit codes of cli.hpp.
#include "cli.hpp"

#include "distribute.hpp"
#include "run.hpp"
#include "error.hpp"
#include "git_commit.hpp"  // generated at build time (cmake/git_commit.cmake)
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
  run_cmd->add_flag("--retry-failed", run.retry_failed,
                    "rerun only the jobs of the finished results file whose status is a failure");
  run_cmd->add_option("--rtol", run.rtol, "with --retry-failed: relative tolerance of the retries")
      ->check(CLI::PositiveNumber);
  run_cmd->add_option("--atol", run.atol, "with --retry-failed: absolute tolerance of the retries")
      ->check(CLI::PositiveNumber);
  run_cmd->add_option("--max-steps", run.max_steps, "with --retry-failed: step budget of the retries")
      ->check(CLI::PositiveNumber);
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

  std::vector<std::string> merge_shards_paths;
  std::string merge_output;
  int merge_threads = 0;
  bool merge_quiet = false;
  auto* merge_cmd = app.add_subcommand("merge", "build one results file from the shards of a run");
  merge_cmd->add_option("shards", merge_shards_paths, "shard files (from `run --shard i/n`)")
      ->required();
  merge_cmd->add_option("-o,--output", merge_output, "merged results file")->required();
  merge_cmd->add_option("--threads", merge_threads, "threads for the threshold search");
  merge_cmd->add_flag("--quiet", merge_quiet, "print nothing but errors");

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
      run.command_line = command;
      const MpiSession mpi;
      if (mpi.size() == 1) return run_study(run, registry, mpi);
      try {
        return run_study(run, registry, mpi);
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
    if (*merge_cmd) {
      return merge_shards(merge_shards_paths, merge_output, registry,
                          merge_threads > 0 ? merge_threads : omp_get_max_threads(), merge_quiet,
                          command);
    }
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
  } catch (const SearchError& e) {
    std::cerr << "oddsweep: " << e.what() << "\n";
    return exit_search_failed;
  } catch (const std::exception& e) {
    std::cerr << "oddsweep: internal error: " << e.what() << "\n";
    return exit_internal;
  }
  return exit_invalid;
}

}  // namespace oddsweep
