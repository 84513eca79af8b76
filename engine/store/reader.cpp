// Reading a results file back: its header, and its rows as the JobResults that produced them
// (merge, --retry-failed), trusting nothing the file says.
#include "layout.hpp"
#include "store.hpp"

#include <hdf5.h>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <set>
#include <span>
#include <string>
#include <utility>
#include <vector>

namespace oddsweep {

using namespace h5io;

namespace {

/// A recorded job's series, in the model's concatenated row layout; every dataset's shape
/// is checked against the series it holds before a value is read (a `time` longer than its
/// series read past the end of a buffer).
void read_series(const Hdf5Calls& h5, hid_t root, const ModelInfo& model, JobResult& row) {
  const std::string group_name = "series/job_" + std::to_string(row.index);
  if (H5Lexists(root, "series", H5P_DEFAULT) <= 0 ||
      H5Lexists(root, group_name.c_str(), H5P_DEFAULT) <= 0) {
    return;
  }
  const Group group{h5.id(H5Gopen2(root, group_name.c_str(), H5P_DEFAULT), "open " + group_name)};
  // Reads a dataset of exactly `want` dimensions (0: any length, the sample count).
  const auto read_all = [&](const std::string& name, std::vector<hsize_t> want,
                            std::vector<double>& values) {
    const Dataset dataset{h5.id(H5Dopen2(group.get(), name.c_str(), H5P_DEFAULT), "open " + name)};
    require_written_storage(h5, dataset.get(), group_name + "/" + name);
    const Dataspace space{h5.id(H5Dget_space(dataset.get()), "read " + name)};
    const int rank = H5Sget_simple_extent_ndims(space.get());
    std::vector<hsize_t> dims(rank > 0 ? static_cast<std::size_t>(rank) : 0);
    if (rank < 0 || H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr) < 0 ||
        dims.size() != want.size() ||
        !std::equal(dims.begin(), dims.end(), want.begin(),
                    [](hsize_t got, hsize_t w) { return w == 0 || got == w; })) {
      h5.reject(group_name + "/" + name + " does not have the shape of its series",
                "the file is damaged: run the study (or the shard) again");
    }
    values.resize(static_cast<std::size_t>(element_count(dims)));
    if (values.empty()) return;
    h5.ok(H5Dread(dataset.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()),
          "read " + group_name + "/" + name);
  };
  read_all("time", {0}, row.series_times);
  std::size_t width = 0;
  for (const auto& spec : model.series) width += spec.width;
  const std::size_t samples = row.series_times.size();
  row.series.assign(samples * width, std::numeric_limits<double>::quiet_NaN());
  std::vector<double> values;
  std::size_t offset = 0;
  for (const auto& spec : model.series) {
    if (H5Lexists(group.get(), spec.name.c_str(), H5P_DEFAULT) > 0) {
      std::vector<hsize_t> shape{samples};
      if (spec.width > 1) shape.push_back(spec.width);
      read_all(spec.name, shape, values);  // samples x width, row-major
      for (std::size_t k = 0; k < samples; ++k) {
        for (std::size_t c = 0; c < spec.width; ++c) {
          row.series[k * width + offset + c] = values[k * spec.width + c];
        }
      }
    }
    offset += spec.width;
  }
}

/// Refuses a shard whose `job` scale (`jobs`, of `rows` values) does not name the jobs of its
/// rows first..end-1 (shard_index + row * shard_count): what h5py and xarray show of it.
void check_shard_jobs(const Hdf5Calls& h5, const BlockReader& jobs_reader, const Shard& shard,
                      hsize_t first, hsize_t end) {
  std::vector<std::int64_t> jobs;
  for (hsize_t block = first, n = 0; block < end; block += n) {
    n = jobs_reader.block_end(block, end) - block;
    jobs.resize(n);
    jobs_reader.read(H5T_NATIVE_INT64, block, n, jobs.data());
    for (hsize_t k = 0; k < n; ++k) {
      if (jobs[k] != static_cast<std::int64_t>(shard.job(block + k))) {
        damaged(h5, "row " + std::to_string(block + k) + " of shard " +
                        std::to_string(shard.index) + "/" + std::to_string(shard.count) +
                        " says job " + std::to_string(jobs[k]) + ", not job " +
                        std::to_string(shard.job(block + k)));
      }
    }
  }
}

}  // namespace

ResultsHeader read_results_header(const std::string& path) {
  QuietHdf5 quiet;
  const OpenedResults results(path);
  const hid_t root = results.file.get();
  ResultsHeader header;
  header.study = read_text_attribute(results.h5, root, "study");
  header.study_sha256 = read_text_attribute(results.h5, root, "study_sha256");
  header.study_text = read_text_attribute(results.h5, root, "study_text");
  const auto job_count = read_number_attribute<std::int64_t>(results.h5, root, "job_count");
  if (job_count < 0) damaged(results.h5, "job_count is " + std::to_string(job_count));
  header.job_count = static_cast<std::uint64_t>(job_count);
  const Shard shard = stored_shard(results.h5, root);
  header.shard_index = shard.index;
  header.shard_count = shard.count;
  header.virtual_shards = stored_virtual_shards(results.h5, root);
  if (H5Lexists(root, "provenance", H5P_DEFAULT) > 0) {
    const Group provenance{
        results.h5.id(H5Gopen2(root, "provenance", H5P_DEFAULT), "open /provenance")};
    if (has_attribute(provenance.get(), "history")) {
      header.history = read_text_attribute(results.h5, provenance.get(), "history");
    }
  }
  return header;
}

namespace {

/// The per-job datasets of the `count` jobs under `parent` (the root, or /refined), open for
/// reading rows by ranges. Trusts nothing: every dataset holds `count` values (checked when
/// opened), every status is a known code and every row its checksum, which covers its point
/// (checked as read).
struct RowTable {
  RowTable(const Hdf5Calls& calls, hid_t parent, hsize_t count, const Study& study,
           const ModelInfo& of_model)
      : h5(calls), model(of_model), recorded(recorded_series_of(study, of_model)) {
    std::vector<std::string> per_job = {"status", "solver_steps", "message",  "row_checksum",
                                        "rtol",   "atol",         "max_steps"};
    for (const auto& name : study.observables) per_job.push_back(name);
    for (const auto& name : per_job) {
      if (H5Lexists(parent, name.c_str(), H5P_DEFAULT) <= 0) {
        damaged(h5, "it has no dataset '" + name + "' (or was written by an older oddsweep)");
      }
    }
    readers.reserve(per_job.size());
    for (const auto& name : per_job) {
      readers.emplace_back(h5, parent, name);
      if (readers.back().size() != count) {
        damaged(h5, "dataset '" + name + "' holds " + std::to_string(readers.back().size()) +
                        " values for " + std::to_string(count) + " jobs");
      }
    }
    for (const auto& [code, name] : status_table()) known_codes.insert(code);
    // Only the jobs of record.jobs have series (the writer refuses any other's): a look-up of
    // series/job_<index> for every row was a sixth of a merge's time.
    if (study.record) recorded_jobs = study.record->jobs;
    std::sort(recorded_jobs.begin(), recorded_jobs.end());
  }

  /// The rows [begin, end): job `index(k)` at `point(k)` is row k; `series_root` reads each
  /// row's recorded series (the root), or none (H5I_INVALID_HID).
  void read(hsize_t begin, hsize_t end, hid_t series_root,
            const std::function<std::uint64_t(hsize_t)>& index,
            const std::function<std::vector<double>(hsize_t)>& point,
            const std::function<void(JobResult&&, hsize_t)>& on_row) const;

  const Hdf5Calls& h5;
  const ModelInfo& model;
  RecordedSeries recorded;
  /// status, solver_steps, message, row_checksum, rtol, atol, max_steps, the observables
  std::vector<BlockReader> readers;
  std::set<std::int32_t> known_codes;
  std::vector<std::uint64_t> recorded_jobs;  ///< sorted
};

void RowTable::read(hsize_t begin, hsize_t end, hid_t series_root,
                    const std::function<std::uint64_t(hsize_t)>& index,
                    const std::function<std::vector<double>(hsize_t)>& point,
                    const std::function<void(JobResult&&, hsize_t)>& on_row) const {
  const Datatype string_type = utf8_string_type(h5);
  const BlockReader& status_reader = readers[0];
  const BlockReader& steps_reader = readers[1];
  const BlockReader& message_reader = readers[2];
  const BlockReader& checksum_reader = readers[3];
  const BlockReader& rtol_reader = readers[4];
  const BlockReader& atol_reader = readers[5];
  const BlockReader& max_steps_reader = readers[6];
  const std::span<const BlockReader> observable_readers(readers.begin() + 7, readers.end());
  const auto recorded_job = [&](std::uint64_t job) {
    return std::binary_search(recorded_jobs.begin(), recorded_jobs.end(), job);
  };
  std::vector<std::uint32_t> checksums;
  std::vector<std::int32_t> status;
  std::vector<std::int64_t> steps;
  std::vector<double> rtols;
  std::vector<double> atols;
  std::vector<std::int64_t> budgets;
  std::vector<char*> messages;
  std::vector<std::vector<double>> observables(observable_readers.size());
  for (hsize_t first = begin, n = 0; first < end; first += n) {
    n = status_reader.block_end(first, end) - first;
    status.resize(n);
    steps.resize(n);
    checksums.resize(n);
    rtols.resize(n);
    atols.resize(n);
    budgets.resize(n);
    messages.assign(n, nullptr);
    checksum_reader.read(H5T_NATIVE_UINT32, first, n, checksums.data());
    status_reader.read(H5T_NATIVE_INT32, first, n, status.data());
    steps_reader.read(H5T_NATIVE_INT64, first, n, steps.data());
    rtol_reader.read(H5T_NATIVE_DOUBLE, first, n, rtols.data());
    atol_reader.read(H5T_NATIVE_DOUBLE, first, n, atols.data());
    max_steps_reader.read(H5T_NATIVE_INT64, first, n, budgets.data());
    message_reader.read(string_type.get(), first, n, messages.data());
    for (std::size_t k = 0; k < observables.size(); ++k) {
      observables[k].resize(n);
      observable_readers[k].read(H5T_NATIVE_DOUBLE, first, n, observables[k].data());
    }
    // The block's strings are HDF5's to free, also when a row is refused.
    struct FreeStrings {
      std::vector<char*>& texts;
      ~FreeStrings() {
        for (char* m : texts) {
          if (m) H5free_memory(m);  // most are null (ok jobs): no library call for them
        }
      }
    } free_strings{messages};
    for (hsize_t i = 0; i < n; ++i) {
      if (status[i] == static_cast<std::int32_t>(JobStatus::not_run)) continue;
      JobResult row;
      row.index = index(first + i);
      // Named only in a refusal: composed for every row, it was a twentieth of a merge.
      const auto job = [&] { return "job " + std::to_string(row.index); };
      if (known_codes.count(status[i]) == 0) {
        damaged(h5, job() + " has the status code " + std::to_string(status[i]) +
                        ", which no oddsweep writes");
      }
      row.status = static_cast<JobStatus>(status[i]);
      row.solver_steps = steps[i];
      row.settings = RowSettings{rtols[i], atols[i], budgets[i]};
      if (messages[i]) row.message = messages[i];
      row.observables.reserve(observables.size());
      for (const auto& values : observables) row.observables.push_back(values[i]);
      if (series_root != H5I_INVALID_HID && recorded_job(row.index)) {
        read_series(h5, series_root, model, row);
      }
      if (row_checksum(row, point(first + i), recorded) != checksums[i]) {
        damaged(h5, job() +
                        "'s row does not match its checksum (row_checksum, which covers its "
                        "values, its settings and its point)");
      }
      on_row(std::move(row), first + i);
    }
  }
}

}  // namespace

void read_results(const std::string& path, const Study& study, const ModelInfo& model,
                  const std::function<void(JobResult&&)>& on_row) {
  read_results(path, study, model, 0, Plan(study, model).grid_job_count(), on_row);
}

struct RowReader::Impl {
  Impl(const std::string& path, const Study& study, const ModelInfo& model)
      : results(path), plan(study, model), job_count(plan.grid_job_count()) {
    const Hdf5Calls& h5 = results.h5;
    const hid_t root = results.file.get();
    // Nothing the file says is trusted: its job count is the study's grid's.
    if (read_number_attribute<std::int64_t>(h5, root, "job_count") !=
        static_cast<std::int64_t>(job_count)) {
      damaged(h5, "job_count differs from the " + std::to_string(job_count) + " jobs of its study");
    }
    if (const std::uint32_t shards = stored_virtual_shards(h5, root); shards > 0) {
      h5.reject("it is a virtual merge of " + std::to_string(shards) +
                    " shards (`merge --virtual`), whose rows stay in the shards: oddsweep reads "
                    "rows only from a file that holds them",
                "merge the shards without --virtual for a file to search, reuse or retry");
    }
    // A shard's rows are its own jobs (store.hpp): those of a range are consecutive rows.
    shard = stored_shard(h5, root);
    const hsize_t rows = shard.size(job_count);
    if (shard.count > 1) {
      if (H5Lexists(root, "job", H5P_DEFAULT) <= 0) {
        damaged(h5,
                "it is a shard without the dataset 'job' (or was written by an older "
                "oddsweep)");
      }
      jobs.emplace(h5, root, "job");
      if (jobs->size() != rows) {
        damaged(h5, "dataset 'job' holds " + std::to_string(jobs->size()) + " values for the " +
                        std::to_string(rows) + " rows of shard " + std::to_string(shard.index) +
                        "/" + std::to_string(shard.count));
      }
    }
    table.emplace(h5, root, rows, study, model);
  }

  OpenedResults results;
  Plan plan;
  hsize_t job_count;
  Shard shard;
  std::optional<BlockReader> jobs;  ///< a shard's `job` scale
  std::optional<RowTable> table;
};

RowReader::RowReader(const std::string& path, const Study& study, const ModelInfo& model) {
  QuietHdf5 quiet;
  impl_ = std::make_unique<Impl>(path, study, model);
}

RowReader::~RowReader() {
  QuietHdf5 quiet;
  impl_.reset();
}

void RowReader::read(std::uint64_t begin, std::uint64_t end,
                     const std::function<void(JobResult&&)>& on_row) const {
  QuietHdf5 quiet;
  const Impl& r = *impl_;
  const Hdf5Calls& h5 = r.results.h5;
  if (begin > end || end > r.job_count) {
    h5.reject("jobs " + std::to_string(begin) + ".." + std::to_string(end) +
                  " are not a range of the sweep's " + std::to_string(r.job_count),
              "this is a bug in the caller");
  }
  const Shard& shard = r.shard;
  const hsize_t first = shard.row_from(begin), last = shard.row_from(end);
  if (r.jobs) check_shard_jobs(h5, *r.jobs, shard, first, last);
  r.table->read(
      first, last, r.results.file.get(), [&](hsize_t k) { return shard.job(k); },
      [&](hsize_t k) { return r.plan.axis_values(shard.job(k)); },
      [&](JobResult&& row, hsize_t) { on_row(std::move(row)); });
}

void read_results(const std::string& path, const Study& study, const ModelInfo& model,
                  std::uint64_t begin, std::uint64_t end,
                  const std::function<void(JobResult&&)>& on_row) {
  RowReader(path, study, model).read(begin, end, on_row);
}

void read_refined_results(const std::string& path, const Study& study, const ModelInfo& model,
                          const std::function<void(JobResult&&, std::vector<double>&&)>& on_row) {
  QuietHdf5 quiet;
  const OpenedResults results(path);
  const Hdf5Calls& h5 = results.h5;
  if (H5Lexists(results.file.get(), "refined", H5P_DEFAULT) <= 0) return;
  const Group group{h5.id(H5Gopen2(results.file.get(), "refined", H5P_DEFAULT), "open /refined")};
  const std::uint64_t grid = Plan(study, model).grid_job_count();
  // The jobs' indices and coordinates first (a refined table is small: at most max_jobs).
  std::vector<std::int64_t> jobs;
  for_each_block<std::int64_t>(
      h5, group.get(), "job", H5T_NATIVE_INT64,
      [&](std::span<const std::int64_t> b) { jobs.insert(jobs.end(), b.begin(), b.end()); });
  for (const std::int64_t job : jobs) {
    if (job < 0 || static_cast<std::uint64_t>(job) < grid) {
      damaged(h5, "/refined holds job " + std::to_string(job) + ", not one after the grid's " +
                      std::to_string(grid));
    }
  }
  std::vector<std::vector<double>> coordinates;
  for (const Axis& axis : study.axes) {
    coordinates.emplace_back();
    for_each_block<double>(
        h5, group.get(), axis.name, H5T_NATIVE_DOUBLE, [&](std::span<const double> b) {
          coordinates.back().insert(coordinates.back().end(), b.begin(), b.end());
        });
    if (coordinates.back().size() != jobs.size()) {
      damaged(h5, "/refined/" + axis.name + " holds " + std::to_string(coordinates.back().size()) +
                      " values for " + std::to_string(jobs.size()) + " jobs");
    }
  }
  const auto refined_point = [&](hsize_t k) {
    std::vector<double> point;
    for (const auto& axis : coordinates) point.push_back(axis[k]);
    return point;
  };
  RowTable(h5, group.get(), jobs.size(), study, model)
      .read(
          0, jobs.size(), H5I_INVALID_HID,
          [&](hsize_t k) { return static_cast<std::uint64_t>(jobs[k]); }, refined_point,
          [&](JobResult&& row, hsize_t k) { on_row(std::move(row), refined_point(k)); });
}

}  // namespace oddsweep
