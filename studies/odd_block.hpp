// The odd block: two hinge angles driven by an odd (non-reciprocal), saturating motor torque
// (docs/physics/odd-block.md; paper Eqs. (1)-(3)). The equations and the observables
// are documented at the top of odd_block.cpp.
#pragma once

#include "model.hpp"
#include "registry.hpp"

#include <complex>
#include <memory>
#include <span>

namespace oddsweep::studies {

/// The parameters of an odd block, each declared once in odd_block.cpp's table.
struct OddBlockParameters {
  double kappa;           ///< hinge bending stiffness, N m/rad
  double tau_max;         ///< motor saturation torque, N m
  double inertia;         ///< moment of inertia of a hinge, kg m^2
  double gamma;           ///< angular damping, N m s/rad
  double kappa_a;         ///< odd stiffness of the motor feedback, N m/rad
  double z0, z0_angle;    ///< initial displacement |z(0)|, rad, and its direction, rad
  double v0, v0_angle;    ///< initial angular speed |z'(0)|, rad/s, and its direction, rad
  double window_periods;  ///< late-time window, natural periods
  double fit_periods;     ///< span of the fitted-growth-rate window, natural periods
  double fit_floor;       ///< smallest energy amplitude the fit uses, rad
};

/// The parameter table, observables, series, integrator defaults and factory of `odd_block`.
ModelInfo odd_block_info();

/// One configured odd block. Public so that tests can compare its closed forms (the linear
/// modes, the limit cycle) with the engine's eigenvalues and with simulations.
class OddBlock final : public Model {
 public:
  explicit OddBlock(const ParameterValues& values);
  explicit OddBlock(const OddBlockParameters& parameters);

  std::size_t state_size() const override { return 4; }
  void initial_state(std::span<double> y) const override;
  void rhs(double t, std::span<const double> y, std::span<double> dydt) const override;
  bool has_dense_jacobian() const override { return true; }
  void dense_jacobian(double t, std::span<const double> y,
                      Eigen::Ref<Eigen::MatrixXd> jac) const override;
  void series(double t, std::span<const double> y, std::span<double> values) const override;
  std::unique_ptr<Observer> observer() const override;
  std::optional<Linearisation> linearisation() const override;

  /// The motor torque f = f1 + i f2 at z = dtheta1 + i dtheta2.
  std::complex<double> motor_torque(std::complex<double> z) const;
  /// True where the motor runs at its saturation torque: |kappa_a z| >= tau_max.
  bool saturated(std::complex<double> z) const;
  /// The root of I s^2 + Gamma s + kappa - i kappa_a = 0 with the larger real part: the
  /// leading linear mode of z = 0 (the other two eigenvalues of the real 4x4 Jacobian are the
  /// complex conjugates of the two roots).
  std::complex<double> leading_root() const;
  /// The other root of the same quadratic.
  std::complex<double> trailing_root() const;
  /// Radius of the saturated limit cycle, tau_max / Gamma * sqrt(I / kappa) (Eq. (3)).
  double limit_cycle_radius() const;
  /// Natural angular frequency sqrt(kappa / I), rad/s.
  double natural_frequency() const { return natural_frequency_; }

 private:
  /// Principal sqrt(Gamma^2 - 4 I (kappa - i kappa_a)), real part >= 0.
  std::complex<double> discriminant_root() const;

  OddBlockParameters p_;
  double natural_frequency_;
};

}  // namespace oddsweep::studies
