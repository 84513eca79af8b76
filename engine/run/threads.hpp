// The thread count of a process, a whole-program policy: its limit, its default (the Slurm
// task's CPUs, else OpenMP's), and its team started before anything is written. The commands
// (run, search, merge) resolve their count here once; the layers below take it as given.
#pragma once

#include <string>

namespace oddsweep {

/// The most threads a process takes: 1024, or the machine's hardware threads where it has
/// more. The jobs are compute-bound, so threads beyond the cores only share them (each with its
/// own integrator, model and stack); libgomp crashes on a team of 100000 instead of failing.
int max_threads();

/// `count` threads asked for by `source` ("--threads", "OMP_NUM_THREADS", ...); throws
/// StudyError, naming the source and the limit, when it is above max_threads().
int checked_threads(long long count, const std::string& source);

/// Threads when none are asked for: SLURM_CPUS_PER_TASK inside a Slurm task, else OpenMP's
/// default (OMP_NUM_THREADS or all cores). Throws StudyError, naming the variable, for a count
/// above max_threads().
int default_threads();

/// Creates the OpenMP team of `threads` threads now, so that a process or memory limit
/// (ulimit -u, ulimit -v) that cannot hold them is an error before any file is written: the
/// threads are first tried as plain threads, and a refusal throws StudyError with the
/// system's reason; libgomp, which keeps its team for the later parallel regions, would
/// otherwise exit inside the first of them ("libgomp: Thread creation failed", status 1).
void start_threads(int threads);

}  // namespace oddsweep
