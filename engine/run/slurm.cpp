#include "slurm.hpp"

#include "error.hpp"
#include "safe_file.hpp"
#include "study.hpp"

#include <sys/stat.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

namespace oddsweep {

namespace {

namespace fs = std::filesystem;

/// Single-quotes a word for bash.
std::string shell_quoted(const std::string& word) {
  std::string out = "'";
  for (char c : word) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

/// At most 60 characters of a value, control characters shown as '?', for messages.
std::string shown(const std::string& value) {
  std::string out;
  for (const char c : value.substr(0, 60)) {
    out += static_cast<unsigned char>(c) < 0x20 || c == 0x7f ? '?' : c;
  }
  return "'" + out + (value.size() > 60 ? "...'" : "'");
}

void require_no_control(const std::string& option, const std::string& value) {
  for (const char c : value) {
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) {
      throw StudyError(option + " " + shown(value) +
                       ": holds a control character (a newline "
                       "would start a new line of the script)");
    }
  }
}

void require_format(const std::string& option, const std::string& value, const std::regex& format,
                    const std::string& expected) {
  require_no_control(option, value);
  if (!std::regex_match(value, format)) {
    throw StudyError(option + " " + shown(value) + ": not " + expected);
  }
}

/// A path that goes into an #SBATCH line, where Slurm splits at whitespace.
void require_sbatch_path(const std::string& option, const std::string& path) {
  require_no_control(option, path);
  if (path.find_first_of(" \t%") != std::string::npos) {
    throw StudyError(option + " " + shown(path) +
                     ": Slurm's #SBATCH lines cannot take a path "
                     "with spaces or '%' (choose another folder)");
  }
}

void validate(const SlurmOptions& o) {
  if (o.tasks < 1) throw StudyError("--tasks must be at least 1");
  if (o.cpus_per_task < 1) throw StudyError("--cpus-per-task must be at least 1");
  if (o.time.empty()) throw StudyError("--time is required (Slurm syntax, e.g. 02:00:00)");
  // sbatch --time: "minutes", "minutes:seconds", "hours:minutes:seconds", "days-hours",
  // "days-hours:minutes" and "days-hours:minutes:seconds", or INFINITE/UNLIMITED.
  static const std::regex time(
      R"((INFINITE|UNLIMITED|[0-9]+(:[0-9]{1,2}){0,2}|[0-9]+-[0-9]{1,2}(:[0-9]{1,2}){0,2}))");
  const std::string time_form = "a Slurm time: MM, MM:SS, HH:MM:SS, D-HH, D-HH:MM or D-HH:MM:SS";
  require_format("--time", o.time, time, time_form);
  if (!o.merge_time.empty()) require_format("--merge-time", o.merge_time, time, time_form);
  static const std::regex name(R"([A-Za-z0-9_.+-]+)");
  static const std::regex names(R"([A-Za-z0-9_.+-]+(,[A-Za-z0-9_.+-]+)*)");
  if (!o.partition.empty()) {
    require_format("--partition", o.partition, names,
                   "partition names (letters, digits, '_', '.', '+', '-'; comma-separated)");
  }
  if (!o.account.empty()) {
    require_format("--account", o.account, name, "an account name (letters, digits, '_.+-')");
  }
  if (!o.qos.empty()) require_format("--qos", o.qos, name, "a QOS name (letters, digits, '_.+-')");
  // sbatch --mem: "<size>[units]", units K, M, G or T (default megabytes).
  if (!o.mem.empty()) {
    require_format("--mem", o.mem, std::regex(R"([0-9]+[KMGT]?)"),
                   "a memory size: a whole number with an optional unit K, M, G or T (e.g. 4G)");
  }
  // sbatch --constraint: features joined by & | , with [ ] ( ) and *count.
  if (!o.constraint.empty()) {
    require_format("--constraint", o.constraint, std::regex(R"([A-Za-z0-9_.:&|,\[\]()*!-]+)"),
                   "a feature expression (letters, digits, '_.:-' joined by '&', '|', ',', "
                   "with '[ ]', '( )' and '*count')");
  }
  for (const auto& line : o.sbatch_lines) {
    require_no_control("--sbatch-line", line);
    if (line.rfind("-", 0) != 0) {
      throw StudyError("--sbatch-line " + shown(line) +
                       ": an sbatch option, starting with '-' "
                       "(e.g. --exclusive); it is written as '#SBATCH <line>'");
    }
  }
  for (const auto& line : o.setup) require_no_control("--setup", line);
  require_sbatch_path("--dir", o.directory);
  for (const auto& [option, value] :
       {std::pair<const char*, const std::string*>{"study", &o.study_path},
        {"--output", &o.output},
        {"the oddsweep executable", &o.oddsweep}}) {
    require_no_control(option, *value);
  }
}

void write_script(const std::string& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
  out.close();
  if (!out) throw StoreError("cannot write " + path);
  fs::permissions(path, fs::perms::owner_exec | fs::perms::group_exec | fs::perms::others_exec,
                  fs::perm_options::add);
}

std::string common_header(const SlurmOptions& o, const std::string& job_name,
                          const std::string& time) {
  std::ostringstream s;
  s << "#!/bin/bash\n"
    << "#SBATCH --job-name=" << job_name << "\n"
    << "#SBATCH --time=" << time << "\n";
  if (!o.partition.empty()) s << "#SBATCH --partition=" << o.partition << "\n";
  if (!o.account.empty()) s << "#SBATCH --account=" << o.account << "\n";
  if (!o.qos.empty()) s << "#SBATCH --qos=" << o.qos << "\n";
  if (!o.mem.empty()) s << "#SBATCH --mem=" << o.mem << "\n";
  if (!o.constraint.empty()) s << "#SBATCH --constraint=" << o.constraint << "\n";
  for (const auto& line : o.sbatch_lines) s << "#SBATCH " << line << "\n";
  s << "#SBATCH --cpus-per-task=" << o.cpus_per_task << "\n"
    << "#SBATCH --ntasks=1\n";
  return s.str();
}

/// Copies `from` to `to` (never through a link), returning the copy's SHA-256.
std::string copy_checked(const std::string& from, const std::string& to) {
  std::string text;
  if (const std::string why = read_regular_file(from, kMaxInputFileBytes, text); !why.empty()) {
    throw StoreError("cannot read " + from + " (" + why + ")");
  }
  if (const std::string why = replace_file_contents(to, text); !why.empty()) {
    throw StoreError("cannot write " + to + " (" + why + ")");
  }
  return sha256_hex(text);
}

/// The lines that stop a script when a copy is not as `oddsweep slurm` wrote it.
std::string check_lines(const std::vector<std::pair<std::string, std::string>>& copies) {
  std::string text =
      "# Every task runs the copies `oddsweep slurm` made, checked first: an edit of the study\n"
      "# after the scripts were written changes nothing that runs.\n";
  for (const auto& [path, sha256] : copies) {
    text += "if [[ \"$(sha256sum < " + shell_quoted(path) + ")\" != '" + sha256 +
            "  -' ]]; then\n  echo " +
            shell_quoted("oddsweep: " + path + " changed since `oddsweep slurm` copied it (its " +
                         "SHA-256 is no longer " + sha256.substr(0, 12) +
                         "...): these scripts run that copy, so write them again with `oddsweep "
                         "slurm` from the study you mean") +
            " >&2\n  exit 2\nfi\n";
  }
  return text;
}

/// The --setup lines, after `set -euo pipefail`.
std::string setup_lines(const SlurmOptions& o) {
  std::string text;
  for (const auto& line : o.setup) text += line + "\n";
  return text;
}

}  // namespace

SlurmScripts write_slurm_scripts(const SlurmOptions& o) {
  validate(o);
  const fs::path dir(o.directory);
  std::error_code ec;
  fs::create_directories(dir / "logs", ec);
  if (!ec) fs::create_directories(dir / "shards", ec);
  if (ec) throw StoreError("cannot create " + (dir / "logs").string() + ": " + ec.message());

  const std::string name = "oddsweep-" + o.study_name;
  const std::string shard_prefix = (dir / "shards" / (o.study_name + ".shard-")).string();
  const std::string logs = (dir / "logs").string();
  SlurmScripts scripts;
  scripts.array_script = (dir / (o.study_name + ".array.sbatch")).string();
  scripts.merge_script = (dir / (o.study_name + ".merge.sbatch")).string();
  scripts.submit_script = (dir / (o.study_name + ".submit.sh")).string();
  const std::string tasks = std::to_string(o.tasks);
  scripts.study_copy = (dir / (o.study_name + ".study.yaml")).string();
  std::vector<std::pair<std::string, std::string>> copies;
  if (!o.calibration_data.empty() && fs::path(o.calibration_data).is_relative()) {
    const fs::path data(o.calibration_data);
    if (std::find(data.begin(), data.end(), fs::path("..")) != data.end()) {
      throw StudyError("calibrate.data " + shown(o.calibration_data) +
                       ": the study's copy beside the scripts cannot take along a data file "
                       "outside the study's folder: give its absolute path, or move it there");
    }
    const fs::path copy = dir / data;
    fs::create_directories(copy.parent_path(), ec);
    if (ec) throw StoreError("cannot create " + copy.parent_path().string() + ": " + ec.message());
    const std::string from = (fs::path(o.study_path).parent_path() / data).string();
    copies.emplace_back(copy.string(), copy_checked(from, copy.string()));
  }
  copies.emplace(copies.begin(), scripts.study_copy,
                 copy_checked(o.study_path, scripts.study_copy));
  const std::string study = shell_quoted(scripts.study_copy);

  std::ostringstream array;
  array << common_header(o, name, o.time) << "#SBATCH --array=0-" << (o.tasks - 1)
        << (o.throttle > 0 ? "%" + std::to_string(o.throttle) : std::string()) << "\n"
        << "#SBATCH --output=" << logs << "/%x-%A_%a.log\n"
        << "#SBATCH --signal=B:TERM@60\n"
        << "# Shard i of " << tasks << " per array task i, whichever tasks an sbatch --array=...\n"
        << "# runs. At the wall-time limit Slurm sends SIGTERM: the finished jobs are safe in\n"
        << "# the shard's journal, and the task resubmitted resumes from it; a finished shard\n"
        << "# is left as it is (--resume on it does nothing).\n"
        << "set -euo pipefail\n"
        << check_lines(copies) << setup_lines(o)
        << "export OMP_NUM_THREADS=\"${SLURM_CPUS_PER_TASK:-1}\"\n"
        << "shard=${SLURM_ARRAY_TASK_ID:?this script runs as a task of a job array}\n"
        << "out=" << shell_quoted(shard_prefix) << "\"${shard}.h5\"\n"
        << "resume=()\n"
        << "if [[ -e \"$out\" || -e \"$out.journal\" ]]; then resume=(--resume); fi\n"
        << "exec " << shell_quoted(o.oddsweep) << " run " << study << " --shard \"${shard}/"
        << tasks << "\" -o \"$out\" --quiet \"${resume[@]}\"\n";
  write_script(scripts.array_script, array.str());

  std::ostringstream merge;
  merge << common_header(o, name + "-merge", o.merge_time.empty() ? o.time : o.merge_time)
        << "#SBATCH --output=" << logs << "/%x-%j.log\n"
        << "# Builds the one results file from the shards once every array task has ended; when\n"
        << "# a shard is missing it prints the lines that resubmit those tasks and this merge.\n"
        << "set -euo pipefail\n"
        << check_lines(copies) << setup_lines(o) << "shards=(";
  for (int i = 0; i < o.tasks; ++i) {
    merge << (i ? " " : "") << shell_quoted(shard_prefix + std::to_string(i) + ".h5");
  }
  merge << ")\n"
        << "missing=()\n"
        << "for i in \"${!shards[@]}\"; do [[ -f \"${shards[$i]}\" ]] || missing+=(\"$i\"); done\n"
        << "if ((${#missing[@]})); then\n"
        << "  list=$(IFS=,; echo \"${missing[*]}\")\n"
        << "  echo \"oddsweep merge: shard(s) $list of " << tasks << " did not finish; resubmit "
        << "them and this merge with:\" >&2\n"
        << "  printf '  array_id=$(sbatch --parsable --array=%s %s)\\n' \"$list\" "
        << shell_quoted(shell_quoted(scripts.array_script)) << " >&2\n"
        << "  printf '  sbatch --dependency=afterany:${array_id%%%%;*} %s\\n' "
        << shell_quoted(shell_quoted(scripts.merge_script)) << " >&2\n"
        << "  exit 1\n"
        << "fi\n";
  const std::string threads = "--threads \"${SLURM_CPUS_PER_TASK:-1}\"";
  if (!o.refine) {
    merge << "exec " << shell_quoted(o.oddsweep) << " merge \"${shards[@]}\" -o "
          << shell_quoted(o.output) << " " << threads << "\n";
  } else {
    // A shard cannot refine (it sees only its rows): the merged grid's rows are taken over by
    // one run that computes the refined jobs; resubmitted, it resumes from its journal.
    const std::string grid = (dir / "shards" / (o.study_name + ".grid.h5")).string();
    merge << "# The study refines: the shards ran its grid; one run over the merged grid runs\n"
          << "# the refinement's levels, taking every grid row over.\n"
          << "grid=" << shell_quoted(grid) << "\n"
          << "out=" << shell_quoted(o.output) << "\n"
          << "if [[ ! -f \"$grid\" ]]; then\n"
          << "  " << shell_quoted(o.oddsweep) << " merge \"${shards[@]}\" -o \"$grid\" " << threads
          << " --quiet\n"
          << "fi\n"
          << "from=(--reuse \"$grid\")\n"
          << "if [[ -e \"$out.journal\" ]]; then from=(--resume); fi\n"
          << "exec " << shell_quoted(o.oddsweep) << " run " << study
          << " \"${from[@]}\" -o \"$out\" " << threads << " --quiet\n";
  }
  write_script(scripts.merge_script, merge.str());

  std::ostringstream submit;
  submit << "#!/bin/bash\n"
         << "# Submits the shard array and the merge job that runs once every task has ended.\n"
         << "set -euo pipefail\n"
         << "array_id=$(sbatch --parsable " << shell_quoted(scripts.array_script) << ")\n"
         << "array_id=${array_id%%;*}\n"
         << "merge_id=$(sbatch --parsable --dependency=afterany:\"$array_id\" "
         << shell_quoted(scripts.merge_script) << ")\n"
         << "echo \"submitted array $array_id and merge ${merge_id%%;*}\"\n";
  write_script(scripts.submit_script, submit.str());
  return scripts;
}

}  // namespace oddsweep
