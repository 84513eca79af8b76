// The /lyapunov group (layout: ResultWriter::write_lyapunov in store.hpp): every grid job's
// largest Lyapunov exponent, drift rate and return map (engine/orbit/job_lyapunov.hpp), over
// the sweep's own dimensions.
#include "writer_impl.hpp"

#include "job_lyapunov.hpp"

#include <hdf5.h>

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace oddsweep {

void ResultWriter::write_lyapunov(const LyapunovTable& table) {
  QuietHdf5 quiet;
  impl_->write_lyapunov(table);
}

void ResultWriter::Impl::write_lyapunov(const LyapunovTable& table) {
  check_first_write("lyapunov");
  if (table.jobs.size() != job_points.grid_job_count()) {
    h5.reject("the Lyapunov table has " + std::to_string(table.jobs.size()) +
                  " jobs for a grid of " + std::to_string(job_points.grid_job_count()),
              "this is a bug in the lyapunov stage");
  }
  const Group group = create_group(h5, file.get(), "lyapunov");
  const hid_t g = group.get();
  const LyapunovSpec& spec = table.spec;
  attribute_number(h5, g, "transient", spec.transient);
  attribute_number(h5, g, "duration", spec.duration);
  attribute_number(h5, g, "renormalise", spec.renormalise);
  attribute_number<std::int64_t>(h5, g, "batches", spec.batches);
  attribute_number(h5, g, "confidence", spec.confidence);
  std::string project;
  for (const std::string& p : spec.project) project += (project.empty() ? "" : ",") + p;
  attribute_text(h5, g, "project", project);
  attribute_text(h5, g, "rate", spec.rate);
  attribute_text(
      h5, g, "section",
      spec.section.series.empty() ? std::string("hyperplane") : spec.section.column_name);
  attribute_number(h5, g, "section_level", spec.section.level);
  attribute_number<std::int64_t>(h5, g, "section_direction", spec.section.direction);
  attribute_number(h5, g, "rtol", spec.rtol);
  attribute_number(h5, g, "atol", spec.atol);

  std::vector<Dataset> scales;
  std::vector<hsize_t> dims;
  write_sweep_scales(g, scales, dims);
  const auto batches = static_cast<hsize_t>(spec.batches);
  scales.push_back(create_index_scale(h5, g, "batch", batches));
  describe(h5, scales.back().get(), "1", "batch of the batch means, in time order");
  const std::span<const Dataset> job_scales = std::span<const Dataset>(scales).first(dims.size());
  using Row = JobLyapunov;
  const auto column = [&](const std::string& name, const std::string& units,
                          const std::string& long_name, auto value_of,
                          const std::string& description = {}) {
    write_described(h5, g, name, string_type.get(), dims, job_scales, units, long_name,
                    values_of(table.jobs, value_of), true, description);
  };
  std::vector<hsize_t> bdims = dims;
  bdims.push_back(batches);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const auto per_batch = [&](const std::string& name, const std::string& units,
                             const std::string& long_name, auto batches_of) {
    std::vector<double> values;
    for (const Row& r : table.jobs) {
      const std::vector<double>& of = batches_of(r);
      for (hsize_t b = 0; b < batches; ++b) values.push_back(b < of.size() ? of[b] : nan);
    }
    write_described(h5, g, name, string_type.get(), bdims, scales, units, long_name, values, true);
  };
  const std::string interval = std::to_string(static_cast<int>(spec.confidence * 100 + 0.5));
  column(
      "ok", "1", "exponent computed", [](const Row& r) { return flag(r.result.ok); },
      "the integration ran to its end (exponent, rate and return map valid)");
  column("reason", "1", "why not computed", [](const Row& r) { return r.result.reason; });
  column(
      "exponent", "1/s", "largest Lyapunov exponent",
      [](const Row& r) { return r.result.exponent.mean; },
      "Benettin's estimate over the duration, the directions of `project` taken out");
  column(
      "exponent_error", "1/s", "standard error of the exponent",
      [](const Row& r) { return r.result.exponent.standard_error; },
      "by batch means over `batches` consecutive batches");
  column("exponent_lower", "1/s", "lower end of the exponent's " + interval + "% interval",
         [](const Row& r) { return r.result.exponent.lower; });
  column("exponent_upper", "1/s", "upper end of the exponent's " + interval + "% interval",
         [](const Row& r) { return r.result.exponent.upper; });
  column("intervals", "1", "renormalisations averaged",
         [](const Row& r) { return static_cast<std::int64_t>(r.result.intervals); });
  column("solver_steps", "1", "integration steps",
         [](const Row& r) { return static_cast<std::int64_t>(r.result.steps); });
  column("crossings", "1", "crossings of the section",
         [](const Row& r) { return static_cast<std::int64_t>(r.result.crossing_times.size()); });
  per_batch("batch_exponent", "1/s", "the exponent over one batch",
            [](const Row& r) -> const std::vector<double>& { return r.result.exponent.batches; });
  if (!spec.rate.empty()) {
    const std::string rate = "rate_" + spec.rate, units = table.rate_unit + "/s";
    column(
        rate, units, "drift rate along " + spec.rate,
        [](const Row& r) { return r.result.rate.mean; },
        "the coordinate along the translation's generator, its change over the duration / D");
    column(rate + "_error", units, "standard error of the drift rate",
           [](const Row& r) { return r.result.rate.standard_error; });
    column(rate + "_lower", units, "lower end of the rate's " + interval + "% interval",
           [](const Row& r) { return r.result.rate.lower; });
    column(rate + "_upper", units, "upper end of the rate's " + interval + "% interval",
           [](const Row& r) { return r.result.rate.upper; });
    column("rate_reason", "1", "why the rate is undefined",
           [](const Row& r) { return r.result.rate_reason; });
    per_batch("batch_" + rate, units, "the drift rate over one batch",
              [](const Row& r) -> const std::vector<double>& { return r.result.rate.batches; });
  }

  // The return maps: /lyapunov/section/job_<i>, `time` of each crossing and the state there.
  const Group section = create_group(h5, g, "section");
  for (const Row& r : table.jobs) {
    const Group job = create_group(h5, section.get(), "job_" + std::to_string(r.job));
    std::vector<Dataset> crossing;
    crossing.push_back(create_scale(h5, job.get(), "time", r.result.crossing_times, true));
    describe(h5, crossing.back().get(), "s", "time of the crossing");
    const auto states = static_cast<hsize_t>(r.result.crossing_states.cols());
    crossing.push_back(create_index_scale(h5, job.get(), "state_component", states));
    describe(h5, crossing.back().get(), "1", "component of the model's state");
    std::vector<double> values;
    const Eigen::MatrixXd& x = r.result.crossing_states;
    for (Eigen::Index c = 0; c < x.rows(); ++c) {
      for (Eigen::Index i = 0; i < x.cols(); ++i) values.push_back(x(c, i));
    }
    const std::vector<hsize_t> sdims{r.result.crossing_times.size(), states};
    write_described(h5, job.get(), "state", string_type.get(), sdims, crossing, "[state]",
                    "state at the crossing", values, true);
    if (!spec.rate.empty()) {
      const std::vector<hsize_t> ddims{r.result.crossing_times.size()};
      write_described(h5, job.get(), "drift_" + spec.rate, string_type.get(), ddims,
                      std::span<const Dataset>(crossing).first(1), table.rate_unit,
                      "coordinate along " + spec.rate + " at the crossing", r.result.crossing_drift,
                      true);
    }
  }
}

}  // namespace oddsweep
