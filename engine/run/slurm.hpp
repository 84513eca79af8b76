// `oddsweep slurm`: ready-to-submit Slurm scripts for a study, as a job array of shards plus a
// merge job that depends on it. The engine does not distribute work itself: Slurm runs the
// array tasks, task i runs `oddsweep run --shard i/N` (N fixed when the scripts are written,
// so resubmitting any subset of tasks, `sbatch --array=2,3 ...`, recomputes exactly those
// shards), with --resume whenever the shard's file or journal exists (a finished shard is then
// a no-op, an interrupted one continues), and `oddsweep merge` builds the single results
// file once every task has ended (afterany), or prints the line that resubmits the missing
// shards.
//
// The scripts never run the live study file: `oddsweep slurm` copies it beside them
// (<dir>/<study>.study.yaml, and a calibration's data file at its relative path below <dir>),
// and every task and the merge job check the copies' SHA-256 before they run, so that an edit
// of the study after the scripts were written changes nothing that runs, and an edit of the
// copy stops each task with exit 2 and what to do.
//
// Every value written into a script is checked first (StudyError naming the option): no
// control characters anywhere, Slurm's documented formats for --time, --mem, names for
// --partition, --account, --qos, --constraint; paths in #SBATCH lines without whitespace;
// everything that reaches the shell single-quoted, except --setup, which is a shell command by
// intent.
#pragma once

#include <string>
#include <vector>

namespace oddsweep {

struct SlurmOptions {
  std::string study_path;  ///< the study file (absolute): copied beside the scripts
  /// A calibration's data file as the study names it (relative to the study's folder, or
  /// absolute), copied beside the study's copy; empty when the study reads none.
  std::string calibration_data;
  std::string study_name;  ///< used in job names and file names
  std::string oddsweep;    ///< absolute path of the oddsweep executable
  std::string output;      ///< final results file (absolute)
  std::string directory;   ///< where scripts, logs/ and shards/ go (absolute)
  int tasks = 1;           ///< array size = number of shards
  int cpus_per_task = 1;
  int throttle = 0;        ///< at most this many tasks at once (%M); 0: no limit
  std::string time;        ///< wall-time limit per task, Slurm syntax (e.g. 01:00:00)
  std::string merge_time;  ///< wall-time limit of the merge job (empty: `time`)
  std::string partition;   ///< optional, comma-separated names
  std::string account;     ///< optional
  std::string mem;         ///< optional, sbatch --mem: <size>[K|M|G|T]
  std::string qos;         ///< optional
  std::string constraint;  ///< optional, sbatch --constraint feature expression
  std::vector<std::string> sbatch_lines;  ///< further "#SBATCH <line>" options, both scripts
  std::vector<std::string> setup;         ///< shell lines run before oddsweep, both scripts
  /// The study refines (a `refine:` block): shards run the grid only, so the merge job merges
  /// them into <directory>/shards/<study>.grid.h5 and then runs the refinement over it
  /// (`oddsweep run STUDY --reuse GRID`, resumed when resubmitted).
  bool refine = false;
};

struct SlurmScripts {
  std::string array_script;   ///< path of <study>.array.sbatch
  std::string merge_script;   ///< path of <study>.merge.sbatch
  std::string submit_script;  ///< path of <study>.submit.sh: submits both with the dependency
  std::string study_copy;     ///< path of <study>.study.yaml: the study every task runs
};

/// Writes the three scripts and the study's copy (and creates logs/ and shards/). Throws
/// StoreError on I/O failure, StudyError for a data file the copy cannot take along.
SlurmScripts write_slurm_scripts(const SlurmOptions& options);

}  // namespace oddsweep
