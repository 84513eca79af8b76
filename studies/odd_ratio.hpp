// Calibration of the odd ratio (paper S2 "Calibration of odd ratio", Fig. S3;
// docs/physics/odd-wall.md#odd-ratio): quasistatic uniaxial compression of the odd wall by force
// balance on the lattice, giving nu^o, the Poisson ratio nu, the Young's modulus E and the odd
// modulus K^o as functions of kappa_a / kappa. The method is documented at the top of
// odd_ratio.cpp.
#pragma once

#include "honeycomb_wall.hpp"
#include "lattice.hpp"
#include "registry.hpp"

#include <Eigen/Sparse>

#include <memory>
#include <vector>

namespace oddsweep::studies {

/// How the top and bottom rows are held.
enum class RowConstraint {
  sliding,  ///< y imposed, x free (uniaxial stress: nu^o, nu, E)
  clamped,  ///< x and y imposed (K^o)
};

struct CompressionSettings {
  double max_strain = 0.01;         ///< largest |imposed strain| = |dy_top| / H, 1
  int steps = 5;                    ///< quasistatic steps on each side of 0 (compression, tension)
  int fit_degree = 3;               ///< degree of the polynomial fits
  double force_tolerance = 1e-10;   ///< N: largest |force| on a free coordinate at balance
  int max_iterations = 30;          ///< Newton iterations allowed per step
};

/// One force-balanced configuration of the wall.
struct BalancedState {
  double imposed = 0.0;          ///< imposed strain dy_top / H
  Strain strain;                 ///< averaged over hexagons
  double sigma_yy = 0.0;         ///< N/m: y-reaction on the top row per width L
  double sigma_xy = 0.0;         ///< N/m: x-reaction on the top row per width L
  double force_residual = 0.0;   ///< N: largest |force| on a free coordinate
  int iterations = 0;            ///< Newton iterations taken
  double max_bond_strain = 0.0;  ///< largest |l/a - 1|
};

/// The wall between two rows held by their constraint, at force balance. The rows are the
/// highest and the lowest vertices; the bottom row stays at rest, the top row moves by
/// imposed x H along y. Forces and Jacobians are the lattice's (velocities zero).
class QuasistaticWall {
 public:
  QuasistaticWall(const WallShape& shape, const WallMaterial& material, RowConstraint rows);

  /// The free coordinates at rest (the starting point of a compression).
  std::vector<double> rest() const;
  /// Newton's method from `free` (updated in place) to force balance with the top row at the
  /// imposed strain; throws ModelError when the tolerance is not reached.
  BalancedState balance(double imposed, std::vector<double>& free,
                        const CompressionSettings& settings) const;
  /// The balanced states from imposed = -max_strain to +max_strain in 2 steps + 1 points (rest
  /// included), in order: two quasistatic branches from rest.
  std::vector<BalancedState> compression(const CompressionSettings& settings) const;
  /// The exact tangent at rest, d/d(imposed) of strain and stresses (one linear solve).
  BalancedState tangent() const;
  /// Largest real part of the eigenvalues of dQ/dq at rest over the free coordinates (N/m),
  /// the rigid translation of a sliding wall excluded: < 0 means that the overdamped
  /// relaxation eta q' = Q(q) of the paper converges to the balanced state.
  double relaxation_eigenvalue() const;

 private:
  /// The response at rest to a unit imposed strain: dQ/dq there (stiffness() order), the
  /// driven coordinates' displacement and the free ones' that keeps the forces balanced.
  struct Tangent {
    std::vector<double> state;
    Eigen::SparseMatrix<double> K;
    Eigen::VectorXd driven, free;
  };
  Tangent tangent_field() const;
  /// The lattice state (positions, zero velocities) of the free coordinates `free` with the
  /// top row at the imposed strain.
  std::vector<double> lattice_state(double imposed, const std::vector<double>& free) const;
  /// Generalised forces Q on every lattice coordinate, N.
  std::vector<double> forces(const std::vector<double>& state) const;
  /// dQ/dq (N/m) over every coordinate, ordered: the free ones, then the driven ones.
  Eigen::SparseMatrix<double> stiffness(const std::vector<double>& state) const;
  /// Solves (dQ/dq over the free coordinates) x = rhs, bordered for sliding rows.
  Eigen::VectorXd solve(const Eigen::SparseMatrix<double>& free_block,
                        const Eigen::VectorXd& rhs) const;
  BalancedState measure(double imposed, const std::vector<double>& state) const;

  RowConstraint constraint_;
  std::shared_ptr<const Lattice> lattice_;  ///< every coordinate free
  HexagonKinematics kinematics_;
  BoundaryRows rows_;
  double width_;
  std::vector<int> free_of_;     ///< per lattice coordinate: index among the free ones or -1
  std::vector<int> driven_of_;   ///< per lattice coordinate: index among the driven ones or -1
  std::vector<int> free_, driven_;  ///< lattice coordinates
  std::vector<double> mass_;     ///< per lattice coordinate
  std::vector<char> is_x_;       ///< per lattice coordinate: an x coordinate
};

/// Everything `odd_ratio` reports for one kappa_a (observables of odd_ratio_info()).
struct Calibration {
  double nu_o = 0, nu = 0, E = 0, K_o = 0;                  ///< polynomial-fit slopes at 0
  double nu_o_linear = 0, nu_linear = 0, E_linear = 0, K_o_linear = 0;  ///< exact tangents
  double fit_residual = 0;        ///< rms residual of the u_xy fit, 1
  double max_force_residual = 0;  ///< N, over every quasistatic step
  int max_iterations = 0;
  double max_bond_strain = 0;
  double relaxation_eigenvalue = 0;  ///< N/m (sliding)
};
Calibration calibrate(const WallShape& shape, const WallMaterial& material,
                      const CompressionSettings& settings);

/// nu^o of a wall from the exact tangent of the sliding compression at rest: the calibration's
/// nu_o_linear, one linear solve.
double odd_ratio_of(const WallShape& shape, const WallMaterial& material);

/// Slope at 0 of the least-squares polynomial of the given degree through (x_k, y_k), and the
/// rms residual.
struct PolynomialSlope {
  double slope = 0.0;
  double residual = 0.0;
};
PolynomialSlope slope_at_zero(const std::vector<double>& x, const std::vector<double>& y,
                              int degree);

/// `odd_ratio`: the S2 calibration at one kappa_a (closed form: the solve runs in finish()).
ModelInfo odd_ratio_info();

}  // namespace oddsweep::studies
