#include "slurm.hpp"

#include "error.hpp"

#include <sys/stat.h>

#include <filesystem>
#include <fstream>
#include <sstream>

namespace oddsweep {

namespace {

namespace fs = std::filesystem;

/// Single-quotes a word for bash.
std::string quoted(const std::string& word) {
  std::string out = "'";
  for (char c : word) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

void write_script(const std::string& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
  out.close();
  if (!out) throw StoreError("cannot write " + path);
  fs::permissions(path, fs::perms::owner_exec | fs::perms::group_exec | fs::perms::others_exec,
                  fs::perm_options::add);
}

std::string common_header(const SlurmOptions& o, const std::string& job_name) {
  std::ostringstream s;
  s << "#!/bin/bash\n"
    << "#SBATCH --job-name=" << job_name << "\n"
    << "#SBATCH --time=" << o.time << "\n";
  if (!o.partition.empty()) s << "#SBATCH --partition=" << o.partition << "\n";
  if (!o.account.empty()) s << "#SBATCH --account=" << o.account << "\n";
  return s.str();
}

}  // namespace

SlurmScripts write_slurm_scripts(const SlurmOptions& o) {
  if (o.tasks < 1) throw StudyError("--tasks must be at least 1");
  if (o.cpus_per_task < 1) throw StudyError("--cpus-per-task must be at least 1");
  if (o.time.empty()) throw StudyError("--time is required (Slurm syntax, e.g. 02:00:00)");
  const fs::path dir(o.directory);
  std::error_code ec;
  fs::create_directories(dir / "logs", ec);
  fs::create_directories(dir / "shards", ec);
  if (ec) throw StoreError("cannot create " + (dir / "logs").string() + ": " + ec.message());

  const std::string name = "oddsweep-" + o.study_name;
  const std::string shard_prefix = (dir / "shards" / (o.study_name + ".shard-")).string();
  const std::string logs = (dir / "logs").string();
  SlurmScripts scripts;
  scripts.array_script = (dir / (o.study_name + ".array.sbatch")).string();
  scripts.merge_script = (dir / (o.study_name + ".merge.sbatch")).string();
  scripts.submit_script = (dir / (o.study_name + ".submit.sh")).string();

  std::ostringstream array;
  array << common_header(o, name)
        << "#SBATCH --array=0-" << (o.tasks - 1)
        << (o.throttle > 0 ? "%" + std::to_string(o.throttle) : std::string()) << "\n"
        << "#SBATCH --cpus-per-task=" << o.cpus_per_task << "\n"
        << "#SBATCH --ntasks=1\n"
        << "#SBATCH --output=" << logs << "/%x-%A_%a.log\n"
        << "#SBATCH --signal=B:TERM@60\n"
        << "# One shard of the study per array task. oddsweep reads its share from\n"
        << "# SLURM_ARRAY_TASK_ID/COUNT/MIN and its threads from SLURM_CPUS_PER_TASK. At the\n"
        << "# wall-time limit Slurm sends SIGTERM: the finished jobs are safe in the shard's\n"
        << "# journal, and a requeued or resubmitted task resumes from it.\n"
        << "set -euo pipefail\n"
        << "export OMP_NUM_THREADS=\"${SLURM_CPUS_PER_TASK:-1}\"\n"
        << "shard=$(( SLURM_ARRAY_TASK_ID - ${SLURM_ARRAY_TASK_MIN:-0} ))\n"
        << "out=" << quoted(shard_prefix) << "\"${shard}.h5\"\n"
        << "resume=()\n"
        << "[[ -e \"$out.journal\" ]] && resume=(--resume)\n"
        << "exec " << quoted(o.oddsweep) << " run " << quoted(o.study_path)
        << " -o \"$out\" --quiet \"${resume[@]}\"\n";
  write_script(scripts.array_script, array.str());

  std::ostringstream merge;
  merge << common_header(o, name + "-merge") << "#SBATCH --cpus-per-task=1\n"
        << "#SBATCH --ntasks=1\n"
        << "#SBATCH --output=" << logs << "/%x-%j.log\n"
        << "# Builds the one results file from the shards once every array task succeeded.\n"
        << "set -euo pipefail\n"
        << "exec " << quoted(o.oddsweep) << " merge";
  for (int i = 0; i < o.tasks; ++i) merge << " " << quoted(shard_prefix + std::to_string(i) + ".h5");
  merge << " -o " << quoted(o.output) << "\n";
  write_script(scripts.merge_script, merge.str());

  std::ostringstream submit;
  submit << "#!/bin/bash\n"
         << "# Submits the shard array and the merge job that waits for it.\n"
         << "set -euo pipefail\n"
         << "array_id=$(sbatch --parsable " << quoted(scripts.array_script) << ")\n"
         << "array_id=${array_id%%;*}\n"
         << "merge_id=$(sbatch --parsable --dependency=afterok:\"$array_id\" "
         << quoted(scripts.merge_script) << ")\n"
         << "echo \"submitted array $array_id and merge ${merge_id%%;*}\"\n";
  write_script(scripts.submit_script, submit.str());
  return scripts;
}

}  // namespace oddsweep
