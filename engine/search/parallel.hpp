// The deterministic parallel map of the outer loops (threshold scans and curves, calibration
// targets): each index's result lands in its own slot, and which failure is reported does
// not depend on the threads. And the thread count of a process: its limit, its default, and
// its team started before anything is written.
#pragma once

#include <functional>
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

/// Runs body(k, thread) for k in [0, n): on `threads` OpenMP threads (dynamic schedule, as
/// costs differ) when `parallel`, else in order on the calling thread, as thread `caller`.
/// A body that throws does not stop the others; afterwards the exception of the lowest k is
/// rethrown.
void parallel_for_index(int n, bool parallel, int threads, int caller,
                        const std::function<void(int k, int thread)>& body);

}  // namespace oddsweep
