// The odd wall (studies/honeycomb_wall.hpp): the paper-sized geometry's counts, the hexagon
// strain estimator against exact affine fields, column averages, the mirror symmetry of the
// kinematics, the `wall_geometry` tables against the builder, and the wall's vertex discs
// (studies/disc.hpp): their mirror-covariant arms, Jacobian and sparsity pattern.
#include "honeycomb_wall.hpp"

#include "disc.hpp"

#include "error.hpp"
#include "model_run.hpp"
#include "registry.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <random>
#include <set>
#include <vector>

namespace os = oddsweep::studies;

namespace {

/// Displacements (2 per vertex) of the affine field u = G r + t.
std::vector<double> affine(const os::Geometry& g, const Eigen::Matrix2d& G,
                           const Eigen::Vector2d& t) {
  std::vector<double> u;
  for (const os::Vertex& v : g.vertices) {
    const Eigen::Vector2d d = G * Eigen::Vector2d(v.x, v.y) + t;
    u.insert(u.end(), {d.x(), d.y()});
  }
  return u;
}

struct Wall {
  os::Geometry geometry;
  os::HoneycombCells cells;
};

Wall paper_wall() {
  const os::HoneycombOptions o = os::honeycomb_options({}, os::hardware_wall(), true);
  return {os::honeycomb(o), os::honeycomb_cells(o)};
}

/// Row `row` of table `table` of the registered wall_geometry model, as name -> value.
std::map<std::string, double> table_row(int table, int row) {
  const oddsweep::ModelInfo info = os::wall_geometry_info();
  const std::vector<double> out = os::test_support::closed_form_observables(
      info, {{"table", static_cast<double>(table)}, {"row", static_cast<double>(row)}});
  std::map<std::string, double> named;
  for (std::size_t k = 0; k < out.size(); ++k) named[info.observables[k].name] = out[k];
  return named;
}

}  // namespace

TEST(HoneycombWall, PaperSizedWallCounts) {
  // 5 rows of 10 / 9 pointy-top hexagons (paper: 17 hexagons, 120 powered vertices,
  // L = 1.28 m; we have 18 x 6 = 108 powered vertices, L = 1.30 m).
  const Wall w = paper_wall();
  const os::WallShape shape;
  const os::WallMaterial material = os::hardware_wall();
  EXPECT_EQ(w.geometry.vertices.size(), 126u);
  EXPECT_EQ(w.geometry.bonds.size(), 173u);
  EXPECT_EQ(w.geometry.hinges.size(), 314u);  // 94 vertices of degree 3, 32 of degree 2
  EXPECT_EQ(w.cells.vertices.size(), 48u);
  EXPECT_EQ(w.geometry.motor_rings.size(), 18u);
  std::set<int> powered;
  for (const auto& ring : w.geometry.motor_rings) {
    for (int h : ring.hinges) powered.insert(w.geometry.hinges[h].j);
  }
  EXPECT_EQ(powered.size(), 108u);  // no vertex powered twice
  EXPECT_NEAR(os::wall_width(shape, material), 1.299038105676658, 1e-12);
  EXPECT_NEAR(os::mirror_axis(shape, material), 4.5 * std::sqrt(3.0) * 0.075, 1e-15);
  const os::BoundaryRows rows = os::boundary_rows(w.geometry);
  EXPECT_EQ(rows.top.size(), 10u);
  EXPECT_EQ(rows.bottom.size(), 10u);
  EXPECT_NEAR(rows.height, 16 * 0.075 / 2, 1e-12);
  for (int v : rows.bottom) EXPECT_TRUE(w.geometry.vertices[v].anchored());
  EXPECT_NEAR(os::hardware_damping(), std::sqrt(0.2 * 0.075 * 0.075 * 48e-3) / 2.6, 1e-18);
  const os::Lattice lattice(w.geometry, os::lattice_parameters(material, material.bond_damping));
  EXPECT_EQ(lattice.state_size(), 464u);  // 116 free vertices x 2 coordinates x 2
  std::printf("[ measured ] paper wall: %zu states, Jacobian non-zeros %zu\n", lattice.state_size(),
              lattice.sparsity().nonzeros());
}

TEST(HexagonKinematics, AffineFieldsGiveTheirStrainInEveryHexagon) {
  const Wall w = paper_wall();
  const os::HexagonKinematics k(w.geometry, w.cells);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> r(-0.1, 0.1);
  for (int trial = 0; trial < 4; ++trial) {
    Eigen::Matrix2d G;
    G << r(rng), r(rng), r(rng), r(rng);
    const Eigen::Vector2d t(r(rng), r(rng));
    const std::vector<double> u = affine(w.geometry, G, t);
    for (std::size_t h = 0; h < k.hexagons(); ++h) {
      const os::Strain s = k.strain(h, u);
      EXPECT_NEAR(s.xx, G(0, 0), 1e-14);
      EXPECT_NEAR(s.yy, G(1, 1), 1e-14);
      EXPECT_NEAR(s.xy, 0.5 * (G(0, 1) + G(1, 0)), 1e-14);
    }
    const os::Strain mean = k.mean_strain(u);
    EXPECT_NEAR(mean.xy, 0.5 * (G(0, 1) + G(1, 0)), 1e-14);
    // u_y of a hexagon is the field at its centre; a column averages equal centre x.
    std::vector<double> hex(k.hexagons()), col(k.column_x().size());
    k.hexagon_u_y(u, hex);
    k.column_u_y(u, col);
    for (std::size_t h = 0; h < k.hexagons(); ++h) {
      const Eigen::Vector2d c(w.cells.centres[2 * h], w.cells.centres[2 * h + 1]);
      EXPECT_NEAR(hex[h], (G * c + t).y(), 1e-14);
    }
    for (std::size_t c = 0; c < col.size(); ++c) {
      double sum = 0.0;
      int n = 0;
      for (std::size_t h = 0; h < k.hexagons(); ++h) {
        if (k.column_of()[h] == static_cast<int>(c)) sum += hex[h], ++n;
      }
      EXPECT_NEAR(col[c], sum / n, 1e-15);
    }
  }
  // A rotation has no strain.
  const double a = 0.05;
  Eigen::Matrix2d rotation;
  rotation << 0.0, -a, a, 0.0;
  const os::Strain s = k.mean_strain(affine(w.geometry, rotation, {0.0, 0.0}));
  EXPECT_NEAR(s.xx, 0.0, 1e-15);
  EXPECT_NEAR(s.yy, 0.0, 1e-15);
  EXPECT_NEAR(s.xy, 0.0, 1e-15);
}

TEST(HexagonKinematics, ColumnsOfThePaperWallAreMirrorSymmetric) {
  const Wall w = paper_wall();
  const os::HexagonKinematics k(w.geometry, w.cells);
  const std::vector<double>& x = k.column_x();
  ASSERT_EQ(x.size(), 19u);  // 2 columns - 1, half a hexagon apart
  const double x0 = os::mirror_axis({}, os::hardware_wall());
  for (std::size_t c = 0; c < x.size(); ++c) {
    EXPECT_NEAR(x[c] - x0, -(x[x.size() - 1 - c] - x0), 1e-12);
    if (c > 0) {
      EXPECT_NEAR(x[c] - x[c - 1], std::sqrt(3.0) * 0.075 / 2, 1e-12);
    }
  }
  EXPECT_NEAR(x[9], x0, 1e-12);
}

TEST(WallDiscs, ArmsMirrorIntoTheOppositeArmAtTheMirroredVertex) {
  // lattice_arms (disc.hpp): disc_arm = +1 at vertex v is the mirror image of disc_arm = -1 at
  // the vertex mirrored about the wall's axis; every vertex of the honeycomb has a disc arm
  // (no vertex has only vertical arms), and a vertex of three arms has two different ones.
  const Wall w = paper_wall();
  const double x0 = os::mirror_axis({}, os::hardware_wall());
  const auto& vertices = w.geometry.vertices;
  const auto mirrored = [&](int v) {
    for (int u = 0; u < static_cast<int>(vertices.size()); ++u) {
      if (std::abs(vertices[u].x - (2 * x0 - vertices[v].x)) < 1e-9 &&
          std::abs(vertices[u].y - vertices[v].y) < 1e-9) {
        return u;
      }
    }
    return -2;
  };
  const std::vector<int> plus = os::lattice_arms(w.geometry, 1);
  const std::vector<int> minus = os::lattice_arms(w.geometry, -1);
  std::vector<int> arms(vertices.size(), 0);
  for (const os::Bond& b : w.geometry.bonds) {
    ++arms[b.i];
    ++arms[b.j];
  }
  for (int v = 0; v < static_cast<int>(vertices.size()); ++v) {
    ASSERT_GE(plus[v], 0) << v;
    EXPECT_EQ(mirrored(plus[v]), minus[mirrored(v)]) << v;
    if (arms[v] == 3) {
      EXPECT_NE(plus[v], minus[v]) << v;
    }
  }
  EXPECT_EQ(os::lattice_arms(w.geometry, 0), std::vector<int>(vertices.size(), -1));
}

TEST(WallDiscs, AnalyticJacobianMatchesCentralDifferencesAndFitsThePattern) {
  // Discs on a small anchored honeycomb, each fixed to its lattice_arms arm, at a perturbed
  // state (the locks twisted and turning): the discs' Jacobian blocks against central
  // differences of their rhs, and every non-zero entry inside the extended pattern.
  const os::WallShape shape{2, 3, true};
  os::WallMaterial material = os::hardware_wall();
  material.kappa_a = 10e-3;
  const os::Lattice lattice(os::honeycomb(os::honeycomb_options(shape, material, true)),
                            os::lattice_parameters(material, material.bond_damping));
  const std::size_t n = lattice.state_size();
  std::vector<double> start(n);
  lattice.rest_state(start);
  const double inertia = 6.25e-5;
  for (const int arm : {1, -1}) {
    const os::VertexDiscs discs(lattice, start, n, inertia,
                                os::lattice_arms(lattice.geometry(), arm));
    const std::size_t size = n + discs.state_size();
    std::vector<double> y(size);
    std::mt19937 random(7);
    std::uniform_real_distribution<double> noise(-1.0, 1.0);
    for (std::size_t i = 0; i < size; ++i) {
      const double scale = i < n / 2 ? 1e-3 : (i < n ? 0.05 : (i < n + discs.count() ? 0.02 : 2));
      y[i] = (i < n ? start[i] : 0.0) + scale * noise(random);
    }
    const std::vector<double> no_torque(lattice.geometry().vertices.size(), 0.0);
    const auto rhs = [&](const std::vector<double>& state) {
      std::vector<double> dydt(size, 0.0);
      discs.add_rhs(lattice, state, dydt, no_torque);
      return dydt;
    };
    Eigen::MatrixXd jac =
        Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(size), static_cast<Eigen::Index>(size));
    os::DenseSink sink(jac);
    discs.add_jacobian(lattice, y, sink);
    const os::ExtendedPattern pattern =
        os::extend_pattern(lattice.sparsity(), size, discs.pattern_entries(lattice));
    std::set<std::pair<std::size_t, std::size_t>> entries;
    for (std::size_t c = 0; c < size; ++c) {
      for (auto k = pattern.pattern.col_start[c]; k < pattern.pattern.col_start[c + 1]; ++k) {
        entries.emplace(static_cast<std::size_t>(pattern.pattern.row_index[k]), c);
      }
    }
    for (std::size_t c = 0; c < size; ++c) {
      const double h = c < n / 2 ? 1e-7 : 1e-5;
      std::vector<double> up = y, down = y;
      up[c] += h;
      down[c] -= h;
      const std::vector<double> fu = rhs(up), fd = rhs(down);
      for (std::size_t r = 0; r < size; ++r) {
        const double fd_entry = (fu[r] - fd[r]) / (2 * h);
        const double entry = jac(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c));
        EXPECT_NEAR(entry, fd_entry, 1e-5 * std::max(1.0, std::abs(entry)))
            << "arm " << arm << " row " << r << " column " << c;
        if (entry != 0.0) {
          EXPECT_TRUE(entries.count({r, c})) << r << " " << c;
        }
      }
    }
  }
}

TEST(WallGeometry, TablesReproduceTheBuilder) {
  const Wall w = paper_wall();
  const auto vertex = table_row(0, 17);
  EXPECT_EQ(vertex.at("count"), 126);
  EXPECT_EQ(vertex.at("x"), w.geometry.vertices[17].x);
  EXPECT_EQ(vertex.at("y"), w.geometry.vertices[17].y);
  EXPECT_EQ(vertex.at("mass"), 0.2);
  EXPECT_EQ(vertex.at("radius"), 0.025);
  EXPECT_TRUE(std::isnan(vertex.at("i")));
  EXPECT_EQ(table_row(0, 0).at("fixed_x"), 1);  // the lowest vertices are anchored
  EXPECT_EQ(table_row(0, 125).at("fixed_y"), 0);

  const auto bond = table_row(1, 40);
  EXPECT_EQ(bond.at("count"), 173);
  EXPECT_EQ(bond.at("i"), w.geometry.bonds[40].i);
  EXPECT_EQ(bond.at("j"), w.geometry.bonds[40].j);
  EXPECT_EQ(bond.at("rest"), 0.075);

  // Hinges and motors: every motor row names a hinge whose own row names the same ring and
  // position, and the rings are those of the geometry, in order.
  const auto first_motor = table_row(3, 0);
  EXPECT_EQ(first_motor.at("count"), 108);
  for (int row : {0, 5, 6, 61, 107}) {
    const auto motor = table_row(3, row);
    const int ring = static_cast<int>(motor.at("ring"));
    const int position = static_cast<int>(motor.at("position"));
    EXPECT_EQ(ring, row / 6);
    EXPECT_EQ(position, row % 6);
    EXPECT_EQ(motor.at("hinge"), w.geometry.motor_rings[ring].hinges[position]);
    const auto hinge = table_row(2, static_cast<int>(motor.at("hinge")));
    EXPECT_EQ(hinge.at("count"), 314);
    EXPECT_EQ(hinge.at("ring"), ring);
    EXPECT_EQ(hinge.at("position"), position);
    EXPECT_EQ(hinge.at("j"), motor.at("j"));
    EXPECT_NEAR(hinge.at("rest"), 2 * std::numbers::pi / 3, 1e-12);
  }
  // Powered hexagons: 18, each the hexagon whose top corner starts its ring.
  int powered = 0;
  for (int h = 0; h < 48; ++h) {
    const auto hexagon = table_row(4, h);
    EXPECT_EQ(hexagon.at("x"), w.cells.centres[2 * h]);
    EXPECT_EQ(hexagon.at("colour"), w.cells.colour[h]);
    if (hexagon.at("ring") >= 0) {
      ++powered;
      const int ring = static_cast<int>(hexagon.at("ring"));
      const int first = w.geometry.motor_rings[ring].hinges[0];
      EXPECT_EQ(w.geometry.hinges[first].j, w.cells.vertices[h][0]);
    }
  }
  EXPECT_EQ(powered, 18);
  // Past the end: NaN, with the count.
  const auto past = table_row(1, 173);
  EXPECT_EQ(past.at("count"), 173);
  EXPECT_TRUE(std::isnan(past.at("i")));
}

TEST(WallParameters, TableDefaultsAreTheHardware) {
  const os::WallParameters wall = os::wall_table().defaults();
  const os::WallShape shape = wall.shape;
  EXPECT_EQ(shape.rows, 5);
  EXPECT_EQ(shape.columns, 10);
  EXPECT_TRUE(shape.motors);
  const os::WallMaterial m = wall.material;
  EXPECT_EQ(m.kappa, 48e-3);
  EXPECT_EQ(m.tau_max, 12e-3);
  EXPECT_NEAR(m.Gamma, 2.8263343186e-3, 1e-13);            // sqrt(m a^2 kappa) / Q, Q = 2.6
  EXPECT_GE(m.bond_stiffness * m.a * m.a / m.kappa, 1e3);  // docs/physics/odd-wall.md#bars
}
