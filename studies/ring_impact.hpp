// The odd projectile: a motorized ring of N vertices launched, not rotating, at a flat wall
// (docs/physics/ring-and-flux.md; paper Methods "Active projectile", Fig. 3b-e). The equations, the
// placement of the ring, the observables and the choices made where the paper is silent are
// documented at the top of ring_impact.cpp.
#pragma once

#include "contact.hpp"
#include "disc.hpp"
#include "lattice.hpp"
#include "model.hpp"
#include "registry.hpp"

#include <memory>
#include <optional>
#include <span>

namespace oddsweep::studies {

/// The parameter table, observables, series, events, integrator defaults and factory of
/// `ring_impact`.
ModelInfo ring_impact_info();

/// The parameters of the odd projectile, each declared once in ring_impact.cpp's table.
struct RingImpactParameters {
  int N;                                ///< vertices (= hinges), a multiple of 4
  double a, m;                          ///< bond rest length, m; vertex mass, kg
  double kappa, Gamma, kappa_a;         ///< hinge stiffness, damping, odd stiffness
  double tau_max;                       ///< motor saturation torque, N m
  double v0, launch_gap, launch_tilt;   ///< m/s, m, rad
  double bond_stiffness, bond_damping;  ///< N/m, N s/m
  ContactLaw contact;                   ///< the wall's contact with the vertices
  double t_c;                           ///< time scale of the flux exponent, s
  double batches;                       ///< batches of the window for the phase rate's error
  VertexDiscChoice discs;               ///< the vertices' discs (0 inertia: point vertices)
};

/// The ring's second harmonic (Methods): S1 = -(2/N) sum_j cos(4 pi j / N) dtheta_j,
/// S2 = (2/N) sum_j sin(4 pi j / N) dtheta_j, and their rates (the paper's 1/6 and j pi/3 at
/// N = 12).
struct RingModes {
  double S1 = 0.0, S2 = 0.0;    ///< rad
  double dS1 = 0.0, dS2 = 0.0;  ///< rad/s
  double amplitude() const;     ///< A = sqrt(S1^2 + S2^2), rad
};
RingModes ring_modes(const Lattice& ring, std::span<const double> y);

/// One configured impact. Public so that tests can reach the lattice, the launch state and the
/// free ring's linearisation.
class RingImpact final : public LatticeModel {
 public:
  explicit RingImpact(const ParameterValues& values);
  explicit RingImpact(const RingImpactParameters& parameters);

  /// g_0 = g_1 = the smallest gap between a vertex disc and the wall (touch: falling through 0,
  /// release: rising through 0).
  void events(double t, std::span<const double> y, std::span<double> g) const override;
  /// With vertex discs (disc_inertia > 0) the lattice carries no wall: the model adds the
  /// wall's contact at each disc's rim and the discs' state, Jacobian and pattern (disc.hpp).
  std::size_t state_size() const override { return lattice().state_size() + discs_.state_size(); }
  void initial_state(std::span<double> y) const override;
  void rhs(double t, std::span<const double> y, std::span<double> dydt) const override;
  void dense_jacobian(double t, std::span<const double> y,
                      Eigen::Ref<Eigen::MatrixXd> jac) const override;
  std::optional<SparsityPattern> sparsity() const override;
  void sparse_jacobian(double t, std::span<const double> y,
                       std::span<double> values) const override;
  const VertexDiscs& discs() const { return discs_; }
  /// Vertex v's contact with the wall (with discs: at its rim).
  RimContact wall_contact(int vertex, std::span<const double> y, bool with_jacobian) const;
  void series(double t, std::span<const double> y, std::span<double> values) const override;
  std::unique_ptr<Observer> observer() const override;
  /// The free ring's (no wall) linearisation at rest, observing only its second harmonic:
  /// the modes whose hinge angles have a component on S1, S2 (q = 2).
  std::optional<Linearisation> linearisation() const override;

  /// Incoming momentum magnitude M v0, kg m/s.
  double incoming_momentum() const { return total_mass_ * launch_speed_; }

 private:
  RingImpact(const RingImpactParameters& parameters, std::shared_ptr<const Lattice> lattice);

  void add_jacobian(std::span<const double> y, JacobianSink& sink) const;

  double launch_speed_, total_mass_, flux_time_;
  std::size_t batches_;
  ContactLaw law_;
  VertexDiscs discs_;
  ExtendedPattern pattern_;  ///< with discs: the lattice's and the discs' entries
};

}  // namespace oddsweep::studies
