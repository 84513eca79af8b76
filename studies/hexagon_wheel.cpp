// The odd wheel (docs/physics/lattice.md#odd-wheel; paper Fig. 2a-c, Methods "Experimental
// protocol")
// ===========================================================================================
//
// Six vertices of mass m on a closed ring of bonds of rest length a (stiffness k, damping c_b),
// listed counter-clockwise, every vertex a motorized hinge (lattice.hpp):
//
//     m r_v'' = sum_bonds F^bond + sum_hinges tau_h d theta_h / d r_v,
//     tau_h   = -kappa dtheta_h - Gamma dtheta_h' + tau_a_h,
//     tau_a_h = clip(kappa_a (dtheta_{h-1} - dtheta_{h+1}), -tau_max, tau_max)    (Eq. (M1))
//
// with no wall, anchor or gravity: the wheel floats on the air table, so its momentum and
// angular momentum stay zero. Hinge h = 0..5 of the ring is the paper's vertex h + 1.
//
// Deformation modes (Eqs. (M2)-(M4) with sqrt(6) in S2: docs/physics/lattice.md#hexagon-modes):
//
//     S1 = (d1 - d3)/sqrt(2),   S2 = (d1 + d3 - 2 d5)/sqrt(6),   B = (d1 + d3 + d5)/sqrt(3),
//
// an orthonormal basis of the three angles the paper tracks. With rigid bars the hexagon has
// exactly three deformation degrees of freedom (12 coordinates - 3 rigid motions - 6 bonds),
// so (S1, S2, B) fix its shape. The shears form the q = 2 wave of the ring
// (dtheta_j ~ cos(2 pi j/3 - w t)); B is the q = 3 wave (alternating), on which
// dtheta_{h-1} = dtheta_{h+1}: the motors do not drive it.
//
// The hinge damping Gamma: what Q = 2.6 means for the hexagon
// (docs/physics/lattice.md#wheel-damping).
// The paper measured Q on "the building block" (Supplementary S2, Fig. S2C: the rubber band on
// the linkage, an angular perturbation of its free edge, the decay fitted by one damped
// harmonic oscillator). The torque -Gamma dtheta' belongs to the hinge (motor, gears, rubber
// band) whatever it is built into, so every hinge of the hexagon carries the same Gamma; what
// the measurement fixes is Gamma relative to the inertia of the mode it saw. With rigid arms
// a geometry's hinge angles obey theta'' = W tau (W = G P G^T: G the angle gradients, P the
// inverse mass restricted to the motions that keep every bond length, which removes rigid
// motions and anchored coordinates; rigid_hinge_mobility()). Stiffness and damping act
// through the same gradients, tau = -kappa theta - Gamma theta', so each eigenvector of W, of
// eigenvalue 1/I, is a damped oscillator I s^2 + Gamma s + kappa = 0 with
//
//     Q = sqrt(kappa I) / Gamma,   hence   Gamma = sqrt(kappa I_cal) / Q,
//
// I_cal the effective inertia of the calibration's mode. The linkages (rigid_mode_inertias(),
// closed forms in tests/studies/test_hexagon_wheel.cpp):
//   free block (Fig. 1: 4 vertices, 3 arms, hinges at theta0, on the air table): a symmetric
//     mode, the end arms turning oppositely while the middle arm translates, with (momentum
//     conserved) I_s = m a^2 (sin^2 theta0 + cos^2 theta0 / 2) = 7/8 m a^2 at theta0 = 2 pi/3,
//     and an antisymmetric one, I_a = 2/13 m a^2. The fit of one damped oscillator sees the
//     symmetric mode: at the Gamma that gives it Q = 2.6 the antisymmetric mode has
//     Q = 2.6 sqrt(I_a/I_s) = 1.09 and decays 5.7 times faster (Gamma/(2 I)), gone within its
//     first period; were Q = 2.6 the antisymmetric mode's, the symmetric one would ring with
//     Q = 6.2, and that ringing is what the fit would have followed.
//   clamped arm (one hinge, one arm held, the other swinging its vertex): I = m a^2.
//   hexagon (the wheel, free): the shear pair I = 5/24 m a^2, the breathing mode 1/12 m a^2,
//     so at any Gamma the hexagon's shear modes have Q_hex = Q sqrt(I_hex/I_cal), their own
//     (1.27 for the free block's calibration, 1.19 for the clamped arm's).
// The default is the free block at the hexagon's rest angle (the block's hinges are the
// hexagon's, and the calibration calls the measured object the building block):
// Gamma = sqrt(7/8 m a^2 kappa)/2.6 = 2.644e-3 N m s/rad. The alternative reading, the clamped
// arm, gives 2.826e-3 (configs/hexagon_cycle_arm.yaml). A damping axis of a study sweeps the
// block's Q through Gamma = sqrt(I_cal kappa)/Q.
//
// Linear modes and the threshold. At rest the shear pair splits under kappa_a into a wave
// running counter-clockwise around the ring (amplified for kappa_a > 0) and one running
// clockwise (damped); the amplified one crosses Re(lambda) = 0 at kappa_a,c = 21.84e-3 N m/rad
// (k = 1e5 N/m, the free block's damping) with |Im lambda| = 14.31 rad/s: a Hopf bifurcation,
// just inside the experiments' |kappa_a| <= 22e-3, which cycle (with the clamped arm's damping
// kappa_a,c = 23.35e-3, just outside: kappa_a,c is proportional to Gamma, below). That wave
// turns (S1, S2) clockwise (lattice.hpp): for
// kappa_a > 0 the cycle's phase velocity is negative. For rigid bars the wave obeys
// m_e s^2 + Gamma k_e s + kappa k_e - i kappa_a a_e = 0 (stiffness and damping act through the
// same hinge-angle gradients), so the Hopf frequency does not depend on Gamma and
// kappa_a,c is proportional to Gamma, as for the block. Its eigenvalue (shear_eigenvalue())
// is picked from the eigenvectors of the lattice's Jacobian at rest: among the modes that bend
// hinges (lattice.hpp's rule), a shear mode projects more on the span of the S1, S2
// functionals and their rates than on the bond lengths and their rates (hexagon, k = 1e3 ..
// 1e5 N/m: 0.72 against <= 0.024 for the two shear waves; the breathing mode projects 0 on
// the shears; every bond mode ~1 on the bonds and <= 0.63 on the shears); the amplified wave
// is the one of larger real part. With the default critically damped bonds it is the leading
// deformation mode of the engine's growth_rate criterion for every kappa_a; with undamped
// bonds a hinge-bending bond mode at -1.88 1/s leads below kappa_a ~ 0.016 N m/rad
// (lattice.hpp).
//
// Bond damping: rigid bars do not ring. The paper's bars are rigid; a finite k leaves bond
// vibrations at sqrt(k/m) ~ 700..1200 rad/s (k = 1e5 N/m), four of them hinge-free and so
// undamped (lattice.hpp). Every kink of a saturating motor (24 per turn on the cycle) and the
// release of the poke set them ringing, and an undamped ringing must be resolved by the
// integrator for the rest of the run. The default bond_damping_ratio = 1 damps a bond between
// two vertices critically, c_b = sqrt(2 k m) (200 N s/m at k = 1e5): the ringing dies within
// a few ms instead of being resolved by the integrator for the whole run, and the physics of
// the rigid limit is kept: the dampers dissipate c_b (stretch rate)^2 with stretches ~ 1/k,
// so their effect falls like k^(-3/2) (tests/studies/test_hexagon_wheel.cpp).
//
// Quadratures. Integrated with the motion, y = [lattice state, W_m, W_d, I_A, I_B]:
//
//     W_m' = sum_h tau_a_h dtheta_h'                                    (motor power)
//     W_d' = sum_h Gamma dtheta_h'^2 + sum_b c_b ((v_j - v_i).e_b)^2    (dissipated power)
//     I_A' = A = sqrt(S1^2 + S2^2),   I_B' = B
//
// The energy E = kinetic + bond + hinge elastic energy obeys E' = W_m' - W_d' exactly, so
// E(t2) - E(t1) = [W_m - W_d](t1..t2) to the integrator's tolerance; I_A and I_B give exact
// averages over whole cycles. The quadratures do not feed back into the motion; their rows of
// the Jacobian are left zero (a simplified Newton matrix: with these rows zero the Newton
// update of the quadratures is exact as soon as the lattice's is, and the lattice block, which
// is exact, sets the convergence).
//
// Cycles. The event `shear_crossing`, g = S2 falling through 0, happens once per turn of
// (S1, S2) around the origin in either sense (at S1 > 0 turning clockwise, at S1 < 0
// counter-clockwise), at the same phase of every turn; the integrator locates it to its
// tolerance, so per-cycle quantities are differences between crossings. Motion that has
// died out to the rounding of the angles (~1e-16 rad: positions are stored to ulp(a)) would
// make S2 flicker through exact zeros, which CVODE's root finder rejects as a double root, so
// the event function is g = S2 + A_0 s(A/A_0) with s = 1 below 1, 0 above 2 (smoothstep
// between) and A_0 = kEventFloor = 1e-12 rad: exactly S2 for any motion above 2e-12 rad, and
// without roots below 1e-12.
//
// What the cycle looks like (docs/physics/lattice.md#wheel-cycle has the numbers). The Hopf
// bifurcation is supercritical: the hexagon's geometric nonlinearity bounds the cycle before
// any motor saturates, with A^2 growing linearly from kappa_a,c. Some 2% above kappa_a,c the
// motors start to saturate (on a q = 2 wave the drive of a hinge reaches sqrt(2) kappa_a A >
// tau_max, at A > 0.38 rad near the threshold) and the amplitude flattens. The breathing mode
// is the q = 3 wave; the shear wave (q = 2) and its harmonics (q = 0, +-2 mod 6) never excite
// it, so B = 0 on the cycle, and whatever a poke gave it decays.
//
// Initial poke (parameters poke_*): a shape with every bond at its rest length (no bond
// vibration is started) and zero momentum, displaced by an amplitude A along PokeShape, plus
// a shear rate (S1', S2') = poke_rate (cos alpha, sin alpha). Shapes are built exactly: the
// apex angles theta_1, theta_3, theta_5 (from S1, S2, B) fix the central triangle of vertices
// 2, 4, 6 (its sides are 2 a sin(theta/2)) and each "ear" vertex 1, 3, 5 sits outside it at
// a cos(theta/2) from the middle of its side; the shape is then placed on the rest hexagon's
// centre and orientation (least-squares rotation). Velocities are the derivative of that
// construction along the shear direction (central differences of step 1e-6 rad: bond rates
// vanish to ~1e-12 relative), with the rigid translation and rotation removed.
//
// Observables, reduced online. "The window" is the last `window` seconds of the run; "whole
// cycles" are those between the first and the last crossing in it, and per-cycle values are
// (value at the last crossing - value at the first) / (crossings - 1); averages over the
// window are means over its samples (every sample_dt):
//
//   amplitude             average of A over the whole cycles (from I_A); with < 2 crossings
//                         (at rest) the window average of A (rad)
//   amplitude_variation   (max - min) of A over the window / amplitude: the cycle is not a
//                         circle (the C6 symmetry leaves it a rounded triangle)
//   phase_velocity        average dphi/dt over the whole cycles, rotation_sense 2 pi / period
//                         (rad/s; negative: clockwise); without crossings the window average of
//                         dphi/dt = (S1 S2' - S2 S1')/A^2; NaN at rest
//   period                (time between the first and last crossing) / cycles (s)
//   rotation_sense        sign of the window average of dphi/dt: +1 counter-clockwise, -1
//                         clockwise in (S1, S2); 0 at rest
//   breathing_mean        average of B over the whole cycles (from I_B), else over the window
//   breathing_amplitude   (max - min)/2 of B over the window (rad)
//   motor_work            W_m per cycle (J): the energy the motors inject in one turn
//   dissipated_work       W_d per cycle (J)
//   energy_change         E per cycle (J): 0 on a limit cycle; equals motor_work -
//                         dissipated_work (energy balance) to the integrator's tolerance
//   saturated_fraction    window average of the fraction of motors at |tau_a| = tau_max
//   max_bond_strain       max over all samples of max_b |l_b/a - 1|
//   regime                1 limit cycle: >= 3 crossings in the window and |energy_change| <=
//                           kSettled motor_work (injected and dissipated energy balance: the
//                           cycle has settled, saturated or not);
//                         0 rest: the energy below kRestEnergy of its initial value throughout
//                           the window;
//                         2 transient: neither (e.g. near kappa_a,c, critical slowing down)
//   (motor_work, dissipated_work, energy_change, period and phase_velocity are NaN at rest or
//    without 2 crossings in the window.)
//   linear_growth_rate    Re of the amplified shear wave's eigenvalue at rest (1/s)
//   linear_frequency      its Im (rad/s)
//   fitted_growth_rate    the same measured on the simulation. While no motor saturates and
//   fitted_frequency      fit_floor <= A <= fit_ceiling the motion is linear (the ceiling keeps
//                         the geometric nonlinearity out: it shifts the growth rate by O(A^2));
//                         once the other waves have died out (they decay faster by >= 5 1/s at
//                         the hardware values, away from kappa_a = 0), S1 + i S2 is one
//                         travelling wave c exp((sigma - i w) t), so ln A is exactly linear in
//                         t. Fitted: the least-squares slope of ln A and the average |dphi/dt|
//                         over the last fit_span seconds of the longest such stretch, which
//                         must last 2 fit_span (the first half lets the faster waves decay);
//                         NaN without such a stretch (a large poke above threshold never is
//                         linear). Near kappa_a = 0 the two shear waves decay alike, A beats,
//                         and the fit is biased by the beat.
//
// Series: shear = (S1, S2), breathing = B, dtheta = the six hinge deviations.
#include "hexagon_wheel.hpp"

#include "eigen_decomposition.hpp"
#include "error.hpp"
#include "geometry.hpp"
#include "hardware.hpp"
#include "reductions.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>
#include <numbers>
#include <string>

namespace oddsweep::studies {

namespace {

constexpr int kSides = 6;
/// regime rules (file comment).
constexpr double kSettled = 1e-3;
constexpr double kRestEnergy = 1e-2;
/// Shear amplitude below which the crossing event is switched off (file comment), rad.
constexpr double kEventFloor = 1e-12;
/// Step of the central differences of the poke construction, rad.
constexpr double kPokeStep = 1e-6;

/// The observables of one run (file comment); NaN until set.
struct Observables {
  double amplitude = kNaN, amplitude_variation = kNaN, phase_velocity = kNaN, period = kNaN,
         rotation_sense = kNaN, breathing_mean = kNaN, breathing_amplitude = kNaN,
         motor_work = kNaN, dissipated_work = kNaN, energy_change = kNaN, saturated_fraction = kNaN,
         max_bond_strain = kNaN, regime = kNaN, linear_growth_rate = kNaN, linear_frequency = kNaN,
         fitted_growth_rate = kNaN, fitted_frequency = kNaN;
};

const QuantityTable<Observables>& observable_table() {
  using O = Observables;
  static const QuantityTable<O> table =
      QuantityTable<O>()
          .add(&O::amplitude, "amplitude", "rad",
               "average of A = sqrt(S1^2 + S2^2) over the late whole cycles", "shear amplitude A")
          .add(&O::amplitude_variation, "amplitude_variation", "1",
               "(max - min)/average of A over the window")
          .add(&O::phase_velocity, "phase_velocity", "rad/s",
               "average dphi/dt of (S1, S2) over the late whole cycles, signed (< 0: "
               "clockwise); NaN at rest",
               "phase velocity of (S1, S2)")
          .add(&O::period, "period", "s",
               "mean time between S2 crossings (one per turn); NaN at rest", "cycle period")
          .add(&O::rotation_sense, "rotation_sense", "1",
               "+1 counter-clockwise, -1 clockwise in (S1, S2), 0 at rest",
               "rotation sense of (S1, S2)")
          .add(&O::breathing_mean, "breathing_mean", "rad",
               "average of the breathing mode B over the late whole cycles",
               "mean breathing mode B")
          .add(&O::breathing_amplitude, "breathing_amplitude", "rad",
               "(max - min)/2 of B over the window")
          .add(&O::motor_work, "motor_work", "J", "work of the motors per cycle; NaN at rest",
               "motor work per cycle")
          .add(&O::dissipated_work, "dissipated_work", "J",
               "energy dissipated by the dampers per cycle; NaN at rest",
               "dissipated work per cycle")
          .add(&O::energy_change, "energy_change", "J",
               "change of the energy per cycle (= motor_work - dissipated_work); NaN at rest",
               "energy change per cycle")
          .add(&O::saturated_fraction, "saturated_fraction", "1",
               "late-time average fraction of the motors at their saturation torque",
               "fraction of saturated motors")
          .add(&O::max_bond_strain, "max_bond_strain", "1",
               "largest |l/a - 1| of a bond over the run")
          .add(&O::regime, "regime", "1",
               "0 rest, 1 limit cycle, 2 transient (not settled by t_end)",
               "regime (0 rest, 1 cycle, 2 transient)")
          .add(&O::linear_growth_rate, "linear_growth_rate", "1/s",
               "Re lambda of the amplified shear wave at rest", "linear growth rate at rest")
          .add(&O::linear_frequency, "linear_frequency", "rad/s", "Im lambda of that wave")
          .add(&O::fitted_growth_rate, "fitted_growth_rate", "1/s",
               "growth rate of A fitted to the simulated linear motion", "fitted growth rate of A")
          .add(&O::fitted_frequency, "fitted_frequency", "rad/s",
               "|dphi/dt| averaged over the same fit");
  return table;
}

const ParameterTable<HexagonWheelParameters>& parameter_table() {
  using P = HexagonWheelParameters;
  static const ParameterTable<P> table =
      ParameterTable<P>()
          .include(wheel_material_table(), &P::material)
          .add(&P::poke_shape, "poke_shape", 0.0, "1", within(0.0, 2.0),
               "initial displacement: 0 shear (S1, S2) = A (cos, sin) of poke_angle, 1 "
               "dtheta_1 = A, 2 breathing B = A",
               "initial displacement shape")
          .add(&P::poke_amplitude, "poke_amplitude", 0.05, "rad", within(0.0, 1.0),
               "amplitude A of the initial displacement")
          .add(&P::poke_angle, "poke_angle", 0.0, "rad", any_value,
               "direction alpha of the shear displacement and of the shear rate in (S1, S2)",
               "direction of the initial shear")
          .add(&P::poke_rate, "poke_rate", 0.0, "rad/s", any_value,
               "initial shear rate (S1', S2') = poke_rate (cos, sin) of poke_angle",
               "initial shear rate")
          .add(&P::window, "window", 3.0, "s", non_negative,
               "late-time window of the amplitude, phase velocity, breathing, work and regime",
               "late-time window")
          .add(&P::fit_span, "fit_span", 1.0, "s", non_negative,
               "span of the growth-rate fit (the linear stretch must last twice as long)",
               "span of the growth-rate fit")
          .add(&P::fit_floor, "fit_floor", 1e-5, "rad", non_negative,
               "smallest shear amplitude A used by the fit (keep it >> rtol: positions are "
               "absolute)",
               "smallest amplitude of the fit")
          .add(&P::fit_ceiling, "fit_ceiling", 1e-2, "rad", non_negative,
               "largest shear amplitude A used by the fit (the hexagon's geometry is nonlinear)",
               "largest amplitude of the fit");
  return table;
}

using Vec2 = Eigen::Vector2d;
using Shape = std::array<Vec2, kSides>;

Vec2 mean(const Shape& points) {
  Vec2 sum = Vec2::Zero();
  for (const Vec2& p : points) sum += p;
  return sum / kSides;
}

/// (dtheta_1, dtheta_3, dtheta_5) of the modes (S1, S2, B): the transpose of the orthonormal
/// map of HexagonModes.
std::array<double, 3> odd_deviations(double s1, double s2, double b) {
  const double r2 = std::sqrt(2.0), r3 = std::sqrt(3.0), r6 = std::sqrt(6.0);
  return {s1 / r2 + s2 / r6 + b / r3, -s1 / r2 + s2 / r6 + b / r3, -2.0 * s2 / r6 + b / r3};
}

/// The hexagon with bonds of length a and apex angles theta at vertices 0, 2, 4 (file
/// comment), centred and oriented on `rest` by least squares.
Shape hexagon_shape(double a, const std::array<double, 3>& apex, const Shape& rest) {
  for (double theta : apex) {
    if (!(theta > 0.0 && theta < std::numbers::pi)) {
      throw ModelError("hexagon_wheel: the poke bends an angle to " + std::to_string(theta) +
                       " rad, outside (0, pi); reduce poke_amplitude");
    }
  }
  // Sides of the central triangle (vertices 1, 3, 5): each spans the ear at 0, 2 or 4.
  const double side51 = 2.0 * a * std::sin(apex[0] / 2.0);
  const double side13 = 2.0 * a * std::sin(apex[1] / 2.0);
  const double side35 = 2.0 * a * std::sin(apex[2] / 2.0);
  const double cosine =
      (side13 * side13 + side51 * side51 - side35 * side35) / (2.0 * side13 * side51);
  if (!(std::abs(cosine) < 1.0)) {
    throw ModelError(
        "hexagon_wheel: no hexagon with these angles (the central triangle "
        "does not close); reduce poke_amplitude");
  }
  Shape shape;
  shape[1] = Vec2(0.0, 0.0);
  shape[3] = Vec2(side13, 0.0);
  shape[5] = side51 * Vec2(cosine, std::sqrt(1.0 - cosine * cosine));
  // Ear j between the triangle vertices j - 1 and j + 1, on the right of that directed side
  // (outside a counter-clockwise polygon).
  for (int ear = 0; ear < kSides; ear += 2) {
    const Vec2& from = shape[(ear + kSides - 1) % kSides];
    const Vec2& to = shape[(ear + 1) % kSides];
    const Vec2 along = (to - from).normalized();
    shape[ear] =
        0.5 * (from + to) + a * std::cos(apex[ear / 2] / 2.0) * Vec2(along.y(), -along.x());
  }
  // Least-squares placement: same centroid, rotation maximising sum rest . R shape.
  const Vec2 centre = mean(shape), rest_centre = mean(rest);
  double c = 0.0, s = 0.0;
  for (int v = 0; v < kSides; ++v) {
    c += (shape[v] - centre).dot(rest[v] - rest_centre);
    s += cross(shape[v] - centre, rest[v] - rest_centre);
  }
  const Eigen::Matrix2d rotation = Eigen::Rotation2Dd(std::atan2(s, c)).toRotationMatrix();
  for (Vec2& p : shape) p = rest_centre + rotation * (p - centre);
  return shape;
}

/// Rest positions, displaced shape and velocity of the poke, as a lattice state.
std::vector<double> poke_state(const Lattice& lattice, PokeShape kind, double amplitude,
                               double angle, double rate) {
  const Geometry& g = lattice.geometry();
  const double a = g.bonds.front().rest_length;
  const double theta0 = g.hinges.front().rest_angle;
  Shape rest;
  for (int v = 0; v < kSides; ++v) rest[v] = Vec2(g.vertices[v].x, g.vertices[v].y);
  double s1 = 0.0, s2 = 0.0, b = 0.0;
  switch (kind) {
    case PokeShape::shear:
      s1 = amplitude * std::cos(angle);
      s2 = amplitude * std::sin(angle);
      break;
    case PokeShape::hinge: {
      const HexagonModes modes = hexagon_modes(std::array<double, 6>{amplitude, 0, 0, 0, 0, 0});
      s1 = modes.shear1, s2 = modes.shear2, b = modes.breathing;
      break;
    }
    case PokeShape::breathing:
      b = amplitude;
      break;
  }
  auto shape_at = [&](double step) {
    const std::array<double, 3> d =
        odd_deviations(s1 + step * std::cos(angle), s2 + step * std::sin(angle), b);
    return hexagon_shape(a, {theta0 + d[0], theta0 + d[1], theta0 + d[2]}, rest);
  };
  const Shape position = shape_at(0.0);
  Shape velocity;
  if (rate != 0.0) {
    const Shape ahead = shape_at(kPokeStep), behind = shape_at(-kPokeStep);
    for (int v = 0; v < kSides; ++v) velocity[v] = rate * (ahead[v] - behind[v]) / (2 * kPokeStep);
  } else {
    velocity.fill(Vec2::Zero());
  }
  // Remove the rigid motion: mean velocity, then the rotation about the centroid.
  const Vec2 centre = mean(position), drift = mean(velocity);
  double spin = 0.0, inertia = 0.0;
  for (int v = 0; v < kSides; ++v) {
    spin += cross(position[v] - centre, velocity[v] - drift);
    inertia += (position[v] - centre).squaredNorm();
  }
  spin /= inertia;
  std::vector<double> y(lattice.state_size(), 0.0);
  const std::size_t P = lattice.coordinates();
  for (int v = 0; v < kSides; ++v) {
    const Vec2 r = position[v] - centre;
    const Vec2 u = velocity[v] - drift - spin * Vec2(-r.y(), r.x());
    for (int axis = 0; axis < 2; ++axis) {
      const auto slot = static_cast<std::size_t>(lattice.coordinate(v, axis));
      y[slot] = position[v][axis];
      y[P + slot] = u[axis];
    }
  }
  return y;
}

std::shared_ptr<const Lattice> wheel_lattice(const WheelMaterial& material) {
  return std::make_shared<const Lattice>(ring(kSides, material.a, material.m, true),
                                         wheel_lattice_parameters(material));
}

/// Reduces one run of a HexagonWheel to its observables (file comment).
class WheelObserver final : public Observer {
 public:
  explicit WheelObserver(const HexagonWheel& wheel) : wheel_(wheel) {}

  bool sample(double t, std::span<const double> y) override {
    // Every hinge's angle once: the modes, the motors and the energy read them from here.
    std::array<HingeState, kSides> hinges{};
    wheel_.lattice().hinge_states(y, hinges);
    std::array<double, kSides> d{}, rate{};
    for (int h = 0; h < kSides; ++h) {
      d[h] = hinges[h].deviation;
      rate[h] = hinges[h].rate;
    }
    const HexagonModes modes = hexagon_modes(d), rates = hexagon_modes(rate);
    const double a = std::hypot(modes.shear1, modes.shear2);
    const double dphi =
        a > 0.0 ? (modes.shear1 * rates.shear2 - modes.shear2 * rates.shear1) / (a * a) : 0.0;
    const int saturated = wheel_.saturated_motors(hinges);
    const double energy = lattice_energy(y, hinges);
    if (!started_) {
      initial_energy_ = energy;
      started_ = true;
    }
    largest_strain_ = std::max(largest_strain_, wheel_.lattice().max_bond_strain(y));

    late_.push_back({t, a, dphi, modes.breathing, energy, static_cast<double>(saturated) / kSides});
    while (late_.front().t < t - wheel_.observation_window()) late_.pop_front();
    forget_old_crossings(t);

    if (saturated == 0 && a >= wheel_.fit_floor() && a <= wheel_.fit_ceiling()) {
      if (linear_.empty()) stretch_start_ = t;
      linear_.push_back({t, std::log(a), std::abs(dphi)});
      while (linear_.front().t < t - wheel_.fit_span()) linear_.pop_front();
    } else {
      close_linear_stretch();
    }
    return true;
  }

  void event(std::size_t, double t, std::span<const double> y) override {
    Crossing c{t, lattice_energy(y), {}};
    for (std::size_t q = 0; q < kQuadratures; ++q) {
      c.integral[q] = y[wheel_.quadrature(static_cast<Quadrature>(q))];
    }
    crossings_.push_back(c);
    forget_old_crossings(t);
  }

  void finish(std::span<double> values) override {
    close_linear_stretch();
    Observables out;
    const auto average = [this](double Late::*field) { return sample_mean(late_, field); };
    // Whole cycles between the first and the last crossing of the window.
    const std::size_t cycles = crossings_.size() < 2 ? 0 : crossings_.size() - 1;
    const auto per_cycle = [&](double change) { return change / static_cast<double>(cycles); };
    const auto integral_change = [&](Quadrature q) {
      return crossings_.back().integral[q] - crossings_.front().integral[q];
    };
    const double duration = cycles ? crossings_.back().t - crossings_.front().t : 0.0;
    const double work = cycles ? per_cycle(integral_change(motor_work_integral)) : kNaN;
    const double change =
        cycles ? per_cycle(crossings_.back().energy - crossings_.front().energy) : kNaN;

    Regime regime = transient;
    if (cycles >= 2 && std::abs(change) <= kSettled * work) {
      regime = limit_cycle;
    } else if (extremes(late_, &Late::energy).second <= kRestEnergy * initial_energy_) {
      regime = rest;
    }
    const bool moving = regime != rest;
    const double mean_dphi = average(&Late::phase_velocity);
    const double sense = moving ? rotation_sign(mean_dphi) : 0.0;
    const double mean_a =
        cycles ? integral_change(amplitude_integral) / duration : average(&Late::amplitude);

    const auto [a_low, a_high] = extremes(late_, &Late::amplitude);
    const auto [b_low, b_high] = extremes(late_, &Late::breathing);
    out.amplitude = mean_a;
    out.amplitude_variation = (a_high - a_low) / mean_a;
    out.rotation_sense = sense;
    out.breathing_mean =
        cycles ? integral_change(breathing_integral) / duration : average(&Late::breathing);
    out.breathing_amplitude = 0.5 * (b_high - b_low);
    out.saturated_fraction = average(&Late::saturated);
    if (moving) {
      const double turns = static_cast<double>(cycles);
      out.phase_velocity = cycles ? sense * 2.0 * std::numbers::pi * turns / duration : mean_dphi;
      if (cycles) {
        out.period = duration / turns;
        out.motor_work = work;
        out.dissipated_work = per_cycle(integral_change(dissipated_integral));
        out.energy_change = change;
      }
    }
    out.max_bond_strain = largest_strain_;
    out.regime = regime;
    const std::complex<double> lambda = wheel_.shear_eigenvalue();
    out.linear_growth_rate = lambda.real();
    out.linear_frequency = lambda.imag();
    out.fitted_growth_rate = fitted_rate_;
    out.fitted_frequency = fitted_frequency_;
    observable_table().write(out, values);
  }

 private:
  struct Late {
    double t, amplitude, phase_velocity, breathing, energy, saturated;
  };
  struct Crossing {
    double t, energy;
    std::array<double, kQuadratures> integral;
  };
  struct Linear {
    double t, log_amplitude, angular_speed;
  };

  double lattice_energy(std::span<const double> y, std::span<const HingeState> hinges = {}) const {
    return wheel_.lattice().energy(y.first(wheel_.lattice().state_size()), hinges);
  }

  void forget_old_crossings(double t) {
    while (!crossings_.empty() && crossings_.front().t < t - wheel_.observation_window()) {
      crossings_.pop_front();
    }
  }

  /// Ends the current stretch of linear samples (already cut to its last fit span): it is
  /// fitted if it lasted 2 fit spans and at least as long as the stretch fitted before.
  void close_linear_stretch() {
    if (linear_.size() >= 2) {
      const double span = linear_.back().t - stretch_start_;
      if (span >= 2.0 * wheel_.fit_span() && span >= fitted_stretch_) {
        double n = 0, st = 0, su = 0, stt = 0, stu = 0;
        for (const Linear& s : linear_) {
          n += 1, st += s.t, su += s.log_amplitude, stt += s.t * s.t, stu += s.t * s.log_amplitude;
        }
        fitted_rate_ = (n * stu - st * su) / (n * stt - st * st);
        fitted_frequency_ = sample_mean(linear_, &Linear::angular_speed);
        fitted_stretch_ = span;
      }
    }
    linear_.clear();
  }

  const HexagonWheel& wheel_;
  bool started_ = false;
  double initial_energy_ = 0.0;
  double largest_strain_ = 0.0;
  std::deque<Late> late_;
  std::deque<Crossing> crossings_;
  std::deque<Linear> linear_;
  double stretch_start_ = 0.0;
  double fitted_stretch_ = 0.0;
  double fitted_rate_ = kNaN, fitted_frequency_ = kNaN;
};

}  // namespace

HexagonModes hexagon_modes(std::span<const double> d) {
  return {(d[0] - d[2]) / std::sqrt(2.0), (d[0] + d[2] - 2.0 * d[4]) / std::sqrt(6.0),
          (d[0] + d[2] + d[4]) / std::sqrt(3.0)};
}

const ParameterTable<WheelMaterial>& wheel_material_table() {
  using P = WheelMaterial;
  using namespace hardware;
  // Gamma from the free block's symmetric mode, on which the hardware's Q was measured.
  static const double damping = calibrated_hinge_damping(
      CalibrationLinkage::free_block, kVertexMass, kArm, kHingeStiffness, kQuality, kRestAngle);
  static const ParameterTable<P> table =
      ParameterTable<P>()
          .add(&P::kappa, "kappa", kHingeStiffness, "N m/rad", positive,
               "hinge bending stiffness (calibrated)")
          .add(&P::kappa_a, "kappa_a", 30e-3, "N m/rad", any_value,
               "odd stiffness of the motors, Eq. (M1) (+: waves run counter-clockwise around "
               "the ring, (S1, S2) turns clockwise)",
               "odd stiffness kappa^a")
          .add(&P::tau_max, "tau_max", kMotorSaturation, "N m", non_negative,
               "motor saturation torque (calibrated)")
          .add(&P::Gamma, "Gamma", damping, "N m s/rad", non_negative,
               "hinge damping sqrt(I kappa)/Q: the hardware's Q of the free block's symmetric "
               "mode, I = 7/8 m a^2 (the clamped arm's I = m a^2 gives a larger Gamma)",
               "hinge damping Gamma")
          .add(&P::m, "vertex_mass", kVertexMass, "kg", positive, "vertex mass (hardware)")
          .add(&P::a, "a", kArm, "m", positive, "bond length (hardware)")
          .add(&P::bond_stiffness, "bond_stiffness", 1e5, "N/m", positive,
               "bond stiffness: the paper's rigid bars as a large k (k a^2/kappa >> 1)",
               "bond stiffness k")
          .add(&P::bond_damping_ratio, "bond_damping_ratio", 1.0, "1", non_negative,
               "damping of the bonds, c_b = ratio sqrt(2 k m): 1 damps a bond between two "
               "vertices critically (rigid bars do not ring)",
               "bond damping ratio");
  return table;
}

LatticeParameters wheel_lattice_parameters(const WheelMaterial& w) {
  return lattice_parameters(w, w.bond_damping_ratio * std::sqrt(2.0 * w.bond_stiffness * w.m));
}

HexagonWheel::HexagonWheel(const ParameterValues& values)
    : HexagonWheel(parameter_table().read(values)) {}

HexagonWheel::HexagonWheel(const HexagonWheelParameters& p)
    : LatticeModel(wheel_lattice(p.material)),
      window_(p.window),
      fit_span_(p.fit_span),
      fit_floor_(p.fit_floor),
      fit_ceiling_(p.fit_ceiling) {
  poke_ = poke_state(lattice(), static_cast<PokeShape>(p.poke_shape), p.poke_amplitude,
                     p.poke_angle, p.poke_rate);
}

void HexagonWheel::initial_state(std::span<double> y) const {
  std::copy(poke_.begin(), poke_.end(), y.begin());
  std::fill(y.begin() + static_cast<std::ptrdiff_t>(poke_.size()), y.end(), 0.0);
}

void HexagonWheel::rhs(double, std::span<const double> y, std::span<double> dydt) const {
  const std::size_t n = lattice().state_size();
  std::array<HingeState, kSides> hinges{};
  lattice().rhs(y.first(n), dydt.first(n), hinges);  // the quadratures reuse the hinge states
  const std::array<double, kQuadratures> rates = quadrature_rates(y, hinges);
  std::copy(rates.begin(), rates.end(), dydt.begin() + static_cast<std::ptrdiff_t>(n));
}

void HexagonWheel::dense_jacobian(double, std::span<const double> y,
                                  Eigen::Ref<Eigen::MatrixXd> jac) const {
  const auto n = static_cast<Eigen::Index>(lattice().state_size());
  jac.setZero();
  lattice().dense_jacobian(y.first(lattice().state_size()), jac.topLeftCorner(n, n));
}

// Symmetries. The free wheel's equations are those of bonds, hinges and motors, which see only
// lengths and angles: a translation of every vertex (x or y) or a rotation of every position
// and velocity about the origin maps a motion to a motion, and leaves the quadratures (work,
// amplitude, breathing integrals) as they are. A cycle of the wheel turns it (a free body
// turns against its deformation wave): it closes up to a rotation, a relative periodic orbit.
void HexagonWheel::apply_symmetry(std::size_t which, double s, std::span<const double> y,
                                  std::span<double> out) const {
  if (which >= kSymmetries) throw ModelError("hexagon_wheel has 3 symmetries");
  std::copy(y.begin(), y.end(), out.begin());
  const Lattice& l = lattice();
  const std::size_t P = l.coordinates();
  const double c = std::cos(s), sn = std::sin(s);
  for (int v = 0; v < static_cast<int>(l.geometry().vertices.size()); ++v) {
    const auto sx = static_cast<std::size_t>(l.coordinate(v, 0));
    const auto sy = static_cast<std::size_t>(l.coordinate(v, 1));
    if (which < 2) {
      out[which == 0 ? sx : sy] += s;
      continue;
    }
    for (const std::size_t offset : {std::size_t{0}, P}) {
      out[offset + sx] = c * y[offset + sx] - sn * y[offset + sy];
      out[offset + sy] = sn * y[offset + sx] + c * y[offset + sy];
    }
  }
}

std::optional<SparsityPattern> HexagonWheel::sparsity() const {
  SparsityPattern pattern = lattice().sparsity();
  pattern.size += kQuadratures;  // empty columns: nothing depends on the quadratures
  pattern.col_start.insert(pattern.col_start.end(), kQuadratures, pattern.col_start.back());
  return pattern;
}

void HexagonWheel::sparse_jacobian(double, std::span<const double> y,
                                   std::span<double> values) const {
  lattice().sparse_jacobian(y.first(lattice().state_size()), values);
}

void HexagonWheel::hinge_deviations(std::span<const double> y, std::span<double> deviations,
                                    std::span<double> rates) const {
  std::array<HingeState, kSides> hinges{};
  lattice().hinge_states(y, hinges);
  for (int h = 0; h < kSides; ++h) {
    deviations[h] = hinges[h].deviation;
    rates[h] = hinges[h].rate;
  }
}

std::array<double, kQuadratures> HexagonWheel::quadrature_rates(std::span<const double> y) const {
  std::array<HingeState, kSides> hinges{};
  lattice().hinge_states(y, hinges);
  return quadrature_rates(y, hinges);
}

std::array<double, kQuadratures> HexagonWheel::quadrature_rates(
    std::span<const double> y, std::span<const HingeState> hinges) const {
  const Lattice& l = lattice();
  const double gamma = l.parameters().hinge_damping, cb = l.parameters().bond_damping;
  std::array<double, kQuadratures> rate{};
  std::array<double, kSides> d{};
  for (int h = 0; h < kSides; ++h) {
    const HingeState& s = hinges[h];
    d[h] = s.deviation;
    rate[motor_work_integral] += s.motor_torque * s.rate;
    rate[dissipated_integral] += gamma * s.rate * s.rate;
  }
  if (cb > 0.0) {
    for (const Bond& b : l.geometry().bonds) {
      const Vec2 e = (l.position(b.j, y) - l.position(b.i, y)).normalized();
      const double stretch_rate = (l.velocity(b.j, y) - l.velocity(b.i, y)).dot(e);
      rate[dissipated_integral] += cb * stretch_rate * stretch_rate;
    }
  }
  const HexagonModes modes = hexagon_modes(d);
  rate[amplitude_integral] = std::hypot(modes.shear1, modes.shear2);
  rate[breathing_integral] = modes.breathing;
  return rate;
}

int HexagonWheel::saturated_motors(std::span<const HingeState> hinges) const {
  const double tau_max = lattice().parameters().max_motor_torque;
  int count = 0;
  for (const HingeState& s : hinges) count += std::abs(s.motor_torque) >= tau_max;
  return count;
}

void HexagonWheel::events(double, std::span<const double> y, std::span<double> g) const {
  std::array<double, kSides> d{}, rate{};
  hinge_deviations(y, d, rate);
  const HexagonModes modes = hexagon_modes(d);
  // 1 for A <= kEventFloor, 0 for A >= 2 kEventFloor, smooth between (file comment).
  const double x = std::clamp(std::hypot(modes.shear1, modes.shear2) / kEventFloor - 1.0, 0.0, 1.0);
  g[0] = modes.shear2 + kEventFloor * (1.0 - x * x * (3.0 - 2.0 * x));
}

void HexagonWheel::series(double, std::span<const double> y, std::span<double> values) const {
  std::array<double, kSides> d{}, rate{};
  hinge_deviations(y, d, rate);
  const HexagonModes modes = hexagon_modes(d);
  values[0] = modes.shear1;
  values[1] = modes.shear2;
  values[2] = modes.breathing;
  std::copy(d.begin(), d.end(), values.begin() + 3);
}

std::unique_ptr<Observer> HexagonWheel::observer() const {
  return std::make_unique<WheelObserver>(*this);
}

std::optional<Linearisation> HexagonWheel::linearisation() const {
  std::optional<Linearisation> bare = lattice().linearisation();
  if (!bare) return bare;
  const Eigen::Index n = bare->jacobian.rows(), extra = kQuadratures;
  const Eigen::Index rigid = bare->zero_modes.cols();
  Linearisation lin;
  lin.jacobian = Eigen::MatrixXd::Zero(n + extra, n + extra);
  lin.jacobian.topLeftCorner(n, n) = bare->jacobian;
  // The quadratures are exact zero modes: nothing depends on them.
  lin.zero_modes = Eigen::MatrixXd::Zero(n + extra, rigid + extra);
  lin.zero_modes.topLeftCorner(n, rigid) = bare->zero_modes;
  lin.zero_modes.bottomRightCorner(extra, extra).setIdentity();
  lin.observed = Eigen::MatrixXd::Zero(bare->observed.rows(), n + extra);
  lin.observed.leftCols(n) = bare->observed;
  lin.min_projection = bare->min_projection;
  lin.rest_state = Eigen::VectorXd::Zero(n + extra);  // the quadratures start at 0
  lin.rest_state.head(n) = bare->rest_state;
  lin.conserved_gradients = Eigen::MatrixXd::Zero(bare->conserved_gradients.rows(), n + extra);
  lin.conserved_gradients.leftCols(n) = bare->conserved_gradients;
  for (const Eigen::MatrixXd& hessian : bare->conserved_hessians) {
    lin.conserved_hessians.push_back(Eigen::MatrixXd::Zero(n + extra, n + extra));
    lin.conserved_hessians.back().topLeftCorner(n, n) = hessian;
  }
  return lin;
}

std::complex<double> HexagonWheel::shear_eigenvalue() const {
  const Lattice& l = lattice();
  const std::optional<Linearisation> lin = l.linearisation();
  if (!lin) throw ModelError("hexagon_wheel: the rest state is not an equilibrium");
  // Rows 2h and 2h + 1 of `observed` are hinge h's angle and rate gradients, each normalised;
  // at the regular hexagon all six have the same norm, so these combinations are S1, S2 and
  // their rates up to one common factor.
  const Eigen::MatrixXd& o = lin->observed;
  Eigen::MatrixXd shear(4, o.cols());
  for (int rate = 0; rate < 2; ++rate) {
    shear.row(2 * rate) = o.row(0 + rate) - o.row(4 + rate);
    shear.row(2 * rate + 1) = o.row(0 + rate) + o.row(4 + rate) - 2.0 * o.row(8 + rate);
  }
  // The bond lengths and their rates, e_b . (u_j - u_i), linearised at rest.
  const auto P = static_cast<Eigen::Index>(l.coordinates());
  std::vector<double> rest(l.state_size());
  l.rest_state(rest);
  Eigen::MatrixXd bonds = Eigen::MatrixXd::Zero(2 * kSides, o.cols());
  Eigen::Index row = 0;
  for (const Bond& b : l.geometry().bonds) {
    const Vec2 e = (l.position(b.j, rest) - l.position(b.i, rest)).normalized();
    for (int axis = 0; axis < 2; ++axis) {
      for (const auto& [vertex, sign] : {std::pair{b.j, 1.0}, std::pair{b.i, -1.0}}) {
        bonds(row, l.coordinate(vertex, axis)) += sign * e[axis];
        bonds(row + 1, P + l.coordinate(vertex, axis)) += sign * e[axis];
      }
    }
    row += 2;
  }
  const auto basis = [](const Eigen::MatrixXd& rows) {
    Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(rows.transpose());
    return Eigen::MatrixXcd(Eigen::MatrixXd(qr.householderQ()).leftCols(qr.rank()));
  };
  const Eigen::MatrixXcd hinge_basis = basis(o), shear_basis = basis(shear),
                         bond_basis = basis(bonds);
  const EigenDecomposition modes = eigen_decomposition(lin->jacobian, true);
  if (!modes.converged) {
    throw ModelError("hexagon_wheel: the eigenvalue iteration did not converge");
  }
  std::complex<double> lead(-kInfinity, 0.0);
  for (Eigen::Index k = 0; k < modes.values.size(); ++k) {
    const std::complex<double> lambda = modes.values(k);
    if (lambda.imag() < 0.0) continue;  // one of each conjugate pair
    const Eigen::VectorXcd v = modes.vectors.col(k).normalized();
    if ((hinge_basis.adjoint() * v).norm() <= lin->min_projection) continue;  // rigid, hinge-free
    const bool shear_mode = (shear_basis.adjoint() * v).norm() > (bond_basis.adjoint() * v).norm();
    if (shear_mode && lambda.real() > lead.real()) lead = lambda;
  }
  return lead;
}

Geometry calibration_linkage(CalibrationLinkage linkage, double m, double a, double rest_angle) {
  switch (linkage) {
    case CalibrationLinkage::free_block:
      return open_chain({rest_angle, rest_angle}, a, m, false);
    case CalibrationLinkage::clamped_arm: {
      Geometry g = open_chain({rest_angle}, a, m, false);
      for (int v : {0, 1}) g.vertices[v].fixed_x = g.vertices[v].fixed_y = true;
      return g;
    }
  }
  throw ModelError("hexagon_wheel: unknown calibration linkage");
}

Eigen::MatrixXd rigid_hinge_mobility(const Geometry& g) {
  validate(g);
  // Free coordinates, x before y, in vertex order (anchored ones have no column).
  const auto n = static_cast<int>(g.vertices.size());
  std::vector<int> slot(2 * static_cast<std::size_t>(n), -1);
  Eigen::Index free = 0;
  std::vector<double> mass;
  for (int v = 0; v < n; ++v) {
    for (int axis = 0; axis < 2; ++axis) {
      if (axis == 0 ? g.vertices[v].fixed_x : g.vertices[v].fixed_y) continue;
      slot[2 * static_cast<std::size_t>(v) + axis] = static_cast<int>(free++);
      mass.push_back(g.vertices[v].mass);
    }
  }
  const auto rest = [&](int v) { return Vec2(g.vertices[v].x, g.vertices[v].y); };
  const auto add = [&](Eigen::MatrixXd& rows, Eigen::Index row, int v, const Vec2& value) {
    for (int axis = 0; axis < 2; ++axis) {
      const int column = slot[2 * static_cast<std::size_t>(v) + axis];
      if (column >= 0) rows(row, column) += value[axis];
    }
  };
  const auto bonds = static_cast<Eigen::Index>(g.bonds.size());
  const auto hinges = static_cast<Eigen::Index>(g.hinges.size());
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(bonds, free), G = Eigen::MatrixXd::Zero(hinges, free);
  for (Eigen::Index b = 0; b < bonds; ++b) {  // d|r_j - r_i| = e . (dr_j - dr_i)
    const Bond& bond = g.bonds[static_cast<std::size_t>(b)];
    const Vec2 e = (rest(bond.j) - rest(bond.i)).normalized();
    add(C, b, bond.j, e);
    add(C, b, bond.i, -e);
  }
  for (Eigen::Index h = 0; h < hinges; ++h) {  // the gradient of lattice.hpp
    const Hinge& hinge = g.hinges[static_cast<std::size_t>(h)];
    const Vec2 u = rest(hinge.l) - rest(hinge.j), w = rest(hinge.i) - rest(hinge.j);
    const Vec2 at_i = Vec2(-w.y(), w.x()) / w.squaredNorm();
    const Vec2 at_l = -Vec2(-u.y(), u.x()) / u.squaredNorm();
    add(G, h, hinge.i, at_i);
    add(G, h, hinge.l, at_l);
    add(G, h, hinge.j, -(at_i + at_l));
  }
  // Rigid bonds: M r'' = G^T tau + C^T lambda with C r'' = 0 gives r'' = P G^T tau,
  // P = M^-1 - M^-1 C^T (C M^-1 C^T)^+ C M^-1 (the pseudo-inverse: clamped bonds are zero rows).
  const Eigen::VectorXd inverse_mass =
      Eigen::Map<const Eigen::VectorXd>(mass.data(), free).cwiseInverse();
  const Eigen::MatrixXd MC = inverse_mass.asDiagonal() * C.transpose();
  const Eigen::MatrixXd constrained =
      Eigen::MatrixXd(inverse_mass.asDiagonal()) -
      MC * (C * MC).completeOrthogonalDecomposition().pseudoInverse() * MC.transpose();
  return G * constrained * G.transpose();
}

std::vector<double> rigid_mode_inertias(const Geometry& geometry) {
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> solver(rigid_hinge_mobility(geometry));
  const Eigen::VectorXd& w = solver.eigenvalues();
  std::vector<double> inertias;
  for (Eigen::Index k = w.size(); k-- > 0;) {  // descending mobility: ascending inertia
    if (w(k) > 1e-12 * w(w.size() - 1)) inertias.push_back(1.0 / w(k));
  }
  return inertias;
}

double calibration_inertia(CalibrationLinkage linkage, double m, double a, double rest_angle) {
  return rigid_mode_inertias(calibration_linkage(linkage, m, a, rest_angle)).back();
}

double calibrated_hinge_damping(CalibrationLinkage linkage, double m, double a, double kappa,
                                double quality, double rest_angle) {
  return std::sqrt(kappa * calibration_inertia(linkage, m, a, rest_angle)) / quality;
}

ModelInfo hexagon_wheel_info() {
  ModelInfo info;
  info.name = "hexagon_wheel";
  info.summary =
      "the odd wheel: a free hexagon of six motorized vertices; its shear modes "
      "S1, S2 cycle beyond a Hopf threshold in kappa_a (Fig. 2; "
      "docs/physics/lattice.md#odd-wheel)";
  info.parameters = parameter_table().specs();
  info.observables = observable_table().specs();
  info.series = {
      {"shear", "rad", "shear modes (S1, S2)", 2, {"S1", "S2"}},
      {"breathing", "rad", "breathing mode B", 1},
      {"dtheta",
       "rad",
       "hinge deviations dtheta_1..dtheta_6",
       6,
       {"dtheta_1", "dtheta_2", "dtheta_3", "dtheta_4", "dtheta_5", "dtheta_6"}},
  };
  info.events = {
      {"shear_crossing", -1, false, "S2 falls through 0: once per turn of (S1, S2)"},
  };
  info.symmetries = {
      {"translation_x", "m", "every vertex moved by s along x"},
      {"translation_y", "m", "every vertex moved by s along y"},
      {"rotation", "rad", "every position and velocity turned by s about the origin"},
  };
  info.stiff = true;  // stiff bars and contacts
  // the observables reduced over the late-time window (file comment)
  info.late_windows = {{"window",
                        {"amplitude", "amplitude_variation", "phase_velocity", "period",
                         "rotation_sense", "breathing_mean", "breathing_amplitude", "motor_work",
                         "dissipated_work", "energy_change", "saturated_fraction", "regime"}}};
  info.integrator.method = Method::cvode_bdf;
  info.integrator.rtol = 1e-8;
  info.integrator.atol = 1e-10;
  info.integrator.t_end = 30.0;
  info.integrator.sample_dt = 0.005;  // 1/88 of the period at threshold
  info.integrator.record_dt = 0.01;
  info.create = [](const ParameterValues& values) -> std::unique_ptr<Model> {
    return std::make_unique<HexagonWheel>(values);
  };
  return info;
}

}  // namespace oddsweep::studies
