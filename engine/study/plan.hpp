// Sweep expansion: a validated Study becomes a Plan, a bijection job index <-> axis values.
//
// Product sweeps are row-major over the axes in file order (the last axis varies fastest);
// zip sweeps walk all axes together (all axes have the same length). A job's index fixes its
// place in every output dataset, whatever thread, rank or shard computes it. The points of a
// refinement (refine.hpp) follow the grid's jobs as they are made: job grid_job_count() + k is
// the k-th refined point.
//
// A study with a `sample:` block crosses its grid with the design's S sample points
// (sample.hpp): grid point g and sample point s are job g S + s (the sample fastest), every
// per-job dataset gains a last dimension `sample`, and a job's point is its axis values
// followed by the drawn inputs' values.
#pragma once

#include "model.hpp"
#include "registry.hpp"
#include "sample.hpp"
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

  /// The grid's jobs and the refined points appended so far.
  std::uint64_t job_count() const { return grid_job_count() + refined_count_; }
  /// The jobs of the grid: the sweep's product (or zip) of axis values.
  std::uint64_t grid_job_count() const { return job_count_; }
  /// The job indices a run of the study may use: the grid's and refine.max_jobs more (the
  /// journal's index range).
  std::uint64_t job_capacity() const { return job_count_ + refined_capacity_; }
  /// Appends refined points (axis values in the axes' order) as the next jobs.
  void append_points(std::span<const std::vector<double>> points);
  const std::vector<Axis>& axes() const { return axes_; }
  Combine combine() const { return combine_; }
  /// Shape of every per-job dataset: the axis lengths (product) or {grid points} (zip); {1}
  /// for a study without axes; then the sample's points, when the study samples (a study
  /// without axes: {sample points} alone).
  std::vector<std::size_t> shape() const;
  /// Position of a grid job along each axis.
  std::vector<std::size_t> axis_indices(std::uint64_t job) const;
  /// Value of each axis for a job (of the grid or refined), then its drawn inputs.
  std::vector<double> axis_values(std::uint64_t job) const;
  /// The design of a sampling study (null without `sample:`).
  const SampleDesign* sample() const { return sample_.get(); }
  /// Points of the grid: jobs over the sample's points (every job without a sample).
  std::uint64_t grid_point_count() const { return grid_points_; }

 private:
  std::vector<Axis> axes_;
  Combine combine_;
  std::uint64_t job_count_;
  std::uint64_t refined_capacity_ = 0;
  std::uint64_t refined_count_ = 0;
  std::vector<double> refined_;  ///< the refined points, axes().size() values each
  std::shared_ptr<const SampleDesign> sample_;
  std::uint64_t grid_points_;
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
                              const std::string& override_name = {}, double override_value = 0.0);
  /// The same with any number of overrides (name, value), applied in order (used by
  /// calibrations: the fitted symbols and a target's conditions).
  std::vector<double> resolve(std::span<const double> axis_values,
                              std::span<const std::pair<std::string, double>> overrides);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace oddsweep
