// The lyapunov block over the jobs of a study (job_lyapunov.hpp).
#include "job_lyapunov.hpp"

#include "error.hpp"
#include "evaluate.hpp"
#include "job_orbits.hpp"
#include "parallel.hpp"
#include "stop.hpp"

#include <algorithm>
#include <cstdio>
#include <memory>

namespace oddsweep {

namespace {

/// The symmetry `name` of the model's table, acting through `model`.
OrbitSymmetry named_symmetry(const ModelInfo& info, const Model& model, const std::string& name) {
  OrbitSpec names;
  names.symmetries = {name};
  return orbit_symmetries(names, info, model).front();
}

}  // namespace

LyapunovSettings lyapunov_settings(const Study& study, const ModelInfo& info) {
  const LyapunovSpec& spec = *study.lyapunov;
  LyapunovSettings s;
  s.flow.rtol = spec.rtol;
  s.flow.atol = spec.atol;
  s.flow.max_steps = study.integrator.max_steps;
  s.transient = spec.transient;
  s.duration = spec.duration;
  s.renormalise = spec.renormalise;
  s.batches = spec.batches;
  s.confidence = spec.confidence;
  s.sample_dt = study.integrator.sample_dt;
  s.project_time =
      std::find(spec.project.begin(), spec.project.end(), "time") != spec.project.end();
  s.section.hyperplane = spec.section.series.empty();
  s.section.column = spec.section.column;
  s.section.level = spec.section.level;
  s.section.direction = spec.section.direction;
  for (const QuantitySpec& q : info.series) s.section.width += q.width;
  return s;
}

Lyapunov job_lyapunov(const Study& study, const ModelInfo& info, const Model& model) {
  const LyapunovSpec& spec = *study.lyapunov;
  std::vector<OrbitSymmetry> projected;
  for (const std::string& name : spec.project) {
    if (name != "time") projected.push_back(named_symmetry(info, model, name));
  }
  OrbitSymmetry rate;
  if (!spec.rate.empty()) rate = named_symmetry(info, model, spec.rate);
  return largest_lyapunov(model, lyapunov_settings(study, info), projected,
                          spec.rate.empty() ? nullptr : &rate);
}

LyapunovTable job_lyapunovs(const Study& study, const ModelInfo& info, const Plan& plan,
                            int threads) {
  LyapunovTable table;
  table.spec = *study.lyapunov;
  for (const QuantitySpec& s : info.symmetries) {
    if (s.name == table.spec.rate) table.rate_unit = s.unit;
  }
  const auto count = static_cast<int>(plan.grid_job_count());
  table.jobs.resize(static_cast<std::size_t>(count));
  std::vector<std::unique_ptr<Evaluator>> evaluators;
  for (int t = 0; t < std::max(threads, 1); ++t) {
    evaluators.push_back(std::make_unique<Evaluator>(study, info));
  }
  parallel_for_index(count, count > 1, threads, 0, [&](int k, int thread) {
    const auto job = static_cast<std::uint64_t>(k);
    JobLyapunov& row = table.jobs[static_cast<std::size_t>(k)];
    if (stop_requested()) throw Interrupted("stopped during the Lyapunov exponents");
    try {
      const std::unique_ptr<Model> model =
          evaluators[static_cast<std::size_t>(thread)]->build(plan.axis_values(job));
      row.result = job_lyapunov(study, info, *model);
    } catch (const Interrupted&) {
      throw;
    } catch (const Error& e) {
      row.result = Lyapunov{};
      row.result.reason = std::string("the model at this point failed: ") + e.what();
    }
    row.job = job;
  });
  for (const JobLyapunov& row : table.jobs) {
    table.state_size = std::max<std::size_t>(
        table.state_size, static_cast<std::size_t>(row.result.crossing_states.cols()));
  }
  return table;
}

std::string lyapunov_summary(const LyapunovTable& table) {
  int done = 0;
  double lowest = kInfinity, highest = -kInfinity;
  for (const JobLyapunov& row : table.jobs) {
    if (!row.result.ok) continue;
    ++done;
    lowest = std::min(lowest, row.result.exponent.mean);
    highest = std::max(highest, row.result.exponent.mean);
  }
  std::string out =
      "lyapunov: " + std::to_string(done) + " of " + std::to_string(table.jobs.size()) + " jobs";
  if (done > 0) {
    char range[96];
    std::snprintf(range, sizeof range, " (largest exponent %.4g .. %.4g 1/s)", lowest, highest);
    out += range;
  }
  if (done < static_cast<int>(table.jobs.size())) {
    out += ", " + std::to_string(table.jobs.size() - static_cast<std::size_t>(done)) + " failed";
  }
  return out;
}

}  // namespace oddsweep
