#include "parallel.hpp"

#include <omp.h>

#include <cstddef>
#include <exception>
#include <vector>

namespace oddsweep {

void parallel_for_index(int n, bool parallel, int threads, int caller,
                        const std::function<void(int k, int thread)>& body) {
  if (!parallel) {
    for (int k = 0; k < n; ++k) body(k, caller);
    return;
  }
  std::vector<std::exception_ptr> errors(static_cast<std::size_t>(n));
#pragma omp parallel for schedule(dynamic) num_threads(threads)
  for (int k = 0; k < n; ++k) {
    try {
      body(k, omp_get_thread_num());
    } catch (...) {
      errors[static_cast<std::size_t>(k)] = std::current_exception();
    }
  }
  for (const auto& e : errors) {
    if (e) std::rethrow_exception(e);
  }
}

}  // namespace oddsweep
