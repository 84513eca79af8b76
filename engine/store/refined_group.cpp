// The /refined group (layout: ResultWriter::write_refined in store.hpp): the jobs of a
// refinement as one unstructured table, one row a job, its coordinates as variables, so that
// xarray opens it as it opens the grid.
#include "writer_impl.hpp"

#include "study.hpp"

#include <hdf5.h>

#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace oddsweep {

void ResultWriter::write_refined(const RefinedTable& table, const Study& study) {
  QuietHdf5 quiet;
  Impl& d = *impl_;
  d.check_first_write("refined");
  const Hdf5Calls& h5 = d.h5;
  const std::size_t n = table.rows.size();
  if (table.points.size() != n || table.levels.size() != n) {
    h5.reject("the refined table has " + std::to_string(n) + " rows, " +
                  std::to_string(table.points.size()) + " points and " +
                  std::to_string(table.levels.size()) + " levels",
              "this is a bug in the refinement");
  }
  if (!study.refine) h5.reject("the study has no refine block", "this is a bug in the caller");
  const RefineSpec& spec = *study.refine;
  const Group group = create_group(h5, d.file.get(), "refined");
  const hid_t g = group.get();
  attribute_text(h5, g, "observable", spec.observable);
  attribute_text(h5, g, "criterion", refine_criterion_name(spec.criterion));
  if (spec.criterion == RefineCriterion::jump) attribute_number(h5, g, "tolerance", spec.tolerance);
  attribute_text(h5, g, "axes", join(spec.axes));
  attribute_number<std::int64_t>(h5, g, "depth", spec.depth);
  attribute_number<std::int64_t>(h5, g, "max_jobs", static_cast<std::int64_t>(spec.max_jobs));
  attribute_number<std::int64_t>(h5, g, "grid_jobs", static_cast<std::int64_t>(d.job_count));
  attribute_number<std::int64_t>(h5, g, "levels", table.level_count);
  attribute_number<std::int8_t>(h5, g, "ran", flag(table.ran));
  attribute_number<std::int8_t>(h5, g, "budget_reached", flag(table.budget_reached));
  attribute_text(h5, g, "stop_reason", table.stop_reason);

  const std::array<hsize_t, 1> dims{n};
  const Dataset scale = create_index_scale(h5, g, "refined_job", n);
  describe(h5, scale.get(), "1", "row of the refined table");
  std::string coordinates = join(table.axes);
  for (std::size_t k : d.derived) coordinates += " " + d.parameter_names[k];
  const auto put = [&](const std::string& name, hid_t file_type, hid_t memory_type,
                       const void* data, const Description& description, bool coordinate) {
    Dataset dataset = create_dataset(h5, g, name, file_type, dims, true);
    describe(h5, dataset.get(), description);
    if (!coordinate) attribute_text(h5, dataset.get(), "coordinates", coordinates);
    attach(h5, dataset, scale, 0, name);
    if (n > 0) write_all(h5, dataset, memory_type, data, name);
    return dataset;
  };

  std::vector<std::int64_t> jobs;
  for (const auto& r : table.rows) jobs.push_back(static_cast<std::int64_t>(r.index));
  put("job", H5T_STD_I64LE, H5T_NATIVE_INT64, jobs.data(), {"1", "job index in the run"}, false);
  for (std::size_t k = 0; k < table.axes.size(); ++k) {
    std::vector<double> values;
    for (const auto& point : table.points) values.push_back(point[k]);
    put(table.axes[k], H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, values.data(),
        symbol_description(d.descriptions, table.axes[k]), true);
  }
  // The derived parameters of each refined job, coordinates as on the grid.
  for (std::size_t k = 0; k < d.derived.size(); ++k) {
    std::vector<double> values;
    for (const auto& point : table.points) values.push_back(d.parameters_at(point)[d.derived[k]]);
    const std::string& name = d.parameter_names[d.derived[k]];
    put(name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, values.data(),
        symbol_description(d.descriptions, name), true);
  }
  put("level", H5T_STD_I32LE, H5T_NATIVE_INT32, table.levels.data(),
      {"1", "refinement level", "refinement level (1: the first bisection of the grid's cells)"},
      false);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (std::size_t k = 0; k < study.observables.size(); ++k) {
    std::vector<double> values;
    for (const auto& r : table.rows) values.push_back(r.observables.at(k));
    const Dataset dataset =
        put(study.observables[k], H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, values.data(),
            symbol_description(d.descriptions, study.observables[k]), false);
    attribute_number(h5, dataset.get(), "_FillValue", nan);
  }
  std::vector<std::int32_t> codes;
  std::vector<std::int64_t> steps;
  std::vector<std::uint32_t> checksums;
  std::vector<double> rtols;
  std::vector<double> atols;
  std::vector<std::int64_t> budgets;
  std::vector<const char*> texts;  // null for "": as the grid's /message
  for (std::size_t k = 0; k < n; ++k) {
    const JobResult& r = table.rows[k];
    codes.push_back(static_cast<std::int32_t>(r.status));
    steps.push_back(r.solver_steps);
    rtols.push_back(r.settings.rtol);
    atols.push_back(r.settings.atol);
    budgets.push_back(r.settings.max_steps);
    checksums.push_back(row_checksum(r, table.points[k], d.series_layout));
    texts.push_back(r.message.empty() ? nullptr : r.message.c_str());
  }
  const Dataset status =
      put("status", H5T_STD_I32LE, H5T_NATIVE_INT32, codes.data(), {"1", "job status"}, false);
  describe_status_flags(h5, status.get());
  put("message", d.string_type.get(), d.string_type.get(), texts.data(),
      {"1", "failure message", "why the job failed (empty when ok)"}, false);
  put("solver_steps", H5T_STD_I64LE, H5T_NATIVE_INT64, steps.data(),
      {"1", "internal integrator steps of the job"}, false);
  put("rtol", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, rtols.data(),
      {"1", "relative tolerance the job ran with"}, false);
  put("atol", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, atols.data(),
      {"1", "absolute tolerance the job ran with"}, false);
  put("max_steps", H5T_STD_I64LE, H5T_NATIVE_INT64, budgets.data(),
      {"1", "step budget the job ran with"}, false);
  put("row_checksum", H5T_STD_U32LE, H5T_NATIVE_UINT32, checksums.data(),
      {"1", "checksum of the job's row", "CRC-32 of the job's row, its point included"}, false);
}

void ResultWriter::copy_refined(const std::string& source) {
  QuietHdf5 quiet;
  impl_->check_first_write("refined");
  const OpenedResults from(source);
  if (H5Lexists(from.file.get(), "refined", H5P_DEFAULT) <= 0) return;
  impl_->copy_group(from, source, "refined");
}

}  // namespace oddsweep
