// Adaptive refinement of a product sweep (the `refine:` block, configs/README.md): after the
// grid, the cells where the observable changes are bisected, level after level.
//
// A cell is the box between neighbouring values of every refined axis (the axes need not be
// uniform); along an axis that is not refined it is one value of that axis. Its 2^r corners
// (r refined axes) are jobs. It splits when its corners' values change (cell_changes). Splitting
// halves every refined interval at (a + b)/2, computed from the cell's own bounds so that a
// point has the same bits whichever neighbour makes it: the 3^r - 2^r points of the bisection
// that are not corners are new, deduplicated across the cells of the level (and against the
// points of earlier levels), ordered lexicographically by their coordinates (the sweep's axes
// in file order) and numbered after the grid: job grid_jobs, grid_jobs + 1, ... Level L + 1
// looks only at the 2^r sub-cells of the cells split at level L.
//
// Refinement stops when no cell changes (or those that change have adjacent doubles for ends,
// so no midpoint), after `depth` levels, or before a level that would take the refined jobs
// beyond `max_jobs` (that level is not run, and stop_reason says so). A level is a function
// of the values of earlier jobs only, so the same values give the same levels, points and
// indices: a resumed run rebuilds them from the journal, and the thread or rank count
// changes nothing.
#pragma once

#include "study.hpp"

#include <cstdint>
#include <functional>
#include <map>
#include <span>
#include <string>
#include <vector>

namespace oddsweep {

/// Whether the values at the corners of a cell call for splitting it. class: any two differ;
/// sign: any two differ in sign (-, 0, +); in both NaN (a failed job) is a class of its own.
/// jump: the finite values span more than the tolerance, or a NaN stands beside a finite value.
bool cell_changes(const RefineSpec& spec, std::span<const double> corner_values);

class Refinement {
 public:
  /// `axes`: the sweep's, in file order (a product sweep, every refined axis strictly
  /// monotonic: parse_study checks both).
  Refinement(const RefineSpec& spec, const std::vector<Axis>& axes);

  /// The points of the next level, as axis values in the sweep's order, lexicographic; their
  /// jobs are numbered on from grid_jobs() + refined_jobs() before the call. `value(job)` is
  /// the refined observable of any earlier job (NaN when it failed). Empty when refinement
  /// has ended (finished() is then true).
  std::vector<std::vector<double>> next_level(const std::function<double(std::uint64_t)>& value);

  bool finished() const { return !stop_reason_.empty(); }
  /// Why refinement ended, e.g. "depth 4 reached" ("" while it goes on).
  const std::string& stop_reason() const { return stop_reason_; }
  /// Whether it ended before a level that would have exceeded max_jobs.
  bool budget_reached() const { return budget_reached_; }
  /// Levels produced so far.
  int levels() const { return static_cast<int>(level_ends_.size()); }
  std::uint64_t grid_jobs() const { return grid_jobs_; }
  std::uint64_t refined_jobs() const { return refined_; }
  /// The level (1, 2, ...) of refined job `job` (grid_jobs() <= job < grid_jobs() +
  /// refined_jobs()).
  int level_of(std::uint64_t job) const;

 private:
  struct Cell {
    std::vector<double> lower, upper;  ///< per sweep axis (equal along an axis not refined)
    std::vector<std::uint64_t>
        corners;  ///< 2^r jobs; bit j of the position: refined axis j at upper
  };
  /// What a cell's corners call for: nothing, a split, or a split its bounds cannot take
  /// (the ends of a refined interval are adjacent doubles).
  enum class Verdict { same, splits, at_resolution };
  Verdict verdict(const Cell& cell, const std::function<double(std::uint64_t)>& value) const;
  /// The cells of the grid that split (level 0); counts those that change but cannot.
  std::vector<Cell> changing_grid_cells(const std::function<double(std::uint64_t)>& value,
                                        std::uint64_t& at_resolution) const;
  /// The point of `cell`'s bisection at `digits` (per refined axis: 0 lower, 1 middle, 2 upper).
  std::vector<double> lattice_point(const Cell& cell, std::span<const int> digits) const;

  RefineSpec spec_;
  std::vector<Axis> axes_;
  std::vector<std::size_t> refined_axes_;  ///< positions in axes_
  std::vector<std::uint64_t> strides_;     ///< row-major strides of the grid
  std::uint64_t grid_jobs_ = 1;
  std::uint64_t refined_ = 0;
  std::map<std::vector<double>, std::uint64_t> known_;  ///< refined point -> its job
  std::vector<Cell> pending_;                           ///< sub-cells of the last level's splits
  std::vector<std::uint64_t> level_ends_;               ///< refined jobs after each level
  std::string stop_reason_;
  bool budget_reached_ = false;
};

}  // namespace oddsweep
