#include "hdf5_file.hpp"

#include "exit_codes.hpp"

#include <fcntl.h>
#include <hdf5.h>
#include <sys/stat.h>
#include <hdf5_hl.h>
#include <sundials/sundials_config.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <ctime>
#include <mutex>
#include <thread>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <map>
#include <set>
#include <iterator>
#include <numeric>
#include <ranges>
#include <sstream>
#include <tuple>
#include <type_traits>
#include <utility>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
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
  std::string file;               ///< the latest watched file, for the message
  int watches = 0;                ///< StallWatch objects alive
  std::atomic<double> progress{0};  ///< process CPU time at the last HDF5 call that returned
};

Watchdog& watchdog() {
  static Watchdog dog;
  static std::once_flag started;
  std::call_once(started, [] {
    std::thread([] {
      for (;;) {
        std::this_thread::sleep_for(std::chrono::milliseconds(500));
        std::string file;
        {
          const std::lock_guard lock(dog.mutex);
          if (dog.watches == 0) continue;
          file = dog.file;
        }
        if (process_cpu_seconds() - dog.progress.load() < StallWatch::kStallCpuSeconds) continue;
        std::fprintf(stderr,
                     "oddsweep: results file '%s': HDF5 spent %.0f s of CPU time in one call "
                     "without returning, as it does on some damaged files (the file is damaged "
                     "or not written by oddsweep: run the study, or the shard, again)\n",
                     file.c_str(), StallWatch::kStallCpuSeconds);
        std::_Exit(exit_io);
      }
    }).detach();
  });
  return dog;
}

}  // namespace

/// StallWatch objects alive: writers' calls (none watched) skip the clock and the watchdog.
static std::atomic<int> g_watches{0};

void note_hdf5_progress() {
  if (g_watches.load(std::memory_order_relaxed) == 0) return;
  watchdog().progress.store(process_cpu_seconds());
}

StallWatch::StallWatch(const std::string& file) {
  Watchdog& dog = watchdog();
  const std::lock_guard lock(dog.mutex);
  dog.file = file;
  ++dog.watches;
  dog.progress.store(process_cpu_seconds());
  ++g_watches;
}

StallWatch::~StallWatch() {
  Watchdog& dog = watchdog();
  const std::lock_guard lock(dog.mutex);
  --dog.watches;
  --g_watches;
}

}  // namespace h5io

std::string hdf5_version() {
  unsigned major = 0, minor = 0, release = 0;
  H5get_libversion(&major, &minor, &release);
  return std::to_string(major) + "." + std::to_string(minor) + "." + std::to_string(release);
}

long open_hdf5_objects() { return static_cast<long>(H5Fget_obj_count(H5F_OBJ_ALL, H5F_OBJ_ALL)); }

}  // namespace oddsweep
