// The odd projectile against a wall (docs/physics/ring-and-flux.md; paper Methods "Active
// projectile", Eq. (M17), Fig. 3b-e)
// ==========================================================================================
//
// The lattice (lattice.hpp) of a ring of N vertices (mass m, contact radius r_v = 0.025 m)
// joined by bonds of rest length a (stiffness k, damping c_b along the bond), with a hinge at
// every vertex (rest angle (N - 2) pi / N, stiffness kappa, damping Gamma) and one closed ring
// of odd motors, tau_a_j = clip(kappa_a (dtheta_{j-1} - dtheta_{j+1}), -tau_max, tau_max)
// (Eq. (M1)), flies at a wall, the half plane y >= 0 (normal +y), in the plane of an air table
// (no gravity).
//
// Placement (convention; mirror symmetry). Vertex j sits at polar angle 2 pi j / N about the
// centre (0, Y0), hinges numbered counter-clockwise, hinge j at vertex j. For N divisible by
// 4 (required) vertex 3N/4 (N = 12: vertex 9) is the lowest, on the vertical through the
// centre, and the ring is mirror symmetric about it: x -> -x maps vertex j to vertex
// N/2 - j (mod N). The mirrored positions are set to exactly -x, so the launch is symmetric
// bit for bit. Y0 puts the lowest vertex disc launch_gap above the wall; every vertex moves
// with (0, -v0): no rotation, incoming momentum (0, -M v0), M = N m. A launch_tilt beta != 0
// turns the ring by beta (counter-clockwise) about its centre before Y0 is chosen: the launch
// is then no longer mirror symmetric, a controlled asymmetry of the size of the experiment's
// (a projectile is never launched exactly upright).
//
// Mirror symmetry. The mirror image of a motion at kappa_a is a motion at -kappa_a
// (geometry.hpp, mirror()) with dtheta_j -> dtheta_{N/2 - j}: S1 -> S1, S2 -> -S2, so
// phi -> -phi, A -> A, Psi -> -Psi, p_x -> -p_x, p_y -> p_y. At kappa_a = 0 the motion is its
// own mirror image: S2 = 0 and Psi = 0 (a standing wave), p_x = 0.
//
// Wall contact (contact.hpp): a vertex disc of penetration delta = r_v - y feels
// F_n = k_c f(delta) + c_c f'(delta) delta' along +y (f: linear spring switched on
// quadratically over eps) and regularised Coulomb friction -mu k_c f(delta) tanh(v_x / v_s)
// along x. Without friction a flat wall gives no sideways impulse at all (p_x,out = 0 for
// every kappa_a): the steering of Fig. 3f is carried by the tangential traction, so mu > 0 is
// the default. k_c, c_c are per vertex; the rebound study calibrates c_c.
//
// Vertex discs (disc.hpp; docs/physics/ring-and-flux.md#vertex-discs). disc_inertia > 0 gives
// every vertex a disc of that moment of inertia (the hardware's m r_v^2 / 2 = 6.25e-5 kg m^2),
// fixed to its arm to vertex j + disc_arm as on the climbing wheel (0: a bearing): its angle
// and spin follow the lattice's state, the wall's friction acts at the rim (slip
// v_x - r_v omega) and puts its torque on the disc. The lattice then carries no wall; the model
// adds the wall's contact per vertex (contact.hpp's law, the same as the lattice's) and the
// discs' Jacobian entries in the lattice's pattern. The default is 0, point vertices: every
// documented number of the ring's studies is of point vertices. The mirror image of a motion
// with discs is the motion at (-kappa_a, -disc_arm): a disc fixed to its counter-clockwise
// arm mirrors into one fixed to its clockwise arm, so with discs on one side kappa_a = 0 is
// no longer its own mirror image. The free ring's linearisation (below) stays that of point
// vertices.
//
// Second harmonic and flux (Eqs. (M15)-(M17) generalised from N = 12 to N;
// docs/physics/ring-and-flux.md#second-harmonic and #flux):
//     S1 = -(2/N) sum_j cos(4 pi j/N) dtheta_j,   S2 = (2/N) sum_j sin(4 pi j/N) dtheta_j,
//     A = sqrt(S1^2 + S2^2),   phi' = (S1 S2' - S2 S1') / A^2,   (ln A)' = (S1 S1' + S2 S2')/A^2,
//     Omega = <S1 S2' - S2 S1'> / <S1^2 + S2^2>,   Psi = Omega exp(<(ln A)'> t_c),
// with dtheta_j' from the vertex velocities (exact, no differencing). phi' is the angular
// velocity of (S1, S2), zero for a standing wave. With the lowest vertex at j = 3N/4, the
// impact's compression (the bottom and top flatten, the sides sharpen) is S1 > 0, the paper's
// sign.
//
// Why a ratio of averages. The paper's phase velocity is the average of phi' itself. A
// standing wave passes through A = 0 twice a period, where phi' is 0/0: any asymmetry, however
// small (rounding at kappa_a = 0, a tilted launch, the experiment's noise), turns the passage
// into a half turn of +-pi in a few samples, so <phi'> of a nearly standing wave is O(1) rad/s
// and its sign is the sign of the asymmetry. (Measured at kappa_a = 0, 0.26 m/s: 0.73 rad/s at
// rtol 1e-7 from rounding alone, and with a launch tilted by 1e-3 rad; Omega gives 1.7e-11 and
// 3.5e-4 rad/s there, the latter the tilt's own travelling component; docs/physics/
// ring-and-flux.md.)
// Omega weights phi' by A^2, Omega = <A^2 phi'> / <A^2>: the passages through A = 0 carry no
// weight, and an asymmetry eps changes Omega by O(eps) (S1 S2' - S2 S1' is bilinear in the
// two components) instead of by O(1). For one travelling wave of constant amplitude the two
// estimators agree exactly; when the phase rate drifts while A grows, Omega leans towards the
// times of large A (|kappa_a| = 9.9e-3: 1.9 % below <phi'> at 0.18 m/s, 0.5 % at 0.26). The
// complex amplitude of the q = 2 mode gives the same quantity: with Z = S1 + i S2,
// S1 S2' - S2 S1' = Im(conj(Z) Z'). The growth factor exp(<(ln A)'> t_c) of the paper's flux
// is kept as it is: it takes A at the two ends of the window only, and no phase. The
// unweighted integral of phi' is kept as the observable phase_change, for comparison.
//
// The window. Events locate the contacts to the integrator's tolerance: g = min_v (y_v - r_v)
// falling through 0 (touch) and rising through 0 (release: no vertex touches any more). The
// analysis window opens at a release and closes at a new touch (the window restarts at the
// next release), at the end of the run, or at self-intersection: at every sample the ring
// polygon is checked for two non-adjacent vertex discs overlapping (|r_i - r_j| < 2 r_v) or two
// non-adjacent bonds crossing; from there on the point-vertex model has vertices passing
// through each other, so the run ends (the window ends at the last sample before it).
// The pairs to check are found on a grid of cells of side max(2 r_v, longest bond), so a check
// costs O(N log N), not O(N^2): two discs closer than 2 r_v, or a vertex of each of two
// crossing bonds (each crossing point lies within half a bond of an end of either bond), lie
// in neighbouring cells.
//
// Averages. <.> is the time average over the window [t_r, t_w] (t_r the release event, then
// every sample). <(ln A)'> is taken exactly, its integrand being a derivative:
//     <(ln A)'> = ln(A(t_w) / A(t_r)) / (t_w - t_r);
// the numerator and denominator of Omega, the S1, S2 means and rms are trapezoidal sums
// (smooth integrands sampled at a few hundredths of the mode's period: relative error
// ~(w dt)^2/12 ~ 2e-5, the same in numerator and denominator). phase_change, the integral of
// phi', is the sum over consecutive window points of the signed angle from (S1, S2) at one
// to (S1, S2) at the next, exact while (S1, S2) turns by less than pi between samples; where
// consecutive points are antiparallel to rounding, the motion passed through a node of a
// standing wave (kappa_a = 0): that is no turn, not the +-pi atan2 would add.
// phase_rate_error is Omega's standard error by batch means (reductions.hpp,
// batch_means_error): the window's points cut into `batches` batches of equal count, Omega
// on each (the same ratio of trapezoidal sums), s / sqrt(batches) of the batches' values: the
// phase rate drifts while A grows, so one window's Omega alone says nothing of its spread.
// flux_error is phase_rate_error times the growth factor, which is exact (its two ends).
//
// Outcome (observable `outcome`; the job status stays ok, the observable says why there is
// no rebound):
//   0 rebound: released, not touching at the end of the window; every observable is defined;
//   1 self-intersection while touching the wall: no release, no outgoing momentum;
//   2 touching the wall at t_end (the ring sticks, or t_end is too short);
//   3 the ring never reached the wall by t_end.
// Outgoing momentum: the total momentum at the last release (constant afterwards: no wall,
// no gravity, and bonds, hinges and motors conserve momentum). Ratios are signed in the frame
// of the shear-box model (shear_box.cpp): p_y,in = M v0 > 0 is the incoming magnitude and a
// rebound has p_y,out > 0.
//
// The lattice's own threshold. linearisation() is that of the free ring (the same lattice
// without the wall) at rest, with its rigid motions excluded and only the second harmonic
// observed: the rows (grad S1, 0), (grad S2, 0), (0, grad S1), (0, grad S2). The free ring is
// invariant under rotation by 2 pi / N, so each eigenmode carries one Fourier index n of the
// hinge angles and its projection on these rows vanishes unless n = +-2 (mod N): the
// growth_rate criterion then follows the q = 2 modes only (the counterpart of the continuum's
// q~ = sgn(kappa~_a) 4 pi). grad S is exact: dS/dt is linear in the velocities, so S's
// gradient is the rate of S at a unit velocity of each coordinate.
#include "ring_impact.hpp"

#include "declare.hpp"
#include "error.hpp"
#include "hardware.hpp"
#include "reductions.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

namespace oddsweep::studies {

namespace {

using Vec2 = Eigen::Vector2d;

constexpr double kPi = std::numbers::pi;
using hardware::kVertexRadius;
/// Relative size of the component of (S1, S2) across its previous direction below which a
/// reversal is a node passage (turning_angle): rounding leaves ~1e-14 at kappa_a = 0; the
/// slowest travelling wave of the sweep (kappa_a = 1.1e-3 N m/rad) keeps A above 0.2 of its
/// largest value and turns (S1, S2) by at most 0.11 rad per sample, never near antiparallel.
constexpr double kNodeTolerance = 1e-9;
/// The paper's projectile: the heat map (series dtheta) has one column per hinge.
constexpr int kRecordedHinges = 12;

enum Outcome { rebound = 0, self_intersection = 1, sticking = 2, no_contact = 3 };
enum Event : std::size_t { touch = 0, release = 1 };

/// The observables of one impact (file comment); NaN until set.
struct Observables {
  double outcome = kNaN, contacts = kNaN, first_contact_time = kNaN, release_time = kNaN,
         contact_time = kNaN, self_intersected = kNaN, self_intersection_time = kNaN, window = kNaN,
         px_out = kNaN, py_out = kNaN, px_out_over_py_in = kNaN, py_out_over_py_in = kNaN,
         outgoing_angle = kNaN, spin_out = kNaN, S1_release = kNaN, S2_release = kNaN,
         A_release = kNaN, A_end = kNaN, A_max = kNaN, S1_mean = kNaN, S2_mean = kNaN,
         S1_rms = kNaN, S2_rms = kNaN, phase_rate = kNaN, phase_rate_error = kNaN,
         growth_rate = kNaN, phase_change = kNaN, flux = kNaN, flux_error = kNaN,
         max_bond_strain = kNaN, max_penetration = kNaN;
};

const ParameterTable<RingImpactParameters>& parameter_table() {
  using P = RingImpactParameters;
  static const ParameterTable<P> table =
      ParameterTable<P>()
          .add(&P::N, "N", 12, "1", at_least(4),
               "vertices (= hinges) of the ring, a multiple of 4 (default: the paper's projectile)",
               "vertices of the ring N")
          .add(&P::a, "a", hardware::kArm, "m", positive, "bond rest length (arm)")
          .add(&P::m, "vertex_mass", hardware::kVertexMass, "kg", positive, "vertex mass")
          .add(&P::kappa, "kappa", projectile_fit::kHingeStiffness, "N m/rad", non_negative,
               "hinge bending stiffness (the paper's projectile fit)",
               "hinge bending stiffness kappa")
          .add(&P::Gamma, "Gamma", projectile_fit::kHingeDamping, "N m s/rad", non_negative,
               "hinge damping (the paper's projectile fit)", "hinge damping Gamma")
          .add(&P::kappa_a, "kappa_a", 0.0, "N m/rad", any_value,
               "odd stiffness of Eq. (M1) (+: the amplified wave runs counter-clockwise, towards "
               "increasing hinge index)",
               "odd stiffness kappa^a")
          .add(&P::tau_max, "tau_max", hardware::kMotorSaturation, "N m", non_negative,
               "motor saturation torque")
          .add(&P::v0, "v0", 0.18, "m/s", positive,
               "launch speed towards the wall (paper: 0.18, 0.26)", "launch speed v0")
          .add(&P::launch_gap, "launch_gap", 1e-3, "m", positive,
               "gap between the lowest vertex disc and the wall at t = 0", "launch gap to the wall")
          .add(&P::launch_tilt, "launch_tilt", 0.0, "rad", within(-kPi / 4, kPi / 4),
               "rotation of the launched ring about its centre (+: counter-clockwise); 0 is the "
               "mirror-symmetric launch",
               "launch tilt of the ring")
          .add(&P::bond_stiffness, "bond_stiffness", 1e5, "N/m", positive,
               "k: the paper's inextensible bars approximated by stiff springs (see "
               "max_bond_strain)",
               "bond stiffness k")
          .add(&P::bond_damping, "bond_damping", 200, "N s/m", non_negative,
               "c_b along each bond: overdamps bond stretching, which rigid bars do not have",
               "bond damping c_b")
          .include(contact_law_table(
                       {.stiffness = 5e3,
                        .damping = 10.0,
                        .smoothing = 1e-4,
                        .friction = 0.5,
                        .slip_velocity = 5e-3},
                       {.damping = "the inelastic loss, which the rebound study calibrates",
                        .friction = "without it a flat wall gives no p_x at all"}),
                   &P::contact)
          .add(&P::t_c, "t_c", 1.0, "s", non_negative,
               "time scale of the flux exponent (default: Eq. (M17)'s)", "flux time scale t_c")
          .include(vertex_disc_table(0.0,
                                     "+1 / -1: each disc fixed to its arm to the next / "
                                     "previous vertex (counter-clockwise / clockwise)"),
                   &P::discs)
          .add(&P::batches, "batches", 5.0, "1", within(2.0, 1000.0),
               "batches of the window for the phase rate's standard error (batch means; a whole "
               "number)",
               "batches of the window");
  return table;
}

const QuantityTable<Observables>& observable_table() {
  using O = Observables;
  static const QuantityTable<O> table =
      QuantityTable<O>()
          .add(&O::outcome, "outcome", "1",
               "0 rebound, 1 self-intersection while touching the wall, 2 touching the wall at "
               "t_end (sticks), 3 never reached the wall",
               "outcome (0 rebound .. 3 no contact)")
          .add(&O::contacts, "contacts", "1",
               "separate contact intervals with the wall (touch events)", "contact intervals")
          .add(&O::first_contact_time, "first_contact_time", "s", "first touch of the wall")
          .add(&O::release_time, "release_time", "s",
               "last release from the wall (start of the analysis window)", "release time")
          .add(&O::contact_time, "contact_time", "s", "last release - first touch")
          .add(&O::self_intersected, "self_intersected", "1",
               "1 if the ring polygon self-intersected (the run ends there)",
               "self-intersected (1) or not (0)")
          .add(&O::self_intersection_time, "self_intersection_time", "s",
               "sample at which self-intersection was first seen", "self-intersection time")
          .add(&O::window, "window", "s", "length of the analysis window, from release to its end",
               "analysis window")
          .add(&O::px_out, "px_out", "kg m/s", "outgoing momentum along the wall (+x)")
          .add(&O::py_out, "py_out", "kg m/s",
               "outgoing momentum along the wall normal (+y, rebound > 0)",
               "outgoing normal momentum p_y")
          .add(&O::px_out_over_py_in, "px_out_over_py_in", "1",
               "p_x,out / p_y,in with p_y,in = N m v0")
          .add(&O::py_out_over_py_in, "py_out_over_py_in", "1", "p_y,out / p_y,in (rebound > 0)")
          .add(&O::outgoing_angle, "outgoing_angle", "rad",
               "atan2(p_x,out, p_y,out): from the wall normal, + towards +x", "outgoing angle")
          .add(&O::spin_out, "spin_out", "rad/s",
               "angular velocity L_cm / I_cm after release (+ counter-clockwise)", "outgoing spin")
          .add(&O::S1_release, "S1_release", "rad", "S1 at release")
          .add(&O::S2_release, "S2_release", "rad", "S2 at release")
          .add(&O::A_release, "A_release", "rad", "A = sqrt(S1^2 + S2^2) at release")
          .add(&O::A_end, "A_end", "rad", "A at the end of the window")
          .add(&O::A_max, "A_max", "rad", "largest A in the window")
          .add(&O::S1_mean, "S1_mean", "rad", "time average of S1 over the window")
          .add(&O::S2_mean, "S2_mean", "rad", "time average of S2 over the window")
          .add(&O::S1_rms, "S1_rms", "rad", "root mean square of S1 over the window")
          .add(&O::S2_rms, "S2_rms", "rad", "root mean square of S2 over the window")
          .add(&O::phase_rate, "phase_rate", "rad/s",
               "Omega = <S1 S2' - S2 S1'>/<S1^2 + S2^2> over the window: dphi/dt weighted by A^2",
               "phase rate Omega")
          .add(&O::phase_rate_error, "phase_rate_error", "rad/s",
               "standard error of phase_rate by batch means over the window's batches",
               "standard error of the phase rate")
          .add(&O::growth_rate, "growth_rate", "1/s", "<dA/dt / A> over the window")
          .add(&O::phase_change, "phase_change", "rad",
               "integral of dphi/dt over the window (unweighted; ill-conditioned near A = 0)",
               "phase change over the window")
          .add(&O::flux, "flux", "rad/s",
               "Psi = Omega exp(<dA/dt / A> t_c) (the paper's flux, Eq. (M17))", "flux Psi")
          .add(&O::flux_error, "flux_error", "rad/s",
               "phase_rate_error exp(<dA/dt / A> t_c): the flux's standard error",
               "standard error of the flux")
          .add(&O::max_bond_strain, "max_bond_strain", "1",
               "largest |l/a - 1| over the bonds and the samples", "largest bond strain")
          .add(&O::max_penetration, "max_penetration", "m",
               "deepest overlap of a vertex disc with the wall at the samples",
               "deepest penetration");
  return table;
}

int ring_size(const RingImpactParameters& p) {
  const auto n = p.N;
  if (n % 4 != 0) {
    throw ModelError(
        "ring_impact: N must be a multiple of 4 so that a vertex lands first, on "
        "the mirror axis (got N = " +
        std::to_string(n) + ")");
  }
  return n;
}

Geometry launch_geometry(const RingImpactParameters& p) {
  const int n = ring_size(p);
  const double a = p.a;
  const double radius = a / (2.0 * std::sin(kPi / n));
  Geometry g = ring(n, a, p.m, true, 0.0, radius + kVertexRadius + p.launch_gap, 0.0);
  // Exact mirror symmetry about x = 0: vertex N/2 - j on the left is the image of vertex j
  // on the right (-N/4 < j < N/4); the top and bottom vertices lie on the axis.
  for (int j = 1 - n / 4; j < n / 4; ++j) {
    const Vertex& source = g.vertices[(j + n) % n];
    Vertex& image = g.vertices[n / 2 - j];
    image.x = -source.x;
    image.y = source.y;
  }
  g.vertices[n / 4].x = g.vertices[3 * n / 4].x = 0.0;
  for (Vertex& v : g.vertices) v.radius = kVertexRadius;
  const double tilt = p.launch_tilt;
  if (tilt != 0.0) {
    // A rigid turn about the centre (rest lengths and angles unchanged), then the lowest disc
    // back at launch_gap above the wall.
    const double cy = radius + kVertexRadius + p.launch_gap;
    const double c = std::cos(tilt), s = std::sin(tilt);
    double lowest = kInfinity;
    for (Vertex& v : g.vertices) {
      const double x = v.x, y = v.y - cy;
      v.x = c * x - s * y;
      v.y = cy + s * x + c * y;
      lowest = std::min(lowest, v.y);
    }
    for (Vertex& v : g.vertices) v.y += kVertexRadius + p.launch_gap - lowest;
  }
  return g;
}

/// The wall y = 0, normal +y.
const Wall kWall{0.0, 0.0, 0.0, 1.0};

/// The lattice's environment: the wall, unless the model adds it at the discs' rims.
Environment wall(const RingImpactParameters& p) {
  Environment env;
  if (p.discs.inertia == 0.0) env.walls.push_back(kWall);
  env.contact = p.contact;
  return env;
}

std::shared_ptr<const Lattice> impact_lattice(const RingImpactParameters& p) {
  return std::make_shared<const Lattice>(launch_geometry(p), lattice_parameters(p, p.bond_damping),
                                         wall(p));
}

std::vector<double> launch_state(const Lattice& lattice, double v0) {
  std::vector<double> y(lattice.state_size());
  lattice.rest_state(y);
  const std::size_t P = lattice.coordinates();
  for (int v = 0; v < static_cast<int>(lattice.geometry().vertices.size()); ++v) {
    y[P + lattice.coordinate(v, 1)] = -v0;
  }
  return y;
}

double smallest_gap(const Lattice& lattice, std::span<const double> y) {
  double gap = kInfinity;
  const auto& vertices = lattice.geometry().vertices;
  for (int v = 0; v < static_cast<int>(vertices.size()); ++v) {
    gap = std::min(gap, lattice.position(v, y).y() - vertices[v].radius);
  }
  return gap;
}

/// The integral of dphi/dt = (S1 S2' - S2 S1') / A^2 from one sample to the next: the signed
/// angle from (S1, S2) at the first to (S1, S2) at the second (exact while (S1, S2) turns by
/// less than pi between samples). Antiparallel to within kNodeTolerance means that the motion
/// passed through A = 0, a node of a standing wave (kappa_a = 0, S2 = 0 up to rounding): no
/// turn, where atan2 would add a spurious +-pi.
double turning_angle(const RingModes& from, const RingModes& to) {
  const Vec2 a(from.S1, from.S2), b(to.S1, to.S2);
  const double sine = cross(a, b), cosine = a.dot(b);
  if (cosine < 0.0 && std::abs(sine) <= kNodeTolerance * a.norm() * b.norm()) return 0.0;
  return std::atan2(sine, cosine);
}

/// Proper crossing of the segments (p, q) and (s, t).
bool segments_cross(const Vec2& p, const Vec2& q, const Vec2& s, const Vec2& t) {
  const double o1 = cross(q - p, s - p), o2 = cross(q - p, t - p);
  const double o3 = cross(t - s, p - s), o4 = cross(t - s, q - s);
  return o1 * o2 < 0.0 && o3 * o4 < 0.0;
}

/// Self-intersection of the ring polygon (file comment): overlapping non-adjacent vertex
/// discs or crossing non-adjacent bonds, found through a grid of cells. Keeps its buffers
/// between calls (one detector per run).
class SelfContact {
 public:
  explicit SelfContact(const Lattice& ring) : ring_(ring), n_(ring.geometry().vertices.size()) {
    positions_.resize(n_);
    cells_.resize(n_);
  }

  bool found(std::span<const double> y) {
    double cell = 2.0 * kVertexRadius;
    for (std::size_t v = 0; v < n_; ++v) positions_[v] = ring_.position(static_cast<int>(v), y);
    for (std::size_t v = 0; v < n_; ++v) {
      cell = std::max(cell, (positions_[(v + 1) % n_] - positions_[v]).norm());
    }
    for (std::size_t v = 0; v < n_; ++v) {
      cells_[v] = {key(std::floor(positions_[v].x() / cell), std::floor(positions_[v].y() / cell)),
                   static_cast<int>(v)};
    }
    std::sort(cells_.begin(), cells_.end());
    for (std::size_t v = 0; v < n_; ++v) {
      const double cx = std::floor(positions_[v].x() / cell);
      const double cy = std::floor(positions_[v].y() / cell);
      for (int dx = -1; dx <= 1; ++dx) {
        for (int dy = -1; dy <= 1; ++dy) {
          const std::int64_t k = key(cx + dx, cy + dy);
          auto it = std::lower_bound(cells_.begin(), cells_.end(), std::pair{k, -1});
          for (; it != cells_.end() && it->first == k; ++it) {
            if (static_cast<std::size_t>(it->second) > v && pair_touches(v, it->second)) {
              return true;
            }
          }
        }
      }
    }
    return false;
  }

 private:
  /// Cells packed into one integer (coordinates far inside +-2^31 cells for any ring).
  static std::int64_t key(double cx, double cy) {
    return (static_cast<std::int64_t>(cx) << 32) + static_cast<std::int64_t>(cy);
  }

  /// Steps between two vertices (or bonds) along the ring.
  std::size_t apart(std::size_t i, std::size_t j) const {
    const std::size_t d = i > j ? i - j : j - i;
    return std::min(d, n_ - d);
  }

  bool pair_touches(std::size_t i, std::size_t j) const {
    if (apart(i, j) >= 2 && (positions_[i] - positions_[j]).norm() < 2.0 * kVertexRadius) {
      return true;
    }
    // Bond b joins vertices b and b + 1: the bonds at i are i - 1 and i.
    for (std::size_t bi : {(i + n_ - 1) % n_, i}) {
      for (std::size_t bj : {(j + n_ - 1) % n_, j}) {
        if (apart(bi, bj) >= 2 && segments_cross(positions_[bi], positions_[(bi + 1) % n_],
                                                 positions_[bj], positions_[(bj + 1) % n_])) {
          return true;
        }
      }
    }
    return false;
  }

  const Lattice& ring_;
  std::size_t n_;
  std::vector<Vec2> positions_;
  std::vector<std::pair<std::int64_t, int>> cells_;
};

/// Reduces one impact to the observables of ring_impact_info() (file comment).
class ImpactObserver final : public Observer {
 public:
  ImpactObserver(const Lattice& ring, double incoming_momentum, double flux_time,
                 std::size_t batches)
      : ring_(ring),
        incoming_(incoming_momentum),
        flux_time_(flux_time),
        batches_(batches),
        self_contact_(ring) {
    for (const Vertex& v : ring.geometry().vertices) mass_ += v.mass;
  }

  bool sample(double t, std::span<const double> y) override {
    strain_ = std::max(strain_, ring_.max_bond_strain(y));
    penetration_ = std::max(penetration_, -smallest_gap(ring_, y));
    if (self_contact_.found(y)) {
      intersection_time_ = t;
      return false;
    }
    if (released_ && !touching_) add_to_window(t, y);
    return true;
  }

  void event(std::size_t which, double t, std::span<const double> y) override {
    if (which == touch) {
      touching_ = true;
      ++contacts_;
      if (contacts_ == 1) first_touch_ = t;
      return;
    }
    touching_ = false;
    released_ = true;
    release_ = t;
    momentum_ = ring_.momentum(y);
    spin_ = spin(y);
    window_ = {};
    add_to_window(t, y);
  }

  void finish(std::span<double> values) override {
    Observables out;
    reduce(out);
    observable_table().write(out, values);
  }

 private:
  /// The observables of the run so far; those a run without a rebound lacks stay NaN.
  void reduce(Observables& out) const {
    const bool intersected = std::isfinite(intersection_time_);
    Outcome result = rebound;
    if (contacts_ == 0) {
      result = no_contact;
    } else if (touching_) {
      result = intersected ? self_intersection : sticking;
    }
    out.outcome = result;
    out.contacts = contacts_;
    out.first_contact_time = first_touch_;
    out.self_intersected = intersected ? 1.0 : 0.0;
    out.self_intersection_time = intersection_time_;
    out.max_bond_strain = strain_;
    out.max_penetration = std::max(penetration_, 0.0);
    if (result != rebound) return;

    out.release_time = release_;
    out.contact_time = release_ - first_touch_;
    out.px_out = momentum_.x();
    out.py_out = momentum_.y();
    out.px_out_over_py_in = momentum_.x() / incoming_;
    out.py_out_over_py_in = momentum_.y() / incoming_;
    out.outgoing_angle = std::atan2(momentum_.x(), momentum_.y());
    out.spin_out = spin_;
    const Window& w = window_;
    out.S1_release = w.first.S1;
    out.S2_release = w.first.S2;
    out.A_release = w.first.amplitude();
    out.A_end = w.last.amplitude();
    out.A_max = w.largest_amplitude;
    const double span = w.t_last - w.t_first;
    out.window = span;
    if (!(span > 0.0)) return;
    // Omega = <S1 S2' - S2 S1'> / <S1^2 + S2^2> (file comment); the spans cancel.
    const double squares = w.S1_squared + w.S2_squared;
    const double mean_phase_rate = squares > 0.0 ? w.circulation / squares : 0.0;
    const double mean_growth_rate = std::log(w.last.amplitude() / w.first.amplitude()) / span;
    out.S1_mean = w.S1 / span;
    out.S2_mean = w.S2 / span;
    out.S1_rms = std::sqrt(w.S1_squared / span);
    out.S2_rms = std::sqrt(w.S2_squared / span);
    out.phase_rate = mean_phase_rate;
    // Omega of each batch of the window's samples, its spans cancelling as above.
    out.phase_rate_error = batch_means_error(w.samples, batches_, [](auto begin, auto end) {
      const double batch_squares = time_average(begin, end, &WindowSample::squared);
      return batch_squares > 0.0
                 ? time_average(begin, end, &WindowSample::circulation) / batch_squares
                 : 0.0;
    });
    out.growth_rate = mean_growth_rate;
    out.phase_change = w.phase;
    const double growth = std::exp(mean_growth_rate * flux_time_);
    out.flux = mean_phase_rate * growth;
    out.flux_error = out.phase_rate_error * growth;
  }

 private:
  /// One point of the analysis window, for the batch means.
  struct WindowSample {
    double t, circulation, squared;  ///< S1 S2' - S2 S1' and S1^2 + S2^2
  };
  /// Running integrals over the analysis window, and its points.
  struct Window {
    bool open = false;
    double t_first = 0.0, t_last = 0.0;
    RingModes first, last;
    double S1 = 0, S2 = 0, S1_squared = 0, S2_squared = 0;  ///< trapezoidal time integrals
    double circulation = 0;  ///< trapezoidal time integral of S1 S2' - S2 S1'
    double phase = 0;        ///< integral of dphi/dt: the sum of turning_angle() over the intervals
    double largest_amplitude = 0.0;
    std::vector<WindowSample> samples;
  };

  void add_to_window(double t, std::span<const double> y) {
    const RingModes s = ring_modes(ring_, y);
    Window& w = window_;
    if (w.open) {
      const double half = 0.5 * (t - w.t_last);
      w.S1 += half * (s.S1 + w.last.S1);
      w.S2 += half * (s.S2 + w.last.S2);
      w.S1_squared += half * (s.S1 * s.S1 + w.last.S1 * w.last.S1);
      w.S2_squared += half * (s.S2 * s.S2 + w.last.S2 * w.last.S2);
      w.circulation += half * (circulation(s) + circulation(w.last));
      w.phase += turning_angle(w.last, s);
    } else {
      w.open = true;
      w.t_first = t;
      w.first = s;
    }
    w.t_last = t;
    w.last = s;
    w.samples.push_back({t, circulation(s), s.S1 * s.S1 + s.S2 * s.S2});
    w.largest_amplitude = std::max(w.largest_amplitude, s.amplitude());
  }

  /// S1 S2' - S2 S1' = A^2 dphi/dt, rad^2/s.
  static double circulation(const RingModes& s) { return s.S1 * s.dS2 - s.S2 * s.dS1; }

  /// Angular velocity of the ring about its centre of mass, L_cm / I_cm, rad/s.
  double spin(std::span<const double> y) const {
    const int n = static_cast<int>(ring_.geometry().vertices.size());
    Vec2 centre = Vec2::Zero(), velocity = Vec2::Zero();
    for (int v = 0; v < n; ++v) {
      const double m = ring_.geometry().vertices[v].mass;
      centre += m * ring_.position(v, y);
      velocity += m * ring_.velocity(v, y);
    }
    centre /= mass_;
    velocity /= mass_;
    double angular = 0.0, inertia = 0.0;
    for (int v = 0; v < n; ++v) {
      const double m = ring_.geometry().vertices[v].mass;
      const Vec2 r = ring_.position(v, y) - centre;
      angular += m * cross(r, ring_.velocity(v, y) - velocity);
      inertia += m * r.squaredNorm();
    }
    return angular / inertia;
  }

  const Lattice& ring_;
  const double incoming_, flux_time_;
  const std::size_t batches_;
  double mass_ = 0.0;
  SelfContact self_contact_;
  bool touching_ = false, released_ = false;
  int contacts_ = 0;
  double first_touch_ = kNaN, release_ = kNaN, intersection_time_ = kNaN;
  double strain_ = 0.0, penetration_ = 0.0;
  Vec2 momentum_ = Vec2::Zero();
  double spin_ = kNaN;
  Window window_;
};

}  // namespace

double RingModes::amplitude() const { return std::hypot(S1, S2); }

RingModes ring_modes(const Lattice& ring, std::span<const double> y) {
  const auto n = static_cast<int>(ring.geometry().hinges.size());
  // each angle once (hinge() would compute each motor's neighbours' again)
  std::vector<HingeState> hinges(static_cast<std::size_t>(n));
  ring.hinge_states(y, hinges);
  RingModes s;
  for (int j = 0; j < n; ++j) {
    const HingeState& h = hinges[static_cast<std::size_t>(j)];
    const double c = std::cos(4.0 * kPi * j / n), si = std::sin(4.0 * kPi * j / n);
    s.S1 -= c * h.deviation;
    s.S2 += si * h.deviation;
    s.dS1 -= c * h.rate;
    s.dS2 += si * h.rate;
  }
  const double scale = 2.0 / n;
  s.S1 *= scale;
  s.S2 *= scale;
  s.dS1 *= scale;
  s.dS2 *= scale;
  return s;
}

RingImpact::RingImpact(const ParameterValues& values)
    : RingImpact(parameter_table().read(values)) {}

RingImpact::RingImpact(const RingImpactParameters& p) : RingImpact(p, impact_lattice(p)) {}

RingImpact::RingImpact(const RingImpactParameters& p, std::shared_ptr<const Lattice> lattice)
    : LatticeModel(lattice, launch_state(*lattice, p.v0)),
      launch_speed_(p.v0),
      total_mass_(static_cast<double>(lattice->geometry().vertices.size()) * p.m),
      flux_time_(p.t_c),
      batches_(static_cast<std::size_t>(p.batches)),
      law_(p.contact) {
  if (p.batches != std::round(p.batches)) {
    throw ModelError("ring_impact: batches must be a whole number");
  }
  std::vector<double> start(lattice->state_size());
  LatticeModel::initial_state(start);
  discs_ = VertexDiscs(*lattice, start, lattice->state_size(), p.discs.inertia,
                       p.discs.checked_arm("ring_impact"));
  if (discs_.count() > 0) {
    pattern_ = extend_pattern(lattice->sparsity(), state_size(), discs_.pattern_entries(*lattice));
  }
}

void RingImpact::initial_state(std::span<double> y) const {
  LatticeModel::initial_state(y.first(lattice().state_size()));
  discs_.start(y, 0.0);
}

RimContact RingImpact::wall_contact(int vertex, std::span<const double> y,
                                    bool with_jacobian) const {
  const Lattice& l = lattice();
  const Vec2 r = l.position(vertex, y);
  const double radius = l.geometry().vertices[vertex].radius;
  const bool disc = discs_.count() > 0;
  return rim_contact(law_, wall_geometry(kWall, r, radius), r, l.velocity(vertex, y), radius, disc,
                     disc ? y[discs_.spin(vertex)] : 0.0, with_jacobian);
}

void RingImpact::rhs(double t, std::span<const double> y, std::span<double> dydt) const {
  if (discs_.count() == 0) return LatticeModel::rhs(t, y, dydt);
  const Lattice& l = lattice();
  const std::size_t n = l.state_size(), P = l.coordinates();
  l.rhs(y.first(n), dydt.first(n));
  const auto vertices = static_cast<int>(l.geometry().vertices.size());
  thread_local std::vector<double> rim_torque;  // the calling thread's, reused
  rim_torque.assign(static_cast<std::size_t>(vertices), 0.0);
  for (int v = 0; v < vertices; ++v) {
    const RimContact c = wall_contact(v, y, false);
    if (!c.touching) continue;
    const double inverse_mass = 1.0 / l.geometry().vertices[v].mass;
    for (int axis = 0; axis < 2; ++axis) {
      dydt[P + static_cast<std::size_t>(l.coordinate(v, axis))] += inverse_mass * c.force[axis];
    }
    rim_torque[static_cast<std::size_t>(v)] = c.torque;
  }
  discs_.add_rhs(l, y, dydt, rim_torque);
}

void RingImpact::add_jacobian(std::span<const double> y, JacobianSink& sink) const {
  const Lattice& l = lattice();
  for (int v = 0; v < static_cast<int>(l.geometry().vertices.size()); ++v) {
    const RimContact c = wall_contact(v, y, true);
    if (c.touching) discs_.add_rim_jacobian(l, v, c.jacobian, sink);
  }
  discs_.add_jacobian(l, y, sink);
}

void RingImpact::dense_jacobian(double t, std::span<const double> y,
                                Eigen::Ref<Eigen::MatrixXd> jac) const {
  if (discs_.count() == 0) return LatticeModel::dense_jacobian(t, y, jac);
  fill_dense(lattice(), y, jac, [&](JacobianSink& sink) { add_jacobian(y, sink); });
}

std::optional<SparsityPattern> RingImpact::sparsity() const {
  if (discs_.count() == 0) return LatticeModel::sparsity();
  return pattern_.pattern;
}

void RingImpact::sparse_jacobian(double t, std::span<const double> y,
                                 std::span<double> values) const {
  if (discs_.count() == 0) return LatticeModel::sparse_jacobian(t, y, values);
  pattern_.fill(lattice(), y, values, [&](JacobianSink& sink) { add_jacobian(y, sink); });
}

void RingImpact::events(double, std::span<const double> y, std::span<double> g) const {
  g[touch] = g[release] = smallest_gap(lattice(), y);
}

void RingImpact::series(double, std::span<const double> y, std::span<double> values) const {
  const Lattice& ring = lattice();
  const auto n = static_cast<int>(ring.geometry().hinges.size());
  if (n != kRecordedHinges) {
    throw ModelError("ring_impact: the series dtheta has one column per hinge of the N = " +
                     std::to_string(kRecordedHinges) + " projectile; with N = " +
                     std::to_string(n) + " record nothing (observables only)");
  }
  std::vector<HingeState> hinges(static_cast<std::size_t>(n));
  ring.hinge_states(y, hinges);
  for (int j = 0; j < n; ++j) values[j] = hinges[static_cast<std::size_t>(j)].deviation;
  const RingModes s = ring_modes(ring, y);
  values[n] = s.S1;
  values[n + 1] = s.S2;
  const Eigen::Vector2d p = ring.momentum(y);
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();  // every vertex has the same mass
  for (int v = 0; v < n; ++v) centre += ring.position(v, y);
  centre /= n;
  values[n + 2] = centre.x();
  values[n + 3] = centre.y();
  values[n + 4] = p.x() / total_mass_;
  values[n + 5] = p.y() / total_mass_;
}

std::unique_ptr<Observer> RingImpact::observer() const {
  return std::make_unique<ImpactObserver>(lattice(), incoming_momentum(), flux_time_, batches_);
}

std::optional<Linearisation> RingImpact::linearisation() const {
  const Lattice free_ring(lattice().geometry(), lattice().parameters());
  std::optional<Linearisation> lin = free_ring.linearisation();
  if (!lin) return lin;
  // grad S1, grad S2: the rates of S1, S2 at a unit velocity of each coordinate.
  const std::size_t P = free_ring.coordinates();
  const auto Pi = static_cast<Eigen::Index>(P);
  std::vector<double> y(free_ring.state_size());
  free_ring.rest_state(y);
  lin->observed = Eigen::MatrixXd::Zero(4, 2 * Pi);
  for (std::size_t p = 0; p < P; ++p) {
    std::fill(y.begin() + static_cast<std::ptrdiff_t>(P), y.end(), 0.0);
    y[P + p] = 1.0;
    const RingModes s = ring_modes(free_ring, y);
    const auto c = static_cast<Eigen::Index>(p);
    lin->observed(0, c) = lin->observed(2, Pi + c) = s.dS1;
    lin->observed(1, c) = lin->observed(3, Pi + c) = s.dS2;
  }
  lin->min_projection = kHingeFreeProjection;
  lin->rest_state.resize(0);  // the free ring's rest, not a state of this model's rhs
  return lin;
}

ModelInfo ring_impact_info() {
  ModelInfo info;
  info.name = "ring_impact";
  info.summary =
      "odd projectile: a motorized ring of N vertices launched at a flat wall; "
      "rebound momenta and the flux Psi of its second harmonic (Fig. 3; "
      "docs/physics/ring-and-flux.md)";
  info.parameters = parameter_table().specs();
  info.observables = observable_table().specs();
  info.series = {
      {"dtheta",
       "rad",
       "hinge deviations dtheta_0..dtheta_11 (the heat map; N = 12 only)",
       kRecordedHinges,
       {},
       "hinge deviations dtheta_i"},
      {"modes", "rad", "second harmonic (S1, S2)", 2, {"S1", "S2"}},
      {"centre_of_mass",
       "m, m/s",
       "centre of mass (X, Y) and its velocity (VX, VY)",
       4,
       {"X", "Y", "VX", "VY"},
       "centre of mass and its velocity"},
  };
  info.events = {
      {"touch", -1, false, "the first vertex disc touches the wall (smallest gap falls to 0)"},
      {"release", +1, false, "the last vertex disc leaves the wall (smallest gap rises to 0)"},
  };
  info.stiff = true;  // stiff bars and contacts
  info.integrator.method = Method::cvode_bdf;
  // rtol 1e-9: Psi and p to ~1e-8 relative (against rtol 1e-11), the mirror pairs agree to
  // ~5e-9; 1e-8 would leave 1e-7 at two thirds of the cost. t_end 3 s: contact lasts 1.5-1.9 s
  // (about one period of the q = 2 mode, 2 pi / 2.8 s), leaving a window of 1.1-1.5 s, the
  // order of the time the experiment's projectile stays in view.
  info.integrator.rtol = 1e-9;
  info.integrator.atol = 1e-11;
  info.integrator.t_end = 3.0;
  info.integrator.sample_dt = 0.005;
  info.integrator.record_dt = 0.01;
  info.create = [](const ParameterValues& values) -> std::unique_ptr<Model> {
    return std::make_unique<RingImpact>(values);
  };
  return info;
}

}  // namespace oddsweep::studies
