// The shear-box model of the projectile's rebound (docs/physics/shear-box.md; paper Methods
// "Center of mass motion", Eqs. (M18)-(M25)). The equations, the conventions and
// the closed-form solution are documented at the top of shear_box.cpp.
#pragma once

#include "model.hpp"
#include "registry.hpp"

#include <memory>
#include <span>

namespace oddsweep::studies {

/// The parameter table, observables, series, event, integrator defaults and factory of
/// `shear_box`.
ModelInfo shear_box_info();

/// The parameters of a shear box, each declared once in shear_box.cpp's table.
struct ShearBoxParameters {
  double kappa_a;  ///< odd stiffness of the ring's motors, N m/rad
  double kappa;    ///< hinge stiffness of the ring, N m/rad
  int N;           ///< vertices of the ring
  double Sigma;    ///< incoming speed factor
  double w;        ///< contact frequency, rad/s
  double M;        ///< mass of the box, kg
  double p_y_in;   ///< incoming normal momentum, kg m/s
};

/// The rebound in closed form (shear_box.cpp): what the integration must reproduce.
struct ShearBoxRebound {
  double contact_time = 0;       ///< T, s: first return of y to the floor
  double px_out_over_py_in = 0;  ///< M x'(T) / p_y,in
  double py_out_over_py_in = 0;  ///< M y'(T) / p_y,in (> 0: a rebound)
};

/// One configured shear box. Public so that tests can compare the integration with the closed
/// form.
class ShearBox final : public Model {
 public:
  explicit ShearBox(const ParameterValues& values);
  explicit ShearBox(const ShearBoxParameters& parameters);

  std::size_t state_size() const override { return 4; }
  void initial_state(std::span<double> y) const override;
  void rhs(double t, std::span<const double> y, std::span<double> dydt) const override;
  bool has_dense_jacobian() const override { return true; }
  void dense_jacobian(double t, std::span<const double> y,
                      Eigen::Ref<Eigen::MatrixXd> jac) const override;
  void events(double t, std::span<const double> y, std::span<double> g) const override;
  void series(double t, std::span<const double> y, std::span<double> values) const override;
  std::unique_ptr<Observer> observer() const override;

  /// theta = -arctan(8 pi kappa_a / (N kappa)), rad, in (-pi/2, pi/2): the ring's handedness.
  double theta() const { return theta_; }
  /// The speed into the floor at contact, Sigma p_y,in / M, m/s.
  double incoming_speed() const { return incoming_speed_; }
  /// The solution of the box's equation of motion (Eq. (M20)) in closed form.
  ShearBoxRebound exact_rebound() const;

 private:
  double theta_;
  double frequency_;  ///< w, rad/s
  double mass_;
  double py_in_;
  double sigma_;
  double incoming_speed_;
  double cos_theta_, sin_theta_;
};

}  // namespace oddsweep::studies
