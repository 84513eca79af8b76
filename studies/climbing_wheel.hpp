// The climbing odd wheel: the hexagon of six motorized vertices (hexagon_wheel) on the tilted
// air table, pressed by gravity against a profile with friction (paper Fig. 2d-e, Extended
// Data "Locomotion over complex terrain", Methods "Experimental setup"). The equations, the
// friction coefficient and the observables are documented at the top of climbing_wheel.cpp and
// in docs/physics/climbing-wheel.md.
#pragma once

#include "contact.hpp"
#include "disc.hpp"
#include "hexagon_wheel.hpp"
#include "lattice.hpp"
#include "model.hpp"
#include "registry.hpp"

#include <Eigen/Dense>

#include <array>
#include <memory>
#include <span>
#include <vector>

namespace oddsweep::studies {

/// The parameter table, observables, series, integrator defaults and factory of
/// `climbing_wheel`.
ModelInfo climbing_wheel_info();

/// The parameters of the climbing wheel: the free wheel's material, then its environment
/// (declared once in climbing_wheel.cpp's table).
struct ClimbingWheelParameters {
  WheelMaterial material;
  double g_eff;                                              ///< gravity in the table plane, m/s^2
  double profile_angle, profile_behind, profile_ahead;       ///< deg, m, m
  double terrain_height, terrain_wavelength, terrain_start;  ///< m
  ContactLaw contact;                  ///< the profile's contact with the vertices
  VertexDiscChoice discs;              ///< the vertices' discs (0 inertia: point vertices)
  double launch_kappa_a, launch_time;  ///< N m/rad, s: the motors' gain before launch_time
  double start_speed;  ///< m/s: the start's rigid roll along the incline (> 0: uphill)
  double window;       ///< s
  double batches;      ///< batches of the window for the rates' errors
};

/// The polyline of the profile the parameters describe (climbing_wheel.cpp): an incline of
/// profile_angle through the origin from -profile_behind to +profile_ahead along it, with
/// sin^2 bumps of terrain_height every terrain_wavelength beyond terrain_start. Listed left to
/// right (the wheel is above it).
std::vector<Eigen::Vector2d> climbing_profile(const ClimbingWheelParameters& parameters);

/// The integrals carried at the end of the state (after the lattice's and the discs').
enum ClimbQuadrature : std::size_t {
  climb_motor_work = 0,     ///< W_m = int sum_h tau_a_h dtheta_h' dt, J
  climb_damper_work = 1,    ///< int (hinge, bond and disc-lock dashpots' power) dt, J
  climb_contact_work = 2,   ///< int sum_v c_c f'(delta) delta'^2 dt (normal dashpots), J
  climb_friction_work = 3,  ///< int sum_v mu k_c f(delta) tanh(v_t/v_s) v_t dt (>= 0), J
  kClimbQuadratures = 4,
};

/// One vertex's contact with the profile at one instant (disc.hpp).
using ProfileContact = RimContact;

/// The energy of a state split into the terms of the balance (J).
struct ClimbEnergy {
  double kinetic = 0.0;
  double potential = 0.0;  ///< M g_eff y_cm
  double elastic = 0.0;    ///< bonds, hinges and profile contacts
  double total() const { return kinetic + potential + elastic; }
};

/// One configured climbing wheel. Public so that tests can reach its lattice and profile.
class ClimbingWheel final : public LatticeModel {
 public:
  explicit ClimbingWheel(const ParameterValues& values);
  explicit ClimbingWheel(const ClimbingWheelParameters& parameters);

  std::size_t state_size() const override {
    return lattice().state_size() + discs_.state_size() + kClimbQuadratures;
  }
  void initial_state(std::span<double> y) const override;
  void rhs(double t, std::span<const double> y, std::span<double> dydt) const override;
  void dense_jacobian(double t, std::span<const double> y,
                      Eigen::Ref<Eigen::MatrixXd> jac) const override;
  /// The lattice's pattern with the discs' entries (disc.hpp) and empty quadrature columns.
  std::optional<SparsityPattern> sparsity() const override { return pattern_.pattern; }
  std::size_t quadratures() const override { return kClimbQuadratures; }
  void sparse_jacobian(double t, std::span<const double> y,
                       std::span<double> values) const override;
  void series(double t, std::span<const double> y, std::span<double> values) const override;
  std::unique_ptr<Observer> observer() const override;
  /// Gravity presses the wheel on the profile: no force-free rest state to linearise.
  std::optional<Linearisation> linearisation() const override { return std::nullopt; }
  /// Symmetry 0, `along`: every vertex moved by s along the incline (a straight profile).
  void apply_symmetry(std::size_t which, double s, std::span<const double> y,
                      std::span<double> out) const override;
  /// The roll by one face, power times: vertex v's state (position, velocity, disc) becomes
  /// vertex v + power's, its disc angle less power pi/3 (file comment, "Rolling as a symmetry").
  void apply_discrete_symmetry(int power, std::span<const double> y,
                               std::span<double> out) const override;

  const std::vector<Eigen::Vector2d>& profile() const { return profile_; }
  /// Unit vector along the incline (cos, sin of profile_angle): the direction of progress.
  const Eigen::Vector2d& uphill() const { return uphill_; }
  double effective_gravity() const { return g_eff_; }
  double observation_window() const { return window_; }
  std::size_t rate_batches() const { return batches_; }

  std::size_t quadrature(ClimbQuadrature q) const {
    return lattice().state_size() + discs_.state_size() + q;
  }
  /// The vertex discs (disc.hpp; their state follows the lattice's).
  const VertexDiscs& discs() const { return discs_; }
  /// Vertex discs in the state: 6, or 0 for point vertices (disc_inertia = 0).
  std::size_t disc_count() const { return discs_.count(); }
  /// Index in y of vertex v's disc angle psi_v (its spin omega_v follows the six angles).
  std::size_t disc_angle(int vertex) const { return discs_.angle(vertex); }
  std::size_t disc_spin(int vertex) const { return discs_.spin(vertex); }
  /// The vertex whose arm holds vertex v's disc, or -1 (point vertex or bearing).
  int disc_arm_end(int vertex) const { return discs_.arm_end(vertex); }
  DiscLock lock(int vertex, std::span<const double> y) const {
    return discs_.lock(lattice(), vertex, y);
  }
  ProfileContact contact(int vertex, std::span<const double> y, bool with_jacobian) const;
  ClimbEnergy energy(std::span<const double> y) const;
  Eigen::Vector2d centre_of_mass(std::span<const double> y) const;
  /// (S1, S2) of the hexagon (hexagon_wheel.hpp) and their rates.
  std::array<double, 4> shears(std::span<const double> y) const;
  /// Orientation of the hexagon about its centre of mass relative to its start, in (-pi, pi]
  /// (circular mean of the vertices' polar angles minus their initial ones), rad.
  double orientation(std::span<const double> y) const;

 private:
  /// The lattice the equations use at time t: the launch gain's before launch_time.
  const Lattice& driven(double t) const { return t < launch_time_ ? *launch_ : lattice(); }
  /// The Jacobian's entries beyond the lattice's: the profile's contacts and the discs.
  void add_jacobian(std::span<const double> y, JacobianSink& sink) const;
  /// Throws ModelError where rolling is no symmetry (bumps, a launch, discs on bearings).
  void check_rolling_symmetry() const;

  std::vector<Eigen::Vector2d> profile_;
  ContactLaw law_;
  Eigen::Vector2d uphill_;
  double g_eff_, window_;
  std::size_t batches_;
  std::shared_ptr<const Lattice> launch_;
  double launch_time_;
  VertexDiscs discs_;
  ExtendedPattern pattern_;          ///< the lattice's, the discs' and the quadratures' columns
  std::vector<double> start_;        ///< the lattice part of y(0)
  double start_spin_ = 0.0;          ///< the discs' spin at t = 0, rad/s
  std::vector<double> start_angle_;  ///< per vertex: polar angle about the centre at t = 0
};

}  // namespace oddsweep::studies
