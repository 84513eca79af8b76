// The chunks of a results file's per-job datasets as ranges of jobs, what `merge` aligns its
// blocks to so that each chunk of the merged file is written whole, once; and the block of
// rows by columns that a merge fills from its shards (RowBlock).
#include "error.hpp"
#include "hdf5_datasets.hpp"
#include "plan.hpp"
#include "store.hpp"

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace oddsweep {

std::uint64_t chunk_end(const Plan& plan, std::uint64_t job) {
  std::vector<hsize_t> dims;
  for (std::size_t n : plan.shape()) dims.push_back(n);
  return h5io::chunk_end(dims, h5io::job_order_chunk(dims), job);
}

void RowBlock::reset(std::uint64_t first_job, std::size_t slots, std::size_t observables_of) {
  first = first_job;
  size = slots;
  observable_count = observables_of;
  status.assign(slots, static_cast<std::int32_t>(JobStatus::not_run));
  solver_steps.resize(slots);
  rtol.resize(slots);
  atol.resize(slots);
  max_steps.resize(slots);
  observables.resize(slots * observables_of);
  messages.clear();
  recorded.clear();
}

bool RowBlock::filled(std::size_t slot) const {
  return status[slot] != static_cast<std::int32_t>(JobStatus::not_run);
}

bool RowBlock::place(JobResult&& row) {
  if (row.index < first || row.index - first >= size ||
      row.observables.size() != observable_count) {
    throw StoreError("job " + std::to_string(row.index) + " with " +
                     std::to_string(row.observables.size()) +
                     " observables does not fit a block of " + std::to_string(size) +
                     " jobs from job " + std::to_string(first) + " with " +
                     std::to_string(observable_count) + " (this is a bug in the merge)");
  }
  const std::size_t slot = row.index - first;
  if (filled(slot)) return false;
  status[slot] = static_cast<std::int32_t>(row.status);
  solver_steps[slot] = row.solver_steps;
  rtol[slot] = row.settings.rtol;
  atol[slot] = row.settings.atol;
  max_steps[slot] = row.settings.max_steps;
  for (std::size_t o = 0; o < observable_count; ++o) {
    observables[o * size + slot] = row.observables[o];
  }
  if (!row.message.empty()) messages.emplace_back(slot, std::move(row.message));
  if (!row.series.empty() || !row.series_times.empty()) recorded.push_back(std::move(row));
  return true;
}

}  // namespace oddsweep
