// The HDF5 results file (layout in store.hpp), written with the HDF5 C API.
//
// A sweep of N jobs fills per-job datasets whose shape is Plan::shape(): the axis lengths
// (n_1, ..., n_k) of a product sweep, or {N} along a dimension `job` for zip sweeps and
// studies without axes. Job j sits at the row-major position of its axis indices,
//
//     j = ((i_1 n_2 + i_2) n_3 + i_3) ... n_k + i_k,
//
// so a run of consecutive job indices [a, b) is a contiguous range of that row-major order.
// Such a range is not one rectangle in k dimensions, but it is a union of at most 2k - 1
// rectangles (a partial leading row, whole rows, a partial trailing row, recursively), and
// HDF5 visits the elements of a union of hyperslabs in row-major order. A batch of any other
// indices (a shard's, every n-th job) is selected by its elements' coordinates, in increasing
// order. A batch therefore costs one H5Dwrite per dataset, with a memory buffer the size of
// the batch: memory never grows with the number of jobs, and HDF5's cost per call (the
// selection, a 1 MiB type-conversion buffer it zeroes for every write of strings) is paid
// once a batch, not once a job.
//
// Storage: every per-job dataset is chunked along the job order (a chunk holds up to
// kChunkElements consecutive jobs: the trailing axes whole, the leading ones cut), shuffled
// and deflated, with a fill value (NaN, status not_run = -1), so a 10^6-job file of untouched
// or smooth data takes little space and an interrupted sweep reads as "not run".
//
// xarray (engine="h5netcdf") names a dimension after the basename of the dimension-scale
// dataset attached to it (attribute DIMENSION_LIST), so each axis of a product sweep is a
// dataset named exactly as the axis, made a scale with H5DSset_scale and attached to every
// per-job dataset; for zip sweeps the scale is `job` (0..N-1) and the axes are 1-D datasets
// along it, listed in each per-job dataset's CF attribute `coordinates` so that xarray makes
// them coordinates. A dataset with an axis but no scale would come out as phony_dim_*.
//
// Atomicity: everything goes to PATH.partial; commit() closes every object, closes the file,
// fsyncs it, renames it to PATH and fsyncs the directory, so PATH is either absent, the
// previous file, or complete. ResultWriter::write() takes whole JobResults and nothing else
// touches the per-job datasets: a journal of JobResults replayed through write() is all that
// crash-safe resume needs.
//
// Determinism: object modification times are not recorded (H5Pset_obj_track_times), every
// value comes from the study or the results, and what changes between runs lives in
// /provenance, so `h5diff --exclude-path /provenance a.h5 b.h5` finds two runs of a study
// identical.
#include "writer_impl.hpp"

#include "calibrate.hpp"
#include "integrator_names.hpp"
#include "search.hpp"
#include "git_commit.hpp"  // generated at build time (cmake/git_commit.cmake)

#include <fcntl.h>
#include <hdf5.h>
#include <hdf5_hl.h>
#include <sundials/sundials_config.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <limits>
#include <memory>
#include <numeric>
#include <span>
#include <string>
#include <vector>

namespace oddsweep {

namespace {

void write_study_attributes(const Hdf5Calls& h5, hid_t root, const Study& study,
                            const ModelInfo& model, const Plan& plan) {
  attribute_text(h5, root, "study", study.name);
  attribute_text(h5, root, "model", study.model);
  attribute_text(h5, root, "description", study.description);
  attribute_text(h5, root, "study_sha256", study.sha256);
  attribute_text(h5, root, "study_text", study.text);
  attribute_text(h5, root, "engine_version", ODDSWEEP_VERSION);
  attribute_text(h5, root, "git_commit", ODDSWEEP_GIT_COMMIT);
  attribute_text(h5, root, "hdf5_version", hdf5_version());
  attribute_text(h5, root, "sundials_version", SUNDIALS_VERSION);
  attribute_text(h5, root, "combine", plan.combine() == Combine::zip ? "zip" : "product");
  attribute_text(h5, root, "axes", axis_names(plan.axes()));
  attribute_text(h5, root, "observables", join(study.observables));
  attribute_number(h5, root, "job_count", static_cast<std::int64_t>(plan.grid_job_count()));

  const IntegratorSettings& s = study.integrator;
  attribute_text(h5, root, "method", method_name(s.method));
  attribute_text(h5, root, "linear_solver", linear_solver_name(s.linear_solver));
  attribute_number(h5, root, "rtol", s.rtol);
  attribute_number(h5, root, "atol", s.atol);
  attribute_number(h5, root, "t_end", s.t_end);
  attribute_number<std::int64_t>(h5, root, "max_steps", s.max_steps);
  attribute_number(h5, root, "sample_dt", s.sample_dt);
  attribute_number(h5, root, "record_dt", s.record_dt);

  // Every model parameter that takes one value for the whole study: the study's fixed value
  // or the model's default. Swept and derived ones vary by job and are described by the
  // axes and the `derived:` expressions.
  const auto is_named = [](const auto& list, const std::string& name) {
    return std::any_of(list.begin(), list.end(), [&](const auto& e) { return e.name == name; });
  };
  for (const auto& spec : model.parameters) {
    if (is_named(plan.axes(), spec.name) || is_named(study.derived, spec.name)) continue;
    if (study.sample && is_named(study.sample->inputs, spec.name)) continue;
    double value = spec.default_value;
    for (const auto& [name, fixed] : study.parameters) {
      if (name == spec.name) value = fixed;
    }
    attribute_number(h5, root, spec.name, value);
    attribute_text(h5, root, spec.name + "_units", spec.unit);
  }
  const Descriptions descriptions = study_descriptions(study, model);
  for (const auto& [name, value] : study.constants) {
    attribute_number(h5, root, "constant:" + name, value);
    attribute_text(h5, root, "constant:" + name + "_units",
                   symbol_description(descriptions, name).units);
  }
  for (const auto& derived : study.derived) {
    attribute_text(h5, root, "derived:" + derived.name, derived.expression);
  }
}

}  // namespace

ResultWriter::Impl::Impl(const std::string& out, const Study& study, const ModelInfo& model,
                         const Plan& plan, const Shard& shard_of,
                         std::vector<std::string> virtual_shard_files)
    : path(out),
      job_points(plan),
      partial(out + ".partial"),
      h5(partial.path(),
         "check that the directory exists and is writable and that the disk has room"),
      descriptions(study_descriptions(study, model)),
      resolver(study, model),
      axes(plan.axes()),
      job_count(plan.grid_job_count()),
      shard(shard_of),
      observable_count(study.observables.size()),
      virtual_shards(std::move(virtual_shard_files)) {
  if (shard.count > 1) {
    shape.push_back(shard.size(job_count));
    chunk_elements = shard_chunk_elements(shard.count);
  } else {
    for (std::size_t n : plan.shape()) shape.push_back(n);
  }
  for (const auto& spec : model.parameters) parameter_names.push_back(spec.name);
  for (const auto& d : study.derived) {
    derived.push_back(static_cast<std::size_t>(model.parameter_index(d.name)));
  }
  if (shard.count == 1 && element_count(shape) != job_count) {
    h5.reject("the plan's shape does not hold its " + std::to_string(job_count) + " jobs",
              "this is a bug in the plan");
  }
  PropertyList access{h5.id(H5Pcreate(H5P_FILE_ACCESS), "create a file access list")};
  // Closing the file fails while an object is still open instead of silently keeping it
  // open: commit() must never rename a file HDF5 has not finished.
  h5.ok(H5Pset_fclose_degree(access.get(), H5F_CLOSE_SEMI), "set the file close degree");
  partial.prepare(h5);
  file = File{h5.id(H5Fcreate(partial.path().c_str(), H5F_ACC_EXCL, H5P_DEFAULT, access.get()),
                    "create the file")};
  string_type = utf8_string_type(h5);
  const hid_t root = file.get();
  write_study_attributes(h5, root, study, model, plan);
  if (!virtual_shards.empty()) {
    attribute_number<std::int64_t>(h5, root, "virtual_shards",
                                   static_cast<std::int64_t>(virtual_shards.size()));
  }

  // Coordinates: the dimension scales every per-job dataset is attached to.
  std::vector<Dataset> scales;
  std::string coordinates;  // zip sweeps, shards: the axes along `job`; a sample's inputs
  if (shard.count > 1) {
    write_shard_coordinates(plan, scales, coordinates);
  } else if (plan.combine() == Combine::product && !plan.axes().empty()) {
    for (const auto& axis : plan.axes()) {
      scales.push_back(create_scale(h5, root, axis.name, axis.values, false));
      describe(h5, scales.back().get(), symbol_description(descriptions, axis.name));
    }
  } else if (!(plan.axes().empty() && plan.sample())) {
    scales.push_back(create_index_scale(h5, root, "job", plan.grid_point_count()));
    describe(h5, scales.back().get(), "1", "job index");
    for (const auto& axis : plan.axes()) {
      const std::array<hsize_t, 1> dims{axis.values.size()};
      Dataset values = create_dataset(h5, root, axis.name, H5T_IEEE_F64LE, dims, true);
      write_all(h5, values, H5T_NATIVE_DOUBLE, axis.values.data(), axis.name);
      describe(h5, values.get(), symbol_description(descriptions, axis.name));
      attach(h5, values, scales.front(), 0, axis.name);
    }
    coordinates = axis_names(plan.axes());
  }
  if (plan.sample()) write_sample_coordinates(study, plan, scales, coordinates);
  // Derived parameters vary by job: coordinates over the same dimensions (CF `coordinates`).
  for (const auto& d : study.derived) coordinates += (coordinates.empty() ? "" : " ") + d.name;
  const auto create_per_job = [&](const std::string& name, hid_t type, Fill fill,
                                  const Description& description) {
    Dataset dataset = create_rows(name, type, fill);
    describe(h5, dataset.get(), description);
    if (!coordinates.empty()) attribute_text(h5, dataset.get(), "coordinates", coordinates);
    for (std::size_t d = 0; d < scales.size(); ++d) {
      attach(h5, dataset, scales[d], static_cast<unsigned>(d), name);
    }
    return dataset;
  };

  const double nan = std::numeric_limits<double>::quiet_NaN();
  // A derived parameter is written with its job's row, as the observables are: an unwritten
  // job costs no space (NaN, the fill value, until it runs).
  for (const auto& d : study.derived) {
    Dataset dataset = create_rows(d.name, H5T_IEEE_F64LE, {H5T_NATIVE_DOUBLE, &nan});
    Description description = symbol_description(descriptions, d.name);
    description.description += " (derived: " + d.name + " = " + d.expression + ")";
    describe(h5, dataset.get(), description);
    attribute_number(h5, dataset.get(), "_FillValue", nan);
    for (std::size_t k = 0; k < scales.size(); ++k) {
      attach(h5, dataset, scales[k], static_cast<unsigned>(k), d.name);
    }
    derived_values.push_back(std::move(dataset));
  }
  for (const auto& name : study.observables) {
    const int index = model.observable_index(name);
    if (index < 0) {
      h5.reject("model '" + model.name + "' has no observable '" + name + "'",
                "see `oddsweep models`");
    }
    const QuantitySpec& spec = model.observables[static_cast<std::size_t>(index)];
    observables.push_back(create_per_job(name, H5T_IEEE_F64LE, {H5T_NATIVE_DOUBLE, &nan},
                                         {spec.unit, label_of(spec), spec.doc}));
    // netCDF readers learn the fill value from this attribute (xarray masks it).
    attribute_number(h5, observables.back().get(), "_FillValue", nan);
  }

  // Status codes are flags, not measurements: no _FillValue attribute, so that xarray keeps
  // them as integers (not_run is a flag value of its own).
  const std::int32_t not_run = static_cast<std::int32_t>(JobStatus::not_run);
  status =
      create_per_job("status", H5T_STD_I32LE, {H5T_NATIVE_INT32, &not_run}, {"1", "job status"});
  describe_status_flags(h5, status.get());
  message = create_per_job("message", string_type.get(), {},
                           {"1", "failure message", "why the job failed (empty when ok)"});
  const std::int64_t no_steps = 0;
  solver_steps = create_per_job("solver_steps", H5T_STD_I64LE, {H5T_NATIVE_INT64, &no_steps},
                                {"1", "internal integrator steps of the job"});

  // The settings a job ran with: the study's (root attributes rtol, atol, max_steps), or
  // those of a `--retry-failed` that recomputed it (RowSettings).
  const double no_tolerance = 0.0;
  rtol = create_per_job("rtol", H5T_IEEE_F64LE, {H5T_NATIVE_DOUBLE, &no_tolerance},
                        {"1", "relative tolerance of the job",
                         "relative tolerance the job ran with (0 when not run)"});
  atol = create_per_job("atol", H5T_IEEE_F64LE, {H5T_NATIVE_DOUBLE, &no_tolerance},
                        {"1", "absolute tolerance of the job",
                         "absolute tolerance the job ran with (0 when not run)"});
  max_steps = create_per_job(
      "max_steps", H5T_STD_I64LE, {H5T_NATIVE_INT64, &no_steps},
      {"1", "step budget of the job", "step budget the job ran with (0 when not run)"});

  const std::uint32_t no_checksum = 0;
  row_checksums = create_per_job(
      "row_checksum", H5T_STD_U32LE, {H5T_NATIVE_UINT32, &no_checksum},
      {"1", "checksum of the job's row", "CRC-32 of the job's row (checked by merge and retry)"});

  series_layout = recorded_series_of(study, model);
  recorded_series = series_layout.columns;
  series_row_width = series_layout.row_width;
  if (study.record && !study.record->jobs.empty()) {
    if (recorded_series.size() != series_layout.selected) {
      h5.reject("record.series names a series model '" + model.name + "' does not have",
                "see `oddsweep models`");
    }
    recorded_jobs = study.record->jobs;
    std::sort(recorded_jobs.begin(), recorded_jobs.end());
    if (recorded_jobs.back() >= job_count) {
      h5.reject("record.jobs names job " + std::to_string(recorded_jobs.back()) +
                    " of a sweep of " + std::to_string(job_count) + " jobs",
                "record jobs 0.." + std::to_string(job_count - 1));
    }
    series_group = create_group(h5, root, "series");
    std::vector<std::int64_t> jobs(recorded_jobs.begin(), recorded_jobs.end());
    attribute_array<std::int64_t>(h5, series_group.get(), "jobs", jobs);
    std::vector<std::string> names;
    for (const auto& s : recorded_series) names.push_back(s.spec.name);
    attribute_text(h5, series_group.get(), "series", join(names));
  }
}

void ResultWriter::Impl::write_shard_coordinates(const Plan& plan, std::vector<Dataset>& scales,
                                                 std::string& coordinates) {
  const hid_t root = file.get();
  attribute_number<std::int64_t>(h5, root, "shard_index", shard.index);
  attribute_number<std::int64_t>(h5, root, "shard_count", shard.count);
  scales.push_back(
      create_index_scale(h5, root, "job", shape.front(), shard.index, shard.count, chunk_elements));
  describe(h5, scales.front().get(),
           {"1", "job index in the study",
            "the study's job in this row of the shard: shard_index + row * shard_count"});
  std::vector<RowCoordinate> axes_along;
  for (const auto& axis : plan.axes()) {
    axes_along.push_back({axis.name, H5T_IEEE_F64LE, symbol_description(descriptions, axis.name)});
  }
  write_row_coordinates(axes_along, scales.front(),
                        [&](std::uint64_t job, std::span<double> values) {
                          // A sampling study's point goes on with the draw's inputs.
                          const std::vector<double> point = plan.axis_values(job);
                          std::copy_n(point.begin(), values.size(), values.begin());
                        });
  coordinates = axis_names(plan.axes());
}

std::vector<Dataset> ResultWriter::Impl::write_row_coordinates(
    const std::vector<RowCoordinate>& columns, const Dataset& job_scale,
    const std::function<void(std::uint64_t, std::span<double>)>& values_at) {
  const hid_t root = file.get();
  const hsize_t rows = shape.front();
  std::vector<Dataset> datasets;
  for (const RowCoordinate& column : columns) {
    datasets.push_back(
        create_dataset(h5, root, column.name, column.file_type, shape, true, {}, chunk_elements));
    describe(h5, datasets.back().get(), column.description);
    attach(h5, datasets.back(), job_scale, 0, column.name);
  }
  std::vector<double> row(columns.size());
  std::vector<std::vector<double>> block(columns.size());
  for (hsize_t first = 0; first < rows; first += kChunkElements) {
    const hsize_t n = std::min(kChunkElements, rows - first);
    for (auto& b : block) b.resize(n);
    for (hsize_t k = 0; k < n; ++k) {
      values_at(shard.job(first + k), row);
      for (std::size_t c = 0; c < columns.size(); ++c) block[c][k] = row[c];
    }
    const Selection selection = select_row_major_range(h5, shape, first, n);
    for (std::size_t c = 0; c < columns.size(); ++c) {
      h5.ok(H5Dwrite(datasets[c].get(), H5T_NATIVE_DOUBLE, selection.memory.get(),
                     selection.file.get(), H5P_DEFAULT, block[c].data()),
            "write dataset '" + columns[c].name + "'");
    }
  }
  return datasets;
}

Dataset ResultWriter::Impl::create_rows(const std::string& name, hid_t type, Fill fill) {
  if (!virtual_shards.empty()) {
    return create_virtual_dataset(h5, file.get(), name, type, shape, fill, virtual_shards);
  }
  return create_dataset(h5, file.get(), name, type, shape, true, fill, chunk_elements);
}

std::vector<double> ResultWriter::Impl::parameters_at(std::span<const double> point) {
  try {
    return resolver.resolve(point);
  } catch (const Error&) {
    return std::vector<double>(parameter_names.size(), std::numeric_limits<double>::quiet_NaN());
  }
}

herr_t ResultWriter::Impl::close_all() {
  series_group.close();
  observables.clear();
  derived_values.clear();
  status.close();
  message.close();
  solver_steps.close();
  row_checksums.close();
  rtol.close();
  atol.close();
  max_steps.close();
  string_type.close();
  return file.close();
}

void ResultWriter::Impl::check_open(const char* what) const {
  if (committed) {
    h5.reject(std::string("cannot ") + what + " after commit()", "this is a bug in the caller");
  }
}

void ResultWriter::Impl::check_first_write(const std::string& name) const {
  check_open(("write the " + name).c_str());
  if (H5Lexists(file.get(), name.c_str(), H5P_DEFAULT) > 0) {
    h5.reject("the " + name + " is written twice", "this is a bug in the caller");
  }
}

bool ResultWriter::Impl::recorded(std::uint64_t job) const {
  return std::binary_search(recorded_jobs.begin(), recorded_jobs.end(), job);
}

void ResultWriter::Impl::check(const JobResult& r) const {
  const std::string job = "job " + std::to_string(r.index);
  if (r.index >= job_count) {
    h5.reject(job + " is outside the sweep of " + std::to_string(job_count) + " jobs",
              "this is a bug in the scheduler");
  }
  if (!shard.selects(r.index)) {
    h5.reject(job + " is not one of shard " + std::to_string(shard.index) + "/" +
                  std::to_string(shard.count) + "'s",
              "this is a bug in the scheduler");
  }
  if (r.observables.size() != observable_count) {
    h5.reject(job + " has " + std::to_string(r.observables.size()) +
                  " observables, the study stores " + std::to_string(observable_count),
              "this is a bug in the scheduler");
  }
  const bool has_series = !r.series.empty() || !r.series_times.empty();
  if (has_series && !recorded(r.index)) {
    h5.reject(job + " carries a series but is not in record.jobs",
              "this is a bug in the scheduler");
  }
  if (recorded(r.index) && r.series.size() != r.series_times.size() * series_row_width) {
    h5.reject(job + " has " + std::to_string(r.series.size()) + " series values for " +
                  std::to_string(r.series_times.size()) + " samples of " +
                  std::to_string(series_row_width) + " columns",
              "this is a bug in the integrator");
  }
}

void ResultWriter::Impl::write(std::span<const JobResult> results) {
  check_open("write results");
  for (const auto& r : results) check(r);  // before writing anything: a bad batch writes none
  std::vector<std::size_t> order(results.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  const auto by_index = [&](std::size_t a, std::size_t b) {
    return results[a].index < results[b].index;
  };
  // A merge's block comes in job order: no sort (2% of a merge's time, measured).
  if (!std::is_sorted(order.begin(), order.end(), by_index)) {
    std::sort(order.begin(), order.end(), by_index);
  }
  for (std::size_t k = 1; k < order.size(); ++k) {
    if (results[order[k]].index == results[order[k - 1]].index) {
      h5.reject("job " + std::to_string(results[order[k]].index) + " appears twice in a batch",
                "this is a bug in the scheduler");
    }
  }
  if (!order.empty() && virtual_shards.empty()) write_rows(results, order);
  for (const auto& r : results) {
    if (recorded(r.index)) write_series(r);
  }
}

void ResultWriter::Impl::write_rows(std::span<const JobResult> results,
                                    std::span<const std::size_t> rows) {
  const std::size_t count = rows.size();
  std::vector<hsize_t> indices(count);
  std::vector<std::uint64_t> jobs(count);
  for (std::size_t i = 0; i < count; ++i) {
    jobs[i] = results[rows[i]].index;
    indices[i] = position(jobs[i]);
  }
  std::vector<double> values(count * observable_count);
  std::vector<std::int32_t> codes(count);
  std::vector<std::int64_t> steps(count);
  std::vector<std::uint32_t> checksums(count);
  std::vector<double> rtols(count);
  std::vector<double> atols(count);
  std::vector<std::int64_t> budgets(count);
  // Empty messages are written as null strings: HDF5 1.10 stores "" as a global-heap object
  // (18 bytes a job, measured), a null string as nothing.
  std::vector<const char*> texts(count);
  for (std::size_t i = 0; i < count; ++i) {
    const JobResult& r = results[rows[i]];
    for (std::size_t k = 0; k < observable_count; ++k) values[k * count + i] = r.observables[k];
    codes[i] = static_cast<std::int32_t>(r.status);
    steps[i] = r.solver_steps;
    rtols[i] = r.settings.rtol;
    atols[i] = r.settings.atol;
    budgets[i] = r.settings.max_steps;
    checksums[i] = row_checksum(r, job_points.axis_values(r.index), series_layout);
    texts[i] = r.message.empty() ? nullptr : r.message.c_str();
  }
  const RowColumns columns{values.data(), codes.data(),   steps.data(),     rtols.data(),
                           atols.data(),  budgets.data(), checksums.data(), texts.data()};
  put_columns(select_row_major_elements(h5, shape, indices), jobs, columns);
}

void ResultWriter::Impl::put_columns(const Selection& selection,
                                     std::span<const std::uint64_t> jobs,
                                     const RowColumns& columns) {
  const std::size_t count = jobs.size();
  const std::string what = std::to_string(count) + " jobs from job " +
                           std::to_string(jobs.front()) + " to " + std::to_string(jobs.back());
  const auto put = [&](const Dataset& dataset, hid_t type, const void* data, const char* name) {
    h5.ok(H5Dwrite(dataset.get(), type, selection.memory.get(), selection.file.get(), H5P_DEFAULT,
                   data),
          std::string("write ") + name + " of " + what);
  };
  for (std::size_t k = 0; k < observable_count; ++k) {
    put(observables[k], H5T_NATIVE_DOUBLE, columns.observables + k * count, "an observable");
  }
  if (!derived.empty()) {
    std::vector<double> values(count * derived.size());
    for (std::size_t i = 0; i < count; ++i) {
      const std::vector<double> parameters = parameters_at(job_points.axis_values(jobs[i]));
      for (std::size_t k = 0; k < derived.size(); ++k) {
        values[k * count + i] = parameters[derived[k]];
      }
    }
    for (std::size_t k = 0; k < derived.size(); ++k) {
      put(derived_values[k], H5T_NATIVE_DOUBLE, values.data() + k * count, "a derived parameter");
    }
  }
  put(status, H5T_NATIVE_INT32, columns.status, "status");
  put(solver_steps, H5T_NATIVE_INT64, columns.solver_steps, "solver_steps");
  put(row_checksums, H5T_NATIVE_UINT32, columns.checksums, "row_checksum");
  put(rtol, H5T_NATIVE_DOUBLE, columns.rtol, "rtol");
  put(atol, H5T_NATIVE_DOUBLE, columns.atol, "atol");
  put(max_steps, H5T_NATIVE_INT64, columns.max_steps, "max_steps");
  put(message, string_type.get(), columns.messages, "message");
}

void ResultWriter::Impl::write(const RowBlock& block) {
  check_open("write results");
  const std::string jobs_text =
      "jobs " + std::to_string(block.first) + ".." + std::to_string(block.first + block.size);
  if (shard.count > 1 || block.size == 0 || block.first + block.size > job_count ||
      block.observable_count != observable_count ||
      block.observables.size() != block.size * observable_count) {
    h5.reject("a block of " + jobs_text + " does not fit this file", "this is a bug in the merge");
  }
  for (std::size_t slot = 0; slot < block.size; ++slot) {
    if (!block.filled(slot)) {
      h5.reject("job " + std::to_string(block.first + slot) + " of a block has no row",
                "this is a bug in the merge");
    }
  }
  for (const JobResult& r : block.recorded) check(r);
  // The recorded jobs of the block, each with its series where the block holds one.
  std::vector<JobResult> series_rows;
  const auto from = std::lower_bound(recorded_jobs.begin(), recorded_jobs.end(), block.first);
  for (auto job = from; job != recorded_jobs.end() && *job < block.first + block.size; ++job) {
    const auto kept = std::find_if(block.recorded.begin(), block.recorded.end(),
                                   [&](const JobResult& r) { return r.index == *job; });
    JobResult row = kept != block.recorded.end() ? *kept : JobResult{};
    row.index = *job;
    series_rows.push_back(std::move(row));
  }
  std::vector<const char*> texts(block.size, nullptr);
  for (const auto& [slot, text] : block.messages) texts[slot] = text.c_str();
  std::vector<std::uint32_t> checksums(block.size);
  std::vector<double> observed(observable_count);
  auto series_row = series_rows.begin();
  for (std::size_t slot = 0; slot < block.size; ++slot) {
    const std::uint64_t job = block.first + slot;
    for (std::size_t k = 0; k < observable_count; ++k) {
      observed[k] = block.observables[k * block.size + slot];
    }
    RowFields row{job,
                  block.status[slot],
                  block.solver_steps[slot],
                  {block.rtol[slot], block.atol[slot], block.max_steps[slot]},
                  texts[slot] ? texts[slot] : "",
                  observed,
                  {},
                  {}};
    if (series_row != series_rows.end() && series_row->index == job) {
      row.series_times = series_row->series_times;
      row.series = series_row->series;
      ++series_row;
    }
    checksums[slot] = row_checksum(row, job_points.axis_values(job), series_layout);
  }
  std::vector<std::uint64_t> jobs(block.size);
  std::iota(jobs.begin(), jobs.end(), block.first);
  const RowColumns columns{block.observables.data(), block.status.data(), block.solver_steps.data(),
                           block.rtol.data(),        block.atol.data(),   block.max_steps.data(),
                           checksums.data(),         texts.data()};
  put_columns(select_row_major_range(h5, shape, block.first, block.size), jobs, columns);
  for (const JobResult& r : series_rows) write_series(r);
}

void ResultWriter::Impl::write_series(const JobResult& r) {
  const std::string name = "job_" + std::to_string(r.index);
  const hsize_t samples = r.series_times.size();
  if (H5Lexists(series_group.get(), name.c_str(), H5P_DEFAULT) > 0) {  // a job written again
    h5.ok(H5Ldelete(series_group.get(), name.c_str(), H5P_DEFAULT), "replace series/" + name);
  }
  const Group group = create_group(h5, series_group.get(), name);
  // The job's parameters, so that a series read alone says what it is a series of.
  const std::vector<double> point = job_points.axis_values(r.index);
  const std::vector<double> values = parameters_at(point);
  for (std::size_t k = 0; k < parameter_names.size(); ++k) {
    attribute_number(h5, group.get(), parameter_names[k], values[k]);
  }
  for (std::size_t k = 0; k < axes.size(); ++k) {
    const auto& axis = axes[k].name;
    if (std::find(parameter_names.begin(), parameter_names.end(), axis) == parameter_names.end()) {
      attribute_number(h5, group.get(), axis, point[k]);  // a pseudo axis
    }
  }
  attribute_number<std::int64_t>(h5, group.get(), "job", static_cast<std::int64_t>(r.index));
  const Dataset time = create_scale(h5, group.get(), "time", r.series_times, /*compress=*/true);
  describe(h5, time.get(), "s", "time");

  // The concatenated series as a samples x row_width array; each dataset takes its columns.
  const std::array<hsize_t, 2> row_dims{samples, series_row_width};
  for (const auto& columns : recorded_series) {
    const QuantitySpec& spec = columns.spec;
    std::vector<hsize_t> dims{samples};
    if (spec.width > 1) dims.push_back(spec.width);
    const Dataset dataset = create_dataset(h5, group.get(), spec.name, H5T_IEEE_F64LE, dims, true);
    describe(h5, dataset.get(), {spec.unit, label_of(spec), spec.doc});
    attach(h5, dataset, time, 0, spec.name);
    if (spec.width > 1) {
      const std::string column_name = spec.name + "_column";
      const Dataset column = spec.columns.empty()
                                 ? create_index_scale(h5, group.get(), column_name, spec.width)
                                 : create_name_scale(h5, group.get(), column_name, spec.columns);
      describe(h5, column.get(), "1", "column of " + spec.name);
      attach(h5, dataset, column, 1, spec.name);
    }
    if (samples == 0) continue;
    const Dataspace memory_space = simple_space(h5, row_dims);
    const std::array<hsize_t, 2> start{0, columns.offset};
    const std::array<hsize_t, 2> count{samples, spec.width};
    h5.ok(H5Sselect_hyperslab(memory_space.get(), H5S_SELECT_SET, start.data(), nullptr,
                              count.data(), nullptr),
          "select the columns of series '" + spec.name + "'");
    h5.ok(H5Dwrite(dataset.get(), H5T_NATIVE_DOUBLE, memory_space.get(), H5S_ALL, H5P_DEFAULT,
                   r.series.data()),
          "write series/" + name + "/" + spec.name);
  }
}

void ResultWriter::Impl::write_provenance(const RunProvenance& provenance) {
  check_open("write the provenance");
  Group group;
  if (H5Lexists(file.get(), "provenance", H5P_DEFAULT) > 0) {
    group = Group{h5.id(H5Gopen2(file.get(), "provenance", H5P_DEFAULT), "open /provenance")};
  } else {
    group = create_group(h5, file.get(), "provenance");
  }
  const hid_t g = group.get();
  for (const char* name : {"host", "user", "started", "finished", "threads", "ranks",
                           "command_line", "history", "study_text_sha256"}) {
    if (H5Aexists(g, name) > 0) h5.ok(H5Adelete(g, name), std::string("replace ") + name);
  }
  attribute_text(h5, g, "host", provenance.host);
  attribute_text(h5, g, "user", provenance.user);
  attribute_text(h5, g, "started", provenance.started);
  attribute_text(h5, g, "finished", provenance.finished);
  attribute_number<std::int64_t>(h5, g, "threads", provenance.threads);
  attribute_number<std::int64_t>(h5, g, "ranks", provenance.ranks);
  attribute_text(h5, g, "command_line", provenance.command_line);
  attribute_text(h5, g, "history", provenance.history);
  attribute_text(h5, g, "study_text_sha256", provenance.study_text_sha256);
}

void ResultWriter::Impl::copy_group(const OpenedResults& from, const std::string& source,
                                    const std::string& group) {
  // The group's dimension scales are referenced from inside it: expanding the references
  // copies them once and points the copies at the copies.
  const PropertyList options{h5.id(H5Pcreate(H5P_OBJECT_COPY), "copy options")};
  h5.ok(H5Pset_copy_object(options.get(), H5O_COPY_EXPAND_REFERENCE_FLAG), "copy options");
  h5.ok(H5Ocopy(from.file.get(), group.c_str(), file.get(), group.c_str(), options.get(),
                H5P_DEFAULT),
        "copy /" + group + " from " + source);
  // HDF5 copies the references inside the dimension-scale attributes as they are (it does
  // not rewrite references held in variable-length attributes), so they point nowhere in
  // this file: drop them and attach the copied scales as the source attaches its own.
  const Group source_group{
      h5.id(H5Gopen2(from.file.get(), group.c_str(), H5P_DEFAULT), "open the source's /" + group)};
  const Group copy_group{h5.id(H5Gopen2(file.get(), group.c_str(), H5P_DEFAULT), "open /" + group)};
  std::vector<std::string> links;
  const auto collect = [](hid_t, const char* link, const H5L_info_t*, void* out) -> herr_t {
    static_cast<std::vector<std::string>*>(out)->emplace_back(link);
    return 0;
  };
  h5.ok(H5Lvisit(source_group.get(), H5_INDEX_NAME, H5_ITER_INC, collect, &links),
        "list /" + group);
  std::vector<std::string> datasets;
  for (const auto& link : links) {
    if (H5Oexists_by_name(source_group.get(), link.c_str(), H5P_DEFAULT) <= 0) continue;
    const hid_t object = H5Oopen(source_group.get(), link.c_str(), H5P_DEFAULT);
    const bool dataset = object >= 0 && H5Iget_type(object) == H5I_DATASET;
    if (object >= 0) H5Oclose(object);
    if (dataset) datasets.push_back(link);
  }
  for (const auto& name : datasets) {
    const Dataset copy{
        h5.id(H5Dopen2(copy_group.get(), name.c_str(), H5P_DEFAULT), "open " + name)};
    for (const char* attribute : {"DIMENSION_LIST", "REFERENCE_LIST"}) {
      if (H5Aexists(copy.get(), attribute) > 0) {
        h5.ok(H5Adelete(copy.get(), attribute), "drop the copied " + std::string(attribute));
      }
    }
  }
  // Each source scale's REFERENCE_LIST names its datasets in the order they were attached:
  // the copies are attached in that order, so the two files agree attribute for attribute.
  struct Reference {
    hobj_ref_t dataset;
    int dim;
  };
  const Datatype reference_type{h5.id(H5Tcreate(H5T_COMPOUND, sizeof(Reference)), "a type")};
  h5.ok(H5Tinsert(reference_type.get(), "dataset", HOFFSET(Reference, dataset), H5T_STD_REF_OBJ),
        "a type");
  h5.ok(H5Tinsert(reference_type.get(), "dimension", HOFFSET(Reference, dim), H5T_NATIVE_INT),
        "a type");
  for (const auto& name : datasets) {
    const Dataset scale{h5.id(H5Dopen2(source_group.get(), name.c_str(), H5P_DEFAULT),
                              "open the source's " + name)};
    if (H5DSis_scale(scale.get()) <= 0 || H5Aexists(scale.get(), "REFERENCE_LIST") <= 0) continue;
    const Attribute list{h5.id(H5Aopen(scale.get(), "REFERENCE_LIST", H5P_DEFAULT),
                               "open the references of " + name)};
    const Dataspace space{h5.id(H5Aget_space(list.get()), "read the references of " + name)};
    std::vector<Reference> references(
        static_cast<std::size_t>(H5Sget_simple_extent_npoints(space.get())));
    h5.ok(H5Aread(list.get(), reference_type.get(), references.data()),
          "read the references of " + name);
    const Dataset copied_scale{
        h5.id(H5Dopen2(copy_group.get(), name.c_str(), H5P_DEFAULT), "open " + name)};
    for (Reference& r : references) {
      const Dataset original{
          h5.id(H5Rdereference2(scale.get(), H5P_DEFAULT, H5R_OBJECT, &r.dataset),
                "follow a reference of " + name)};
      char dataset_path[1024];
      if (H5Iget_name(original.get(), dataset_path, sizeof dataset_path) <= 0) {
        h5.fail("name a dataset of " + name);
      }
      const Dataset copy{h5.id(H5Dopen2(file.get(), dataset_path, H5P_DEFAULT),
                               std::string("open ") + dataset_path)};
      h5.ok(H5DSattach_scale(copy.get(), copied_scale.get(), static_cast<unsigned>(r.dim)),
            "attach " + name + " to " + dataset_path);
    }
  }
}

namespace {

/// Flushes a file or directory to the disk.
void fsync_path(const Hdf5Calls& h5, const std::string& path, int flags, const std::string& what) {
  const int fd = ::open(path.c_str(), flags);
  if (fd < 0) h5.fail_errno("open " + what + " to sync it");
  const int synced = ::fsync(fd);
  ::close(fd);
  if (synced != 0) h5.fail_errno("sync " + what);
}

}  // namespace

void ResultWriter::Impl::commit() {
  check_open("commit");
  h5.ok(H5Fflush(file.get(), H5F_SCOPE_GLOBAL), "flush the file");
  h5.ok(close_all(), "close the file");
  fsync_path(h5, partial.path(), O_RDONLY, "the file");
  if (std::rename(partial.path().c_str(), path.c_str()) != 0) {
    h5.fail_errno("rename it to " + path);
  }
  partial.renamed();
  committed = true;
  std::string directory = std::filesystem::path(path).parent_path().string();
  if (directory.empty()) directory = ".";
  fsync_path(h5, directory, O_RDONLY | O_DIRECTORY, "the directory " + directory);
}

ResultWriter::ResultWriter(const std::string& path, const Study& study, const ModelInfo& model,
                           const Plan& plan, const Shard& shard) {
  QuietHdf5 quiet;
  impl_ = std::make_unique<Impl>(path, study, model, plan, shard);
}

ResultWriter::~ResultWriter() {
  QuietHdf5 quiet;  // an uncommitted writer closes its objects and removes its partial file
  impl_.reset();
}

void ResultWriter::write(std::span<const JobResult> results) {
  QuietHdf5 quiet;
  impl_->write(results);
}

void ResultWriter::write(const RowBlock& block) {
  QuietHdf5 quiet;
  impl_->write(block);
}

void ResultWriter::write_threshold(const ThresholdResult& threshold) {
  QuietHdf5 quiet;
  impl_->write_threshold(threshold);
}

void ResultWriter::write_sensitivity(const std::vector<SensitivityOutput>& outputs,
                                     const Study& study) {
  QuietHdf5 quiet;
  impl_->write_sensitivity(outputs, study);
}

void ResultWriter::write_calibration(const CalibrationResult& calibration) {
  QuietHdf5 quiet;
  impl_->write_calibration(calibration);
}

void ResultWriter::write_provenance(const RunProvenance& provenance) {
  QuietHdf5 quiet;
  impl_->write_provenance(provenance);
}

void ResultWriter::commit() {
  QuietHdf5 quiet;
  impl_->commit();
}

}  // namespace oddsweep
