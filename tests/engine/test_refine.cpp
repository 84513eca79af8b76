// Adaptive refinement's cells (engine/study/refine.hpp), on known boundaries: a step in 1-D,
// a straight line in 2-D, a plane in 3-D. Each level's points are exact midpoints, new, unique
// and in lexicographic order; the boundary ends up bracketed by the final cell size; depth and
// budget stop it; the same values give the same points. Then the refine block's schema.
#include "error.hpp"
#include "plan.hpp"
#include "refine.hpp"
#include "study.hpp"
#include "study_test_models.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <set>
#include <string>
#include <vector>

namespace oddsweep {
namespace {

std::vector<double> linspace(double a, double b, int n) {
  std::vector<double> v;
  for (int i = 0; i < n; ++i) v.push_back(a + (b - a) * i / (n - 1));
  return v;
}

RefineSpec class_spec(std::vector<std::string> axes, int depth, std::uint64_t max_jobs = 100000) {
  RefineSpec spec;
  spec.observable = "class";
  spec.axes = std::move(axes);
  spec.depth = depth;
  spec.max_jobs = max_jobs;
  return spec;
}

/// Every job's coordinates (the grid row-major, then the refined points level by level) and
/// the refinement that made them from `field`.
struct Refined {
  std::vector<std::vector<double>> points;
  std::vector<std::size_t> level_sizes;
  Refinement refinement;

  Refined(const RefineSpec& spec, const std::vector<Axis>& axes,
          const std::function<double(const std::vector<double>&)>& field)
      : refinement(spec, axes) {
    std::vector<std::size_t> at(axes.size(), 0);
    for (;;) {
      std::vector<double> p;
      for (std::size_t k = 0; k < axes.size(); ++k) p.push_back(axes[k].values[at[k]]);
      points.push_back(p);
      std::size_t k = axes.size();
      while (k-- > 0 && ++at[k] == axes[k].values.size()) at[k] = 0;
      if (k == static_cast<std::size_t>(-1)) break;
    }
    const auto value = [&](std::uint64_t job) { return field(points.at(job)); };
    for (auto level = refinement.next_level(value); !level.empty();
         level = refinement.next_level(value)) {
      level_sizes.push_back(level.size());
      points.insert(points.end(), level.begin(), level.end());
    }
  }
  std::size_t grid() const { return refinement.grid_jobs(); }
};

/// Among the points whose coordinate `across` is `fixed`: the largest coordinate `along` of
/// class 0 and the smallest of class 1 (a boundary crossing the line lies between them).
std::pair<double, double> bracket(const Refined& run, std::size_t along, std::size_t across,
                                  double fixed,
                                  const std::function<double(const std::vector<double>&)>& field) {
  double below = -std::numeric_limits<double>::infinity();
  double above = std::numeric_limits<double>::infinity();
  for (const auto& p : run.points) {
    if (p[across] != fixed) continue;
    if (field(p) == 0) {
      below = std::max(below, p[along]);
    } else {
      above = std::min(above, p[along]);
    }
  }
  return {below, above};
}

TEST(Refine, OneDimensionalStepIsBracketedByHalvingOneCellALevel) {
  const std::vector<Axis> axes{{"x", {0, 1, 2, 3, 4}}};
  const auto step = [](const std::vector<double>& p) { return p[0] > 1.3 ? 1.0 : 0.0; };
  const Refined run(class_spec({"x"}, 6), axes, step);
  // One cell changes at each level: its midpoint is the level's one point, at exact halves.
  EXPECT_EQ(run.level_sizes, (std::vector<std::size_t>(6, 1)));
  const std::vector<double> expected{1.5, 1.25, 1.375, 1.3125, 1.28125, 1.296875};
  for (std::size_t k = 0; k < expected.size(); ++k) EXPECT_EQ(run.points[5 + k][0], expected[k]);
  EXPECT_EQ(run.refinement.stop_reason(), "depth 6 reached");
  EXPECT_FALSE(run.refinement.budget_reached());
  EXPECT_EQ(run.refinement.level_of(5), 1);
  EXPECT_EQ(run.refinement.level_of(10), 6);
  EXPECT_THROW(run.refinement.level_of(4), Error);
  EXPECT_THROW(run.refinement.level_of(11), Error);
}

TEST(Refine, TwoDimensionalLineIsBracketedWithinTheFinalCellOnEveryGridColumn) {
  // A 5 x 5 grid on the unit square, the boundary y = 0.37 + 0.2 x; depth 5: cells of 1/128.
  const std::vector<Axis> axes{{"x", linspace(0, 1, 5)}, {"y", linspace(0, 1, 5)}};
  const auto field = [](const std::vector<double>& p) {
    return p[1] > 0.37 + 0.2 * p[0] ? 1.0 : 0.0;
  };
  const int depth = 5;
  const Refined run(class_spec({"x", "y"}, depth), axes, field);
  const double final_cell = 0.25 / (1 << depth);
  for (double x : axes[0].values) {
    const auto [below, above] = bracket(run, 1, 0, x, field);
    EXPECT_LE(above - below, final_cell) << "x = " << x;
    EXPECT_LT(below, 0.37 + 0.2 * x);
    EXPECT_GE(above, 0.37 + 0.2 * x);
  }
  // Points are unique, none is a grid point, and each level is in lexicographic order.
  const std::set<std::vector<double>> unique(run.points.begin(), run.points.end());
  EXPECT_EQ(unique.size(), run.points.size());
  std::size_t first = run.grid();
  for (std::size_t n : run.level_sizes) {
    EXPECT_TRUE(std::is_sorted(run.points.begin() + static_cast<long>(first),
                               run.points.begin() + static_cast<long>(first + n)));
    first += n;
  }
  // The uniform grid of the same final cell has 129 x 129 points: refinement needs far fewer.
  const std::size_t uniform = 129 * 129;
  EXPECT_LT(10 * run.points.size(), uniform) << run.points.size() << " jobs";
}

TEST(Refine, ThreeDimensionalPlaneSplitsOnlyTheCellsItCrosses) {
  const std::vector<Axis> axes{
      {"x", linspace(0, 1, 3)}, {"y", linspace(0, 1, 3)}, {"z", linspace(0, 1, 3)}};
  const auto field = [](const std::vector<double>& p) {
    return p[0] + p[1] + p[2] > 1.3 ? 1.0 : 0.0;
  };
  const Refined run(class_spec({"x", "y", "z"}, 4), axes, field);
  const std::set<std::vector<double>> unique(run.points.begin(), run.points.end());
  EXPECT_EQ(unique.size(), run.points.size());
  ASSERT_EQ(run.level_sizes.size(), 4u);
  // Level 1: the plane crosses 7 of the 8 cells, all but the far one (x + y + z >= 1.5
  // there). Their bisections, deduplicated, are the 5^3 - 3^3 points of the whole grid's but
  // the 7 that only the far cell has: its centre, 3 outer face centres, 3 outer edge midpoints.
  EXPECT_EQ(run.level_sizes[0], 125u - 27u - 7u);
  // On the diagonal x = y = z the boundary is at 1.3/3, bracketed within the final cell.
  double below = 0, above = 1;
  for (const auto& p : run.points) {
    if (p[0] != p[1] || p[1] != p[2]) continue;
    if (field(p) == 0)
      below = std::max(below, p[0]);
    else
      above = std::min(above, p[0]);
  }
  EXPECT_LE(above - below, 0.5 / 16);
  EXPECT_LT(below, 1.3 / 3);
  EXPECT_GE(above, 1.3 / 3);
  // A surface in a volume: the saving grows with depth (33^3 points at the final cell).
  EXPECT_LT(4 * run.points.size(), 33u * 33u * 33u) << run.points.size() << " jobs";
}

TEST(Refine, TheSameValuesGiveTheSamePointsBitForBit) {
  const std::vector<Axis> axes{{"x", {0.1, 0.35, 0.9}}, {"y", {-1, 0.3, 2}}};
  const auto field = [](const std::vector<double>& p) {
    return std::floor(3 * std::sin(4 * p[0] + p[1]));
  };
  const Refined a(class_spec({"x", "y"}, 4), axes, field);
  const Refined b(class_spec({"x", "y"}, 4), axes, field);
  EXPECT_EQ(a.points, b.points);
  EXPECT_EQ(a.level_sizes, b.level_sizes);
  // Midpoints of non-uniform cells are (a + b)/2 of the cell's own bounds.
  EXPECT_NE(std::find(a.points.begin(), a.points.end(), std::vector<double>{(0.1 + 0.35) / 2, 0.3}),
            a.points.end());
}

TEST(Refine, AnAxisNotRefinedKeepsItsGridValues) {
  const std::vector<Axis> axes{{"Q", {1, 2, 4}}, {"x", linspace(0, 1, 5)}};
  // The step moves with Q: refinement runs along x on each Q separately.
  const auto field = [](const std::vector<double>& p) {
    return p[1] > 0.1 * p[0] + 0.07 ? 1.0 : 0.0;
  };
  const Refined run(class_spec({"x"}, 4), axes, field);
  for (std::size_t j = run.grid(); j < run.points.size(); ++j) {
    EXPECT_TRUE(run.points[j][0] == 1 || run.points[j][0] == 2 || run.points[j][0] == 4);
  }
  EXPECT_EQ(run.level_sizes, (std::vector<std::size_t>(4, 3)));  // one cell per Q a level
  for (double q : axes[0].values) {
    const auto [below, above] = bracket(run, 1, 0, q, field);
    EXPECT_LE(above - below, 0.25 / 16);
    EXPECT_LT(below, 0.1 * q + 0.07);
    EXPECT_GE(above, 0.1 * q + 0.07);
  }
}

TEST(Refine, JumpSplitsOnALargeChangeOrAFailureBesideAValue) {
  RefineSpec spec = class_spec({"x"}, 1);
  spec.criterion = RefineCriterion::jump;
  spec.tolerance = 0.5;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(cell_changes(spec, std::vector<double>{1.0, 1.5}));
  EXPECT_TRUE(cell_changes(spec, std::vector<double>{1.0, 1.5000001}));
  EXPECT_TRUE(cell_changes(spec, std::vector<double>{1.0, nan}));
  EXPECT_FALSE(cell_changes(spec, std::vector<double>{nan, nan}));
  spec.criterion = RefineCriterion::class_change;
  EXPECT_TRUE(cell_changes(spec, std::vector<double>{1.0, 1.0000001}));
  EXPECT_TRUE(cell_changes(spec, std::vector<double>{1.0, nan}));
  EXPECT_FALSE(cell_changes(spec, std::vector<double>{nan, nan, nan, nan}));
  EXPECT_FALSE(cell_changes(spec, std::vector<double>{2.0, 2.0, 2.0, 2.0}));
  spec.criterion = RefineCriterion::sign;
  EXPECT_FALSE(cell_changes(spec, std::vector<double>{0.1, 3.0, 1e-300, 7.0}));
  EXPECT_TRUE(cell_changes(spec, std::vector<double>{0.1, -3.0}));
  EXPECT_TRUE(cell_changes(spec, std::vector<double>{0.1, 0.0}));
  EXPECT_TRUE(cell_changes(spec, std::vector<double>{0.1, nan}));
  EXPECT_FALSE(cell_changes(spec, std::vector<double>{nan, nan}));

  // A smooth ramp of height 4 over [1, 2]: jump 0.5 refines where it rises, until each cell
  // rises by at most 0.5 (cells of 1/8: level 3), and stops there.
  spec.criterion = RefineCriterion::jump;
  spec.depth = 10;
  const auto ramp = [](const std::vector<double>& p) { return 4 * std::clamp(p[0] - 1, 0.0, 1.0); };
  const Refined run(spec, {{"x", {0, 1, 2, 3}}}, ramp);
  EXPECT_EQ(run.level_sizes, (std::vector<std::size_t>{1, 2, 4}));
  EXPECT_EQ(run.refinement.stop_reason(), "no cell of level 3 changes");
}

TEST(Refine, TheBudgetStopsBeforeALevelThatWouldExceedIt) {
  const std::vector<Axis> axes{{"x", linspace(0, 1, 5)}, {"y", linspace(0, 1, 5)}};
  const auto field = [](const std::vector<double>& p) {
    return p[1] > 0.37 + 0.2 * p[0] ? 1.0 : 0.0;
  };
  const Refined full(class_spec({"x", "y"}, 3), axes, field);
  ASSERT_EQ(full.level_sizes.size(), 3u);
  const std::uint64_t two_levels = full.level_sizes[0] + full.level_sizes[1];
  const Refined capped(class_spec({"x", "y"}, 3, two_levels + full.level_sizes[2] - 1), axes,
                       field);
  EXPECT_EQ(capped.level_sizes,
            (std::vector<std::size_t>{full.level_sizes[0], full.level_sizes[1]}));
  EXPECT_TRUE(capped.refinement.budget_reached());
  EXPECT_EQ(capped.refinement.refined_jobs(), two_levels);
  EXPECT_NE(capped.refinement.stop_reason().find("more than max_jobs"), std::string::npos);
  // The levels run are those of the uncapped refinement.
  EXPECT_TRUE(std::equal(capped.points.begin(), capped.points.end(), full.points.begin()));
}

TEST(Refine, NoChangeOnTheGridRefinesNothing) {
  const Refined run(class_spec({"x"}, 3), {{"x", {0, 1, 2}}},
                    [](const std::vector<double>&) { return 1.0; });
  EXPECT_TRUE(run.level_sizes.empty());
  EXPECT_EQ(run.refinement.stop_reason(), "no cell of the grid changes");
}

// A changing cell whose ends are adjacent doubles has no midpoint: refinement stops there and
// says so, instead of claiming that nothing changes.
TEST(Refine, CellsBetweenAdjacentDoublesStopWithTheirReason) {
  const double a = 1.0;
  const double b = std::nextafter(a, 2.0);
  const auto step = [&](const std::vector<double>& p) { return p[0] > a ? 1.0 : 0.0; };
  const Refined grid(class_spec({"x"}, 3), {{"x", {0.0, a, b}}}, step);
  EXPECT_TRUE(grid.level_sizes.empty());
  EXPECT_EQ(grid.refinement.stop_reason(),
            "1 cell(s) of the grid change but cannot be bisected further: their ends are "
            "adjacent doubles, with no double between them");
  // At a later level: the cell [a, a + 2 ulp] splits once, and its halves are adjacent.
  const double c = std::nextafter(b, 2.0);
  const Refined level(class_spec({"x"}, 3), {{"x", {a, c}}}, step);
  EXPECT_EQ(level.level_sizes, (std::vector<std::size_t>{1}));
  EXPECT_EQ(level.refinement.stop_reason(),
            "1 cell(s) of level 1 change but cannot be bisected further: their ends are "
            "adjacent doubles, with no double between them");
}

// ---- the schema ---------------------------------------------------------------------------

class RefineBlock : public ::testing::Test {
 protected:
  Study parse(const std::string& body) {
    return parse_study_text("study: r\nmodel: toy\n" + body, "r.yaml", registry_);
  }
  std::string error(const std::string& body) {
    try {
      parse(body);
    } catch (const StudyError& e) {
      return e.what();
    }
    return "";
  }
  ModelRegistry registry_ = test_models::registry();
};

TEST_F(RefineBlock, ReadsEveryKeyAndAppendsPointsAfterTheGrid) {
  const Study study = parse(
      "sweep:\n  kappa: [1, 2, 3]\n  Gamma: [0.1, 0.2]\n"
      "refine: {observable: amplitude, criterion: jump, tolerance: 0.1, axes: [Gamma], depth: 3, "
      "max_jobs: 50}\n");
  ASSERT_TRUE(study.refine);
  EXPECT_EQ(study.refine->observable, "amplitude");
  EXPECT_EQ(study.refine->criterion, RefineCriterion::jump);
  EXPECT_EQ(study.refine->tolerance, 0.1);
  EXPECT_EQ(study.refine->axes, (std::vector<std::string>{"Gamma"}));
  EXPECT_EQ(study.refine->depth, 3);
  EXPECT_EQ(study.refine->max_jobs, 50u);
  Plan plan(study, test_models::registry().find("toy"));
  EXPECT_EQ(plan.grid_job_count(), 6u);
  EXPECT_EQ(plan.job_capacity(), 56u);
  const std::vector<std::vector<double>> points{{1, 0.15}, {2, 0.15}};
  plan.append_points(points);
  EXPECT_EQ(plan.job_count(), 8u);
  EXPECT_EQ(plan.axis_values(7), (std::vector<double>{2, 0.15}));
  EXPECT_EQ(plan.axis_values(5), (std::vector<double>{3, 0.2}));
}

TEST_F(RefineBlock, RefusesWhatCannotBeRefinedWithItsPlace) {
  const std::string sweep = "sweep:\n  kappa: [1, 2, 3]\n  Gamma: [0.1, 0.2, 0.3]\n";
  EXPECT_EQ(error(sweep + "refine: {observable: amplitude, depth: 2, spacing: 3}\n"),
            "r.yaml:6:43: refine.spacing: unknown key (allowed: observable, criterion, "
            "tolerance, axes, depth, max_jobs)");
  EXPECT_EQ(error(sweep + "refine: {observable: amplitude}\n"),
            "r.yaml:6:9: refine.depth: required key is missing (the levels of bisection, from 1 "
            "to 30)");
  EXPECT_NE(error(sweep + "refine: {observable: nope, depth: 2}\n")
                .find("is not one of the "
                      "observables"),
            std::string::npos);
  EXPECT_NE(error(sweep + "refine: {observable: amplitude, axes: [I], depth: 2}\n")
                .find("'I' is not an axis of the sweep (axes: kappa, Gamma)"),
            std::string::npos);
  EXPECT_NE(error(sweep + "refine: {observable: amplitude, tolerance: 1, depth: 2}\n")
                .find("only for criterion: jump"),
            std::string::npos);
  EXPECT_NE(error(sweep + "refine: {observable: amplitude, criterion: jump, depth: 2}\n")
                .find("tolerance: required key is missing"),
            std::string::npos);
  EXPECT_NE(error(sweep + "refine: {observable: amplitude, depth: 31}\n").find("from 1 to 30"),
            std::string::npos);
  EXPECT_NE(error(sweep + "combine: zip\nrefine: {observable: amplitude, depth: 2}\n")
                .find("refines the cells of a product sweep, not a zip"),
            std::string::npos);
  EXPECT_NE(error("sweep:\n  kappa: [1, 3, 2]\nrefine: {observable: amplitude, depth: 2}\n")
                .find("strictly ascending or descending"),
            std::string::npos);
}

}  // namespace
}  // namespace oddsweep
