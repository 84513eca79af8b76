// The writer's state, shared by the files that write a results file's parts (writer.cpp:
// rows, series, provenance, commit; the *_group.cpp files), and the per-job datasets that the
// /orbit and /lyapunov groups write alike.
#pragma once

#include "layout.hpp"
#include "plan.hpp"
#include "store.hpp"

#include <hdf5.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <span>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

namespace oddsweep {

namespace h5io {

/// The path a writer writes to until commit(). Removes the file when the writer goes away
/// uncommitted, also when its constructor fails half-way: declared before the HDF5 handles,
/// it is destroyed after they have closed the file.
class PartialFile {
 public:
  explicit PartialFile(std::string path) : path_(std::move(path)) {}
  ~PartialFile() {
    if (created_ && !renamed_) std::remove(path_.c_str());
  }
  /// Makes room for the file: refuses a symbolic link (or anything but a regular file) at
  /// the path, removes a regular file a killed run left. HDF5 then creates it exclusively
  /// (O_EXCL), which never follows a link put there in between.
  void prepare(const Hdf5Calls& h5) {
    struct stat info {};
    if (::lstat(path_.c_str(), &info) == 0) {
      if (!S_ISREG(info.st_mode)) {
        h5.reject(S_ISLNK(info.st_mode) ? "is a symbolic link, which oddsweep never writes through"
                                        : "is not a regular file",
                  "remove it, or choose another output with -o");
      }
      if (::unlink(path_.c_str()) != 0) h5.fail_errno("remove the partial file of a killed run");
    }
    created_ = true;
  }
  PartialFile(const PartialFile&) = delete;
  PartialFile& operator=(const PartialFile&) = delete;

  const std::string& path() const { return path_; }
  /// The file is now at its final path: nothing is left to remove.
  void renamed() { renamed_ = true; }

 private:
  std::string path_;
  bool created_ = false;
  bool renamed_ = false;
};

/// A virtual dataset `name` of `shape` over the same-named datasets of `shards` (shard i's
/// rows are the jobs i, i + n, ...; names as HDF5 stores them), with the fill value `fill`:
/// virtual_merge.cpp.
Dataset create_virtual_dataset(const Hdf5Calls& h5, hid_t root, const std::string& name,
                               hid_t file_type, std::span<const hsize_t> shape, Fill fill,
                               const std::vector<std::string>& shards);

}  // namespace h5io

using namespace h5io;

struct ResultWriter::Impl {
  /// `virtual_shards` not empty: a virtual merge of those shard files (virtual_merge.cpp).
  Impl(const std::string& path, const Study& study, const ModelInfo& model, const Plan& plan,
       const Shard& shard, std::vector<std::string> virtual_shards = {});

  void write(std::span<const JobResult> results);
  /// Throws StoreError when a result does not fit the plan, the shard or the record spec.
  void check(const JobResult& result) const;
  /// A shard's rows along `job` and the coordinates of each (store.hpp): the job indices
  /// as the dimension scale, each axis's values at the shard's jobs.
  void write_shard_coordinates(const Plan& plan, std::vector<Dataset>& scales,
                               std::string& coordinates);
  /// A coordinate along a shard's rows: its name, file type and description.
  struct RowCoordinate {
    std::string name;
    hid_t file_type;
    Description description;
  };
  /// One dataset per column along a shard's rows, attached to `job_scale`, column c of row k
  /// holding values_at(shard.job(k))[c] (converted to its file type: integers are exact);
  /// written kChunkElements rows at a time, so that no buffer grows with the rows.
  std::vector<Dataset> write_row_coordinates(
      const std::vector<RowCoordinate>& columns, const Dataset& job_scale,
      const std::function<void(std::uint64_t, std::span<double>)>& values_at);
  /// Where job `job` sits in the per-job datasets (row-major): the job itself in a complete
  /// file, its row in a shard.
  hsize_t position(std::uint64_t job) const { return (job - shard.index) / shard.count; }
  bool recorded(std::uint64_t job) const;
  /// A per-job dataset of `shape`: chunked along the job order, or in a virtual merge a
  /// virtual dataset over the shards' rows of the same name.
  Dataset create_rows(const std::string& name, hid_t type, Fill fill);
  /// Writes results[rows[0..n)], in increasing index order, as one write per dataset: the
  /// HDF5 call's own cost (selections, a type-conversion buffer HDF5 zeroes for every write
  /// of strings) then comes once a batch, not once a job.
  void write_rows(std::span<const JobResult> results, std::span<const std::size_t> rows);
  void write(const RowBlock& block);
  /// The per-job values of `jobs`' rows, column by column (observable k's values at
  /// observables + k * count): one H5Dwrite per dataset of `selection`, the derived
  /// parameters computed at each job's point.
  struct RowColumns {
    const double* observables;
    const std::int32_t* status;
    const std::int64_t* solver_steps;
    const double* rtol;
    const double* atol;
    const std::int64_t* max_steps;
    const std::uint32_t* checksums;
    const char* const* messages;  ///< null for none
  };
  void put_columns(const Selection& selection, std::span<const std::uint64_t> jobs,
                   const RowColumns& columns);
  void write_series(const JobResult& result);
  void write_threshold(const ThresholdResult& threshold);
  /// The `sample` dimension scale and the drawn inputs along it (sensitivity_group.cpp),
  /// appended to `scales` and `coordinates`; in a shard, each row's sample point and drawn
  /// inputs along `job` (scales.front()), appended to `coordinates`.
  void write_sample_coordinates(const Study& study, const Plan& plan, std::vector<Dataset>& scales,
                                std::string& coordinates);
  void write_sensitivity(const std::vector<SensitivityOutput>& outputs, const Study& study);
  void write_orbits(const OrbitTable& table);  ///< orbit_group.cpp
  void write_branches(const OrbitTable& table, hid_t orbit);
  /// The sweep's dimensions in `group`, as at the root: the axes of a product sweep (their
  /// scales), else `job` (orbit_group.cpp).
  void write_sweep_scales(hid_t group, std::vector<Dataset>& scales, std::vector<hsize_t>& dims);
  /// Refuses a `stage`'s table of `rows` rows that is not one row per grid job (a bug in the
  /// stage: orbit_group.cpp).
  void check_grid_rows(const std::string& stage, std::size_t rows) const;
  void write_lyapunov(const LyapunovTable& table);  ///< lyapunov_group.cpp
  /// What the /orbit and /lyapunov groups write alike (below): their datasets of a value per
  /// grid job, and a job's own series along time.
  template <typename Row>
  class JobDatasets;
  class JobSeries;
  void write_calibration(const CalibrationResult& calibration);
  void write_provenance(const RunProvenance& provenance);
  /// Copies the group `group` of `from` (the file `source`) as it is, its dimension scales
  /// attached to its copied datasets as in the source.
  void copy_group(const OpenedResults& from, const std::string& source, const std::string& group);
  void commit();
  /// Closes every object and the file; the close status of the file.
  herr_t close_all();
  void check_open(const char* what) const;
  /// check_open, and rejects a second write of the top-level group `name` (a bug in the
  /// caller: /threshold and /calibration are written once).
  void check_first_write(const std::string& name) const;
  /// Every model parameter's value at a job's point (axis values), in the model's order; NaN
  /// throughout where the point does not resolve (the job is then invalid_parameters).
  std::vector<double> parameters_at(std::span<const double> point);

  std::string path;
  const Plan& job_points;  ///< the plan, whose points each row's checksum covers
  PartialFile partial;
  Hdf5Calls h5;
  Descriptions descriptions;
  ParameterResolver resolver;                ///< each job's parameters from its point
  std::vector<std::string> parameter_names;  ///< the model's, in order
  std::vector<Axis> axes;                    ///< the study's (names; values for zip sweeps)
  std::vector<std::size_t> derived;  ///< indices in parameter_names of the derived, study order
  std::vector<hsize_t> shape;        ///< of every per-job dataset
  std::uint64_t job_count = 0;       ///< the grid's
  Shard shard;                       ///< the jobs the file holds
  hsize_t chunk_elements = kChunkElements;  ///< of every per-job dataset
  std::size_t observable_count = 0;
  std::vector<SeriesColumns> recorded_series;
  std::size_t series_row_width = 0;          ///< all series of the model, concatenated
  std::vector<std::uint64_t> recorded_jobs;  ///< sorted
  RecordedSeries series_layout;
  /// A virtual merge's shard files, in shard order, relative to the file's folder (empty: the
  /// file holds its rows); its write() checks rows and writes only their series.
  std::vector<std::string> virtual_shards;

  // Declared after `partial` and the file: destroyed (closed) before them.
  File file;
  Datatype string_type;
  std::vector<Dataset> observables;     ///< study order
  std::vector<Dataset> derived_values;  ///< per derived parameter, study order
  Dataset status, message, solver_steps, row_checksums;
  Dataset rtol, atol, max_steps;  ///< the settings each row ran with (RowSettings)
  Group series_group;
  bool committed = false;
};

/// The datasets of a group that hold a value per grid job (/orbit, /lyapunov), from its table's
/// rows (`Row`, one per grid job, in job order): over the sweep's dimensions (`column`), or
/// over them and one dimension of the group's own after them (`per_entry`: a value per entry
/// of a list each job has, the orbit's multipliers, the Lyapunov batches).
template <typename Row>
class ResultWriter::Impl::JobDatasets {
 public:
  /// Writes the sweep's dimension scales in `group` (Impl::write_sweep_scales), then the
  /// index scale `entry` of `entries` entries, labelled `entry_long_name` (units "1").
  JobDatasets(Impl& writer, hid_t group, const std::vector<Row>& rows, const std::string& entry,
              hsize_t entries, const std::string& entry_long_name)
      : writer_(writer), group_(group), rows_(rows), entries_(entries) {
    writer.write_sweep_scales(group, scales_, dims_);
    entry_dims_ = dims_;
    entry_dims_.push_back(entries);
    scales_.push_back(create_index_scale(writer.h5, group, entry, entries));
    describe(writer.h5, scales_.back().get(), "1", entry_long_name);
  }

  /// value_of(row) of every job.
  template <typename ValueOf>
  void column(const std::string& name, const std::string& units, const std::string& long_name,
              ValueOf value_of, const std::string& description = {}) const {
    write_described(writer_.h5, group_, name, writer_.string_type.get(), dims_,
                    std::span<const Dataset>(scales_).first(dims_.size()), units, long_name,
                    values_of(rows_, value_of), true, description);
  }

  /// value_of(row, i) of every job and entry i (row-major: a job's entries together), each
  /// value_of giving what a job without entry i holds there.
  template <typename ValueOf>
  void per_entry(const std::string& name, const std::string& units, const std::string& long_name,
                 ValueOf value_of, const std::string& description = {}) const {
    std::vector<std::decay_t<decltype(value_of(rows_.front(), hsize_t{0}))>> values;
    for (const Row& r : rows_) {
      for (hsize_t i = 0; i < entries_; ++i) values.push_back(value_of(r, i));
    }
    write_described(writer_.h5, group_, name, writer_.string_type.get(), entry_dims_, scales_,
                    units, long_name, values, true, description);
  }

 private:
  Impl& writer_;
  hid_t group_;
  const std::vector<Row>& rows_;
  hsize_t entries_;
  std::vector<hsize_t> dims_, entry_dims_;  ///< the sweep's; and the entries' after them
  std::vector<Dataset> scales_;             ///< the sweep's, then the entries'
};

/// A job's own group of series along time (/orbit/series/job_<i>, /lyapunov/section/job_<i>):
/// `job_<job>` in `parent`, its dimension scale `time`, and datasets along it.
class ResultWriter::Impl::JobSeries {
 public:
  JobSeries(Impl& writer, hid_t parent, std::uint64_t job, std::span<const double> times,
            const Description& time)
      : writer_(writer),
        group_(create_group(writer.h5, parent, "job_" + std::to_string(job))),
        samples_(times.size()) {
    scales_.push_back(create_scale(writer.h5, group_.get(), "time", times, true));
    describe(writer.h5, scales_.back().get(), time);
  }

  /// One value per time.
  void column(const std::string& name, const Description& d, const std::vector<double>& values) {
    write_described(writer_.h5, group_.get(), name, writer_.string_type.get(),
                    std::vector<hsize_t>{samples_}, std::span<const Dataset>(scales_).first(1),
                    d.units, d.long_name, values, true, d.description);
  }

  /// `width` values per time (row-major), along the index scale `columns` (labelled
  /// `columns_long_name`), which it writes before the dataset.
  void columns(const std::string& name, const Description& d, const std::vector<double>& values,
               const std::string& columns, hsize_t width, const std::string& columns_long_name) {
    scales_.push_back(create_index_scale(writer_.h5, group_.get(), columns, width));
    describe(writer_.h5, scales_.back().get(), "1", columns_long_name);
    write_described(writer_.h5, group_.get(), name, writer_.string_type.get(),
                    std::vector<hsize_t>{samples_, width}, scales_, d.units, d.long_name, values,
                    true, d.description);
    scales_.resize(1);
  }

 private:
  Impl& writer_;
  Group group_;
  hsize_t samples_;
  std::vector<Dataset> scales_;  ///< time, then a dataset's columns while it is written
};

}  // namespace oddsweep
