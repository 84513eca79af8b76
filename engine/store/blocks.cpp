// The chunks of a results file's per-job datasets as ranges of jobs: what `merge` aligns its
// blocks to, so that each chunk of the merged file is written whole, once.
#include "hdf5_datasets.hpp"
#include "plan.hpp"
#include "store.hpp"

#include <cstdint>
#include <vector>

namespace oddsweep {

std::uint64_t chunk_end(const Plan& plan, std::uint64_t job) {
  std::vector<hsize_t> dims;
  for (std::size_t n : plan.shape()) dims.push_back(n);
  return h5io::chunk_end(dims, h5io::job_order_chunk(dims), job);
}

}  // namespace oddsweep
