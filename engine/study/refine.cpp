#include "refine.hpp"

#include "error.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>

namespace oddsweep {

bool cell_changes(const RefineSpec& spec, std::span<const double> v) {
  if (v.empty()) return false;
  if (spec.criterion != RefineCriterion::jump) {
    // The class of a value: itself, or its sign; NaN is a class of its own.
    const auto key = [&](double a) {
      return spec.criterion == RefineCriterion::sign ? static_cast<double>((a > 0) - (a < 0)) : a;
    };
    const auto same = [&](double a) {
      return std::isnan(a) ? std::isnan(v[0]) : !std::isnan(v[0]) && key(a) == key(v[0]);
    };
    return !std::all_of(v.begin(), v.end(), same);
  }
  double lo = std::numeric_limits<double>::infinity();
  double hi = -lo;
  bool failed = false;
  for (double x : v) {
    if (std::isnan(x)) {
      failed = true;
      continue;
    }
    lo = std::min(lo, x);
    hi = std::max(hi, x);
  }
  const bool finite = lo <= hi;
  return (failed && finite) || (finite && hi - lo > spec.tolerance);
}

Refinement::Refinement(const RefineSpec& spec, const std::vector<Axis>& axes)
    : spec_(spec), axes_(axes), strides_(axes.size(), 1) {
  for (std::size_t k = axes_.size(); k-- > 0;) {
    strides_[k] = grid_jobs_;
    grid_jobs_ *= axes_[k].values.size();
  }
  for (std::size_t k = 0; k < axes_.size(); ++k) {
    if (std::find(spec.axes.begin(), spec.axes.end(), axes_[k].name) != spec.axes.end()) {
      refined_axes_.push_back(k);
    }
  }
  if (refined_axes_.size() != spec.axes.size()) {
    throw Error(
        "refine: an axis of refine.axes is not an axis of the sweep (a bug: "
        "parse_study checks it)");
  }
}

int Refinement::level_of(std::uint64_t job) const {
  const std::uint64_t k = job - grid_jobs_;
  const auto it = std::upper_bound(level_ends_.begin(), level_ends_.end(), k);
  if (job < grid_jobs_ || it == level_ends_.end()) {
    throw Error("refine: job " + std::to_string(job) + " is not a refined job");
  }
  return static_cast<int>(it - level_ends_.begin()) + 1;
}

Refinement::Verdict Refinement::verdict(const Cell& cell,
                                        const std::function<double(std::uint64_t)>& value) const {
  std::vector<double> values;
  values.reserve(cell.corners.size());
  for (std::uint64_t job : cell.corners) values.push_back(value(job));
  if (!cell_changes(spec_, values)) return Verdict::same;
  // An interval of neighbouring doubles has no midpoint: such a cell is as fine as it gets.
  for (std::size_t k : refined_axes_) {
    const double mid = (cell.lower[k] + cell.upper[k]) / 2;
    if (mid == cell.lower[k] || mid == cell.upper[k]) return Verdict::at_resolution;
  }
  return Verdict::splits;
}

std::vector<Refinement::Cell> Refinement::changing_grid_cells(
    const std::function<double(std::uint64_t)>& value, std::uint64_t& at_resolution) const {
  // An odometer over the cells: per axis the position of the cell's lower corner.
  std::vector<std::size_t> count(axes_.size());
  for (std::size_t k = 0; k < axes_.size(); ++k) count[k] = axes_[k].values.size();
  for (std::size_t k : refined_axes_) count[k] -= 1;
  const std::size_t r = refined_axes_.size();
  std::vector<Cell> out;
  std::vector<std::size_t> at(axes_.size(), 0);
  Cell cell;
  cell.lower.resize(axes_.size());
  cell.upper.resize(axes_.size());
  cell.corners.resize(std::size_t{1} << r);
  for (;;) {
    std::uint64_t base = 0;
    for (std::size_t k = 0; k < axes_.size(); ++k) {
      base += at[k] * strides_[k];
      cell.lower[k] = cell.upper[k] = axes_[k].values[at[k]];
    }
    for (std::size_t k : refined_axes_) cell.upper[k] = axes_[k].values[at[k] + 1];
    for (std::size_t c = 0; c < cell.corners.size(); ++c) {
      std::uint64_t job = base;
      for (std::size_t j = 0; j < r; ++j) {
        if (c >> j & 1) job += strides_[refined_axes_[j]];
      }
      cell.corners[c] = job;
    }
    const Verdict v = verdict(cell, value);
    if (v == Verdict::splits) out.push_back(cell);
    at_resolution += v == Verdict::at_resolution;
    std::size_t k = axes_.size();
    while (k-- > 0) {
      if (++at[k] < count[k]) break;
      at[k] = 0;
    }
    if (k == static_cast<std::size_t>(-1)) break;
  }
  return out;
}

std::vector<double> Refinement::lattice_point(const Cell& cell, std::span<const int> digits) const {
  std::vector<double> point = cell.lower;
  for (std::size_t j = 0; j < refined_axes_.size(); ++j) {
    const std::size_t k = refined_axes_[j];
    point[k] = digits[j] == 0   ? cell.lower[k]
               : digits[j] == 2 ? cell.upper[k]
                                : (cell.lower[k] + cell.upper[k]) / 2;
  }
  return point;
}

std::vector<std::vector<double>> Refinement::next_level(
    const std::function<double(std::uint64_t)>& value) {
  if (finished()) return {};
  const int level = levels();
  if (level == spec_.depth) {
    stop_reason_ = "depth " + std::to_string(spec_.depth) + " reached";
    return {};
  }
  std::vector<Cell> split;
  std::uint64_t at_resolution = 0;  // cells that change but have no midpoint
  if (level == 0) {
    split = changing_grid_cells(value, at_resolution);
  } else {
    for (Cell& cell : pending_) {
      const Verdict v = verdict(cell, value);
      if (v == Verdict::splits) split.push_back(std::move(cell));
      at_resolution += v == Verdict::at_resolution;
    }
  }
  pending_.clear();
  if (split.empty()) {
    const std::string cells = level == 0 ? "of the grid" : "of level " + std::to_string(level);
    stop_reason_ = at_resolution == 0
                       ? "no cell " + cells + " changes"
                       : std::to_string(at_resolution) + " cell(s) " + cells +
                             " change but cannot be bisected further: their ends are adjacent "
                             "doubles, with no double between them";
    return {};
  }

  // Every point of a split cell's bisection, as digits 0, 1, 2 per refined axis; the points
  // whose digits are all 0 or 2 are the cell's corners.
  const std::size_t r = refined_axes_.size();
  std::size_t lattice = 1;
  for (std::size_t j = 0; j < r; ++j) lattice *= 3;
  std::vector<int> digits(r);
  const auto set_digits = [&](std::size_t p) {
    for (std::size_t j = 0; j < r; ++j, p /= 3) digits[j] = static_cast<int>(p % 3);
  };
  const auto is_corner = [&] {
    return std::all_of(digits.begin(), digits.end(), [](int d) { return d != 1; });
  };
  std::set<std::vector<double>> fresh;
  for (const Cell& cell : split) {
    for (std::size_t p = 0; p < lattice; ++p) {
      set_digits(p);
      if (is_corner()) continue;
      std::vector<double> point = lattice_point(cell, digits);
      if (known_.count(point) == 0) fresh.insert(std::move(point));
    }
  }
  if (refined_ + fresh.size() > spec_.max_jobs) {
    budget_reached_ = true;
    stop_reason_ = "level " + std::to_string(level + 1) + " would add " +
                   std::to_string(fresh.size()) + " jobs to the " + std::to_string(refined_) +
                   " refined ones, more than max_jobs " + std::to_string(spec_.max_jobs);
    return {};
  }
  std::vector<std::vector<double>> points;
  for (const auto& point : fresh) {
    known_.emplace(point, grid_jobs_ + refined_++);
    points.push_back(point);
  }
  level_ends_.push_back(refined_);

  // The 2^r sub-cells of each split cell: sub-cell s takes, along refined axis j, the lower
  // half (bit j of s clear) or the upper half; its corner c sits at digit bit_j(s) + bit_j(c).
  for (const Cell& cell : split) {
    for (std::size_t s = 0; s < (std::size_t{1} << r); ++s) {
      Cell sub;
      std::vector<int> at(r, 0);
      for (std::size_t j = 0; j < r; ++j) at[j] = static_cast<int>(s >> j & 1);
      sub.lower = lattice_point(cell, at);
      for (auto& d : at) ++d;
      sub.upper = lattice_point(cell, at);
      sub.corners.resize(std::size_t{1} << r);
      for (std::size_t c = 0; c < sub.corners.size(); ++c) {
        for (std::size_t j = 0; j < r; ++j) {
          digits[j] = static_cast<int>((s >> j & 1) + (c >> j & 1));
        }
        if (is_corner()) {
          std::size_t parent = 0;
          for (std::size_t j = 0; j < r; ++j)
            parent |= static_cast<std::size_t>(digits[j] / 2) << j;
          sub.corners[c] = cell.corners[parent];
        } else {
          sub.corners[c] = known_.at(lattice_point(cell, digits));
        }
      }
      pending_.push_back(std::move(sub));
    }
  }
  return points;
}

}  // namespace oddsweep
