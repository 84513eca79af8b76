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
#include "json.hpp"
#include "threads.hpp"
#include "plan.hpp"
#include "schedule.hpp"
#include "snapshot.hpp"
#include "slurm.hpp"
#include "search.hpp"
#include "store.hpp"
#include "study.hpp"
#include "suggest.hpp"
#include "warnings.hpp"

#include <CLI/CLI.hpp>
#include <unistd.h>

#include <csignal>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <optional>
#include <sstream>

namespace oddsweep {

namespace {

/// The exit code of an error (README.md's table), as the single-process path below returns it:
/// under MPI the ranks end together by MPI_Abort, which passes the code on to mpirun.
int exit_code_of(const std::exception& e) {
  if (dynamic_cast<const StudyError*>(&e) || dynamic_cast<const ModelError*>(&e)) {
    return exit_invalid;
  }
  if (dynamic_cast<const StateError*>(&e)) return exit_state;
  if (dynamic_cast<const StoreError*>(&e)) return exit_io;
  if (dynamic_cast<const SearchError*>(&e)) return exit_search_failed;
  return exit_internal;
}

/// The models named (every model when none is), each known: an unknown name is refused with
/// the nearest registered ones.
std::vector<std::string> chosen_models(const ModelRegistry& registry,
                                       const std::vector<std::string>& names) {
  if (names.empty()) return registry.names();
  for (const auto& name : names) {
    if (!registry.contains(name)) {
      std::string list;
      for (const auto& known : registry.names()) list += (list.empty() ? "" : ", ") + known;
      const std::string suggestion = did_you_mean(name, registry.names());
      throw ModelError("unknown model '" + name + "'" +
                       (suggestion.empty() ? " " : ": " + suggestion) +
                       "(registered models: " + list + ")");
    }
  }
  return names;
}

void print_models(const ModelRegistry& registry, const std::vector<std::string>& names) {
  for (const auto& name : names) {
    const ModelInfo& m = registry.find(name);
    std::cout << m.name << ": " << m.summary << "\n  parameters:\n";
    for (const auto& p : m.parameters) {
      std::cout << "    " << std::left << std::setw(14) << p.name << " = " << std::setw(12)
                << format_value(p.default_value) << " [" << p.unit << "]";
      if (std::isfinite(p.lower) || std::isfinite(p.upper)) {
        std::cout << " in " << bounds_text(p);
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
/// `oddsweep models --json`: every model's tables as docs/json.md describes.
void print_models_json(const ModelRegistry& registry, const std::vector<std::string>& names) {
  JsonWriter json;
  json.begin_object().key("schema").value("oddsweep.models/1").key("models").begin_array();
  for (const auto& name : names) {
    const ModelInfo& m = registry.find(name);
    json.begin_object().key("name").value(m.name).key("summary").value(m.summary);
    json.key("parameters").begin_array();
    for (const auto& p : m.parameters) {
      json.begin_object().key("name").value(p.name).key("default").value(p.default_value);
      json.key("unit").value(p.unit).key("lower").value(p.lower).key("upper").value(p.upper);
      json.key("lower_open").value(p.lower_open).key("upper_open").value(p.upper_open);
      json.key("bounds").value(bounds_text(p)).key("integer").value(p.integer);
      json.key("doc").value(p.doc).end_object();
    }
    json.end_array().key("observables").begin_array();
    for (const auto& q : m.observables) {
      json.begin_object().key("name").value(q.name).key("unit").value(q.unit);
      json.key("doc").value(q.doc).end_object();
    }
    json.end_array().key("series").begin_array();
    for (const auto& q : m.series) {
      json.begin_object().key("name").value(q.name).key("unit").value(q.unit);
      json.key("columns").value(static_cast<std::uint64_t>(q.width)).key("doc").value(q.doc);
      json.end_object();
    }
    json.end_array().key("events").begin_array();
    for (const auto& e : m.events) {
      json.begin_object().key("name").value(e.name);
      json.key("direction")
          .value(e.direction > 0   ? "rising"
                 : e.direction < 0 ? "falling"
                                   : "both");
      json.key("terminal").value(e.terminal).key("doc").value(e.doc).end_object();
    }
    const IntegratorSettings& i = m.integrator;
    json.end_array().key("integrator").begin_object();
    json.key("method").value(method_name(i.method));
    json.key("linear_solver").value(linear_solver_name(i.linear_solver));
    json.key("rtol").value(i.rtol).key("atol").value(i.atol).key("t_end").value(i.t_end);
    json.key("max_steps").value(static_cast<std::int64_t>(i.max_steps));
    json.key("sample_dt").value(i.sample_dt).key("record_dt").value(i.record_dt);
    json.end_object().key("stiff").value(m.stiff).end_object();
  }
  json.end_array().end_object();
  std::cout << json.text();
}

/// `oddsweep validate --json`: the study's outline, or why it is refused.
void print_validation_json(const std::string& path, const Study* study, const Plan* plan,
                           const std::vector<std::string>& warnings, const std::string& error) {
  JsonWriter json;
  json.begin_object().key("schema").value("oddsweep.validate/1").key("study_file").value(path);
  json.key("ok").value(study != nullptr);
  if (study == nullptr) {
    json.key("error").value(error).end_object();
    std::cout << json.text();
    return;
  }
  json.key("study").value(study->name).key("model").value(study->model);
  json.key("study_sha256").value(study->sha256).key("output").value(study->output);
  json.key("jobs").value(plan->job_count());
  json.key("combine").value(study->combine == Combine::zip ? "zip" : "product");
  json.key("axes").begin_array();
  for (const auto& axis : plan->axes()) {
    json.begin_object().key("name").value(axis.name);
    json.key("values").value(static_cast<std::uint64_t>(axis.values.size()));
    json.key("first").value(axis.values.front()).key("last").value(axis.values.back());
    json.end_object();
  }
  json.end_array().key("observables").value(study->observables);
  json.key("threshold").value(study->threshold.has_value());
  json.key("refine").value(study->refine.has_value());
  json.key("calibrate").value(study->calibration.has_value());
  json.key("warnings").value(warnings).end_object();
  std::cout << json.text();
}

/// `oddsweep completion bash|zsh`: a completion script generated from the command line's own
/// definitions (every subcommand and its options), so it cannot drift from them. Options
/// that take a value complete file names; study and results arguments complete file names.
std::string completion_script(const CLI::App& app, const std::string& shell) {
  std::string commands;
  std::string cases;
  for (const CLI::App* sub : app.get_subcommands([](const CLI::App*) { return true; })) {
    commands += (commands.empty() ? "" : " ") + sub->get_name();
    if (sub->get_name() == "help" || sub->get_name() == "completion") continue;
    std::string words;
    for (const CLI::Option* option : sub->get_options()) {
      for (const auto& name : option->get_lnames()) words += " --" + name;
      for (const auto& name : option->get_snames()) words += " -" + name;
    }
    cases +=
        "    " + sub->get_name() + ") opts=\"" + words.substr(words.empty() ? 0 : 1) + "\" ;;\n";
  }
  const std::string install = shell == "bash"
                                  ? "~/.local/share/bash-completion/completions/oddsweep"
                                  : "a file that ~/.zshrc sources";
  std::string script = "# oddsweep completion for " + shell +
                       ", generated by `oddsweep completion " + shell +
                       "` from the command line's definitions.\n# Install: oddsweep " +
                       "completion " + shell + " > " + install + "\n";
  if (shell == "zsh") script += "autoload -U +X bashcompinit && bashcompinit\n";
  script += R"(_oddsweep() {
  local cur="${COMP_WORDS[COMP_CWORD]}" command="${COMP_WORDS[1]}" opts=""
  if [ "$COMP_CWORD" -eq 1 ]; then
    COMPREPLY=($(compgen -W ")" +
            commands + R"( --help --version" -- "$cur"))
    return
  fi
  case "$command" in
)" + cases + R"(    help) COMPREPLY=($(compgen -W ")" +
            commands + R"(" -- "$cur")); return ;;
    completion) COMPREPLY=($(compgen -W "bash zsh" -- "$cur")); return ;;
  esac
  if [ "${cur#-}" != "$cur" ]; then
    COMPREPLY=($(compgen -W "$opts" -- "$cur"))
  else
    COMPREPLY=($(compgen -f -- "$cur"))
  fi
}
complete -o filenames -F _oddsweep oddsweep
)";
  return script;
}

/// A table cell: the text with Markdown's column separator escaped.
std::string cell(const std::string& text) {
  std::string out;
  for (char c : text) {
    if (c == '|') out += '\\';
    out += c;
  }
  return out;
}

/// The reference of every model (docs/models.md is this output): generated from the models'
/// own tables, so it cannot drift from the code (tests/postprocess/test_docs.py).
void print_models_markdown(const ModelRegistry& registry, const std::vector<std::string>& names) {
  std::cout << "# Models\n\n"
               "Generated by `oddsweep models --markdown` from the parameter, observable, series "
               "and event tables of each model in `studies/` (do not edit: "
               "`build/oddsweep models --markdown > docs/models.md`). Units are SI; bounds "
               "are intervals: [ ] includes the end, ( ) excludes it. A label is the "
               "quantity's `long_name` in a results file (what a plot's axis shows), its "
               "meaning the `description`. The physics of each model is in "
               "[physics/](physics/README.md), on the page its summary names.\n\n";
  for (const auto& name : names) std::cout << "- [`" << name << "`](#" << name << ")\n";
  for (const auto& name : names) {
    const ModelInfo& m = registry.find(name);
    std::cout << "\n## " << m.name << "\n\n"
              << m.summary << "\n\n"
              << "| parameter | default | unit | bounds | label | meaning |\n"
              << "|---|---|---|---|---|---|\n";
    for (const auto& p : m.parameters) {
      std::cout << "| `" << p.name << "` | " << format_value(p.default_value) << " | "
                << cell(p.unit) << " | " << bounds_text(p) << " | " << cell(label_of(p)) << " | "
                << cell(p.doc) << (p.integer ? " (an integer)" : "") << " |\n";
    }
    std::cout << "\n| observable | unit | label | meaning |\n|---|---|---|---|\n";
    for (const auto& q : m.observables) {
      std::cout << "| `" << q.name << "` | " << cell(q.unit) << " | " << cell(label_of(q)) << " | "
                << cell(q.doc) << " |\n";
    }
    if (!m.series.empty()) {
      std::cout << "\n| series | unit | columns | label | meaning |\n|---|---|---|---|---|\n";
      for (const auto& q : m.series) {
        std::cout << "| `" << q.name << "` | " << cell(q.unit) << " | " << q.width << " | "
                  << cell(label_of(q)) << " | " << cell(q.doc) << " |\n";
      }
    }
    if (!m.events.empty()) {
      std::cout << "\n| event | direction | terminal | meaning |\n|---|---|---|---|\n";
      for (const auto& e : m.events) {
        const char* direction = e.direction > 0 ? "rising" : e.direction < 0 ? "falling" : "both";
        std::cout << "| `" << e.name << "` | " << direction << " | " << (e.terminal ? "yes" : "no")
                  << " | " << cell(e.doc) << " |\n";
      }
    }
    std::cout << "\nDefault integrator: " << method_name(m.integrator.method) << ", rtol "
              << format_value(m.integrator.rtol) << ", atol " << format_value(m.integrator.atol)
              << ", t_end " << format_value(m.integrator.t_end) << " s.\n";
  }
}
/// A number option's check with a readable message ("--threads: must be a number > 0, got
/// '0'"), where CLI11's own range checks print the limits of a double in full.
CLI::Validator number_check(bool zero_allowed) {
  return CLI::Validator(
      [zero_allowed](std::string& input) -> std::string {
        char* end = nullptr;
        const double value = std::strtod(input.c_str(), &end);
        const bool number = !input.empty() && end == input.c_str() + input.size();
        if (number && std::isfinite(value) && (zero_allowed ? value >= 0 : value > 0)) return {};
        return std::string("must be a number ") + (zero_allowed ? ">= 0" : "> 0") + ", got '" +
               input + "'";
      },
      zero_allowed ? ">= 0" : "> 0");
}

/// A thread count's check: at most max_threads() (parallel.hpp says why).
CLI::Validator thread_count_check() {
  return CLI::Validator(
      [](std::string& input) -> std::string {
        char* end = nullptr;
        const double value = std::strtod(input.c_str(), &end);
        if (end != input.c_str() + input.size() || !(value <= max_threads())) {
          return "at most " + std::to_string(max_threads()) +
                 " threads (1024, or the "
                 "machine's hardware threads where it has more), got '" +
                 input + "'";
        }
        return {};
      },
      "<= " + std::to_string(max_threads()));
}

}  // namespace

int run_cli(int argc, char** argv, const ModelRegistry& registry) {
  CLI::App app{"oddsweep: parameter sweeps of odd active matter"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string(ODDSWEEP_VERSION) + " (" ODDSWEEP_GIT_COMMIT ")");

  const CLI::Validator positive = number_check(false);
  const CLI::Validator non_negative = number_check(true);
  const CLI::Validator thread_count = thread_count_check();
  RunOptions run;
  auto* run_cmd = app.add_subcommand("run", "run a study and write its HDF5 results");
  run_cmd->add_option("study", run.study_path, "study file (YAML)")->required();
  run_cmd->add_option("-o,--output", run.output,
                      "results file (default: the study's output); a folder (an existing one, "
                      "or a path ending in /) gets <study>.h5");
  run_cmd->add_flag("--overwrite", run.overwrite,
                    "replace an existing output that is not a results file of this study");
  run_cmd->add_option("--threads", run.threads, "threads (default: OMP_NUM_THREADS or all cores)")
      ->check(positive)
      ->check(thread_count);
  run_cmd->add_flag("--dry-run", run.dry_run,
                    "print the expanded plan (the first 5 jobs and the total) and write nothing");
  run_cmd->add_flag("--all", run.dry_run_all, "with --dry-run: list every job");
  run_cmd
      ->add_option("--estimate", run.estimate_jobs,
                   "with --dry-run: run N pilot jobs spread over the plan (one thread, results "
                   "discarded) and estimate the run's time from them")
      ->check(positive);
  run_cmd->add_flag("--resume", run.resume, "continue an interrupted run from its journal");
  run_cmd
      ->add_option("--reuse", run.reuse,
                   "take over the rows of an earlier results file for every job that repeats "
                   "one of its jobs (same model, integrator, observables and parameter "
                   "values), computing only the others; may be the output itself")
      ->check(CLI::ExistingFile);
  run_cmd->add_flag("--retry-failed", run.retry_failed,
                    "rerun only the jobs of the finished results file whose status is a failure");
  run_cmd->add_option("--rtol", run.rtol, "with --retry-failed: relative tolerance of the retries")
      ->check(positive);
  run_cmd->add_option("--atol", run.atol, "with --retry-failed: absolute tolerance of the retries")
      ->check(positive);
  run_cmd
      ->add_option("--max-steps", run.max_steps, "with --retry-failed: step budget of the retries")
      ->check(positive);
  run_cmd->add_option("--shard", run.shard,
                      "run only share i of n (0-based; job j belongs to shard j mod n); "
                      "default inside a Slurm array: the task's share");
  run_cmd
      ->add_option("--grace", run.grace_seconds,
                   "seconds running jobs may take to finish after SIGTERM/SIGINT (default 5)")
      ->check(non_negative);
  run_cmd->add_flag("--progress", run.progress,
                    "show progress even when stderr is not a terminal (there: one line per "
                    "interval)");
  run_cmd
      ->add_option("--progress-interval", run.progress_interval,
                   "seconds between progress lines (default 0.5 on a terminal, 10 otherwise)")
      ->check(positive);
  run_cmd->add_flag("--quiet", run.quiet, "print nothing but errors");

  std::string validate_path;
  bool validate_json = false;
  auto* validate_cmd = app.add_subcommand("validate", "check a study file and report problems");
  validate_cmd->add_option("study", validate_path, "study file (YAML)")->required();
  validate_cmd->add_flag("--json", validate_json,
                         "print the outcome as JSON (docs/json.md), a refusal included");

  auto* models_cmd = app.add_subcommand("models", "list the models with their parameters");
  std::vector<std::string> models_names;
  bool models_markdown = false, models_list = false, models_json = false;
  models_cmd->add_option("names", models_names, "only these models (default: every one)");
  models_cmd->add_flag("--list", models_list, "print the models' names only, one a line");
  models_cmd->add_flag("--markdown", models_markdown,
                       "print the reference as Markdown (docs/models.md)");
  auto* models_as_json =
      models_cmd->add_flag("--json", models_json, "print the tables as JSON (docs/json.md)");
  models_as_json->excludes(models_cmd->get_option("--list"))
      ->excludes(models_cmd->get_option("--markdown"));
  models_cmd->get_option("--list")->excludes(models_cmd->get_option("--markdown"));

  std::string info_path;
  bool info_json = false;
  auto* info_cmd = app.add_subcommand("info", "summarise a results file");
  info_cmd->add_option("results", info_path, "results file (HDF5)")->required();
  info_cmd->add_flag("--json", info_json, "print the summary as JSON (docs/json.md)");

  std::vector<std::string> merge_shards_paths;
  std::string merge_output;
  int merge_threads = 0;
  bool merge_quiet = false;
  auto* merge_cmd = app.add_subcommand("merge", "build one results file from the shards of a run");
  merge_cmd->add_option("shards", merge_shards_paths, "shard files (from `run --shard i/n`)")
      ->required();
  bool merge_overwrite = false;
  merge_cmd->add_option("-o,--output", merge_output, "merged results file")->required();
  merge_cmd->add_flag("--overwrite", merge_overwrite,
                      "replace an existing output that is not a results file of this study");
  merge_cmd->add_option("--threads", merge_threads, "threads for the threshold search")
      ->check(positive)
      ->check(thread_count);
  merge_cmd->add_flag("--quiet", merge_quiet, "print nothing but errors");
  bool merge_virtual = false;
  merge_cmd->add_flag("--virtual", merge_virtual,
                      "copy no row: HDF5 virtual datasets over the shards, which must stay in "
                      "place (README.md)");

  std::string search_path, search_study, search_output;
  int search_threads = 0;
  bool search_quiet = false;
  auto* search_cmd = app.add_subcommand(
      "search", "locate the threshold again over a finished results file, without running a job");
  search_cmd->add_option("results", search_path, "results file (HDF5)")->required();
  search_cmd->add_option("--study", search_study,
                         "the study with a changed threshold block (default: the file's own); "
                         "everything else must be as in the file's study");
  bool search_overwrite = false;
  search_cmd->add_option("-o,--output", search_output, "write here (default: replace RESULTS)");
  search_cmd->add_flag("--overwrite", search_overwrite,
                       "replace an existing output that is not a results file of this study");
  search_cmd->add_option("--threads", search_threads, "threads for the search")
      ->check(positive)
      ->check(thread_count);
  search_cmd->add_flag("--quiet", search_quiet, "print nothing but errors");

  std::string status_path;
  bool status_json = false;
  auto* status_cmd = app.add_subcommand("status", "report a running, interrupted or finished run");
  status_cmd->add_option("output", status_path, "the run's results file (OUT.h5)")->required();
  status_cmd->add_flag("--json", status_json, "print the report as JSON (docs/json.md)");

  std::string clean_path;
  bool clean_quiet = false;
  auto* clean_cmd = app.add_subcommand(
      "clean",
      "remove the journal, lock and partial file that a run which is not running left beside "
      "its output (the output itself stays; refused while the run is live)");
  clean_cmd->add_option("output", clean_path, "the run's results file (OUT.h5)")->required();
  clean_cmd->add_flag("--quiet", clean_quiet, "print nothing but errors");

  std::string snapshot_of, snapshot_output;
  bool snapshot_overwrite = false, snapshot_quiet = false;
  auto* snapshot_cmd = app.add_subcommand(
      "snapshot", "write the finished jobs of a running or interrupted run as a results file");
  snapshot_cmd->add_option("output", snapshot_of, "the run's results file (OUT.h5)")->required();
  snapshot_cmd->add_option("-o,--output", snapshot_output, "the snapshot file to write")
      ->required();
  snapshot_cmd->add_flag("--overwrite", snapshot_overwrite, "replace an existing snapshot file");
  snapshot_cmd->add_flag("--quiet", snapshot_quiet, "print nothing but errors");

  SlurmOptions slurm;
  std::string slurm_study;
  std::string slurm_output;
  std::string slurm_directory = "slurm";
  auto* slurm_cmd =
      app.add_subcommand("slurm", "write sbatch scripts for a job array and its merge");
  slurm_cmd->add_option("study", slurm_study, "study file (YAML)")->required();
  slurm_cmd->add_option("--tasks", slurm.tasks, "array tasks = shards")
      ->required()
      ->check(positive);
  slurm_cmd
      ->add_option("--cpus-per-task", slurm.cpus_per_task,
                   "threads per task (and for the merge's threshold search)")
      ->required()
      ->check(positive)
      ->check(thread_count);
  slurm_cmd
      ->add_option("--time", slurm.time,
                   "wall-time limit per task: MM, MM:SS, HH:MM:SS, D-HH, D-HH:MM or "
                   "D-HH:MM:SS")
      ->required();
  slurm_cmd->add_option("--merge-time", slurm.merge_time,
                        "wall-time limit of the merge job (default: --time)");
  slurm_cmd->add_option("--throttle", slurm.throttle, "at most this many tasks at once (%M)")
      ->check(positive);
  slurm_cmd->add_option("--partition", slurm.partition, "Slurm partition(s), comma-separated");
  slurm_cmd->add_option("--account", slurm.account, "Slurm account");
  slurm_cmd->add_option("--mem", slurm.mem, "memory per node, e.g. 4G or 500M (sbatch --mem)");
  slurm_cmd->add_option("--qos", slurm.qos, "quality of service (sbatch --qos)");
  slurm_cmd->add_option("--constraint", slurm.constraint,
                        "node features, e.g. 'skylake&ib' (sbatch --constraint)");
  slurm_cmd->add_option("--sbatch-line", slurm.sbatch_lines,
                        "a further #SBATCH option for both scripts, e.g. --exclusive "
                        "(repeatable)");
  slurm_cmd->add_option("--setup", slurm.setup,
                        "a shell command run before oddsweep in both scripts, e.g. "
                        "'module load hdf5' (repeatable; runs as written)");
  slurm_cmd->add_option("-o,--output", slurm_output,
                        "merged results file (default: the study's output)");
  slurm_cmd->add_option("--dir", slurm_directory,
                        "folder for scripts, logs/ and shards/ (default: slurm)");

  std::string help_command;
  auto* help_cmd = app.add_subcommand("help", "describe the commands, or one command's options");
  help_cmd->add_option("command", help_command, "the command to describe");

  std::string completion_shell;
  auto* completion_cmd = app.add_subcommand(
      "completion", "print a shell completion script (bash or zsh) for oddsweep's commands");
  completion_cmd->add_option("shell", completion_shell, "bash or zsh")
      ->required()
      ->check(CLI::IsMember({"bash", "zsh"}));

  std::vector<std::string> command_names;
  for (const CLI::App* sub : app.get_subcommands([](const CLI::App*) { return true; })) {
    command_names.push_back(sub->get_name());
  }
  const auto unknown_command = [&](const std::string& name) {
    std::string list;
    for (const auto& known : command_names) list += (list.empty() ? "" : ", ") + known;
    const std::string suggestion = did_you_mean(name, command_names);
    std::cerr << "oddsweep: unknown command '" << name << "'"
              << (suggestion.empty() ? " " : ": " + suggestion) << "(commands: " << list
              << "; `oddsweep help COMMAND` describes one)\n";
    return exit_invalid;
  };
  if (argc > 1 && argv[1][0] != '-' &&
      std::find(command_names.begin(), command_names.end(), argv[1]) == command_names.end()) {
    return unknown_command(argv[1]);
  }

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    // An option the command does not know: the nearest of its own options.
    const std::vector<CLI::App*> chosen = app.get_subcommands();
    if (code != 0 && !chosen.empty()) {
      std::vector<std::string> known;
      for (const CLI::Option* option : chosen.front()->get_options()) {
        for (const auto& name : option->get_lnames()) known.push_back("--" + name);
      }
      for (int i = 2; i < argc; ++i) {
        const std::string word = std::string(argv[i]).substr(0, std::string(argv[i]).find('='));
        if (word.rfind("--", 0) != 0 ||
            std::find(known.begin(), known.end(), word) != known.end()) {
          continue;
        }
        if (const std::string suggestion = did_you_mean(word, known); !suggestion.empty()) {
          std::cerr << "oddsweep " << chosen.front()->get_name() << ": " << word << ": "
                    << suggestion.substr(0, suggestion.size() - 1) << "\n";
        }
      }
    }
    return code == 0 ? exit_ok : exit_invalid;
  }

  std::string command;
  for (int i = 0; i < argc; ++i) command += (i ? " " : "") + std::string(argv[i]);

  try {
    hdf5_stall_cpu_seconds();  // the environment's limit checked before any command's work
    if (*run_cmd) {
      run.command_line = command;
      const MpiSession mpi;
      // The thread team exists before the run writes anything (start_threads says why).
      const auto start_and_run = [&] {
        if (!run.dry_run) {
          if (run.threads == 0) run.threads = default_threads();
          start_threads(run.threads);
        }
        return run_study(run, registry, mpi);
      };
      if (mpi.size() == 1) return start_and_run();
      try {
        return start_and_run();
      } catch (const std::exception& e) {
        std::cerr << "oddsweep: rank " << mpi.rank() << ": " << e.what() << "\n";
        mpi.abort_all(exit_code_of(e));
      }
    }
    if (*help_cmd) {
      if (help_command.empty()) {  // app.help() would describe `help`, the command parsed
        std::cout << app.get_formatter()->make_help(&app, app.get_name(),
                                                    CLI::AppFormatMode::Normal);
        return exit_ok;
      }
      if (std::find(command_names.begin(), command_names.end(), help_command) ==
          command_names.end()) {
        return unknown_command(help_command);
      }
      std::cout << app.get_subcommand(help_command)->help();
      return exit_ok;
    }
    if (*completion_cmd) {
      std::cout << completion_script(app, completion_shell);
      return exit_ok;
    }
    if (*validate_cmd) {
      std::optional<Study> study;
      try {
        study.emplace(parse_study(validate_path, registry));
      } catch (const Error& e) {
        if (validate_json) print_validation_json(validate_path, nullptr, nullptr, {}, e.what());
        throw;
      }
      const ModelInfo& model = registry.find(study->model);
      const Plan plan(*study, model);
      const std::vector<std::string> warnings = study_warnings(*study, model);
      if (validate_json) {
        print_validation_json(validate_path, &*study, &plan, warnings, {});
        return exit_ok;
      }
      for (const auto& warning : warnings) std::cerr << "oddsweep: warning: " << warning << "\n";
      std::cout << validate_path << ": ok: study " << study->name << ", model " << study->model
                << ", " << plan.job_count() << " jobs\n";
      return exit_ok;
    }
    if (*models_cmd) {
      const std::vector<std::string> names = chosen_models(registry, models_names);
      if (models_list) {
        for (const auto& name : names) std::cout << name << "\n";
      } else if (models_json) {
        print_models_json(registry, names);
      } else if (models_markdown) {
        print_models_markdown(registry, names);
      } else {
        print_models(registry, names);
      }
      return exit_ok;
    }
    if (*status_cmd) return print_status(status_path, registry, status_json);
    if (*clean_cmd) return clean_run(clean_path, clean_quiet);
    if (*snapshot_cmd) {
      return snapshot_results(snapshot_of, snapshot_output, snapshot_overwrite, registry,
                              snapshot_quiet, command);
    }
    if (*search_cmd) {
      const int threads = search_threads > 0 ? search_threads : default_threads();
      start_threads(threads);
      return search_results(search_path, search_study, search_output, search_overwrite, registry,
                            threads, search_quiet, command);
    }
    if (*merge_cmd) {
      const int threads = merge_threads > 0 ? merge_threads : default_threads();
      start_threads(threads);
      return merge_shards(merge_shards_paths, merge_output, merge_overwrite, registry, threads,
                          merge_quiet, command, kMergeMemoryBudget,
                          merge_virtual ? MergeKind::virtual_datasets : MergeKind::copy);
    }
    if (*slurm_cmd) {
      const Study study = parse_study(slurm_study, registry);
      const std::uint64_t jobs = Plan(study, registry.find(study.model)).grid_job_count();
      if (static_cast<std::uint64_t>(slurm.tasks) > jobs) {
        throw StudyError("--tasks " + std::to_string(slurm.tasks) + ": study '" + study.name +
                         "' has " + std::to_string(jobs) +
                         " jobs, and a task (a shard) "
                         "runs at least one: give at most " +
                         std::to_string(jobs) + " tasks");
      }
      namespace fs = std::filesystem;
      slurm.study_path = fs::absolute(slurm_study).string();
      if (study.calibration) slurm.calibration_data = study.calibration->data;
      slurm.study_name = study.name;
      slurm.oddsweep = fs::canonical("/proc/self/exe").string();
      slurm.output = fs::absolute(slurm_output.empty() ? study.output : slurm_output).string();
      slurm.directory = fs::absolute(slurm_directory).string();
      slurm.refine = study.refine.has_value();
      const SlurmScripts scripts = write_slurm_scripts(slurm);
      std::cout << "wrote " << scripts.array_script << "\n      " << scripts.merge_script
                << "\n      " << scripts.submit_script << "\n      " << scripts.study_copy
                << " (the study every task runs, checked by its SHA-256)\nsubmit with: "
                << scripts.submit_script << "\n";
      return exit_ok;
    }
    if (*info_cmd) {
      std::cout << (info_json ? summarize_results_json(info_path) : summarize_results(info_path));
      return exit_ok;
    }
  } catch (const StudyError& e) {
    std::cerr << "oddsweep: " << e.what() << "\n(nothing was run or written)\n";
    return exit_invalid;
  } catch (const ModelError& e) {
    std::cerr << "oddsweep: " << e.what() << "\n(see `oddsweep models`)\n";
    return exit_invalid;
  } catch (const StateError& e) {
    std::cerr << "oddsweep: " << e.what() << "\n(nothing was run or written)\n";
    return exit_state;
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
