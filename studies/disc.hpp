// Vertex discs of a lattice's vertices (docs/physics/climbing-wheel.md#vertex-discs):
// their spin, their lock to an arm, and the Jacobian's entries and pattern they add.
//
// A vertex is a disc of radius r_v and moment of inertia I_d about its axis; its angle psi_v
// and spin omega_v = psi_v' are state, after the lattice's. The disc turns with one of its
// arms, the bond to the vertex a table names (its arm end), or with none (on a bearing, turned
// by the rim's friction alone). Each vertex is a motor in a heat sink, and "rigid arms
// connect each motor's drive shaft to the heat sink of the adjacent unit" (paper, Methods):
// the disc (the heat sink) turns with one arm of its motor's hinge (i, j, l) and the shaft
// turns the other. arm = +1 fixes it to the arm to l (the next arm end), -1 to the arm to i,
// 0 puts it on a bearing; the paper does not say which. On a ring (ring_arms) hinge v is
// (v - 1, v, v + 1), so the arm end is v + arm. On any lattice (lattice_arms) a vertex with a
// motor takes its motor hinge's arm; a vertex without one (the wall's boundary) takes, of its
// arms at rest at the angles phi = atan2(-d_x, d_y) from the upward vertical (counter-
// clockwise positive), the one of largest phi for +1 and of smallest for -1, among the arms
// that are not vertical (a vertical arm is its own mirror image; a vertex with only vertical
// arms is on a bearing). A mirror x -> x0 - x (geometry.hpp: mirror()) swaps a hinge's i and
// l and maps phi to -phi, so the disc fixed by +1 maps to the one fixed by -1 at the mirrored
// vertex: the motion at (kappa_a, arm) mirrors into the motion at (-kappa_a, -arm).
// The equation of motion is
//     I_d omega_v' = tau_v + T_v,
// tau_v the torque of whatever touches the rim (contact.hpp: r_v F_t against an
// obstacle, fixed or moving) and T_v the lock to the arm d = r_end - r_v. Like the bars, a stiff
// torsional spring and critical dashpot stand for the rigid joint:
//     beta_v = (polar angle of d - its value at t = 0) - psi_v,   T_v = k_r beta + c_r beta',
//     k_r = k I_d / m,  c_r = 2 sqrt(k_r I_d)   (the bonds' frequency sqrt(k / m)),
// T_v on the disc and -T_v on the arm, as the couple F_v = T_v g, F_end = -T_v g
// (g = z x d / |d|^2, the gradient of the arm's angle): the lock conserves momentum and
// angular momentum (disc spin included), stores k_r beta^2 / 2, dissipates c_r beta'^2.
// Inertia 0 gives point vertices: no disc state, and the rim's friction acts through the
// centre.
//
// Jacobian. Per disc, the identity d psi' / d omega = 1; the rim's 3 x 5 block
// d(F, tau) / d(r_v, v_v, omega_v) of its contact; and the lock's 5 x 10 block over
// (r_v, r_end, psi_v) and their rates: with B = d beta / d(r_v, r_end, psi) = (-g, g, -1) and
// Hb its derivative (the arm angle's Hessian), the generalised force -T B has
// d/dz = -B (k_r B + c_r Hb z')^T - T Hb and d/dz' = -c_r B B^T. Each block couples a vertex
// with its own disc and with a bonded neighbour, so the Newton matrix stays sparse: the
// model's pattern is the lattice's with these entries (extend_pattern), and one routine
// fills either a dense matrix or the pattern's values (JacobianSink).
#pragma once

#include "contact.hpp"
#include "geometry.hpp"
#include "lattice.hpp"
#include "model.hpp"

#include <Eigen/Dense>

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <utility>
#include <vector>

namespace oddsweep::studies {

/// Additions to a Jacobian entry by entry: a dense matrix or a sparse pattern's values.
class JacobianSink {
 public:
  virtual ~JacobianSink() = default;
  virtual void add(std::size_t row, std::size_t col, double value) = 0;
};

/// Into a dense matrix.
class DenseSink final : public JacobianSink {
 public:
  explicit DenseSink(Eigen::Ref<Eigen::MatrixXd> jac) : jac_(jac) {}
  void add(std::size_t row, std::size_t col, double value) override {
    jac_(static_cast<Eigen::Index>(row), static_cast<Eigen::Index>(col)) += value;
  }

 private:
  Eigen::Ref<Eigen::MatrixXd> jac_;
};

/// The dense Jacobian at y: the lattice's block (its state y's first unknowns), zero beyond
/// it, then the further entries `add_entries(sink)` adds (the dense form of
/// ExtendedPattern::fill).
template <typename AddEntries>
void fill_dense(const Lattice& lattice, std::span<const double> y, Eigen::Ref<Eigen::MatrixXd> jac,
                const AddEntries& add_entries) {
  const auto n = static_cast<Eigen::Index>(lattice.state_size());
  jac.setZero();
  lattice.dense_jacobian(y.first(lattice.state_size()), jac.topLeftCorner(n, n));
  DenseSink sink(jac);
  add_entries(sink);
}

/// Into the values of a pattern (an entry outside it is a ModelError: the pattern is the
/// model's promise of where its Jacobian can be non-zero).
class PatternSink final : public JacobianSink {
 public:
  PatternSink(const SparsityPattern& pattern, std::span<double> values)
      : pattern_(pattern), values_(values) {}
  void add(std::size_t row, std::size_t col, double value) override;

 private:
  const SparsityPattern& pattern_;
  std::span<double> values_;
};

/// A pattern extended by further entries, and where each of the base pattern's entries went.
struct ExtendedPattern {
  SparsityPattern pattern;
  std::vector<std::int64_t> base_slots;  ///< per entry of the base: its position in `pattern`

  /// `values` holds the base pattern's values in its first base_slots.size() entries: moves
  /// each to its place in `pattern`, the added entries set to zero (in place, no allocation).
  void spread_base(std::span<double> values) const;

  /// The Jacobian's values in `pattern` at y: the lattice's (its state y's first unknowns),
  /// spread to their places, then the further entries `add_entries(sink)` adds.
  template <typename AddEntries>
  void fill(const Lattice& lattice, std::span<const double> y, std::span<double> values,
            const AddEntries& add_entries) const {
    lattice.sparse_jacobian(y.first(lattice.state_size()),
                            values.first(lattice.sparsity().nonzeros()));
    spread_base(values);
    PatternSink sink(pattern, values);
    add_entries(sink);
  }
};

/// The union of `base` (its size at most `size`) with `entries` (row, column), as a pattern
/// of `size` columns (the columns beyond base's, and duplicated entries, allowed).
ExtendedPattern extend_pattern(const SparsityPattern& base, std::size_t size,
                               std::vector<std::pair<std::size_t, std::size_t>> entries);

/// The lock of one vertex disc to its arm at one instant (file comment).
struct DiscLock {
  double twist = 0.0;   ///< beta: the arm's turn since t = 0 minus the disc's, rad
  double rate = 0.0;    ///< beta', rad/s
  double torque = 0.0;  ///< T = k_r beta + c_r beta' on the disc (-T on the arm), N m
};

/// d(F, tau) / d(x, y, vx, vy, omega) of the rim contact of one vertex and its disc.
using RimJacobian = Eigen::Matrix<double, 3, 5>;

/// One vertex's contact with a fixed obstacle (a wall, a profile) at one instant.
struct RimContact {
  bool touching = false;
  Eigen::Vector2d force = Eigen::Vector2d::Zero();  ///< on the vertex, N
  double normal_loss = 0.0;                         ///< power dissipated by the normal dashpot, W
  double friction_loss = 0.0;                       ///< power dissipated by friction, W (>= 0)
  double energy = 0.0;                              ///< elastic energy of the contact, J
  double torque = 0.0;  ///< friction's torque r_v F_t on the vertex disc, N m (0: no disc)
  RimJacobian jacobian = RimJacobian::Zero();  ///< (with_jacobian only)
};

/// The contact law (contact.hpp) of a vertex at r moving at v, of radius `radius`, with the
/// fixed obstacle's geometry `g` at r: a disc spinning at `spin` when `disc`, else a point
/// vertex (friction through its centre, no torque). The powers split as contact.hpp says:
/// (N - k_c f) delta' into the dashpot, -F_t v_t (the rim's slip) into friction.
RimContact rim_contact(const ContactLaw& law, const ContactGeometry& g, const Eigen::Vector2d& r,
                       const Eigen::Vector2d& v, double radius, bool disc, double spin,
                       bool with_jacobian);

/// Per vertex of a lattice listed as one ring (vertex v's neighbours v -+ 1 modulo n), the
/// end of the arm its disc is fixed to: v + arm, or -1 for arm = 0 (file comment).
std::vector<int> ring_arms(int vertices, int arm);
/// Per vertex of any lattice, the end of the arm its disc is fixed to by the mirror-covariant
/// rule of the file comment (arm -1, 0 or +1: its motor hinge's arm, else from the rest
/// positions); -1: a bearing.
std::vector<int> lattice_arms(const Geometry& geometry, int arm);

/// A model's vertex discs as its parameters choose them (vertex_disc_table).
struct VertexDiscChoice {
  double inertia = 0.0;  ///< I_d, kg m^2 (0: point vertices)
  double arm = 1.0;      ///< +1 / -1: the arm each disc is fixed to; 0: each on a bearing
  /// `arm` as the integer it must be; throws ModelError naming `model` unless inertia >= 0
  /// and arm is -1, 0 or 1 (a model built directly, without its table's bounds).
  int checked_arm(const std::string& model) const;
};

/// The parameters `disc_inertia` (default `default_inertia`) and `disc_arm` (default +1),
/// `arm_doc` saying which arms +1 and -1 name on the model's lattice. A model includes it:
/// `.include(vertex_disc_table(I_d, doc), &P::discs)`.
ParameterTable<VertexDiscChoice> vertex_disc_table(double default_inertia,
                                                   const std::string& arm_doc);

/// The discs of the vertices of a lattice, of one moment of inertia, each fixed to the arm a
/// table names. Every method takes the lattice the discs belong to (the same geometry as at
/// construction).
class VertexDiscs {
 public:
  VertexDiscs() = default;
  /// Discs of moment of inertia `inertia` (0: point vertices, no state) whose state begins
  /// at index `first` of y, vertex v's fixed to its bond to arm_ends[v] (-1: a bearing; one
  /// entry per vertex, each a bonded neighbour or -1), locked to their arms at the lattice
  /// state `start`; the locks from the bonds' stiffness k and the vertices' mass.
  VertexDiscs(const Lattice& lattice, std::span<const double> start, std::size_t first,
              double inertia, std::vector<int> arm_ends);
  /// The same on a lattice listed as one ring, `arm` -1, 0 or +1 (ring_arms).
  VertexDiscs(const Lattice& lattice, std::span<const double> start, std::size_t first,
              double inertia, int arm);

  /// Discs in the state: every vertex, or 0 for point vertices.
  std::size_t count() const { return count_; }
  std::size_t state_size() const { return 2 * count_; }
  double inertia() const { return inertia_; }
  /// Index in y of vertex v's disc angle psi_v, and of its spin omega_v.
  std::size_t angle(int vertex) const { return first_ + static_cast<std::size_t>(vertex); }
  std::size_t spin(int vertex) const { return angle(vertex) + count_; }
  /// The vertex whose arm holds vertex v's disc, or -1 (point vertex or bearing).
  int arm_end(int vertex) const;

  /// The discs at rest relative to their arms, spinning at `spin` (a rigid roll's rate).
  void start(std::span<double> y, double spin) const;
  DiscLock lock(const Lattice& lattice, int vertex, std::span<const double> y) const;
  /// Adds the locks' couples to the lattice's accelerations in dydt and sets the discs' rows:
  /// psi' = omega, omega' = (rim_torque_v + T_v) / I_d. Returns the locks' dissipated power.
  double add_rhs(const Lattice& lattice, std::span<const double> y, std::span<double> dydt,
                 std::span<const double> rim_torque) const;
  /// The discs' spin energy sum I_d omega^2 / 2 and the locks' sum k_r beta^2 / 2, J.
  double kinetic(std::span<const double> y) const;
  double lock_energy(const Lattice& lattice, std::span<const double> y) const;

  /// The identity rows psi' = omega and the locks' blocks (file comment).
  void add_jacobian(const Lattice& lattice, std::span<const double> y, JacobianSink& sink) const;
  /// Vertex v's rim block: F / m_v into its velocity rows, tau / I_d into its spin's row (only
  /// the 2 x 4 block of F over (r_v, v_v) for point vertices).
  void add_rim_jacobian(const Lattice& lattice, int vertex, const RimJacobian& block,
                        JacobianSink& sink) const;
  /// Vertex v's contact with body b, contact.hpp's response at the disc's rim: the vertex's
  /// force / m_v into its velocity rows, the body's force and torque / (M, I) into the body's,
  /// the disc's torque / I_d into its spin's row, over the contact's (z, z') and the spin
  /// (only the vertex's and the body's rows and columns for point vertices).
  void add_body_jacobian(const Lattice& lattice, int vertex, int body,
                         const ContactResponse& response, JacobianSink& sink) const;
  /// Every (row, column) the three routines above can fill, for every vertex (with every
  /// body of the lattice's environment).
  std::vector<std::pair<std::size_t, std::size_t>> pattern_entries(const Lattice& lattice) const;

 private:
  std::size_t first_ = 0, count_ = 0;
  double inertia_ = 0.0;
  std::vector<int> arm_end_;                          ///< per vertex: its arm's other end, or -1
  double lock_stiffness_ = 0.0, lock_damping_ = 0.0;  ///< k_r, c_r (file comment)
  std::vector<double> arm_start_;                     ///< per vertex: its arm's angle at t = 0
};

}  // namespace oddsweep::studies
