// The writer's state, shared by the files that write a results file's parts (writer.cpp:
// rows, series, provenance, commit; threshold_group.cpp; calibration_group.cpp).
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
  void write_lyapunov(const LyapunovTable& table);  ///< lyapunov_group.cpp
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

}  // namespace oddsweep
