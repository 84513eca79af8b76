// The HDF5 results file. Layout (readable by h5py, and by xarray with engine="h5netcdf"):
//
//   /                     attrs: study, model, description, study_sha256, study_text,
//                                engine_version, git_commit, hdf5_version, sundials_version,
//                                combine; one attribute per fixed model parameter (its value,
//                                with units in <name>_units)
//   /<axis>               coordinate dataset per swept axis, an HDF5 dimension scale named
//                         exactly as the axis (zip sweeps: dimension "job", axes as
//                         coordinates along it)
//   /<observable>         float64, shaped by the sweep, NaN fill; attrs units, long_name;
//                         dimension scales attached
//   /status               int32 per job, attrs flag_values, flag_meanings; /message: string
//                         per job ("" when ok)
//   /solver_steps         int64 per job (SUNDIALS steps), for cost maps
//   /threshold            group when requested (see write_threshold)
//   /series/job_<index>/  recorded series of selected jobs: time + one dataset per series
//   /provenance           things that change every run: host, start/end time, threads, user
//
// so that `h5diff --exclude-path /provenance a.h5 b.h5` compares two runs. The file is
// written to OUT.h5.partial and renamed into place by commit(): a reader never sees half a
// file; an uncommitted writer removes its partial file.
#pragma once

#include "integrate.hpp"
#include "plan.hpp"
#include "registry.hpp"
#include "search.hpp"
#include "study.hpp"

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace oddsweep {

/// One finished job: the unit the store (and later journals, MPI messages, shard merges)
/// moves around.
struct JobResult {
  std::uint64_t index = 0;
  JobStatus status = JobStatus::not_run;
  std::string message;
  std::vector<double> observables;   ///< the study's stored observables, in study order
  long solver_steps = 0;
  std::vector<double> series;        ///< only for recorded jobs (RunResult::series)
  std::vector<double> series_times;
};

/// Things that change every run, kept apart from the results.
struct RunProvenance {
  std::string host;
  std::string user;
  std::string started;   ///< ISO 8601 UTC
  std::string finished;  ///< ISO 8601 UTC
  int threads = 1;
  std::string command_line;
};

class ResultWriter {
 public:
  /// Creates `path`.partial with the full layout (every observable NaN, status not_run).
  /// Throws StoreError naming the file when it cannot be created.
  ResultWriter(const std::string& path, const Study& study, const ModelInfo& model,
               const Plan& plan);
  ~ResultWriter();  ///< removes the partial file if commit() was not reached
  ResultWriter(const ResultWriter&) = delete;
  ResultWriter& operator=(const ResultWriter&) = delete;

  /// Writes a batch of results (any indices, any order). Call from one thread only.
  void write(std::span<const JobResult> results);
  void write_threshold(const ThresholdResult& threshold);
  void write_provenance(const RunProvenance& provenance);
  /// Closes, fsyncs and renames the partial file to `path`.
  void commit();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Human-readable summary of a results file for `oddsweep info`: study, model, axes,
/// observables, status counts, threshold. Throws StoreError.
std::string summarize_results(const std::string& path);

/// Version strings of the linked libraries, e.g. "1.10.8".
std::string hdf5_version();

}  // namespace oddsweep
