// Sweep expansion: a validated Study becomes a Plan, a bijection job index <-> axis values.
//
// Product sweeps are row-major over the axes in file order (the last axis varies fastest);
// zip sweeps walk all axes together (all axes have the same length). A job's index fixes its
// place in every output dataset, whatever thread, rank or shard computes it.
#pragma once

#include "model.hpp"
#include "registry.hpp"
#include "study.hpp"

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <utility>
#include <vector>

namespace oddsweep {

/// Why `value` is not allowed for the parameter `spec`: "is not finite", "is outside the bounds
/// [lo, hi]" or "is not an integer"; empty when it is allowed. The one check shared by study
/// validation (fixed and swept values) and ParameterResolver::resolve (every job).
std::string parameter_value_problem(const ParameterSpec& spec, double value);

class Plan {
 public:
  Plan(const Study& study, const ModelInfo& model);

  std::uint64_t job_count() const { return job_count_; }
  const std::vector<Axis>& axes() const { return axes_; }
  Combine combine() const { return combine_; }
  /// Shape of every per-job dataset: the axis lengths (product) or {job_count} (zip); {1}
  /// for a study without axes.
  std::vector<std::size_t> shape() const;
  /// Position of a job along each axis.
  std::vector<std::size_t> axis_indices(std::uint64_t job) const;
  /// Value of each axis for a job.
  std::vector<double> axis_values(std::uint64_t job) const;

 private:
  std::vector<Axis> axes_;
  Combine combine_;
  std::uint64_t job_count_;
};

/// Turns a point of the sweep into the model's parameter values (table order): model
/// defaults, then fixed values, then axis values, then derived expressions in order.
/// Holds muparser state: one resolver per thread.
class ParameterResolver {
 public:
  ParameterResolver(const Study& study, const ModelInfo& model);
  ~ParameterResolver();
  ParameterResolver(const ParameterResolver&) = delete;
  ParameterResolver& operator=(const ParameterResolver&) = delete;

  /// `axis_values` as from Plan::axis_values. If `override_name` is non-empty, that symbol
  /// (an axis, a constant or a non-derived model parameter) takes `override_value` before the
  /// derived parameters are evaluated (used by threshold searches). Throws ModelError when a
  /// resulting value is non-finite, outside the model's bounds or not an integer where one is
  /// required; the message names the parameter and the value.
  std::vector<double> resolve(std::span<const double> axis_values,
                              const std::string& override_name = {},
                              double override_value = 0.0);
  /// The same with any number of overrides (name, value), applied in order (used by
  /// calibrations: the fitted symbols and a target's conditions).
  std::vector<double> resolve(std::span<const double> axis_values,
                              std::span<const std::pair<std::string, double>> overrides);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace oddsweep
