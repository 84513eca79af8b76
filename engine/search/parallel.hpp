// The deterministic parallel map of the outer loops (threshold scans and curves, calibration
// targets): each index's result lands in its own slot, and which failure is reported does
// not depend on the threads. How many threads a process takes is the run layer's policy
// (engine/run/threads.hpp); this map takes the count it is given.
#pragma once

#include <functional>

namespace oddsweep {

/// Runs body(k, thread) for k in [0, n): on `threads` OpenMP threads (dynamic schedule, as
/// costs differ) when `parallel`, else in order on the calling thread, as thread `caller`.
/// A body that throws does not stop the others; afterwards the exception of the lowest k is
/// rethrown.
void parallel_for_index(int n, bool parallel, int threads, int caller,
                        const std::function<void(int k, int thread)>& body);

}  // namespace oddsweep
