// `oddsweep slurm`: ready-to-submit Slurm scripts for a study, as a job array of shards plus a
// merge job that depends on it. The engine does not distribute work itself: Slurm runs the
// array tasks, each task runs `oddsweep run --shard` for its own share (taken from
// SLURM_ARRAY_TASK_ID/COUNT/MIN), and `oddsweep merge` builds the single results file.
#pragma once

#include <string>

namespace oddsweep {

struct SlurmOptions {
  std::string study_path;   ///< the study file (made absolute in the scripts)
  std::string study_name;   ///< used in job names and file names
  std::string oddsweep;     ///< absolute path of the oddsweep executable
  std::string output;       ///< final results file (absolute)
  std::string directory;    ///< where scripts, logs/ and shards/ go (absolute)
  int tasks = 1;            ///< array size = number of shards
  int cpus_per_task = 1;
  int throttle = 0;         ///< at most this many tasks at once (%M); 0: no limit
  std::string time;         ///< wall-time limit per task, Slurm syntax (e.g. 01:00:00)
  std::string partition;    ///< optional
  std::string account;      ///< optional
};

struct SlurmScripts {
  std::string array_script;   ///< path of <study>.array.sbatch
  std::string merge_script;   ///< path of <study>.merge.sbatch
  std::string submit_script;  ///< path of <study>.submit.sh: submits both with the dependency
};

/// Writes the three scripts (and creates logs/ and shards/). Throws StoreError on I/O failure.
SlurmScripts write_slurm_scripts(const SlurmOptions& options);

}  // namespace oddsweep
