// The chunks of a results file's per-job datasets as ranges of jobs: what `merge` aligns its
// blocks to, so that each chunk of the merged file is written whole, once.
#include "hdf5_datasets.hpp"
#include "plan.hpp"
#include "store.hpp"

#include <algorithm>
#include <cstdint>
#include <vector>

namespace oddsweep {

std::uint64_t chunk_end(const Plan& plan, std::uint64_t job) {
  const std::uint64_t jobs = plan.grid_job_count();
  std::vector<hsize_t> dims;
  for (std::size_t n : plan.shape()) dims.push_back(n);
  const std::vector<hsize_t> chunk = h5io::job_order_chunk(dims);
  // A chunk is 1 along the leading dimensions, a cut of length chunk[d] of dimension d and
  // the trailing ones whole: in job order, the slabs of one leading index (n_d x inner jobs)
  // are cut every chunk[d] x inner jobs, the last cut of each slab possibly shorter.
  std::size_t d = dims.size();
  while (d > 0 && chunk[d - 1] == dims[d - 1]) --d;
  if (d == 0) return jobs;  // one chunk holds them all
  --d;
  hsize_t inner = 1;
  for (std::size_t k = d + 1; k < dims.size(); ++k) inner *= dims[k];
  const std::uint64_t slab = dims[d] * inner;
  const std::uint64_t cut = chunk[d] * inner;
  const std::uint64_t in_slab = job % slab;
  return std::min(jobs, job - in_slab + std::min(slab, (in_slab / cut + 1) * cut));
}

}  // namespace oddsweep
