// Builders of lattice geometries (see geometry.hpp for the conventions).
//
// Honeycomb construction. A pointy-top hexagon of side a has corners at polar angles
// 30 + 60 k degrees about its centre; all corners and centres of the patch lie on the grid
//     x = (sqrt(3) a / 2) X,   y = (a / 2) Y,   X, Y integers,
// with hexagon (row r, column c) centred at X = 2c + (r mod 2), Y = 3r and corner offsets
// (dX, dY) = (0, 2), (-1, 1), (-1, -1), (0, -2), (1, -1), (1, 1) counter-clockwise from the
// top. Vertices shared by neighbouring hexagons are merged exactly on these integer keys.
// In axial coordinates q = (X - r) / 2, the six neighbours of a hexagon change q - r by
// +-1 or +-2, so colour = (q - r) mod 3 is a proper 3-colouring of the hexagons; the three
// hexagons around a vertex are mutual neighbours, so each colour class is vertex-disjoint
// and meets every vertex of degree 3 exactly once. The mirror X -> 2 (columns - 1) - X
// maps colour k to (columns - 1 - k) mod 3; the class with 2k = columns - 1 (mod 3), i.e.
// k = 2 (columns - 1) mod 3, is the one that is mirror invariant.
#include "geometry.hpp"

#include "error.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <string>
#include <tuple>
#include <utility>

namespace oddsweep::studies {

namespace {

std::string hinge_name(std::size_t h, const Hinge& hinge) {
  return "hinge " + std::to_string(h) + " (" + std::to_string(hinge.i) + ", " +
         std::to_string(hinge.j) + ", " + std::to_string(hinge.l) + ")";
}

std::pair<int, int> bond_key(int i, int j) { return {std::min(i, j), std::max(i, j)}; }

/// Adds one hinge per pair of angularly neighbouring arms at every vertex (the arm to l
/// followed counter-clockwise by the arm to i), with the rest angle of the current
/// positions; at a vertex of degree 2 only the angle below pi is a hinge.
void add_hinges_from_bonds(Geometry& g) {
  std::vector<std::vector<int>> neighbours(g.vertices.size());
  for (const Bond& b : g.bonds) {
    neighbours[b.i].push_back(b.j);
    neighbours[b.j].push_back(b.i);
  }
  for (std::size_t j = 0; j < g.vertices.size(); ++j) {
    auto& arms = neighbours[j];
    if (arms.size() < 2) continue;
    const Vertex& apex = g.vertices[j];
    auto polar = [&](int v) {
      return std::atan2(g.vertices[v].y - apex.y, g.vertices[v].x - apex.x);
    };
    std::sort(arms.begin(), arms.end(), [&](int p, int q) { return polar(p) < polar(q); });
    for (std::size_t k = 0; k < arms.size(); ++k) {
      Hinge h{arms[(k + 1) % arms.size()], static_cast<int>(j), arms[k], 0.0};
      double angle = hinge_angle(g, h);
      if (angle <= 0.0) angle += 2.0 * std::numbers::pi;
      if (arms.size() == 2 && angle >= std::numbers::pi) continue;
      h.rest_angle = angle;
      g.hinges.push_back(h);
    }
  }
}

}  // namespace

double hinge_angle(const Geometry& geometry, const Hinge& hinge) {
  const Vertex& i = geometry.vertices[hinge.i];
  const Vertex& j = geometry.vertices[hinge.j];
  const Vertex& l = geometry.vertices[hinge.l];
  const double ux = l.x - j.x, uy = l.y - j.y, wx = i.x - j.x, wy = i.y - j.y;
  return std::atan2(ux * wy - uy * wx, ux * wx + uy * wy);
}

void validate(const Geometry& g) {
  const int n = static_cast<int>(g.vertices.size());
  auto vertex_ok = [n](int v) { return v >= 0 && v < n; };
  for (std::size_t v = 0; v < g.vertices.size(); ++v) {
    const Vertex& x = g.vertices[v];
    if (!(x.mass > 0.0) || !std::isfinite(x.mass)) {
      throw ModelError("geometry: vertex " + std::to_string(v) + " has mass " +
                       std::to_string(x.mass) + " (must be positive)");
    }
    if (!(x.radius >= 0.0) || !std::isfinite(x.x) || !std::isfinite(x.y)) {
      throw ModelError("geometry: vertex " + std::to_string(v) +
                       " has a non-finite position or a negative radius");
    }
  }
  std::set<std::pair<int, int>> bonds;
  for (std::size_t b = 0; b < g.bonds.size(); ++b) {
    const Bond& bond = g.bonds[b];
    // built only for a message: every bond of a large wall passes
    const auto name = [&] {
      return "bond " + std::to_string(b) + " (" + std::to_string(bond.i) + ", " +
             std::to_string(bond.j) + ")";
    };
    if (!vertex_ok(bond.i) || !vertex_ok(bond.j)) {
      throw ModelError("geometry: " + name() + " names a vertex outside 0.." +
                       std::to_string(n - 1));
    }
    if (bond.i == bond.j) throw ModelError("geometry: " + name() + " joins a vertex to itself");
    if (!(bond.rest_length > 0.0)) {
      throw ModelError("geometry: " + name() + " has a non-positive rest length");
    }
    if (!bonds.insert(bond_key(bond.i, bond.j)).second) {
      throw ModelError("geometry: " + name() + " repeats an earlier bond");
    }
  }
  for (std::size_t h = 0; h < g.hinges.size(); ++h) {
    const Hinge& hinge = g.hinges[h];
    if (!vertex_ok(hinge.i) || !vertex_ok(hinge.j) || !vertex_ok(hinge.l)) {
      throw ModelError("geometry: " + hinge_name(h, hinge) + " names a vertex outside 0.." +
                       std::to_string(n - 1));
    }
    if (hinge.i == hinge.l || hinge.i == hinge.j || hinge.j == hinge.l) {
      throw ModelError("geometry: " + hinge_name(h, hinge) + " repeats a vertex");
    }
    if (!bonds.count(bond_key(hinge.i, hinge.j)) || !bonds.count(bond_key(hinge.j, hinge.l))) {
      throw ModelError("geometry: " + hinge_name(h, hinge) + " has an arm that is not a bond");
    }
    if (!std::isfinite(hinge.rest_angle)) {
      throw ModelError("geometry: " + hinge_name(h, hinge) + " has a non-finite rest angle");
    }
  }
  std::vector<int> ring_of(g.hinges.size(), -1);
  for (std::size_t r = 0; r < g.motor_rings.size(); ++r) {
    const MotorRing& ring = g.motor_rings[r];
    const std::string name = "motor ring " + std::to_string(r);
    if (ring.closed && ring.hinges.size() < 3) {
      throw ModelError("geometry: " + name +
                       " is closed with fewer than 3 hinges "
                       "(its motors would cancel); make it open");
    }
    for (int h : ring.hinges) {
      if (h < 0 || h >= static_cast<int>(g.hinges.size())) {
        throw ModelError("geometry: " + name + " names hinge " + std::to_string(h) +
                         " outside 0.." + std::to_string(g.hinges.size() - 1));
      }
      if (ring_of[h] >= 0) {
        throw ModelError("geometry: " + name + " lists hinge " + std::to_string(h) +
                         (ring_of[h] == static_cast<int>(r)
                              ? " twice"
                              : ", already in motor ring " + std::to_string(ring_of[h])));
      }
      ring_of[h] = static_cast<int>(r);
    }
  }
}

Geometry open_chain(const std::vector<double>& interior_angles, double a, double mass,
                    bool motorized) {
  Geometry g;
  const std::size_t n = interior_angles.size() + 2;
  double x = 0.0, y = 0.0, heading = 0.0;
  for (std::size_t v = 0; v < n; ++v) {
    g.vertices.push_back(Vertex{x, y, mass});
    if (v + 1 == n) break;
    if (v > 0) heading += std::numbers::pi - interior_angles[v - 1];
    x += a * std::cos(heading);
    y += a * std::sin(heading);
  }
  MotorRing motors{{}, false};
  for (std::size_t v = 0; v + 1 < n; ++v) {
    g.bonds.push_back(Bond{static_cast<int>(v), static_cast<int>(v + 1), a});
  }
  for (std::size_t j = 1; j + 1 < n; ++j) {
    const int jj = static_cast<int>(j);
    g.hinges.push_back(Hinge{jj - 1, jj, jj + 1, interior_angles[j - 1]});
    motors.hinges.push_back(jj - 1);
  }
  if (motorized && !motors.hinges.empty()) g.motor_rings.push_back(std::move(motors));
  validate(g);
  return g;
}

double ring_default_phase(int n) { return -std::numbers::pi / 2.0 - std::numbers::pi / n; }

Geometry ring(int n, double a, double mass, bool motorized, double cx, double cy) {
  return ring(n, a, mass, motorized, cx, cy, ring_default_phase(n));
}

Geometry ring(int n, double a, double mass, bool motorized, double cx, double cy, double phase) {
  if (n < 3) throw ModelError("ring: needs at least 3 vertices, got " + std::to_string(n));
  Geometry g;
  const double radius = a / (2.0 * std::sin(std::numbers::pi / n));
  const double rest = (n - 2) * std::numbers::pi / n;
  MotorRing motors{{}, true};
  for (int k = 0; k < n; ++k) {
    const double angle = phase + 2.0 * std::numbers::pi * k / n;
    g.vertices.push_back(
        Vertex{cx + radius * std::cos(angle), cy + radius * std::sin(angle), mass});
    g.bonds.push_back(Bond{k, (k + 1) % n, a});
    g.hinges.push_back(Hinge{(k + n - 1) % n, k, (k + 1) % n, rest});
    motors.hinges.push_back(k);
  }
  if (motorized) g.motor_rings.push_back(std::move(motors));
  validate(g);
  return g;
}

namespace {

/// The integer grid of the honeycomb construction (file comment).
struct HoneycombGrid {
  // Corner offsets counter-clockwise from the top corner.
  static constexpr int corner_dx[6] = {0, -1, -1, 0, 1, 1};
  static constexpr int corner_dy[6] = {2, 1, -1, -2, -1, 1};

  std::map<std::pair<int, int>, int> vertex_of;  ///< (Y, X) -> vertex index
  std::vector<std::pair<int, int>> hex_centre;   ///< (X, Y) per hexagon
  std::vector<int> hex_row;

  explicit HoneycombGrid(const HoneycombOptions& o) {
    if (o.rows < 1 || o.columns < 1 || (o.rows > 1 && o.columns < 2)) {
      throw ModelError(
          "honeycomb: needs rows >= 1 and columns >= 1 (columns >= 2 with more "
          "than one row), got rows = " +
          std::to_string(o.rows) + ", columns = " + std::to_string(o.columns));
    }
    for (int r = 0; r < o.rows; ++r) {
      const int in_row = o.columns - (r % 2);
      for (int c = 0; c < in_row; ++c) {
        hex_centre.emplace_back(2 * c + (r % 2), 3 * r);
        hex_row.push_back(r);
      }
    }
    // Keys sorted by (Y, X): bottom to top, left to right.
    for (const auto& [cx, cy] : hex_centre) {
      for (int k = 0; k < 6; ++k) vertex_of[{cy + corner_dy[k], cx + corner_dx[k]}] = 0;
    }
    int next = 0;
    for (auto& entry : vertex_of) entry.second = next++;
  }

  int corner(std::size_t hex, int k) const {
    const auto& [cx, cy] = hex_centre[hex];
    return vertex_of.at({cy + corner_dy[k], cx + corner_dx[k]});
  }

  int colour(std::size_t hex) const {
    const int r = hex_row[hex];
    const int q = (hex_centre[hex].first - r) / 2;
    return ((q - r) % 3 + 3) % 3;
  }
};

}  // namespace

HoneycombCells honeycomb_cells(const HoneycombOptions& o) {
  const HoneycombGrid grid(o);
  HoneycombCells cells;
  const double dx = std::sqrt(3.0) * o.a / 2.0, dy = o.a / 2.0;
  for (std::size_t h = 0; h < grid.hex_centre.size(); ++h) {
    cells.centres.push_back(dx * grid.hex_centre[h].first);
    cells.centres.push_back(dy * grid.hex_centre[h].second);
    std::vector<int> corners(6);
    for (int k = 0; k < 6; ++k) corners[k] = grid.corner(h, k);
    cells.vertices.push_back(std::move(corners));
    cells.colour.push_back(grid.colour(h));
  }
  return cells;
}

Geometry honeycomb(const HoneycombOptions& o) {
  const HoneycombGrid grid(o);
  const HoneycombCells cells = honeycomb_cells(o);
  Geometry g;
  const double dx = std::sqrt(3.0) * o.a / 2.0, dy = o.a / 2.0;
  const int lowest = grid.vertex_of.begin()->first.first;
  for (const auto& [key, index] : grid.vertex_of) {
    Vertex v{dx * key.second, dy * key.first, o.mass};
    v.fixed_x = v.fixed_y = o.anchor_bottom && key.first == lowest;
    g.vertices.push_back(v);
  }
  std::set<std::pair<int, int>> seen;
  for (const auto& corners : cells.vertices) {
    for (int k = 0; k < 6; ++k) {
      const int p = corners[k], q = corners[(k + 1) % 6];
      if (seen.insert(bond_key(p, q)).second) g.bonds.push_back(Bond{p, q, o.a});
    }
  }
  add_hinges_from_bonds(g);
  if (o.active == ActiveHexagons::symmetric_class) {
    const int active_colour = (2 * (o.columns - 1)) % 3;
    std::map<std::tuple<int, int, int>, int> hinge_of;
    for (std::size_t h = 0; h < g.hinges.size(); ++h) {
      hinge_of[{g.hinges[h].i, g.hinges[h].j, g.hinges[h].l}] = static_cast<int>(h);
    }
    for (std::size_t hex = 0; hex < cells.vertices.size(); ++hex) {
      if (cells.colour[hex] != active_colour) continue;
      const auto& c = cells.vertices[hex];
      MotorRing ring{{}, true};
      for (int k = 0; k < 6; ++k) {
        ring.hinges.push_back(hinge_of.at({c[(k + 5) % 6], c[k], c[(k + 1) % 6]}));
      }
      g.motor_rings.push_back(std::move(ring));
    }
  }
  validate(g);
  return g;
}

Geometry mirror(const Geometry& geometry, double x0) {
  Geometry m = geometry;
  for (Vertex& v : m.vertices) v.x = 2.0 * x0 - v.x;
  for (Hinge& h : m.hinges) std::swap(h.i, h.l);
  for (MotorRing& r : m.motor_rings) std::reverse(r.hinges.begin(), r.hinges.end());
  return m;
}

}  // namespace oddsweep::studies
