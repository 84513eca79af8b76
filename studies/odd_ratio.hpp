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
  double max_strain = 0.01;        ///< largest |imposed strain| = |dy_top| / H, 1
  int steps = 5;                   ///< quasistatic steps on each side of 0 (compression, tension)
  int fit_degree = 3;              ///< degree of the polynomial fits
  double force_tolerance = 1e-10;  ///< N: largest |force| on a free coordinate at balance
  int max_iterations = 30;         ///< Newton iterations allowed per step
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
  std::vector<int> free_of_;        ///< per lattice coordinate: index among the free ones or -1
  std::vector<int> driven_of_;      ///< per lattice coordinate: index among the driven ones or -1
  std::vector<int> free_, driven_;  ///< lattice coordinates
  std::vector<double> mass_;        ///< per lattice coordinate
  std::vector<char> is_x_;          ///< per lattice coordinate: an x coordinate
};

/// Everything `odd_ratio` reports for one kappa_a (observables of odd_ratio_info()).
struct Calibration {
  double nu_o = 0, nu = 0, E = 0, K_o = 0;  ///< polynomial-fit slopes at 0
  double nu_o_linear = 0, nu_linear = 0, E_linear = 0, K_o_linear = 0;  ///< exact tangents
  double fit_residual = 0;        ///< rms residual of the u_xy fit, 1
  double max_force_residual = 0;  ///< N, over every quasistatic step
  int max_iterations = 0;
  double max_bond_strain = 0;
  double relaxation_eigenvalue = 0;  ///< N/m (sliding)
};
Calibration calibrate(const WallShape& shape, const WallMaterial& material,
                      const CompressionSettings& settings);

/// The exact tangents at rest of a sliding and a clamped wall: nu^o, nu, E (sliding) and K^o
/// (clamped), the calibration's *_linear values.
struct WallTangents {
  double nu_o = 0, nu = 0, E = 0, K_o = 0;
};
WallTangents tangents(const QuasistaticWall& sliding, const QuasistaticWall& clamped);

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

/// The bulk limit of the calibration (odd_ratio.cpp, "The bulk"): the honeycomb with the
/// wall's active pattern (one colour class of the 3-colouring powered) as a periodic cell of
/// three hexagons under an imposed macroscopic strain, linear response at rest.
struct BulkResponse {
  /// (sigma_xx, sigma_yy, sigma_xy) = C (u_xx, u_yy, u_xy), N/m (tensor strains, virial
  /// stress per area of the cell).
  Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
  /// Uniaxial stress along y (sigma_xx = sigma_xy = 0), per unit u_yy: the sliding wall's
  /// nu^o = -u_xy, nu = -u_xx, E = sigma_yy.
  double nu_o = 0, nu = 0, E = 0;
  /// sigma_xy per unit u_yy at u_xx = u_xy = 0 (the clamped wall's K^o), N/m.
  double K_o = 0;
  /// Isotropic moduli of C (2D): (sigma_xx + sigma_yy)/2 = B (u_xx + u_yy), and
  /// ((sigma_xx - sigma_yy)/2, sigma_xy) = [[mu, K^o], [-K^o, mu]] (u_xx - u_yy, 2 u_xy), N/m
  /// (read off C; bulk_response() reports how far C is from that form).
  double bulk_modulus = 0, shear_modulus = 0, odd_shear_modulus = 0;
  /// Largest entry of C minus its isotropic form, relative to the largest entry of C: the
  /// cell's three-fold symmetry makes it vanish to rounding.
  double anisotropy = 0;
  /// Largest |force| on a cell vertex left by the linear solve, per unit strain, N.
  double force_residual = 0;
};
BulkResponse bulk_response(const WallMaterial& material);

/// `odd_ratio`: the S2 calibration at one kappa_a (closed form: the solve runs in finish()).
ModelInfo odd_ratio_info();

/// `odd_ratio_bulk`: bulk_response() at one kappa_a (closed form).
ModelInfo odd_ratio_bulk_info();

}  // namespace oddsweep::studies
