#include "threads.hpp"

#include "error.hpp"

#include <omp.h>

#include <algorithm>
#include <charconv>
#include <condition_variable>
#include <cstddef>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <system_error>
#include <thread>
#include <vector>

namespace oddsweep {

int max_threads() {
  constexpr int kMaxThreads = 1024;
  return std::max(kMaxThreads, omp_get_num_procs());
}

namespace {

[[noreturn]] void refuse_threads(const std::string& source, const std::string& written) {
  throw StudyError(source + " asks for " + written + " threads, more than the limit of " +
                   std::to_string(max_threads()) +
                   " (1024, or the machine's hardware threads "
                   "where it has more: beyond its cores threads only share them)");
}

/// The thread count a variable gives: its digits up to `end` (the whole value, or the first
/// level of OMP_NUM_THREADS's list), refused above the limit; 0 when they are not a positive
/// integer, which leaves the value unused.
int threads_of_variable(const char* name, const char* value, const char* end) {
  unsigned long long n = 0;
  const auto [at, error] = std::from_chars(value, end, n);
  if (value == end || at != end || error == std::errc::invalid_argument) return 0;
  if (error == std::errc::result_out_of_range ||
      n > static_cast<unsigned long long>(max_threads())) {
    refuse_threads(name, std::string(value, end));
  }
  return static_cast<int>(n);
}

}  // namespace

int checked_threads(long long count, const std::string& source) {
  if (count > max_threads()) refuse_threads(source, std::to_string(count));
  return static_cast<int>(count);
}

int default_threads() {
  if (const char* cpus = std::getenv("SLURM_CPUS_PER_TASK")) {
    const int n = threads_of_variable("SLURM_CPUS_PER_TASK", cpus, cpus + std::strlen(cpus));
    if (n > 0) return n;
  }
  // libgomp keeps OMP_NUM_THREADS in 64 bits and returns it as an int, so 2^32 + 2 would be
  // 2 threads: the variable is checked as written.
  if (const char* omp = std::getenv("OMP_NUM_THREADS")) {
    threads_of_variable("OMP_NUM_THREADS", omp, omp + std::strcspn(omp, ","));
  }
  return omp_get_max_threads();
}

void start_threads(int threads) {
  if (threads <= 1) return;
  // The threads wait for each other, so that they exist together, as the team's will.
  std::mutex mutex;
  std::condition_variable released;
  bool release = false;
  std::vector<std::thread> trial;
  trial.reserve(static_cast<std::size_t>(threads - 1));
  std::string refusal;
  try {
    for (int k = 1; k < threads; ++k) {
      trial.emplace_back([&] {
        std::unique_lock<std::mutex> lock(mutex);
        released.wait(lock, [&] { return release; });
      });
    }
  } catch (const std::system_error& e) {
    refusal = e.code().message();
  }
  {
    const std::lock_guard<std::mutex> lock(mutex);
    release = true;
  }
  released.notify_all();
  for (std::thread& t : trial) t.join();
  if (!refusal.empty()) {
    throw StudyError("cannot start " + std::to_string(threads) +
                     " threads: the system refused "
                     "thread " +
                     std::to_string(trial.size() + 2) + " of " + std::to_string(threads) + " (" +
                     refusal +
                     "; a limit on memory or "
                     "processes, ulimit -v or ulimit -u?): give fewer with --threads");
  }
#pragma omp parallel num_threads(threads)
  {
    // Nothing to do: the team now exists, and libgomp keeps it for the later regions.
  }
}

}  // namespace oddsweep
