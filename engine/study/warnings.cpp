#include "warnings.hpp"

#include "error.hpp"
#include "plan.hpp"

#include <algorithm>
#include <cstdio>

namespace oddsweep {

namespace {

std::string six_digits(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.6g", value);
  return text;
}

}  // namespace

std::vector<std::string> study_warnings(const Study& study, const ModelInfo& model) {
  std::vector<std::string> warnings;
  if (model.late_windows.empty()) return warnings;
  const Plan plan(study, model);
  ParameterResolver resolver(study, model);
  const std::uint64_t jobs = plan.grid_job_count();
  const std::uint64_t checked = std::min(jobs, kWarnedJobs);
  const double t_end = study.integrator.t_end;
  for (const auto& window : model.late_windows) {
    std::string affected;  // the stored observables reduced over the window
    for (const auto& name : window.observables) {
      if (std::find(study.observables.begin(), study.observables.end(), name) !=
          study.observables.end()) {
        affected += (affected.empty() ? "" : ", ") + name;
      }
    }
    if (affected.empty()) continue;
    const auto slot = static_cast<std::size_t>(model.parameter_index(window.parameter));
    std::uint64_t shorter = 0, first = 0;
    double longest = 0;
    for (std::uint64_t k = 0; k < checked; ++k) {
      const std::uint64_t job = checked < 2 ? 0 : k * (jobs - 1) / (checked - 1);
      double value = 0;
      try {
        value = resolver.resolve(plan.axis_values(job))[slot];
      } catch (const Error&) {
        continue;  // a job the model refuses fails on its own, with its own message
      }
      if (value <= t_end) continue;
      if (shorter++ == 0) first = job;
      longest = std::max(longest, value);
    }
    if (shorter == 0) continue;
    warnings.push_back("integrator.t_end: " + six_digits(t_end) + " s is shorter than the " +
                       "observation window '" + window.parameter + "' of model '" + model.name +
                       "' (" + six_digits(longest) + " s at most, " + std::to_string(shorter) +
                       " of " + std::to_string(checked) + " jobs checked, first job " +
                       std::to_string(first) + "): the observables over it (" + affected +
                       ") then span the whole run, its transient included; lengthen t_end or "
                       "shorten the window");
  }
  return warnings;
}

}  // namespace oddsweep
