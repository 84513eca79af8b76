// The odd wheel: a free hexagon of six motorized vertices (docs/physics/lattice.md#odd-wheel; paper
// Fig. 2a-c and Methods "Experimental protocol"). The equations, the choice of the hinge
// damping and the observables are documented at the top of hexagon_wheel.cpp.
#pragma once

#include "declare.hpp"
#include "geometry.hpp"
#include "lattice.hpp"
#include "model.hpp"
#include "registry.hpp"

#include <array>
#include <complex>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace oddsweep::studies {

/// The parameter table, observables, series, events, integrator defaults and factory of
/// `hexagon_wheel`.
ModelInfo hexagon_wheel_info();

/// The hexagon's deformation coordinates (Eqs. (M2)-(M4), S2 with sqrt(6):
/// docs/physics/lattice.md#hexagon-modes) of the hinge
/// deviations dtheta_1..dtheta_6 (hinges 0..5 of the ring, counter-clockwise):
///     S1 = (d1 - d3)/sqrt(2),  S2 = (d1 + d3 - 2 d5)/sqrt(6),  B = (d1 + d3 + d5)/sqrt(3).
struct HexagonModes {
  double shear1 = 0.0, shear2 = 0.0, breathing = 0.0;
};
HexagonModes hexagon_modes(std::span<const double> deviations);

/// The wheel's bars, hinges and motors: the table entries shared by every model built on the
/// wheel (the free wheel, the climbing wheel), declared once in wheel_material_table().
struct WheelMaterial {
  double kappa;               ///< hinge bending stiffness, N m/rad
  double kappa_a;             ///< odd stiffness of the motors, N m/rad
  double tau_max;             ///< motor saturation torque, N m
  double Gamma;               ///< hinge damping, N m s/rad
  double m;                   ///< vertex mass, kg
  double a;                   ///< bond length, m
  double bond_stiffness;      ///< k, N/m
  double bond_damping_ratio;  ///< c_b / sqrt(2 k m)
};
const ParameterTable<WheelMaterial>& wheel_material_table();
/// The lattice parameters (bonds, hinges, motors) of a wheel: c_b = bond_damping_ratio
/// sqrt(2 k m).
LatticeParameters wheel_lattice_parameters(const WheelMaterial& material);

/// The parameters of the free wheel: its material, then its poke and its observation.
struct HexagonWheelParameters {
  WheelMaterial material;
  int poke_shape;  ///< PokeShape
  double poke_amplitude, poke_angle, poke_rate;
  double window, fit_span, fit_floor, fit_ceiling;
};

/// The linkages on which a hinge's quality factor can be read (hexagon_wheel.cpp, "The hinge
/// damping"): the one the calibration measured decides the hexagon's Gamma.
enum class CalibrationLinkage {
  free_block = 0,   ///< the odd block of Fig. 1 free on the air table: 4 vertices, 3 rigid
                    ///< arms, 2 hinges at the rest angle
  clamped_arm = 1,  ///< one hinge with one arm clamped, the other arm carrying one vertex
};

/// The calibrating linkage at rest: vertices of mass m joined by arms of length a, hinges at
/// rest_angle; the clamped arm's first two vertices anchored.
Geometry calibration_linkage(CalibrationLinkage linkage, double m, double a, double rest_angle);

/// Mobility of the hinge angles of a geometry with rigid bonds at rest: the matrix W with
/// theta'' = W tau for hinge torques tau (W = G P G^T, G the angle gradients, P the inverse
/// mass restricted to motions that keep every bond length; hexagon_wheel.cpp). Its
/// eigenvalues w_i give the hinge modes' effective inertias 1/w_i; rigid motions and anchored
/// coordinates do not enter.
Eigen::MatrixXd rigid_hinge_mobility(const Geometry& geometry);

/// Effective inertias 1/w_i of the hinge modes of `geometry` with rigid bonds, ascending,
/// kg m^2 (modes with w_i below 1e-12 of the largest, which no torque moves, left out).
std::vector<double> rigid_mode_inertias(const Geometry& geometry);

/// Inertia of the mode a quality-factor measurement on `linkage` sees: its longest-lived
/// hinge mode, the one of largest effective inertia (decay rate Gamma / (2 I)), kg m^2.
double calibration_inertia(CalibrationLinkage linkage, double m, double a, double rest_angle);

/// The hinge damping that gives that mode the quality factor Q: sqrt(kappa I) / Q, N m s/rad.
double calibrated_hinge_damping(CalibrationLinkage linkage, double m, double a, double kappa,
                                double quality, double rest_angle);

/// Displacement patterns of the initial poke (parameter `poke_shape`).
enum class PokeShape {
  shear = 0,      ///< (S1, S2, B) = A (cos alpha, sin alpha, 0)
  hinge = 1,      ///< dtheta_1 = A, dtheta_3 = dtheta_5 = 0: one vertex bent
  breathing = 2,  ///< (S1, S2, B) = (0, 0, A)
};

/// The integrals carried in the state after the lattice's coordinates (hexagon_wheel.cpp).
enum Quadrature : std::size_t {
  motor_work_integral = 0,  ///< W_m = int sum_h tau_a_h dtheta_h' dt, J
  dissipated_integral = 1,  ///< W_d = int (sum_h Gamma dtheta_h'^2 + bond dampers) dt, J
  amplitude_integral = 2,   ///< int sqrt(S1^2 + S2^2) dt, rad s
  breathing_integral = 3,   ///< int B dt, rad s
  kQuadratures = 4,
};

/// One configured odd wheel. Public so that tests can reach its lattice, its poke and the
/// linear modes it reports.
class HexagonWheel final : public LatticeModel {
 public:
  explicit HexagonWheel(const ParameterValues& values);
  explicit HexagonWheel(const HexagonWheelParameters& parameters);

  /// The lattice state, then the quadratures in the order of enum Quadrature.
  std::size_t state_size() const override { return lattice().state_size() + kQuadratures; }
  void initial_state(std::span<double> y) const override;
  void rhs(double t, std::span<const double> y, std::span<double> dydt) const override;
  void dense_jacobian(double t, std::span<const double> y,
                      Eigen::Ref<Eigen::MatrixXd> jac) const override;
  std::optional<SparsityPattern> sparsity() const override;
  std::size_t quadratures() const override { return kQuadratures; }
  void sparse_jacobian(double t, std::span<const double> y,
                       std::span<double> values) const override;
  void events(double t, std::span<const double> y, std::span<double> g) const override;
  void series(double t, std::span<const double> y, std::span<double> values) const override;
  std::unique_ptr<Observer> observer() const override;
  std::optional<Linearisation> linearisation() const override;
  /// translation_x, translation_y, rotation about the origin (hexagon_wheel.cpp, "Symmetries").
  void apply_symmetry(std::size_t which, double s, std::span<const double> y,
                      std::span<double> out) const override;
  static constexpr std::size_t kSymmetries = 3;

  /// Index in y of quadrature q.
  std::size_t quadrature(Quadrature q) const { return lattice().state_size() + q; }
  /// Time derivatives of the quadratures at y (enum Quadrature order).
  std::array<double, kQuadratures> quadrature_rates(std::span<const double> y) const;
  /// The same from the hinges' states at y.
  std::array<double, kQuadratures> quadrature_rates(std::span<const double> y,
                                                    std::span<const HingeState> hinges) const;
  /// Hinge deviations dtheta_1..dtheta_6 and their rates (rad, rad/s) of a state.
  void hinge_deviations(std::span<const double> y, std::span<double> deviations,
                        std::span<double> rates) const;
  /// How many motors run at their saturation torque |tau_a| = tau_max, from the hinges'
  /// states at a state.
  int saturated_motors(std::span<const HingeState> hinges) const;
  /// The eigenvalue of the amplified shear wave at rest (Im > 0), 1/s (file comment).
  std::complex<double> shear_eigenvalue() const;
  /// The lattice state the run starts from (the poke).
  const std::vector<double>& poke() const { return poke_; }

  double observation_window() const { return window_; }
  double fit_span() const { return fit_span_; }
  double fit_floor() const { return fit_floor_; }
  double fit_ceiling() const { return fit_ceiling_; }

 private:
  double window_, fit_span_, fit_floor_, fit_ceiling_;
  std::vector<double> poke_;  ///< the lattice part of y(0)
};

}  // namespace oddsweep::studies
