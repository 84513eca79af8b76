// The odd wall (docs/physics/odd-wall.md; paper Fig. 4, Methods, Supplementary S2, Fig. S3)
// ========================================================================================
//
// Geometry. The honeycomb builder of geometry.hpp with pointy-top hexagons of side a: `rows`
// rows, `columns` hexagons in the even rows and columns - 1 in the odd ones (shifted by half a
// hexagon), so the patch is exactly mirror symmetric about x0 = sqrt(3) a (columns - 1) / 2.
// Every vertex carries passive hinges (kappa, Gamma); with `motors` the hexagons of the
// mirror-invariant colour class of the 3-colouring are closed motor rings (Eq. (M1)), which share
// no vertex. The paper's wall (17 hexagons, 120 powered vertices, L = 1.28 m; its own counts
// disagree, 17 x 6 = 102) is matched by the defaults rows = 5, columns = 10: 48 hexagons, 18 of
// them powered (108 powered vertices), L = 10 sqrt(3) a = 1.30 m, 126 vertices, 173 bonds,
// 314 hinges, height 0.6 m. The lowest vertices (the ten tips of the bottom row) are anchored.
// Bars: Hookean bonds of stiffness k standing in for the paper's rigid bars; its
// near-incompressible regime needs k a^2 / kappa of order 10^3 or more
// (docs/physics/odd-wall.md#bars). k = 1e5 N/m gives k a^2 / kappa = 11719: the bars stretch by at
// most 0.3 % under the 8.2 kg impact (2e4 N/m: 1.3 %, and alpha, ell move by 2 %). The bond dashpot
// c_b only damps the stretching of the bars, modes of about sqrt(2 k / m) = 1000 rad/s with no
// counterpart in the rigid-bar hardware (damping ratio c_b / (2 sqrt(k m / 2)) = 0.2).
//
// Hexagon kinematics. With the rest corners X_k of a hexagon relative to its rest centre and
// their displacements u_k (k = 1..6), the displacement gradient G_ij = d u_i / d x_j of the
// affine field that fits them best (least squares over the six corners, the translation
// being their mean u-bar) is
//
//     G = [sum_k (u_k - u-bar) X_k^T] [sum_k X_k X_k^T]^-1,
//
// exact for any affine displacement (a test), and the hexagon's linear strain is
// u_ij = (G_ij + G_ji) / 2 (the Methods' u_ij = (d_i u_j + d_j u_i) / 2). The wall's strain is
// the average over hexagons (equal areas, equal weights), and its shear components are the
// Methods' "Experimental strains":
//
//     S1 = (u_xy + u_yx) / 2 = u_xy,     S2 = (u_yy - u_xx) / 2.
//
// u_y of a hexagon is the mean vertical displacement of its six corners (the colour of Fig.
// 4b); the column average u_y(x, t) of Fig. 4c averages the hexagons whose centres share an x
// (2 columns - 1 columns of centres, half a hexagon apart).
//
// Signs: standard linear strain, so a compression along y has u_yy < 0, and Eq. (M35) gives for
// a uniaxial stress sigma_yy (sliding rows, free sides) u_xx = -nu u_yy and
// u_xy = -nu^o u_yy: the calibration's nu^o = -d u_xy / d u_yy (Fig. S3) is the odd ratio of
// Eq. (M33) that the point-force and Rayleigh-wave theory use.
//
// Tables (`wall_geometry`, closed form): job (table, row) gives row `row` of one table; the
// columns that do not belong to the table, and rows past its end, are NaN; `count` is the
// table's length.
//   table 0 vertices  x, y (rest, m), fixed_x, fixed_y (0/1), mass (kg), radius (m)
//   table 1 bonds     i, j (vertices), rest (length, m)
//   table 2 hinges    i, j, l (j the apex; theta turns counter-clockwise from the arm to l to
//                     the arm to i), rest (angle, rad), ring, position (motor ring and the
//                     hinge's place in its order 1..6 counted from 0; -1: passive)
//   table 3 motors    ring, position, hinge (index into table 2), j (the powered vertex): the
//                     motor rings of Eq. (M1) in order, counter-clockwise from the top vertex
//   table 4 hexagons  x, y (centre, m), colour (0..2, the 3-colouring), ring (-1: passive)
#include "honeycomb_wall.hpp"

#include "stateless_model.hpp"
#include "error.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <string>
#include <utility>

namespace oddsweep::studies {

double hardware_damping() {
  const WallMaterial m;
  return std::sqrt(m.vertex_mass * m.a * m.a * m.kappa) / hardware::kQuality;
}

WallMaterial hardware_wall() {
  WallMaterial m;
  m.Gamma = hardware_damping();
  return m;
}

HoneycombOptions honeycomb_options(const WallShape& shape, const WallMaterial& material,
                                   bool anchor_bottom) {
  HoneycombOptions o;
  o.rows = shape.rows;
  o.columns = shape.columns;
  o.a = material.a;
  o.mass = material.vertex_mass;
  o.active = shape.motors ? ActiveHexagons::symmetric_class : ActiveHexagons::none;
  o.anchor_bottom = anchor_bottom;
  return o;
}

double mirror_axis(const WallShape& shape, const WallMaterial& material) {
  return std::sqrt(3.0) * material.a * (shape.columns - 1) / 2.0;
}

double wall_width(const WallShape& shape, const WallMaterial& material) {
  return std::sqrt(3.0) * material.a * shape.columns;
}

BoundaryRows boundary_rows(const Geometry& g) {
  BoundaryRows rows;
  if (g.vertices.empty()) return rows;
  double low = g.vertices.front().y, high = low, shortest = kInfinity;
  for (const Vertex& v : g.vertices) {
    low = std::min(low, v.y);
    high = std::max(high, v.y);
  }
  for (const Bond& b : g.bonds) shortest = std::min(shortest, b.rest_length);
  const double tolerance = 1e-9 * (std::isfinite(shortest) ? shortest : 1.0);
  for (std::size_t v = 0; v < g.vertices.size(); ++v) {
    if (std::abs(g.vertices[v].y - high) <= tolerance) rows.top.push_back(static_cast<int>(v));
    if (std::abs(g.vertices[v].y - low) <= tolerance) rows.bottom.push_back(static_cast<int>(v));
  }
  rows.height = high - low;
  return rows;
}

// ---- hexagon kinematics ----------------------------------------------------------------------

HexagonKinematics::HexagonKinematics(const Geometry& g, const HoneycombCells& cells)
    : corners_(cells.vertices) {
  for (const Vertex& v : g.vertices) rest_.insert(rest_.end(), {v.x, v.y});
  for (std::size_t h = 0; h < corners_.size(); ++h) {
    if (corners_[h].size() != 6) throw ModelError("hexagon kinematics: a cell needs 6 corners");
    Eigen::Vector2d centre = Eigen::Vector2d::Zero();
    for (int v : corners_[h]) centre += Eigen::Vector2d(rest_[2 * v], rest_[2 * v + 1]);
    centre /= 6.0;
    Eigen::Matrix<double, 2, 6> offsets;
    for (int k = 0; k < 6; ++k) {
      const int v = corners_[h][k];
      offsets.col(k) = Eigen::Vector2d(rest_[2 * v], rest_[2 * v + 1]) - centre;
    }
    offsets_.push_back(offsets);
    inverse_moment_.push_back((offsets * offsets.transpose()).inverse());
    centre_x_.push_back(centre.x());
  }
  // Columns: centres equal to within 1e-9 m (they lie on a grid of sqrt(3) a / 2).
  std::vector<double> sorted = centre_x_;
  std::sort(sorted.begin(), sorted.end());
  for (double x : sorted) {
    if (column_x_.empty() || x - column_x_.back() > 1e-9) column_x_.push_back(x);
  }
  column_size_.assign(column_x_.size(), 0);
  for (double x : centre_x_) {
    const auto it = std::lower_bound(column_x_.begin(), column_x_.end(), x - 1e-9);
    const int c = static_cast<int>(it - column_x_.begin());
    column_of_.push_back(c);
    ++column_size_[c];
  }
}

void HexagonKinematics::displacements(const Lattice& lattice, std::span<const double> y,
                                      std::vector<double>& u) const {
  const std::size_t nv = rest_.size() / 2;
  u.resize(rest_.size());
  for (std::size_t v = 0; v < nv; ++v) {
    const Eigen::Vector2d r = lattice.position(static_cast<int>(v), y);
    u[2 * v] = r.x() - rest_[2 * v];
    u[2 * v + 1] = r.y() - rest_[2 * v + 1];
  }
}

void HexagonKinematics::hexagon_u_y(std::span<const double> u, std::span<double> out) const {
  for (std::size_t h = 0; h < corners_.size(); ++h) {
    double sum = 0.0;
    for (int v : corners_[h]) sum += u[2 * v + 1];
    out[h] = sum / 6.0;
  }
}

void HexagonKinematics::column_u_y(std::span<const double> u, std::span<double> out) const {
  std::fill(out.begin(), out.begin() + static_cast<std::ptrdiff_t>(column_x_.size()), 0.0);
  for (std::size_t h = 0; h < corners_.size(); ++h) {
    double sum = 0.0;
    for (int v : corners_[h]) sum += u[2 * v + 1];
    out[column_of_[h]] += sum / (6.0 * column_size_[column_of_[h]]);
  }
}

Strain HexagonKinematics::strain(std::size_t h, std::span<const double> u) const {
  Eigen::Matrix<double, 2, 6> d;
  for (int k = 0; k < 6; ++k) {
    const int v = corners_[h][k];
    d.col(k) = Eigen::Vector2d(u[2 * v], u[2 * v + 1]);
  }
  d.colwise() -= d.rowwise().mean();
  const Eigen::Matrix2d G = d * offsets_[h].transpose() * inverse_moment_[h];
  return {G(0, 0), G(1, 1), 0.5 * (G(0, 1) + G(1, 0))};
}

Strain HexagonKinematics::mean_strain(std::span<const double> u) const {
  Strain mean;
  for (std::size_t h = 0; h < corners_.size(); ++h) {
    const Strain s = strain(h, u);
    mean.xx += s.xx;
    mean.yy += s.yy;
    mean.xy += s.xy;
  }
  const double n = static_cast<double>(corners_.size());
  return {mean.xx / n, mean.yy / n, mean.xy / n};
}

// ---- parameter tables ------------------------------------------------------------------------

const ParameterTable<WallShape>& wall_shape_table() {
  using P = WallShape;
  const WallShape s;
  static const ParameterTable<P> table =
      ParameterTable<P>()
          .add(&P::rows, "rows", s.rows, "1", within(1, 200), "rows of hexagons, bottom row first")
          .add(&P::columns, "columns", s.columns, "1", within(2, 200),
               "hexagons in the even rows (odd rows: columns - 1); width sqrt(3) a columns",
               "hexagons per even row")
          .add(&P::motors, "motors", s.motors,
               "1: odd motors on the mirror-invariant colour class of hexagons; 0: a passive "
               "wall",
               "odd motors on (1) or passive (0)");
  return table;
}

const ParameterTable<WallMaterial>& wall_material_table() {
  using P = WallMaterial;
  const WallMaterial m = hardware_wall();
  static const ParameterTable<P> table =
      ParameterTable<P>()
          .add(&P::a, "a", m.a, "m", positive, "bond (bar) length")
          .add(&P::vertex_mass, "vertex_mass", m.vertex_mass, "kg", positive,
               "mass of a vertex (hardware)")
          .add(&P::kappa, "kappa", m.kappa, "N m/rad", non_negative,
               "passive hinge stiffness of every hinge (calibrated)", "hinge stiffness kappa")
          .add(&P::Gamma, "Gamma", m.Gamma, "N m s/rad", non_negative,
               "hinge damping: sqrt(m a^2 kappa)/Q with the hardware's Q", "hinge damping Gamma")
          .add(&P::tau_max, "tau_max", m.tau_max, "N m", non_negative,
               "motor saturation torque (calibrated)")
          .add(&P::kappa_a, "kappa_a", m.kappa_a, "N m/rad", any_value,
               "odd stiffness of the powered hinges, Eq. (M1) (experiments: -22e-3 .. 22e-3)",
               "odd stiffness kappa^a")
          .add(&P::bond_stiffness, "bond_stiffness", m.bond_stiffness, "N/m", non_negative,
               "bar stiffness k standing in for rigid bars (k a^2/kappa >> 1)", "bar stiffness k")
          .add(&P::bond_damping, "bond_damping", m.bond_damping, "N s/m", non_negative,
               "dashpot along each bar: damps the bar-stretching modes only", "bar damping");
  return table;
}

const ParameterTable<WallParameters>& wall_table() {
  static const ParameterTable<WallParameters> table =
      ParameterTable<WallParameters>()
          .include(wall_shape_table(), &WallParameters::shape)
          .include(wall_material_table(), &WallParameters::material);
  return table;
}

// ---- wall_geometry: the tables ---------------------------------------------------------------

namespace {

enum Table { vertices = 0, bonds, hinges, motors, hexagons };

/// One row of one of the wall's tables; NaN where the table has no such column.
struct TableRow {
  double count = kNaN, x = kNaN, y = kNaN, fixed_x = kNaN, fixed_y = kNaN, mass = kNaN,
         radius = kNaN, i = kNaN, j = kNaN, l = kNaN, rest = kNaN, ring = kNaN, position = kNaN,
         hinge = kNaN, colour = kNaN;
};

struct GeometryParameters {
  WallShape shape;
  double a;
  bool anchor_bottom;
  int table, row;
};

const ParameterTable<GeometryParameters>& geometry_parameters() {
  using P = GeometryParameters;
  static const ParameterTable<P> table =
      ParameterTable<P>()
          .include(wall_shape_table(), &P::shape)
          .add(&P::a, "a", hardware::kArm, "m", non_negative, "bond (bar) length")
          .add(&P::anchor_bottom, "anchor_bottom", true,
               "1: the lowest vertices are anchored (both coordinates)", "lowest vertices anchored")
          .add(&P::table, "table", 0, "1", within(0, 4),
               "0 vertices, 1 bonds, 2 hinges, 3 motors, 4 hexagons",
               "table (vertices .. hexagons)")
          .add(&P::row, "row", 0, "1", non_negative,
               "row of the table (past its end: NaN, see count)", "row of the table");
  return table;
}

const QuantityTable<TableRow>& geometry_observables() {
  using O = TableRow;
  static const QuantityTable<O> table =
      QuantityTable<O>()
          .add(&O::count, "count", "1", "number of rows of the chosen table")
          .add(&O::x, "x", "m", "vertex rest x (table 0) or hexagon centre x (table 4)", "rest x")
          .add(&O::y, "y", "m", "vertex rest y (table 0) or hexagon centre y (table 4)", "rest y")
          .add(&O::fixed_x, "fixed_x", "1", "1 if the vertex's x is anchored (table 0)",
               "x anchored")
          .add(&O::fixed_y, "fixed_y", "1", "1 if the vertex's y is anchored (table 0)",
               "y anchored")
          .add(&O::mass, "mass", "kg", "vertex mass (table 0)")
          .add(&O::radius, "radius", "m", "vertex contact radius (table 0)")
          .add(&O::i, "i", "1", "first vertex of a bond, previous arm end of a hinge (tables 1, 2)",
               "first vertex")
          .add(&O::j, "j", "1",
               "second vertex of a bond, apex of a hinge or the powered vertex (tables 1-3)",
               "second vertex")
          .add(&O::l, "l", "1", "next arm end of a hinge (table 2)")
          .add(&O::rest, "rest", "m or rad",
               "bond rest length (table 1, m) or hinge rest angle (table 2, rad)",
               "rest length or rest angle")
          .add(&O::ring, "ring", "1",
               "motor ring of a hinge, motor or hexagon, -1 if passive (tables 2-4)",
               "motor ring (-1: passive)")
          .add(&O::position, "position", "1",
               "place of the hinge in its ring's order of Eq. (M1), from 0 (tables 2, 3)",
               "place in the motor ring")
          .add(&O::hinge, "hinge", "1", "hinge index of a motor (table 3)")
          .add(&O::colour, "colour", "1",
               "colour class of the hexagon in the 3-colouring (table 4)",
               "colour class of the hexagon");
  return table;
}

TableRow table_row(const WallShape& shape, const WallMaterial& material, bool anchor_bottom,
                   int table, int row) {
  const HoneycombOptions options = honeycomb_options(shape, material, anchor_bottom);
  const Geometry g = honeycomb(options);
  const HoneycombCells cells = honeycomb_cells(options);
  // Motor ring and place in it of every hinge, and the ring of every powered hexagon.
  std::vector<std::pair<int, int>> ring_of(g.hinges.size(), {-1, -1});
  std::vector<std::pair<int, int>> motor_rows;  // (ring, position) in ring order
  for (std::size_t r = 0; r < g.motor_rings.size(); ++r) {
    for (std::size_t k = 0; k < g.motor_rings[r].hinges.size(); ++k) {
      ring_of[g.motor_rings[r].hinges[k]] = {static_cast<int>(r), static_cast<int>(k)};
      motor_rows.emplace_back(static_cast<int>(r), static_cast<int>(k));
    }
  }
  // A ring starts at its hexagon's top corner, which tops no other hexagon.
  std::map<int, int> ring_at_top;
  for (std::size_t r = 0; r < g.motor_rings.size(); ++r) {
    ring_at_top[g.hinges[g.motor_rings[r].hinges[0]].j] = static_cast<int>(r);
  }
  std::vector<int> hexagon_ring;
  for (const auto& corners : cells.vertices) {
    const auto it = ring_at_top.find(corners[0]);
    hexagon_ring.push_back(it == ring_at_top.end() ? -1 : it->second);
  }

  TableRow out;
  const std::size_t sizes[] = {g.vertices.size(), g.bonds.size(), g.hinges.size(),
                               motor_rows.size(), cells.vertices.size()};
  out.count = static_cast<double>(sizes[table]);
  if (row < 0 || static_cast<std::size_t>(row) >= sizes[table]) return out;
  switch (table) {
    case vertices: {
      const Vertex& v = g.vertices[row];
      out.x = v.x, out.y = v.y, out.fixed_x = v.fixed_x, out.fixed_y = v.fixed_y;
      out.mass = v.mass, out.radius = v.radius;
      break;
    }
    case bonds:
      out.i = g.bonds[row].i, out.j = g.bonds[row].j, out.rest = g.bonds[row].rest_length;
      break;
    case hinges: {
      const Hinge& h = g.hinges[row];
      out.i = h.i, out.j = h.j, out.l = h.l, out.rest = h.rest_angle;
      out.ring = ring_of[row].first, out.position = ring_of[row].second;
      break;
    }
    case motors: {
      const auto [r, k] = motor_rows[row];
      const int h = g.motor_rings[r].hinges[k];
      out.ring = r, out.position = k, out.hinge = h, out.j = g.hinges[h].j;
      break;
    }
    case hexagons:
      out.x = cells.centres[2 * row], out.y = cells.centres[2 * row + 1];
      out.colour = cells.colour[row], out.ring = hexagon_ring[row];
      break;
    default:
      break;
  }
  return out;
}

}  // namespace

ModelInfo wall_geometry_info() {
  ModelInfo info;
  info.name = "wall_geometry";
  info.summary =
      "tables of the odd wall (vertices, bonds, hinges, motors, hexagons), one row "
      "per job, for drawing it; closed form (docs/physics/odd-wall.md#honeycomb-wall)";
  info.parameters = geometry_parameters().specs();
  info.observables = geometry_observables().specs();
  info.create = [](const ParameterValues& values) -> std::unique_ptr<Model> {
    const GeometryParameters p = geometry_parameters().read(values);
    WallMaterial material;
    material.a = p.a;
    if (!(material.a > 0.0)) throw ModelError("wall_geometry: a must be positive");
    std::vector<double> row(geometry_observables().specs().size());
    geometry_observables().write(table_row(p.shape, material, p.anchor_bottom, p.table, p.row),
                                 row);
    return std::make_unique<StatelessModel>(std::move(row));
  };
  return info;
}

}  // namespace oddsweep::studies
