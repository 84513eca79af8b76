#include "hdf5_file.hpp"

#include "exit_codes.hpp"
#include "store.hpp"

#include <hdf5.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace oddsweep {

namespace h5io {

namespace {

/// HDF5 closes every file still open when the process exits (H5_term_library, atexit). A
/// file whose flush failed (a full disk) stays open after H5Fclose fails, and that exit-time
/// close crashed (SIGSEGV) after oddsweep had reported the error. Every file oddsweep opens
/// is closed by its own handle, so the exit-time cleanup is switched off before HDF5 starts
/// (H5dont_atexit only works before the library's first call: hence a static initializer).
const bool kNoHdf5ExitCleanup = [] {
  H5dont_atexit();
  return true;
}();

}  // namespace

std::string hdf5_error_detail() {
  std::string detail;
  H5Ewalk2(
      H5E_DEFAULT, H5E_WALK_DOWNWARD,
      [](unsigned, const H5E_error2_t* error, void* out) -> herr_t {
        if (error->desc && *error->desc) *static_cast<std::string*>(out) = error->desc;
        return 0;
      },
      &detail);
  H5Eclear2(H5E_DEFAULT);
  return detail;
}

namespace {

double process_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

struct Watchdog {
  std::mutex mutex;
  std::string file;                            ///< the latest watched file, for the message
  int watches = 0;                             ///< ReadWatch objects alive
  double limit = kDefaultHdf5StallCpuSeconds;  ///< hdf5_stall_cpu_seconds(), set by ReadWatch
  /// HDF5 calls that returned in a watched read (and watches begun): a count, not a time,
  /// since reading the process's CPU clock is a system call (a third of a merge of 256
  /// shards' time when every call read it, measured); the watchdog reads the clock itself.
  std::atomic<std::uint64_t> progress{0};
};

Watchdog& watchdog() {
  static Watchdog dog;
  static std::once_flag started;
  std::call_once(started, [] {
    std::thread([] {
      // The CPU time at which the watchdog last saw the count of returned calls change: a
      // stall is measured from there, so it is detected within one poll of its limit.
      std::uint64_t seen = dog.progress.load();
      double since = process_cpu_seconds();
      for (;;) {
        std::this_thread::sleep_for(std::chrono::milliseconds(500));
        std::string file;
        double limit = 0;
        const double now = process_cpu_seconds();
        const std::uint64_t calls = dog.progress.load();
        {
          const std::lock_guard lock(dog.mutex);
          if (dog.watches == 0 || calls != seen) {
            seen = calls;
            since = now;
            continue;
          }
          file = dog.file;
          limit = dog.limit;
        }
        if (now - since < limit) continue;
        std::fprintf(stderr,
                     "oddsweep: results file '%s': HDF5 spent %g s of CPU time in one call "
                     "without returning, as it does on some damaged files (the file is damaged "
                     "or not written by oddsweep: run the study, or the shard, again)\n",
                     file.c_str(), limit);
        std::_Exit(exit_io);
      }
    }).detach();
  });
  return dog;
}

// ---- faults inside a watched read ------------------------------------------------------
// The handler may only make async-signal-safe calls: its message is composed beforehand.

#if defined(__SANITIZE_ADDRESS__)
#define ODDSWEEP_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define ODDSWEEP_ASAN 1
#endif
#endif

char g_fault_message[1024];
std::size_t g_fault_message_size = 0;
struct sigaction g_previous_segv {
}, g_previous_bus{};

extern "C" void on_fault_in_read(int) {
  [[maybe_unused]] const ssize_t written =
      ::write(STDERR_FILENO, g_fault_message, g_fault_message_size);
  std::_Exit(exit_io);
}

/// The handler runs on a stack of its own: a fault from a stack overflow has none left.
void use_fault_stack() {
  static thread_local std::vector<char> stack(std::max<std::size_t>(SIGSTKSZ, 64 * 1024));
  stack_t current{};
  if (sigaltstack(nullptr, &current) == 0 && !(current.ss_flags & SS_DISABLE)) return;
  stack_t own{};
  own.ss_sp = stack.data();
  own.ss_size = stack.size();
  sigaltstack(&own, nullptr);
}

void catch_faults([[maybe_unused]] const std::string& file) {
#ifndef ODDSWEEP_ASAN
  const int n = std::snprintf(
      g_fault_message, sizeof g_fault_message,
      "oddsweep: results file '%.700s': the read faulted inside HDF5, as HDF5 1.10.8 does on "
      "some damaged files (the file is damaged or not written by oddsweep: run the study, or "
      "the shard, again)\n",
      file.c_str());
  g_fault_message_size =
      n < 0 ? 0 : std::min(static_cast<std::size_t>(n), sizeof g_fault_message - 1);
  use_fault_stack();
  struct sigaction fault {};
  fault.sa_handler = on_fault_in_read;
  fault.sa_flags = SA_ONSTACK;
  sigemptyset(&fault.sa_mask);
  sigaction(SIGSEGV, &fault, &g_previous_segv);
  sigaction(SIGBUS, &fault, &g_previous_bus);
#endif
}

void release_faults() {
#ifndef ODDSWEEP_ASAN
  sigaction(SIGSEGV, &g_previous_segv, nullptr);
  sigaction(SIGBUS, &g_previous_bus, nullptr);
#endif
}

}  // namespace

/// ReadWatch objects alive: writers' calls (none watched) skip the clock and the watchdog.
static std::atomic<int> g_watches{0};

void note_hdf5_progress() {
  if (g_watches.load(std::memory_order_relaxed) == 0) return;
  watchdog().progress.fetch_add(1, std::memory_order_relaxed);
}

ReadWatch::ReadWatch(const std::string& file) {
  const double limit = hdf5_stall_cpu_seconds();  // a bad value throws before the watch
  Watchdog& dog = watchdog();
  const std::lock_guard lock(dog.mutex);
  dog.file = file;
  dog.limit = limit;
  if (dog.watches++ == 0) catch_faults(file);
  dog.progress.fetch_add(1, std::memory_order_relaxed);
  ++g_watches;
}

ReadWatch::~ReadWatch() {
  Watchdog& dog = watchdog();
  const std::lock_guard lock(dog.mutex);
  if (--dog.watches == 0) release_faults();
  --g_watches;
}

}  // namespace h5io

double hdf5_stall_cpu_seconds() {
  static const double seconds = [] {
    const char* name = "ODDSWEEP_HDF5_STALL_SECONDS";
    const char* text = std::getenv(name);
    if (!text) return kDefaultHdf5StallCpuSeconds;
    const char* end = text + std::strlen(text);
    double value = 0;
    const auto [at, error] = std::from_chars(text, end, value);
    if (error != std::errc() || at != end || !std::isfinite(value) || value <= 0) {
      char fallback[32];
      std::snprintf(fallback, sizeof fallback, "%g", kDefaultHdf5StallCpuSeconds);
      throw StudyError(std::string(name) + " is '" + text +
                       "': it is the CPU time in seconds HDF5 may spend in one call of a read "
                       "before the read ends with exit code 3, a positive number (unset: " +
                       fallback + ")");
    }
    return value;
  }();
  return seconds;
}

std::string hdf5_version() {
  unsigned major = 0, minor = 0, release = 0;
  H5get_libversion(&major, &minor, &release);
  return std::to_string(major) + "." + std::to_string(minor) + "." + std::to_string(release);
}

long open_hdf5_objects() { return static_cast<long>(H5Fget_obj_count(H5F_OBJ_ALL, H5F_OBJ_ALL)); }

}  // namespace oddsweep
