// The general 2D vertex lattice (docs/physics/lattice.md; paper Eqs. (S2)-(S3), (M1)).
//
// Point vertices of mass m_v at r_v move under
//     m_v r_v'' = sum_bonds F^bond + sum_hinges F^hinge + F^contact + m_v g.
// Bond (i, j), rest length a, stiffness k, damping c_b, with d = r_j - r_i, e = d / |d|:
//     F^bond_i = [k (|d| - a) + c_b (v_j - v_i).e] e = -F^bond_j.
// Hinge (i, j, l), apex j, signed angle (geometry.hpp)
//     theta = atan2(cross(u, w), dot(u, w)),  u = r_l - r_j,  w = r_i - r_j,
//     dtheta = theta - theta0 wrapped into (-pi, pi] (so a straight chain, theta0 = pi, is
//              not cut by the branch of atan2), evaluated as the angle from u turned by
//              theta0 to w, which keeps relative precision near rest,
// with the exact gradient (theta is the polar angle of w minus that of u)
//     d theta/d r_i = z x w / |w|^2,  d theta/d r_l = -z x u / |u|^2,
//     d theta/d r_j = -(d theta/d r_i + d theta/d r_l),
// carries the torque
//     tau = -kappa dtheta - Gamma dtheta' + tau_a,   dtheta' = sum_p (d theta/d r_p).v_p,
// applied as the vertex forces F^hinge_p = tau d theta/d r_p, p in {i, j, l}. The gradient
// sums to zero and, theta being invariant under rotations, has zero moment about any point:
// every bond and hinge force conserves the total linear and angular momentum exactly.
// Odd motors (Eq. (M1), docs/physics/lattice.md#motors) on a ring of hinges 1..n:
//     tau_a_j = clip(kappa_a (dtheta_{j-1} - dtheta_{j+1}), -tau_max, tau_max);
// in an open ring the missing neighbour of an end hinge counts as dtheta = 0 (two hinges:
// Eq. (1)). Their work on the lattice over a closed path of the angles is
//     W_motor = oint sum_j tau_a_j d theta_j,
// for two hinges kappa_a oint (dtheta_1 d dtheta_2 - dtheta_2 d dtheta_1) = 2 kappa_a x
// (area enclosed counter-clockwise in the (dtheta_1, dtheta_2) plane): positive for
// kappa_a > 0 on a counter-clockwise cycle. The paper's W = int kappa_a (dtheta_2 dtheta_1'
// - dtheta_1 dtheta_2') dt is -W_motor: it carries the sign of the paper's text (f = -i kappa_a
// z), while we follow Eq. (1) (f = +i kappa_a z, docs/physics/lattice.md#motor-work).
// Sense of the amplified motion. On a wave dtheta_j = cos(q j - w t) along a ring the motor
// power is 2 kappa_a w sin(q) sum_j sin^2(q j - w t), so for kappa_a > 0 the waves running
// towards increasing hinge index grow: counter-clockwise around a ring listed counter-
// clockwise (the paper's Fig. 3c), and counter-clockwise in the (dtheta_1, dtheta_2) plane of
// two hinges (the odd block). With the Methods' S1 = (d1 - d3)/sqrt(2), S2 = (d1 + d3 -
// 2 d5)/sqrt(6) and hexagon hinges numbered counter-clockwise, that wave (q = 2 pi / 3) turns
// (S1, S2) clockwise. Tests pin all three senses.
// Environment (contact.hpp): walls, rigid bodies, uniform gravity, anchors.
//
// State layout. Generalised coordinates q: the free coordinates of the vertices in vertex
// order (x before y; a fixed coordinate is not in the state, its value stays the rest value
// of the geometry), then for each body its centre of mass X, Y and orientation phi. The state
// is y = [q, q'] (2 P entries for P coordinates), and
//     q'' = M^-1 Q(q, q'),   M = diag(m_v or body mass, inertia for phi),
// with Q the generalised forces above (torque for phi). Fixed coordinates have neither rows
// nor columns, so every Jacobian entry is structurally exact.
//
// Jacobian. d y'/d y = [[0, I], [M^-1 dQ/dq, M^-1 dQ/dq']], every term differentiated
// analytically: the bond Hessian, the hinge Hessian (H theta, 6 x 6, exact), the dependence of
// dtheta' on the positions (Gamma (H theta) v), the motor coupling to the neighbours' angles
// (rank one, kappa_a grad theta_j grad theta_{j+-1}^T; zero on the saturated branch, where
// clip is flat), and the contacts. The pattern is fixed at construction: bonds, hinges with
// their motor neighbours, every vertex-wall pair and every vertex-body pair (contacts may occur
// anywhere), so values change but never the structure. The rhs and Jacobian allocate nothing
// and use index tables built once.
//
// Linear stability. At the rest configuration (velocities zero, bodies at rest) with
// vanishing forces the Jacobian has: rigid motions xi (translations, rotation; each free body's
// X, Y, phi) with K xi = 0 and C xi = 0, giving the Jordan chains J (xi, 0) = 0 and
// J (0, xi) = (xi, 0) at lambda = 0, so both (xi, 0) and (0, xi) are zero modes; the hinge
// deformation modes; and the fast bond-stretching modes, |lambda| ~ sqrt(k / m). The observed
// functionals are the linearised hinge angles and their rates, rows (grad theta_h, 0) and
// (0, grad theta_h). Rule (leading_mode counts a unit eigenvector v when |P_O v| >
// min_projection, P_O the projector on the span of those rows): min_projection =
// kHingeFreeProjection. It excludes exactly the bond modes that move no hinge: they have
// |P_O v| = 0 up to rounding (measured <= 1e-10 for the hexagon, k = 1e2..1e5 N/m) and, with
// no bond damping, Re(lambda) = 0 exactly, so counting them would pin the leading growth rate
// at 0 whatever kappa_a. Bond modes that do bend hinges (|P_O v| >= 0.6 on the hexagon,
// hinge modes >= 0.8) are damped by Gamma and driven by the motors like any deformation, so
// they count: if one of them went unstable first that would be a real instability of the
// model. Consequence: far below threshold the leading counted mode can be such a bond mode
// (hexagon, hardware values: Re(lambda) = -1.88 1/s at kappa_a = 0 for every k, leading below
// kappa_a = 0.0155 N m/rad); the threshold crossing itself is the hinge (S1, S2) mode's.
#pragma once

#include "contact.hpp"
#include "geometry.hpp"
#include "model.hpp"

#include <Eigen/Dense>

#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <span>
#include <vector>

namespace oddsweep::studies {

/// z component of the cross product of two plane vectors.
inline double cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return a.x() * b.y() - a.y() * b.x();
}

struct LatticeParameters {
  double bond_stiffness = 0.0;   ///< k, N/m
  double bond_damping = 0.0;     ///< c_b, N s/m, along the bond
  double hinge_stiffness = 0.0;  ///< kappa, N m/rad
  double hinge_damping = 0.0;    ///< Gamma, N m s/rad
  double odd_stiffness = 0.0;    ///< kappa_a, N m/rad (Eq. (M1))
  double max_motor_torque = std::numeric_limits<double>::infinity();  ///< tau_max, N m
};

/// The lattice parameters of a material whose parameter struct names its hinges, motors and
/// bonds as every model's table does (kappa, Gamma, kappa_a, tau_max, bond_stiffness), with
/// the bond damping c_b given (a model may derive it, e.g. from a damping ratio): the one
/// builder of lattice material for the ring, the wheels and the walls.
template <typename Material>
LatticeParameters lattice_parameters(const Material& material, double bond_damping) {
  LatticeParameters lattice;
  lattice.bond_stiffness = material.bond_stiffness;
  lattice.bond_damping = bond_damping;
  lattice.hinge_stiffness = material.kappa;
  lattice.hinge_damping = material.Gamma;
  lattice.odd_stiffness = material.kappa_a;
  lattice.max_motor_torque = material.tau_max;
  return lattice;
}

/// Projection on the hinge angles and rates below which a mode moves no hinge (file comment):
/// far above rounding (1e-10), far below any mode that bends a hinge (0.6).
inline constexpr double kHingeFreeProjection = 1e-6;

/// One hinge's state at one instant.
struct HingeState {
  double deviation = 0.0;     ///< dtheta, rad
  double rate = 0.0;          ///< dtheta', rad/s
  double motor_torque = 0.0;  ///< tau_a, N m
  double torque = 0.0;        ///< tau = -kappa dtheta - Gamma dtheta' + tau_a, N m
};

/// The lattice's force law over its state layout. Immutable after construction; every method
/// is const and safe to call from several threads at once.
class Lattice {
 public:
  /// Validates geometry and environment (ModelError) and builds the index tables.
  Lattice(Geometry geometry, const LatticeParameters& parameters, Environment environment = {});

  const Geometry& geometry() const { return geometry_; }
  const LatticeParameters& parameters() const { return parameters_; }
  const Environment& environment() const { return environment_; }

  // ---- state layout ------------------------------------------------------------------------
  std::size_t coordinates() const { return inverse_mass_.size(); }  ///< P
  std::size_t state_size() const { return 2 * coordinates(); }
  /// Index in q of coordinate `axis` (0: x, 1: y) of a vertex; -1 when fixed.
  int coordinate(int vertex, int axis) const { return slot_[2 * vertex + axis]; }
  /// Index in q of body b's X (Y and phi follow).
  int body_coordinate(int body) const { return body_slot_[body]; }
  /// Rest state: geometry positions, zero vertex velocities, bodies at their initial
  /// position, angle, velocity and spin.
  void rest_state(std::span<double> y) const;
  /// (Inline: the forces, the Jacobian and every observer call them per vertex per
  /// evaluation.)
  Eigen::Vector2d position(int vertex, std::span<const double> y) const {
    const int sx = coordinate(vertex, 0), sy = coordinate(vertex, 1);
    const Vertex& rest = geometry_.vertices[static_cast<std::size_t>(vertex)];
    return {sx >= 0 ? y[static_cast<std::size_t>(sx)] : rest.x,
            sy >= 0 ? y[static_cast<std::size_t>(sy)] : rest.y};
  }
  Eigen::Vector2d velocity(int vertex, std::span<const double> y) const {
    const std::size_t P = coordinates();
    const int sx = coordinate(vertex, 0), sy = coordinate(vertex, 1);
    return {sx >= 0 ? y[P + static_cast<std::size_t>(sx)] : 0.0,
            sy >= 0 ? y[P + static_cast<std::size_t>(sy)] : 0.0};
  }

  // ---- equations ---------------------------------------------------------------------------
  /// y' at y; when `hinges` is not empty (one entry per hinge) also every hinge's state, as
  /// the forces computed it.
  void rhs(std::span<const double> y, std::span<double> dydt,
           std::span<HingeState> hinges = {}) const;
  const SparsityPattern& sparsity() const { return pattern_; }
  /// Values in pattern order.
  void sparse_jacobian(std::span<const double> y, std::span<double> values) const;
  void dense_jacobian(std::span<const double> y, Eigen::Ref<Eigen::MatrixXd> jac) const;

  // ---- observables -------------------------------------------------------------------------
  HingeState hinge(int h, std::span<const double> y) const;
  /// Every hinge's state (one entry per hinge), each angle computed once: cheaper than
  /// hinge() for each, which recomputes the motor's neighbour angles.
  void hinge_states(std::span<const double> y, std::span<HingeState> hinges) const;
  /// Largest |l / a - 1| over the bonds.
  double max_bond_strain(std::span<const double> y) const;
  /// Total linear momentum of vertices and bodies, kg m/s.
  Eigen::Vector2d momentum(std::span<const double> y) const;
  /// Total angular momentum about the origin (orbital, plus the bodies' spin), kg m^2/s.
  double angular_momentum(std::span<const double> y) const;
  /// Power of the motors, sum_h tau_a_h dtheta_h', and of the dampers, sum_h Gamma
  /// dtheta_h'^2 + sum_b c_b ((v_j - v_i).e_b)^2 (hinges and bonds; contacts not included), W.
  /// `hinges`, when not empty, are the hinge states rhs() returned at y: they are not
  /// computed again.
  struct Power {
    double motors = 0.0, dampers = 0.0;
  };
  Power power(std::span<const double> y, std::span<const HingeState> hinges = {}) const;
  /// Kinetic + bond + hinge + contact elastic + gravitational energy, J (motors are not
  /// conservative and have no energy). `hinges`, when not empty, are the hinge states at y
  /// (hinge_states()): their angles are not computed again.
  double energy(std::span<const double> y, std::span<const HingeState> hinges = {}) const;

  /// Linearisation at the rest state (file comment); nullopt when the rest configuration is
  /// not an equilibrium (gravity, overlapping contacts).
  std::optional<Linearisation> linearisation() const;
  /// The rigid motions of the rest configuration that are exact zero modes (columns of
  /// coordinate displacements), as used by linearisation().
  Eigen::MatrixXd rigid_modes() const;
  /// The rigid rotation about the rest centre of mass, per coordinate of q.
  Eigen::VectorXd rigid_rotation() const;

 private:
  struct HingeFrame;
  HingeFrame hinge_frame(int h, std::span<const double> y) const;
  double hinge_deviation(int h, std::span<const double> y) const;
  double motor_torque(int h, std::span<const double> y, bool& linear_branch) const;
  /// The same from the frames of every hinge at one state.
  double motor_torque(int h, std::span<const HingeFrame> frames, bool& linear_branch) const;
  double clipped_drive(double prev, double next, bool& linear_branch) const;
  /// Every hinge's frame at y, in a buffer of the calling thread reused by the next call.
  std::span<const HingeFrame> hinge_frames(std::span<const double> y) const;
  /// Generalised forces Q (size P; skipped when `forces` is empty) and, when `jacobian` is
  /// not null, dQ/d(q, q') handed entry by entry (pattern slot, value) to it; the hinges'
  /// states into `hinges` when it is not empty.
  template <class Sink>
  void assemble(std::span<const double> y, std::span<double> forces, Sink* jacobian,
                std::span<HingeState> hinges = {}) const;
  void build_pattern();

  Geometry geometry_;
  LatticeParameters parameters_;
  Environment environment_;

  std::vector<int> slot_;             ///< 2 per vertex: index in q or -1
  std::vector<int> body_slot_;        ///< per body: index of X in q
  std::vector<double> body_reach_;    ///< per body: largest distance of its surface from X, m
  std::vector<double> inverse_mass_;  ///< per coordinate of q
  std::vector<int> motor_prev_, motor_next_;  ///< per hinge: neighbour in its ring, or -1
  std::vector<char> motorized_;               ///< per hinge
  std::vector<Eigen::Vector2d> rest_turn_;    ///< per hinge: (cos, sin) of the rest angle

  SparsityPattern pattern_;
  std::vector<double> value_scale_;          ///< per pattern entry: 1 (identity block) or 1/m_row
  std::vector<std::int64_t> slot_column_;    ///< per pattern entry: its column
  std::vector<std::int64_t> identity_slot_;  ///< per coordinate: entry (p, P + p)
  // Pattern positions of each term's local block, row-major (-1: fixed coordinate).
  std::vector<std::int64_t> bond_slots_;   ///< 4 x 8 per bond
  std::vector<std::int64_t> hinge_slots_;  ///< 6 x 12 per hinge, then 6 x 6 per neighbour
  std::vector<std::size_t> hinge_offset_;  ///< start of each hinge's slots
  std::vector<std::int64_t> wall_slots_;   ///< 2 x 4 per (wall, vertex)
  std::vector<std::int64_t> body_slots_;   ///< 5 x 10 per (body, vertex)
};

/// A lattice as an engine Model: y(0) from the rest state or given, rhs and Jacobians from
/// the Lattice, and by default one observable, the largest bond strain max_t max_b
/// |l_b / a_b - 1| seen at the sample times (how far a finite k is from the paper's
/// inextensible bars). Registered studies derive from it to add their observables, series and
/// events.
class LatticeModel : public Model {
 public:
  /// `initial_state` empty: the lattice's rest state.
  explicit LatticeModel(std::shared_ptr<const Lattice> lattice,
                        std::vector<double> initial_state = {});

  const Lattice& lattice() const { return *lattice_; }

  std::size_t state_size() const override { return lattice_->state_size(); }
  void initial_state(std::span<double> y) const override;
  void rhs(double t, std::span<const double> y, std::span<double> dydt) const override;
  bool has_dense_jacobian() const override { return true; }
  void dense_jacobian(double t, std::span<const double> y,
                      Eigen::Ref<Eigen::MatrixXd> jac) const override;
  std::optional<SparsityPattern> sparsity() const override { return lattice_->sparsity(); }
  void sparse_jacobian(double t, std::span<const double> y,
                       std::span<double> values) const override;
  std::unique_ptr<Observer> observer() const override;
  std::optional<Linearisation> linearisation() const override { return lattice_->linearisation(); }

 private:
  std::shared_ptr<const Lattice> lattice_;
  std::vector<double> initial_state_;
};

}  // namespace oddsweep::studies
