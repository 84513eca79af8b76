// The orbit block over the jobs of a study (job_orbits.hpp).
#include "job_orbits.hpp"

#include "error.hpp"
#include "evaluate.hpp"
#include "hopf_seed.hpp"
#include "parallel.hpp"
#include "search.hpp"
#include "stop.hpp"

#include <algorithm>
#include <cstdio>
#include <map>
#include <memory>
#include <optional>

namespace oddsweep {

OrbitSettings orbit_settings(const OrbitSpec& spec) {
  OrbitSettings settings;
  settings.flow.rtol = spec.rtol;
  settings.flow.atol = spec.atol;
  settings.tolerance = spec.tolerance;
  settings.max_iterations = spec.max_iterations;
  settings.monodromy = spec.finite_differences ? MonodromyMethod::finite_differences
                                               : MonodromyMethod::sensitivities;
  settings.stability_margin = spec.stability_margin;
  settings.segments = spec.segments;
  return settings;
}

std::vector<OrbitSymmetry> orbit_symmetries(const OrbitSpec& spec, const ModelInfo& info,
                                            const Model& model) {
  std::vector<OrbitSymmetry> out;
  for (const std::string& name : spec.symmetries) {
    std::size_t index = 0;
    while (index < info.symmetries.size() && info.symmetries[index].name != name) ++index;
    if (index == info.symmetries.size()) {
      throw StudyError("orbit: model '" + info.name + "' has no symmetry '" + name + "'");
    }
    out.push_back({name, [&model, index](double s, std::span<const double> x, std::span<double> y) {
                     model.apply_symmetry(index, s, x, y);
                   }});
  }
  return out;
}

DiscreteSymmetry orbit_discrete(const OrbitSpec& spec, const ModelInfo& info, const Model& model) {
  DiscreteSymmetry out;
  if (spec.rolls == 0) return out;
  if (info.discrete_symmetry.empty()) {
    throw StudyError("orbit: model '" + info.name + "' declares no discrete symmetry to roll by");
  }
  out.power = spec.rolls;
  out.apply = [&model](int power, std::span<const double> x, std::span<double> y) {
    model.apply_discrete_symmetry(power, x, y);
  };
  return out;
}

int trivial_multipliers(const OrbitSpec& spec, const Model& model) {
  if (spec.trivial > 0) return spec.trivial;
  const std::optional<Linearisation> lin = model.linearisation();
  if (lin && lin->zero_modes.cols() > 0) {
    const auto motion = static_cast<Eigen::Index>(model.state_size() - model.quadratures());
    int modes = 0;
    for (Eigen::Index c = 0; c < lin->zero_modes.cols(); ++c) {
      if (lin->zero_modes.col(c).head(motion).norm() > 0) ++modes;
    }
    return 1 + modes;
  }
  return 1 + static_cast<int>(spec.symmetries.size());
}

JobOrbit job_orbit(const Study& study, const ModelInfo& info, const Model& model) {
  const OrbitSpec& spec = *study.orbit;
  JobOrbit row;
  const OrbitSettings settings = orbit_settings(spec);
  const std::vector<OrbitSymmetry> symmetries = orbit_symmetries(spec, info, model);
  const DiscreteSymmetry discrete = orbit_discrete(spec, info, model);
  std::string why;
  OrbitSeed seed;
  try {
    seed = spec.hopf_seed ? job_hopf_seed(model, settings.flow, symmetries.size(), why)
                          : transient_seed(model, settings.flow, spec.transient, spec.max_period,
                                           why, symmetries, discrete);
  } catch (const Interrupted&) {
    throw;  // the job is not done: it reruns on resume
  } catch (const Error& e) {
    why = std::string(spec.hopf_seed ? "the Hopf seed failed: " : "the transient failed: ") +
          e.what();
  }
  if (!why.empty()) {
    row.orbit.status = OrbitStatus::no_seed;
    row.orbit.reason = why;
    row.orbit.source = spec.hopf_seed ? "hopf" : "transient";
  } else {
    seed.shifts.resize(symmetries.size(), 0.0);
    const std::vector<OrbitInvariant> invariants = conserved_invariants(model);
    row.orbit = converge_orbit(model, seed, settings, symmetries, trivial_multipliers(spec, model),
                               invariants, discrete);
  }
  row.observables.assign(study.observables.size(), kNaN);
  if (row.orbit.converged()) {
    try {
      const std::vector<double> all = orbit_observables(
          model, info, row.orbit, settings.flow,
          {study.integrator.sample_dt, study.integrator.t_end}, symmetries, discrete);
      for (std::size_t k = 0; k < study.observables.size(); ++k) {
        row.observables[k] =
            all[static_cast<std::size_t>(info.observable_index(study.observables[k]))];
      }
    } catch (const Interrupted&) {
      throw;
    } catch (const Error& e) {
      row.orbit.reason = std::string("the observables on the orbit failed: ") + e.what();
    }
  }
  return row;
}

namespace {

/// The study's observables on each cycle of `branch`.
std::vector<std::vector<double>> branch_observables(const Study& study, const ModelInfo& info,
                                                    const BranchModelAt& model_at,
                                                    const Branch& branch) {
  const OrbitSettings settings = orbit_settings(*study.orbit);
  std::vector<std::vector<double>> out;
  for (const BranchPoint& on : branch.points) {
    if (stop_requested()) throw Interrupted("stopped during a branch of cycles");
    const BranchModel bm = model_at(on.parameter);
    const std::vector<double> all = orbit_observables(
        *bm.model, info, on.orbit, settings.flow,
        {study.integrator.sample_dt, study.integrator.t_end}, bm.symmetries, bm.discrete);
    std::vector<double> picked;
    for (const std::string& name : study.observables) {
      picked.push_back(all[static_cast<std::size_t>(info.observable_index(name))]);
    }
    out.push_back(std::move(picked));
  }
  return out;
}

/// The value of `name` (an axis, a fixed parameter or the model's default) at a job.
double parameter_value(const Study& study, const ModelInfo& info, const Plan& plan,
                       std::span<const double> values, const std::string& name) {
  for (std::size_t a = 0; a < plan.axes().size(); ++a) {
    if (plan.axes()[a].name == name) return values[a];
  }
  for (const auto& [fixed, value] : study.parameters) {
    if (fixed == name) return value;
  }
  const int index = info.parameter_index(name);
  if (index < 0) throw StudyError("orbit.continuation: no parameter '" + name + "'");
  return info.parameters[static_cast<std::size_t>(index)].default_value;
}

/// The continuation block's limits and steps, with the trivial multipliers of `at_start`.
BranchSettings branch_settings(const OrbitSpec& orbit, const Model& at_start) {
  const BranchSpec& spec = *orbit.continuation;
  BranchSettings b;
  b.lower = spec.lower;
  b.upper = spec.upper;
  b.step = spec.step;
  b.max_points = spec.max_points;
  b.grid = spec.grid;
  b.multipliers = spec.multipliers;
  b.trivial = trivial_multipliers(orbit, at_start);
  return b;
}

/// The model of each parameter value `build` makes, with its symmetries, invariants and
/// discrete symmetry as the study's orbit block declares them.
template <typename Build>
BranchModelAt branch_models(const Study& study, const ModelInfo& info, const Build& build) {
  return [&study, &info, &build](double p) {
    BranchModel bm;
    bm.model = build(p);
    bm.symmetries = orbit_symmetries(*study.orbit, info, *bm.model);
    bm.invariants = conserved_invariants(*bm.model);
    bm.discrete = orbit_discrete(*study.orbit, info, *bm.model);
    return bm;
  };
}

/// The branches of a continuation with a start_step: one from each grid job's converged orbit
/// (table.jobs), in the job's own values of the plan's axes, the continued parameter from
/// the job's value.
void job_branches(const Study& study, const ModelInfo& info, const Plan& plan, int threads,
                  const BranchProgress& progress, OrbitTable& table) {
  const BranchSpec& spec = *study.orbit->continuation;
  for (const Axis& axis : plan.axes()) {
    if (axis.name != spec.parameter) table.branch_axes.push_back(axis.name);
  }
  table.branches.resize(table.jobs.size());
  std::vector<std::unique_ptr<Evaluator>> evaluators;
  for (int t = 0; t < std::max(threads, 1); ++t) {
    evaluators.push_back(std::make_unique<Evaluator>(study, info));
  }
  const OrbitSettings settings = orbit_settings(*study.orbit);
  const auto count = static_cast<int>(table.jobs.size());
  parallel_for_index(count, count > 1, threads, 0, [&](int k, int thread) {
    const auto i = static_cast<std::size_t>(k);
    const std::vector<double> values = plan.axis_values(table.jobs[i].job);
    for (std::size_t a = 0; a < values.size(); ++a) {
      if (plan.axes()[a].name != spec.parameter) table.branches[i].axis_values.push_back(values[a]);
    }
    Branch& branch = table.branches[i].branch;
    const Orbit& orbit = table.jobs[i].orbit;
    if (!orbit.converged()) {
      branch.end = "no orbit at this job to start from: " + orbit.reason;
      return;
    }
    Evaluator& evaluator = *evaluators[static_cast<std::size_t>(thread)];
    const auto build = [&](double p) {
      const Override searched{spec.parameter, p};
      return evaluator.build(values, {&searched, 1});
    };
    try {
      const std::unique_ptr<Model> at_start = evaluator.build(values);
      const double start = parameter_value(study, info, plan, values, spec.parameter);
      BranchSettings b = branch_settings(*study.orbit, *at_start);
      if (progress) b.on_point = [&progress, i](std::size_t n, double p) { progress(i, n, p); };
      const BranchModelAt model_at = branch_models(study, info, build);
      OrbitSeed seed{orbit.state, orbit.period, orbit.shifts, "orbit"};
      branch = continue_branch_from(model_at, seed, start, spec.start_step, settings, b);
      table.branches[i].observables = branch_observables(study, info, model_at, branch);
    } catch (const Interrupted&) {
      throw;
    } catch (const Error& e) {
      branch.end = e.what();
    }
  });
}

/// The branches of the study's continuation, one per threshold curve point.
void study_branches(const Study& study, const ModelInfo& info, const Plan& plan, int threads,
                    const BranchProgress& progress, OrbitTable& table) {
  const BranchSpec& spec = *study.orbit->continuation;
  const ThresholdResult threshold = search_threshold(study, info, plan, threads);
  table.branch_axes = threshold.point_axes;
  const std::size_t count = threshold.points.size();
  table.branches.resize(count);
  std::vector<std::unique_ptr<Evaluator>> evaluators;
  for (int t = 0; t < std::max(threads, 1); ++t) {
    evaluators.push_back(std::make_unique<Evaluator>(study, info));
  }
  const OrbitSettings settings = orbit_settings(*study.orbit);
  parallel_for_index(static_cast<int>(count), count > 1, threads, 0, [&](int k, int thread) {
    const auto i = static_cast<std::size_t>(k);
    const ThresholdPoint& point = threshold.points[i];
    if (stop_requested()) throw Interrupted("stopped during the branches of cycles");
    table.branches[i].axis_values = point.axis_values;
    Branch& branch = table.branches[i].branch;
    if (!point.found || !point.hopf) {
      branch.end =
          "no Hopf point here: " + (point.found ? "the crossing mode is real" : point.message);
      return;
    }
    // The full point of the plan's axes: the curve's values, the searched axis overridden.
    std::vector<double> values;
    for (const Axis& axis : plan.axes()) {
      const auto at =
          std::find(threshold.point_axes.begin(), threshold.point_axes.end(), axis.name);
      values.push_back(
          at == threshold.point_axes.end()
              ? axis.values.front()
              : point.axis_values[static_cast<std::size_t>(at - threshold.point_axes.begin())]);
    }
    Evaluator& evaluator = *evaluators[static_cast<std::size_t>(thread)];
    const auto build = [&](double p) {
      const Override searched{spec.parameter, p};
      return evaluator.build(values, {&searched, 1});
    };
    try {
      const std::unique_ptr<Model> at_hopf = build(point.value);
      const std::optional<Linearisation> lin = at_hopf->linearisation();
      if (!lin || lin->rest_state.size() == 0) {
        branch.end = "the model gives no rest state at the Hopf point";
        return;
      }
      const LeadingMode mode = leading_mode(*lin);
      HopfStart start;
      start.parameter = point.value;
      start.frequency = mode.frequency;
      start.radius_squared_slope = point.radius_squared_slope;
      start.rest = lin->rest_state;
      start.eigenvector = mode.eigenvector;
      BranchSettings b = branch_settings(*study.orbit, *at_hopf);
      if (progress) b.on_point = [&progress, i](std::size_t n, double p) { progress(i, n, p); };
      const BranchModelAt model_at = branch_models(study, info, build);
      branch = continue_branch(model_at, start, spec.start_amplitude, settings, b);
      table.branches[i].observables = branch_observables(study, info, model_at, branch);
    } catch (const Interrupted&) {
      throw;
    } catch (const Error& e) {
      branch.end = e.what();
    }
  });
}

}  // namespace

OrbitTable job_orbits(const Study& study, const ModelInfo& info, const Plan& plan, int threads,
                      const BranchProgress& progress) {
  OrbitTable table;
  table.spec = *study.orbit;
  table.symmetries = study.orbit->symmetries;
  for (const std::string& name : table.symmetries) {
    std::string unit;
    for (const QuantitySpec& q : info.symmetries) {
      if (q.name == name) unit = q.unit;
    }
    table.symmetry_units.push_back(unit);
  }
  table.observables = study.observables;
  const bool from_jobs = study.orbit->continuation && study.orbit->continuation->start_step != 0;
  if (study.orbit->continuation && !from_jobs)
    study_branches(study, info, plan, threads, progress, table);
  if (!study.orbit->jobs) return table;
  const auto count = static_cast<int>(plan.grid_job_count());
  table.jobs.resize(static_cast<std::size_t>(count));
  std::vector<std::unique_ptr<Evaluator>> evaluators;
  for (int t = 0; t < std::max(threads, 1); ++t) {
    evaluators.push_back(std::make_unique<Evaluator>(study, info));
  }
  std::vector<int> trivial(static_cast<std::size_t>(count), 1);
  std::vector<std::size_t> sizes(static_cast<std::size_t>(count), 0);
  parallel_for_index(count, count > 1, threads, 0, [&](int k, int thread) {
    const auto job = static_cast<std::uint64_t>(k);
    JobOrbit& row = table.jobs[static_cast<std::size_t>(k)];
    if (stop_requested()) throw Interrupted("stopped during the orbits");
    try {
      const std::vector<double> values = plan.axis_values(job);
      const std::unique_ptr<Model> model =
          evaluators[static_cast<std::size_t>(thread)]->build(values);
      row = job_orbit(study, info, *model);
      if (records_series(study, job) && row.orbit.converged()) {
        row.series = orbit_series(*model, info, row.orbit, orbit_settings(*study.orbit).flow,
                                  row.series_times);
      }
      trivial[static_cast<std::size_t>(k)] = trivial_multipliers(*study.orbit, *model);
      sizes[static_cast<std::size_t>(k)] = model->state_size() - model->quadratures();
    } catch (const Interrupted&) {
      throw;
    } catch (const Error& e) {
      row.orbit.status = OrbitStatus::integration_failed;
      row.orbit.reason = std::string("the model at this point failed: ") + e.what();
      row.observables.assign(study.observables.size(), kNaN);
    }
    row.job = job;
  });
  table.multipliers = count > 0 ? *std::max_element(sizes.begin(), sizes.end()) : 0;
  table.trivial = count > 0 ? trivial.front() : 1;
  if (from_jobs) job_branches(study, info, plan, threads, progress, table);
  return table;
}

std::string orbit_summary(const OrbitTable& table) {
  std::map<std::string, int> by_status, by_stability;
  for (const JobOrbit& row : table.jobs) {
    ++by_status[orbit_status_name(row.orbit.status)];
    if (row.orbit.converged()) ++by_stability[stability_name(row.orbit.stability)];
  }
  if (!table.spec.jobs) return "orbit: the branches only (orbit.jobs false)";
  std::string out = "orbit: " + std::to_string(by_status["converged"]) + " of " +
                    std::to_string(table.jobs.size()) + " jobs converged";
  std::string stability;
  for (const auto& [name, n] : by_stability) {
    stability += (stability.empty() ? "" : ", ") + std::to_string(n) + " " + name;
  }
  if (!stability.empty()) out += " (" + stability + ")";
  for (const auto& [name, n] : by_status) {
    if (name != "converged") out += ", " + std::to_string(n) + " " + name;
  }
  return out;
}

std::vector<std::string> branch_summaries(const OrbitTable& table) {
  std::vector<std::string> out;
  if (!table.spec.continuation) return out;
  const std::string& parameter = table.spec.continuation->parameter;
  const auto number = [](double v) {
    char text[32];
    std::snprintf(text, sizeof text, "%.6g", v);
    return std::string(text);
  };
  for (std::size_t i = 0; i < table.branches.size(); ++i) {
    const StudyBranch& b = table.branches[i];
    std::string line =
        "branch " + std::to_string(i + 1) + " of " + std::to_string(table.branches.size());
    std::string at;
    for (std::size_t a = 0; a < b.axis_values.size() && a < table.branch_axes.size(); ++a) {
      at += (at.empty() ? "" : ", ") + table.branch_axes[a] + " = " + number(b.axis_values[a]);
    }
    if (!at.empty()) line += " (" + at + ")";
    const std::vector<BranchPoint>& points = b.branch.points;
    if (points.empty()) {
      out.push_back(line + ": no start: " + b.branch.end);
      continue;
    }
    const auto [low, high] = std::minmax_element(
        points.begin(), points.end(),
        [](const BranchPoint& x, const BranchPoint& y) { return x.parameter < y.parameter; });
    line += ": " + std::to_string(points.size()) + " points, " + parameter + " " +
            number(low->parameter) + " .. " + number(high->parameter);
    std::map<std::string, int> by_stability;
    for (const BranchPoint& point : points) ++by_stability[stability_name(point.orbit.stability)];
    std::string stability;
    for (const auto& [name, n] : by_stability) {
      if (name.empty()) continue;  // not computed (multipliers: none)
      stability += (stability.empty() ? "" : ", ") + std::to_string(n) + " " + name;
    }
    line += " (" + (stability.empty() ? std::string("stability not computed") : stability) + ")";
    for (const BranchBifurcation& f : b.branch.bifurcations) {
      line += ", " + f.kind + (f.located ? " at " : " near ") + number(f.parameter);
    }
    out.push_back(line + "; ends: " + b.branch.end);
  }
  return out;
}

}  // namespace oddsweep
