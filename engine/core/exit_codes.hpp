// The exit codes of `oddsweep` (documented in README.md):
//   0  every job ok            1  some jobs failed (file written, status per job)
//   2  invalid study or usage  3  I/O failure (results file cannot be written or read)
//   4  internal error         5  interrupted (SIGTERM/SIGINT): resume with --resume
//   6  a search failed: a calibration with apply: true that did not converge or ends on a
//      bound (no job was run), a run inside a calibration failed, or the threshold was not
//      found at some point of its curve (file written, as for 1)
//   7  the state of the files refuses the command, nothing was run or written: a live run
//      writes the output (named by pid and host), an interrupted run's journal is there
//      (continue it with --resume), or a merge lacks shards
#pragma once

namespace oddsweep {

enum ExitCode : int {
  exit_ok = 0,
  exit_jobs_failed = 1,
  exit_invalid = 2,
  exit_io = 3,
  exit_internal = 4,
  exit_resumable = 5,
  exit_search_failed = 6,
  exit_state = 7,
};

}  // namespace oddsweep
