// The odd wall of Fig. 4 (docs/physics/odd-wall.md#honeycomb-wall; paper Methods "Impact of an
// odd wall", S2 "Calibration of odd ratio"): a hinged honeycomb of bars with passive hinges at
// every vertex and odd motors on a vertex-disjoint, mirror-invariant class of hexagons, and the
// hexagon-averaged kinematics (u_y per hexagon, strains) every wall study measures. The
// geometry, the strain estimator and the table model `wall_geometry` are documented at the top
// of honeycomb_wall.cpp.
#pragma once

#include "declare.hpp"
#include "geometry.hpp"
#include "hardware.hpp"
#include "lattice.hpp"
#include "model.hpp"
#include "registry.hpp"

#include <Eigen/Dense>

#include <span>
#include <string>
#include <vector>

namespace oddsweep::studies {

/// The wall's shape: the honeycomb builder's parameters (geometry.hpp).
struct WallShape {
  int rows = 5;        ///< rows of hexagons, bottom row first
  int columns = 10;    ///< hexagons in the even rows; odd rows hold columns - 1
  bool motors = true;  ///< odd motors on the mirror-invariant colour class (false: passive)
};

/// The wall's bars, hinges and motors (docs/physics/README.md#hardware-values by default).
struct WallMaterial {
  double a = hardware::kArm;                   ///< bond length, m
  double vertex_mass = hardware::kVertexMass;  ///< kg
  double kappa = hardware::kHingeStiffness;    ///< passive hinge stiffness (every hinge), N m/rad
  double Gamma = 0.0;  ///< hinge damping, N m s/rad (hardware: hardware_damping())
  double tau_max = hardware::kMotorSaturation;  ///< motor saturation torque, N m
  double kappa_a = 0.0;         ///< odd stiffness of the powered hinges, N m/rad (Eq. (M1))
  double bond_stiffness = 1e5;  ///< k, N/m: k a^2 / kappa >> 1, near-inextensible bars
  double bond_damping = 40.0;   ///< c_b, N s/m: damps the bar-stretching modes (zeta ~ 0.2)
};

/// Gamma = sqrt(m a^2 kappa) / Q with the hardware's m, a, kappa and Q (hardware.hpp).
double hardware_damping();
/// WallMaterial with the hardware damping.
WallMaterial hardware_wall();

/// Builder options of the wall; `anchor_bottom` anchors the lowest vertices (the tips of the
/// bottom row, both coordinates), as the wall clamped to the aluminium profile.
HoneycombOptions honeycomb_options(const WallShape& shape, const WallMaterial& material,
                                   bool anchor_bottom);

/// x of the wall's mirror axis, sqrt(3) a (columns - 1) / 2, m.
double mirror_axis(const WallShape& shape, const WallMaterial& material);
/// Width L = sqrt(3) a columns of the full (even) rows, corner to corner, m: the length
/// stresses are taken per.
double wall_width(const WallShape& shape, const WallMaterial& material);

/// The vertices of the highest and lowest rows of a geometry (equal y to 1e-9 of a bond).
struct BoundaryRows {
  std::vector<int> top, bottom;
  double height = 0.0;  ///< y_top - y_bottom at rest, m
};
BoundaryRows boundary_rows(const Geometry& geometry);

/// A 2D strain tensor u_ij = (d_i u_j + d_j u_i) / 2 (linear strain).
struct Strain {
  double xx = 0.0, yy = 0.0, xy = 0.0;
};

/// Hexagon-averaged kinematics of a honeycomb (file comment of honeycomb_wall.cpp): the mean
/// vertical displacement of each hexagon, its least-squares displacement gradient, the
/// average strain over all hexagons, and averages over the columns of hexagon centres.
class HexagonKinematics {
 public:
  HexagonKinematics(const Geometry& geometry, const HoneycombCells& cells);

  std::size_t hexagons() const { return corners_.size(); }
  /// x of the centre of each hexagon at rest, m.
  const std::vector<double>& centre_x() const { return centre_x_; }
  /// x of each column of hexagon centres (ascending), m, and the column of each hexagon.
  const std::vector<double>& column_x() const { return column_x_; }
  const std::vector<int>& column_of() const { return column_of_; }

  /// Displacements from rest of every vertex, 2 per vertex (x, y), at the lattice state y.
  void displacements(const Lattice& lattice, std::span<const double> y,
                     std::vector<double>& u) const;
  /// Mean u_y of each hexagon's six vertices, m.
  void hexagon_u_y(std::span<const double> u, std::span<double> out) const;
  /// Average of the hexagons' u_y over each column (column_x order), m.
  void column_u_y(std::span<const double> u, std::span<double> out) const;
  /// Linear strain of one hexagon from its least-squares displacement gradient.
  Strain strain(std::size_t hexagon, std::span<const double> u) const;
  /// Strain averaged over all hexagons (equal areas, equal weights).
  Strain mean_strain(std::span<const double> u) const;

 private:
  std::vector<std::vector<int>> corners_;
  std::vector<Eigen::Matrix<double, 2, 6>> offsets_;  ///< rest corner - centre, per hexagon
  std::vector<Eigen::Matrix2d> inverse_moment_;       ///< (sum X X^T)^-1, per hexagon
  std::vector<double> centre_x_, column_x_;
  std::vector<int> column_of_;
  std::vector<int> column_size_;
  std::vector<double> rest_;  ///< 2 per vertex
};

/// A wall: its shape and its material.
struct WallParameters {
  WallShape shape;
  WallMaterial material = hardware_wall();
};

/// The wall's parameters, shared by every wall model (hardware defaults): the shape (rows,
/// columns, motors), the material, and both in that order.
const ParameterTable<WallShape>& wall_shape_table();
const ParameterTable<WallMaterial>& wall_material_table();
const ParameterTable<WallParameters>& wall_table();

/// `wall_geometry`: the wall's vertex, bond, hinge, motor and hexagon tables, one row per job
/// (closed form), so that `oddsweep run configs/wall_geometry.yaml` writes them out for
/// drawing.
ModelInfo wall_geometry_info();

}  // namespace oddsweep::studies
