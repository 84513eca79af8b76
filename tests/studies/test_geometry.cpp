// Geometry builders: rest angles and lengths, honeycomb counts, vertex-disjoint motors,
// mirror symmetry, validation messages.
#include "geometry.hpp"

#include "error.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <set>
#include <tuple>
#include <utility>
#include <vector>

namespace os = oddsweep::studies;
using std::numbers::pi;

namespace {

double bond_length(const os::Geometry& g, const os::Bond& b) {
  return std::hypot(g.vertices[b.j].x - g.vertices[b.i].x, g.vertices[b.j].y - g.vertices[b.i].y);
}

/// Index of the vertex of `g` at (x, y) to 1e-12 m, or -1.
int vertex_at(const os::Geometry& g, double x, double y) {
  for (std::size_t v = 0; v < g.vertices.size(); ++v) {
    if (std::abs(g.vertices[v].x - x) < 1e-12 && std::abs(g.vertices[v].y - y) < 1e-12) {
      return static_cast<int>(v);
    }
  }
  return -1;
}

/// The permutation p with mirror(g) vertex v at the position of g's vertex p[v]; asserts
/// that it exists, and that bonds, hinges (with rest angles) and motor rings map onto g's.
void expect_mirror_symmetric(const os::Geometry& g, double x0) {
  const os::Geometry m = os::mirror(g, x0);
  std::vector<int> p(g.vertices.size());
  for (std::size_t v = 0; v < g.vertices.size(); ++v) {
    p[v] = vertex_at(g, m.vertices[v].x, m.vertices[v].y);
    ASSERT_GE(p[v], 0) << "mirror image of vertex " << v << " is not a vertex";
    EXPECT_EQ(m.vertices[v].anchored(), g.vertices[p[v]].anchored());
  }
  std::set<std::pair<int, int>> bonds;
  for (const auto& b : g.bonds) bonds.insert(std::minmax(b.i, b.j));
  for (const auto& b : m.bonds) EXPECT_TRUE(bonds.count(std::minmax(p[b.i], p[b.j])));
  std::map<std::tuple<int, int, int>, double> hinges;
  for (const auto& h : g.hinges) hinges[{h.i, h.j, h.l}] = h.rest_angle;
  for (const auto& h : m.hinges) {
    const auto it = hinges.find({p[h.i], p[h.j], p[h.l]});
    ASSERT_NE(it, hinges.end()) << "mirrored hinge is not a hinge of the original";
    EXPECT_NEAR(it->second, h.rest_angle, 1e-12);
  }
  // Motor rings: the same sets of hinges (as vertex triples), in the same cyclic order.
  auto ring_key = [](const os::Geometry& geo, const os::MotorRing& r, const std::vector<int>& map) {
    std::vector<std::tuple<int, int, int>> key;
    for (int h : r.hinges) {
      const auto& x = geo.hinges[h];
      key.emplace_back(map[x.i], map[x.j], map[x.l]);
    }
    std::rotate(key.begin(), std::min_element(key.begin(), key.end()), key.end());
    return key;
  };
  std::vector<int> identity(g.vertices.size());
  for (std::size_t v = 0; v < identity.size(); ++v) identity[v] = static_cast<int>(v);
  std::set<std::vector<std::tuple<int, int, int>>> rings;
  for (const auto& r : g.motor_rings) rings.insert(ring_key(g, r, identity));
  ASSERT_EQ(m.motor_rings.size(), g.motor_rings.size());
  for (const auto& r : m.motor_rings) EXPECT_TRUE(rings.count(ring_key(m, r, p)));
}

}  // namespace

TEST(Ring, HexagonAndDodecagonRestAnglesLengthsAndOrientation) {
  for (int n : {6, 12}) {
    const os::Geometry g = os::ring(n, 0.075, 0.2, true);
    ASSERT_EQ(g.vertices.size(), static_cast<std::size_t>(n));
    ASSERT_EQ(g.hinges.size(), static_cast<std::size_t>(n));
    for (const auto& b : g.bonds) EXPECT_NEAR(bond_length(g, b), 0.075, 1e-15);
    for (const auto& h : g.hinges) {
      EXPECT_DOUBLE_EQ(h.rest_angle, (n - 2) * pi / n);
      EXPECT_NEAR(os::hinge_angle(g, h), (n - 2) * pi / n, 1e-14);  // interior angle, positive
    }
    EXPECT_NEAR(g.vertices[0].y, g.vertices[1].y, 1e-15);  // flat bottom face
    EXPECT_LT(g.vertices[0].x, g.vertices[1].x);           // counter-clockwise
    ASSERT_EQ(g.motor_rings.size(), 1u);
    EXPECT_TRUE(g.motor_rings[0].closed);
  }
  EXPECT_NEAR(os::ring(6, 0.075, 0.2, false).hinges[0].rest_angle, 2 * pi / 3, 1e-15);
}

TEST(Ring, IsMirrorSymmetricAboutItsCentre) {
  expect_mirror_symmetric(os::ring(6, 0.075, 0.2, true, 0.3, 0.1), 0.3);
  expect_mirror_symmetric(os::ring(12, 0.075, 0.2, true), 0.0);
}

TEST(OpenChain, AnglesAreTheSignedHingeAngles) {
  const std::vector<double> angles{pi, 2.0, -2.5, 3.0};
  const os::Geometry g = os::open_chain(angles, 0.1, 0.3, true);
  ASSERT_EQ(g.vertices.size(), 6u);
  ASSERT_EQ(g.hinges.size(), 4u);
  for (std::size_t h = 0; h < angles.size(); ++h) {
    EXPECT_NEAR(std::remainder(os::hinge_angle(g, g.hinges[h]) - angles[h], 2 * pi), 0.0, 1e-14);
    EXPECT_EQ(g.hinges[h].j, static_cast<int>(h) + 1);
  }
  for (const auto& b : g.bonds) EXPECT_NEAR(bond_length(g, b), 0.1, 1e-15);
  ASSERT_EQ(g.motor_rings.size(), 1u);
  EXPECT_FALSE(g.motor_rings[0].closed);
  EXPECT_EQ(g.motor_rings[0].hinges, (std::vector<int>{0, 1, 2, 3}));
  // A chain bent left (theta < pi) turns counter-clockwise.
  const os::Geometry bent = os::open_chain({pi / 2}, 1.0, 1.0, false);
  EXPECT_NEAR(bent.vertices[2].x, 1.0, 1e-15);
  EXPECT_NEAR(bent.vertices[2].y, 1.0, 1e-15);
}

TEST(Honeycomb, CountsOfSmallPatches) {
  // Hand counts: hexagons H, vertices V (Euler: V - E + H = 1), bonds E, hinges = 3 n3 + n2.
  struct Case {
    int rows, columns;
    std::size_t vertices, bonds, hinges, hexagons, motors;
  };
  for (const Case& c : {Case{1, 1, 6, 6, 6, 1, 1}, Case{1, 2, 10, 11, 14, 2, 0},
                        Case{2, 3, 19, 23, 35, 5, 1}, Case{3, 3, 28, 35, 56, 8, 2}}) {
    os::HoneycombOptions o;
    o.rows = c.rows;
    o.columns = c.columns;
    const os::Geometry g = os::honeycomb(o);
    EXPECT_EQ(g.vertices.size(), c.vertices) << c.rows << "x" << c.columns;
    EXPECT_EQ(g.bonds.size(), c.bonds) << c.rows << "x" << c.columns;
    EXPECT_EQ(g.hinges.size(), c.hinges) << c.rows << "x" << c.columns;
    EXPECT_EQ(os::honeycomb_cells(o).vertices.size(), c.hexagons);
    EXPECT_EQ(g.motor_rings.size(), c.motors) << c.rows << "x" << c.columns;
    EXPECT_EQ(g.vertices.size() + c.hexagons, g.bonds.size() + 1);  // Euler
  }
}

TEST(Honeycomb, RestGeometryAndHingesPerVertex) {
  const os::HoneycombOptions o{.rows = 4, .columns = 5};
  const os::Geometry g = os::honeycomb(o);
  for (const auto& b : g.bonds) EXPECT_NEAR(bond_length(g, b), o.a, 1e-14);
  std::vector<int> degree(g.vertices.size(), 0), hinges(g.vertices.size(), 0);
  for (const auto& b : g.bonds) ++degree[b.i], ++degree[b.j];
  std::vector<double> angle_sum(g.vertices.size(), 0.0);
  for (const auto& h : g.hinges) {
    EXPECT_NEAR(h.rest_angle, 2 * pi / 3, 1e-12);
    EXPECT_NEAR(os::hinge_angle(g, h), h.rest_angle, 1e-12);
    ++hinges[h.j];
    angle_sum[h.j] += h.rest_angle;
  }
  for (std::size_t v = 0; v < g.vertices.size(); ++v) {
    ASSERT_TRUE(degree[v] == 2 || degree[v] == 3);
    EXPECT_EQ(hinges[v], degree[v] == 3 ? 3 : 1);
    if (degree[v] == 3) {
      EXPECT_NEAR(angle_sum[v], 2 * pi, 1e-12);
    }
  }
  // Listed bottom to top, then left to right.
  for (std::size_t v = 1; v < g.vertices.size(); ++v) {
    const auto& a = g.vertices[v - 1];
    const auto& b = g.vertices[v];
    EXPECT_TRUE(a.y < b.y - 1e-12 || (std::abs(a.y - b.y) < 1e-12 && a.x < b.x));
  }
}

TEST(Honeycomb, MotorsAreVertexDisjointAndCoverEveryInteriorVertexOnce) {
  const os::HoneycombOptions o{.rows = 7, .columns = 10};
  const os::Geometry g = os::honeycomb(o);
  const os::HoneycombCells cells = os::honeycomb_cells(o);
  std::vector<int> motors(g.vertices.size(), 0), cells_at(g.vertices.size(), 0);
  for (const auto& ring : g.motor_rings) {
    ASSERT_EQ(ring.hinges.size(), 6u);
    EXPECT_TRUE(ring.closed);
    for (int h : ring.hinges) ++motors[g.hinges[h].j];
    // Listed counter-clockwise: consecutive hinges share an arm, i of the next is the apex.
    for (std::size_t k = 0; k < 6; ++k) {
      const auto& a = g.hinges[ring.hinges[k]];
      const auto& b = g.hinges[ring.hinges[(k + 1) % 6]];
      EXPECT_EQ(a.l, b.j);
      EXPECT_EQ(b.i, a.j);
    }
  }
  for (const auto& corners : cells.vertices) {
    for (int v : corners) ++cells_at[v];
  }
  int interior = 0;
  for (std::size_t v = 0; v < g.vertices.size(); ++v) {
    EXPECT_LE(motors[v], 1) << "vertex " << v << " carries two motors";
    if (cells_at[v] == 3) {
      ++interior;
      EXPECT_EQ(motors[v], 1) << "interior vertex " << v << " has no motor";
    }
  }
  EXPECT_GT(interior, 60);
  // Colour classes of neighbouring hexagons differ.
  for (std::size_t a = 0; a < cells.vertices.size(); ++a) {
    for (std::size_t b = a + 1; b < cells.vertices.size(); ++b) {
      int shared = 0;
      for (int v : cells.vertices[a]) {
        shared +=
            static_cast<int>(std::count(cells.vertices[b].begin(), cells.vertices[b].end(), v));
      }
      if (shared > 0) {
        EXPECT_NE(cells.colour[a], cells.colour[b]);
      }
    }
  }
}

TEST(Honeycomb, PatchIsMirrorSymmetricForEveryWidth) {
  for (int columns : {2, 3, 4, 5, 10}) {
    const os::HoneycombOptions o{.rows = 5, .columns = columns, .anchor_bottom = true};
    const os::Geometry g = os::honeycomb(o);
    SCOPED_TRACE(columns);
    expect_mirror_symmetric(g, std::sqrt(3.0) * o.a * (columns - 1) / 2.0);
  }
}

TEST(Honeycomb, PaperSizedWallAndBottomAnchors) {
  // 5 rows of 10 / 9 hexagons: 1.30 m wide (paper: L = 1.28 m), 18 active hexagons (paper: ~17).
  const os::HoneycombOptions o{.rows = 5, .columns = 10, .anchor_bottom = true};
  const os::Geometry g = os::honeycomb(o);
  double left = 1e9, right = -1e9, bottom = 1e9;
  for (const auto& v : g.vertices) {
    left = std::min(left, v.x);
    right = std::max(right, v.x);
    bottom = std::min(bottom, v.y);
  }
  EXPECT_NEAR(right - left, 10 * std::sqrt(3.0) * o.a, 1e-12);
  EXPECT_EQ(g.motor_rings.size(), 18u);
  int anchored = 0;
  for (const auto& v : g.vertices) {
    EXPECT_EQ(v.anchored(), std::abs(v.y - bottom) < 1e-12);
    anchored += v.anchored();
  }
  EXPECT_EQ(anchored, 10);  // the bottom tips of row 0
}

TEST(Mirror, ReversesOrientationButKeepsAngles) {
  const os::Geometry g = os::open_chain({2.0, 2.5}, 0.1, 0.2, true);
  const os::Geometry m = os::mirror(g, 0.0);
  for (std::size_t v = 0; v < g.vertices.size(); ++v) {
    EXPECT_EQ(m.vertices[v].x, -g.vertices[v].x);
    EXPECT_EQ(m.vertices[v].y, g.vertices[v].y);
  }
  for (std::size_t h = 0; h < g.hinges.size(); ++h) {
    EXPECT_EQ(m.hinges[h].i, g.hinges[h].l);
    EXPECT_EQ(m.hinges[h].l, g.hinges[h].i);
    EXPECT_EQ(os::hinge_angle(m, m.hinges[h]), os::hinge_angle(g, g.hinges[h]));
  }
  EXPECT_EQ(m.motor_rings[0].hinges, (std::vector<int>{1, 0}));
}

TEST(Validate, NamesTheProblem) {
  os::Geometry g = os::ring(6, 0.075, 0.2, true);
  auto message = [](const os::Geometry& bad) -> std::string {
    try {
      os::validate(bad);
    } catch (const oddsweep::ModelError& e) {
      return e.what();
    }
    return "";
  };
  os::Geometry bad = g;
  bad.bonds.push_back({0, 9, 0.075});
  EXPECT_NE(message(bad).find("bond 6 (0, 9) names a vertex outside 0..5"), std::string::npos);
  bad = g;
  bad.hinges.push_back({0, 2, 4, 1.0});
  EXPECT_NE(message(bad).find("hinge 6 (0, 2, 4) has an arm that is not a bond"),
            std::string::npos);
  bad = g;
  bad.motor_rings.push_back({{3, 4, 5}, true});
  EXPECT_NE(message(bad).find("lists hinge 3, already in motor ring 0"), std::string::npos);
  bad = g;
  bad.motor_rings[0] = {{0, 1}, true};
  EXPECT_NE(message(bad).find("closed with fewer than 3 hinges"), std::string::npos);
  bad = g;
  bad.vertices[2].mass = 0.0;
  EXPECT_NE(message(bad).find("vertex 2 has mass"), std::string::npos);
  EXPECT_EQ(message(g), "");
}
