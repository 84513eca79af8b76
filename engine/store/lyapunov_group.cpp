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
  check_grid_rows("lyapunov", table.jobs.size());
  const Group group = create_group(h5, file.get(), "lyapunov");
  const hid_t g = group.get();
  const LyapunovSpec& spec = table.spec;
  attribute_number(h5, g, "transient", spec.transient);
  attribute_number(h5, g, "duration", spec.duration);
  attribute_number(h5, g, "renormalise", spec.renormalise);
  attribute_number<std::int64_t>(h5, g, "batches", spec.batches);
  attribute_number(h5, g, "confidence", spec.confidence);
  attribute_text(h5, g, "project", join(spec.project, ","));
  attribute_text(h5, g, "rate", spec.rate);
  attribute_text(
      h5, g, "section",
      spec.section.series.empty() ? std::string("hyperplane") : spec.section.column_name);
  attribute_number(h5, g, "section_level", spec.section.level);
  attribute_number<std::int64_t>(h5, g, "section_direction", spec.section.direction);
  attribute_number(h5, g, "rtol", spec.rtol);
  attribute_number(h5, g, "atol", spec.atol);

  using Row = JobLyapunov;
  const JobDatasets<Row> jobs(*this, g, table.jobs, "batch", static_cast<hsize_t>(spec.batches),
                              "batch of the batch means, in time order");
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const auto batch = [nan](const std::vector<double>& batches, hsize_t b) {
    return b < batches.size() ? batches[b] : nan;
  };
  const std::string interval = std::to_string(static_cast<int>(spec.confidence * 100 + 0.5));
  jobs.column(
      "ok", "1", "exponent computed", [](const Row& r) { return flag(r.result.ok); },
      "the integration ran to its end (exponent, rate and return map valid)");
  jobs.column("reason", "1", "why not computed", [](const Row& r) { return r.result.reason; });
  jobs.column(
      "exponent", "1/s", "largest Lyapunov exponent",
      [](const Row& r) { return r.result.exponent.mean; },
      "Benettin's estimate over the duration, the directions of `project` taken out");
  jobs.column(
      "exponent_error", "1/s", "standard error of the exponent",
      [](const Row& r) { return r.result.exponent.standard_error; },
      "by batch means over `batches` consecutive batches");
  jobs.column("exponent_lower", "1/s", "lower end of the exponent's " + interval + "% interval",
              [](const Row& r) { return r.result.exponent.lower; });
  jobs.column("exponent_upper", "1/s", "upper end of the exponent's " + interval + "% interval",
              [](const Row& r) { return r.result.exponent.upper; });
  jobs.column("intervals", "1", "renormalisations averaged",
              [](const Row& r) { return static_cast<std::int64_t>(r.result.intervals); });
  jobs.column("solver_steps", "1", "integration steps",
              [](const Row& r) { return static_cast<std::int64_t>(r.result.steps); });
  jobs.column("crossings", "1", "crossings of the section", [](const Row& r) {
    return static_cast<std::int64_t>(r.result.crossing_times.size());
  });
  jobs.per_entry("batch_exponent", "1/s", "the exponent over one batch",
                 [&](const Row& r, hsize_t b) { return batch(r.result.exponent.batches, b); });
  if (!spec.rate.empty()) {
    const std::string rate = "rate_" + spec.rate, units = table.rate_unit + "/s";
    jobs.column(
        rate, units, "drift rate along " + spec.rate,
        [](const Row& r) { return r.result.rate.mean; },
        "the coordinate along the translation's generator, its change over the duration / D");
    jobs.column(rate + "_error", units, "standard error of the drift rate",
                [](const Row& r) { return r.result.rate.standard_error; });
    jobs.column(rate + "_lower", units, "lower end of the rate's " + interval + "% interval",
                [](const Row& r) { return r.result.rate.lower; });
    jobs.column(rate + "_upper", units, "upper end of the rate's " + interval + "% interval",
                [](const Row& r) { return r.result.rate.upper; });
    jobs.column("rate_reason", "1", "why the rate is undefined",
                [](const Row& r) { return r.result.rate_reason; });
    jobs.per_entry("batch_" + rate, units, "the drift rate over one batch",
                   [&](const Row& r, hsize_t b) { return batch(r.result.rate.batches, b); });
  }

  // The return maps: /lyapunov/section/job_<i>, `time` of each crossing and the state there.
  const Group section = create_group(h5, g, "section");
  for (const Row& r : table.jobs) {
    JobSeries job(*this, section.get(), r.job, r.result.crossing_times,
                  Description("s", "time of the crossing"));
    std::vector<double> values;
    const Eigen::MatrixXd& x = r.result.crossing_states;
    for (Eigen::Index c = 0; c < x.rows(); ++c) {
      for (Eigen::Index i = 0; i < x.cols(); ++i) values.push_back(x(c, i));
    }
    job.columns("state", Description("[state]", "state at the crossing"), values, "state_component",
                static_cast<hsize_t>(x.cols()), "component of the model's state");
    if (!spec.rate.empty()) {
      job.column("drift_" + spec.rate,
                 Description(table.rate_unit, "coordinate along " + spec.rate + " at the crossing"),
                 r.result.crossing_drift);
    }
  }
}

}  // namespace oddsweep
