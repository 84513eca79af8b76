// The process-wide stop request: SIGTERM or SIGINT (a wall-time limit, Ctrl-C), or a stop that
// another MPI rank reports. Every stage polls it: the sweep starts no new job, an evaluation of
// the calibration or the threshold search does not start, the results file is not renamed
// into place; running integrations are abandoned once the grace time is over.
#pragma once

#include <chrono>

namespace oddsweep {

/// Asks the running stage to stop: nothing new starts; what runs is abandoned after `grace`.
/// A second request abandons at once. Async-signal-safe (call it from a signal handler).
void request_stop(std::chrono::milliseconds grace) noexcept;
bool stop_requested() noexcept;
/// Whether running work is due to be abandoned: a stop was requested and its grace is over.
bool abandon_due() noexcept;
/// Forgets a stop request (tests, and a process that runs several sweeps).
void clear_stop_request() noexcept;

}  // namespace oddsweep
