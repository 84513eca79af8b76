#include "stop.hpp"

#include <time.h>

#include <atomic>
#include <cstdint>
#include <limits>

namespace oddsweep {

namespace {

// Written by request_stop, possibly in a signal handler: lock-free atomics only.
std::atomic<bool> g_stop{false};
std::atomic<std::int64_t> g_abandon_at_ns{std::numeric_limits<std::int64_t>::max()};
static_assert(std::atomic<bool>::is_always_lock_free);
static_assert(std::atomic<std::int64_t>::is_always_lock_free);

std::int64_t monotonic_ns() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);  // async-signal-safe, unlike std::chrono in theory
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

}  // namespace

void request_stop(std::chrono::milliseconds grace) noexcept {
  if (!g_stop.load()) {
    g_abandon_at_ns.store(monotonic_ns() + static_cast<std::int64_t>(grace.count()) * 1'000'000);
    g_stop.store(true);
  } else {
    g_abandon_at_ns.store(monotonic_ns());  // a second request: abandon now
  }
}

bool stop_requested() noexcept { return g_stop.load(); }

bool abandon_due() noexcept {
  return g_stop.load(std::memory_order_relaxed) &&
         monotonic_ns() >= g_abandon_at_ns.load(std::memory_order_relaxed);
}

void clear_stop_request() noexcept {
  g_stop.store(false);
  g_abandon_at_ns.store(std::numeric_limits<std::int64_t>::max());
}

}  // namespace oddsweep
