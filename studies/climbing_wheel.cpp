// The climbing odd wheel (paper Fig. 2d-e, Extended Data "Locomotion over complex terrain",
// Methods "Experimental setup"; docs/physics/climbing-wheel.md)
// ===========================================================================================
//
// The odd wheel of hexagon_wheel (six vertices of mass m on a closed ring of bonds of length
// a, every vertex a motorized hinge, docs/physics/lattice.md) on the air table tilted by
// 6 degrees: gravity's projection on the table, g_eff = 9.81 sin 6 deg ~ 1 m/s^2, points along
// -y and presses the wheel on an aluminium profile, itself rotated by the profile angle alpha
// about the table normal (default 5 degrees: the profile rises to the right). In the table's
// plane,
//
//     m r_v'' = sum_bonds F^bond + sum_hinges tau_h d theta_h / d r_v + F^profile_v - m g_eff y^
//
// with the hinge law and the odd motors of hexagon_wheel (docs/physics/lattice.md). The
// profile is a polyline (contact.hpp, profile_geometry): the incline through the origin
// along u = (cos alpha, sin alpha) from -profile_behind to +profile_ahead, optionally with
// bumps of height H every wavelength lambda beyond s0 = terrain_start, offset along the
// incline's normal n_u:
//
//     p(s) = s u + h(s) n_u,   h(s) = H sin^2(pi (s - s0) / lambda)  (s > s0),  0 otherwise,
//
// sampled 48 times per wavelength (a bump's smallest radius of curvature lambda^2/(2 pi^2 H),
// 0.23 m at the defaults of the terrain study, is far above the vertex radius, so the nearest
// feature changes smoothly). Each vertex is a disc of radius r_v = 0.025 m touching the
// profile through the wall contact law of contact.hpp: a smoothed linear spring and dashpot
// along the profile normal that only pushes, and regularised Coulomb friction
// F_t = -mu N tanh(v_t / v_s) at the disc's rim, v_t = t.v - r_v omega the rim's slip.
//
// Vertex discs (docs/physics/climbing-wheel.md#vertex-discs; their equations in disc.hpp). A
// vertex is a motor in a cylindrical heat sink, 50 mm across; the arms join each motor's drive
// shaft to the heat sink of the next unit (Methods), so the disc of vertex v turns with one of
// its two arms, the one to vertex v + disc_arm (+1: the counter-clockwise neighbour);
// disc_arm = 0 puts it on a bearing instead (turned by friction alone). Its angle psi_v and
// spin omega_v are state, with the moment of inertia I_d = disc_inertia (m r_v^2 / 2 by
// default), I_d omega_v' = r_v F_t,v + T_v: the rim friction (contact.hpp) and the lock T_v to
// its arm. disc_inertia = 0 gives point vertices (no disc state; friction acts through the
// centre).
//
// Rolling as a symmetry. On a straight profile (no bumps; its ends far away) the equations
// keep their form when every vertex moves by s along the incline u (symmetry `along`), and
// when the labels turn by one, vertex v becoming vertex v + 1 (G): the vertices are equal, the
// ring of bonds, hinges and motors is cyclic, and vertex v + 1's rest geometry is vertex v's
// turned by 60 degrees, so its disc angle (measured from its own arm's start direction, which
// is v's turned by 60 degrees) is v's less pi/3. A wheel that rolls one face clockwise
// (kappa_a > 0: to the right) returns as G x(0) shifted along u: vertex v + 1 where v was,
// one face on; x(T) = g_along(s) G^k x(0) is then a relative periodic orbit of k faces
// (engine/orbit/orbit.hpp) whose speed is exactly s / T; k < 0 rolls to the left. Neither is
// a symmetry with bumps (the model refuses them then) nor during a launch (the equations
// depend on time).
//
// Rolling start. start_speed != 0 starts the hexagon in a rigid roll about the line under its
// bottom face, at that speed of its centre along the incline (discs spinning with it).
//
// Launch. For t < launch_time the motors run at launch_kappa_a: the state at launch_time,
// rolling where launch_kappa_a makes the wheel roll, is the start for kappa_a (the rolling
// start of the study's downward scan; the window must lie after launch_time).
//
// The friction coefficient. The profile carries strips of vinylpolysiloxane (Elite Double 32,
// a Shore A 32 silicone) "to provide additional friction" (Methods); the vertices are hard.
// The paper gives no value. Soft silicone elastomers on hard smooth surfaces have mu ~ 1
// (0.5 to above 1.5, rising as the rubber softens); the default is mu = 1, and the band
// study (configs/climbing_band.yaml) sweeps it with the contact damping c_c, so that the
// result's dependence on these unmeasured numbers is shown rather than hidden. Any mu > tan alpha
// holds a passive wheel, and the wheel climbs only through friction: without it the profile can
// push only along its normal, so the centre of mass accelerates down the incline at exactly g_eff
// sin alpha whatever the motors do (a test). The slip velocity v_s = 1 mm/s is small against the
// vertices' speeds on the cycle (~0.1 m/s), so friction is Coulomb's except in a creep
// regime: a passive wheel on the incline slides down at the steady speed
// v_s atanh(tan alpha / mu) (mu tanh(v/v_s) M g_eff cos alpha = M g_eff sin alpha),
// 8.8e-5 m/s at the defaults: the regularisation's only trace, and a known answer.
//
// Start. The regular hexagon at rest with its bottom bond (vertices 0, 1) on the incline at
// s = 0, both bottom vertices touching the profile (gap 0). It then settles by the contact's
// compression (M g_eff / (2 k_c) ~ 0.1 mm) and the hinge load; that load is not mirror
// symmetric on an incline, and even on a level profile it moves the shears S1, S2
// (hexagon_wheel.hpp) off zero, so no poke is needed: above the Hopf threshold the amplified
// shear wave grows out of the settling.
//
// Quadratures. y = [lattice state, psi (6), omega (6), W_m, W_d, W_c, W_f] (no psi, omega for
// point vertices):
//     W_m' = sum_h tau_a_h dtheta_h'                     (motor power)
//     W_d' = sum_h Gamma dtheta_h'^2 + sum_b c_b stretch'^2 + sum_v c_r beta_v'^2  (dampers)
//     W_c' = sum_v (N - k_c f(delta)) delta' >= 0        (contact dashpots, clamped)
//     W_f' = sum_v F_t v_t >= 0                          (friction at the rims)
// and the energy E = kinetic (discs' spin included) + M g_eff y_cm + bond + hinge + lock +
// contact elastic obeys
// E' = W_m' - W_d' - W_c' - W_f' exactly (the contact's power splits this way because the
// rate of the gap is n.v for every feature of the polyline). As in hexagon_wheel, the
// quadratures' rows of the Jacobian are left zero (a simplified Newton matrix that is exact on
// the lattice block).
//
// Jacobian. The lattice's analytic Jacobian (lattice.hpp) plus, per vertex, the 3 x 5 block
// d(F^profile, r_v F_t) / d(r_v, v_v, omega_v) of the contact law (contact.hpp) and the
// discs' lock blocks (disc.hpp), in one pattern: the lattice's extended by the discs' entries
// (a vertex, its disc and its arm's bonded neighbour), with empty quadrature columns. One
// routine (add_jacobian) fills the dense matrix or the pattern's values.
//
// Observables, over "the window", the last `window` seconds of the run (its samples, every
// sample_dt; rates are least-squares slopes over them (reductions.hpp: the wheel bounces, so
// the difference of two end samples would carry a bounce's height), with standard errors by
// batch means over `batches` equal batches of the window (reductions.hpp, slope_error: the
// speed is intermittent, so one window's rate alone says nothing of its spread); energy
// terms are differences between the first and the last sample):
//   speed            progress of the centre of mass along u per second (m/s; > 0 uphill for
//                    alpha > 0: to the right); speed_error its batch-means standard error
//   height_rate      y_cm per second: the climb against g_eff in the table plane (m/s)
//   altitude_rate    the true altitude per second, height_rate g_eff / g0 (g0 = 9.80665:
//                    the table plane rises by sin 6 deg = g_eff / g0 per metre of y), m/s;
//                    altitude_rate_error its batch-means standard error
//   roll_rate        the hexagon's orientation per second (rad/s; < 0: turning clockwise,
//                    as a wheel rolling to the right)
//   amplitude        window average of A = sqrt(S1^2 + S2^2) (rad)
//   phase_velocity   <S1 S2' - S2 S1'> / <S1^2 + S2^2> over the window (rad/s): the ratio of
//                    averages, well conditioned where A passes near zero
//   rotation_sense   sign of phase_velocity (+1: (S1, S2) turns counter-clockwise), 0 when
//                    |phase_velocity| < 0.1 rad/s (a cycle turns at ~14 rad/s: the wheel is
//                    not cycling)
//   motor_work, damper_work, contact_work, friction_work (J): W_m and the dissipations over
//                    the window
//   potential_gain   M g_eff (y_cm(end) - y_cm(start)) (J)
//   kinetic_change, elastic_change   changes of those energies over the window (J)
//   energy_residual  motor_work - damper_work - contact_work - friction_work - potential_gain
//                    - kinetic_change - elastic_change: 0 to the integrator's tolerance
//   contacts         window average of the number of vertices touching the profile
//   max_bond_strain  max over all samples of max_b |l_b/a - 1|
#include "climbing_wheel.hpp"

#include "error.hpp"
#include "geometry.hpp"
#include "hardware.hpp"
#include "hexagon_wheel.hpp"
#include "reductions.hpp"

#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>
#include <numbers>
#include <string>

namespace oddsweep::studies {

namespace {

using Vec2 = Eigen::Vector2d;

constexpr int kSides = 6;
constexpr double kDegree = std::numbers::pi / 180.0;
/// Standard gravity, m/s^2: g_eff / g0 is the sine of the table's tilt.
constexpr double kStandardGravity = 9.80665;
/// Polyline points per bump of the terrain (file comment).
constexpr int kPointsPerBump = 48;
/// |phase_velocity| below which the wheel is not cycling (file comment), rad/s.
constexpr double kStillPhaseRate = 0.1;

/// The observables of one run (file comment); NaN until set.
struct Observables {
  double speed = kNaN, speed_error = kNaN, height_rate = kNaN, altitude_rate_error = kNaN,
         altitude_rate = kNaN, roll_rate = kNaN, amplitude = kNaN, phase_velocity = kNaN,
         rotation_sense = kNaN, motor_work = kNaN, damper_work = kNaN, contact_work = kNaN,
         friction_work = kNaN, potential_gain = kNaN, kinetic_change = kNaN, elastic_change = kNaN,
         energy_residual = kNaN, contacts = kNaN, max_bond_strain = kNaN;
};

const ParameterTable<ClimbingWheelParameters>& parameter_table() {
  using P = ClimbingWheelParameters;
  static const ParameterTable<P> table =
      ParameterTable<P>()
          .include(wheel_material_table(), &P::material)
          .add(&P::g_eff, "g_eff", 1.0, "m/s^2", non_negative,
               "gravity in the table plane, along -y (table tilted 6 deg: 9.81 sin 6 deg ~ 1)",
               "gravity in the table plane")
          .add(&P::profile_angle, "profile_angle", 5.0, "deg", within(-45.0, 45.0),
               "angle alpha of the profile to the x axis (> 0: it rises to the right)",
               "incline angle alpha of the profile")
          .add(&P::profile_behind, "profile_behind", 0.5, "m", non_negative,
               "length of the profile behind the wheel's start, along the incline",
               "profile length behind the start")
          .add(&P::profile_ahead, "profile_ahead", 2.0, "m", non_negative,
               "length of the profile ahead of the wheel's start, along the incline",
               "profile length ahead of the start")
          .add(&P::terrain_height, "terrain_height", 0.0, "m", within(0.0, 0.2),
               "height H of the terrain's sin^2 bumps, normal to the incline (0: a straight "
               "profile)",
               "bump height H of the terrain")
          .add(&P::terrain_wavelength, "terrain_wavelength", 0.3, "m", non_negative,
               "distance lambda between bumps")
          .add(&P::terrain_start, "terrain_start", 0.25, "m", any_value,
               "where the bumps begin along the incline (the wheel starts at 0)",
               "start of the bumps along the incline")
          .include(
              contact_law_table(
                  {.stiffness = 5e3,
                   .damping = 10.0,
                   .smoothing = 1e-4,
                   .friction = 1.0,
                   .slip_velocity = 1e-3},
                  {.stiffness = "compression M g_eff / (2 k_c) ~ 0.1 mm",
                   .damping = "damping ratio 0.16 on one vertex",
                   .friction = "the profile's silicone strips on the vertices: not "
                               "measured; ~1 for a soft silicone on a hard surface "
                               "(docs/physics/climbing-wheel.md)",
                   .slip_velocity = "a passive wheel creeps down at v_s atanh(tan alpha / mu)"}),
              &P::contact)
          .include(vertex_disc_table(hardware::kVertexDiscInertia,
                                     "+1 / -1: each disc fixed to its arm to the next / previous "
                                     "vertex (counter-clockwise / clockwise)"),
                   &P::discs)
          .add(&P::launch_kappa_a, "launch_kappa_a", 0.0, "N m/rad", any_value,
               "the motors' kappa_a before launch_time (a rolling start for kappa_a)",
               "odd stiffness of the launch")
          .add(&P::launch_time, "launch_time", 0.0, "s", non_negative,
               "when the motors switch from launch_kappa_a to kappa_a (0: no launch)",
               "duration of the launch")
          .add(&P::start_speed, "start_speed", 0.0, "m/s", any_value,
               "the start's rigid roll along the incline about the bottom face's contact line "
               "(> 0: uphill; 0: at rest)",
               "initial rolling speed")
          .add(&P::window, "window", 5.0, "s", non_negative,
               "late-time window of the speed, rates, cycle and energy terms", "late-time window")
          .add(&P::batches, "batches", 5.0, "1", within(2.0, 1000.0),
               "batches of the window for the rates' standard errors (batch means)",
               "batches of the window");
  return table;
}

const QuantityTable<Observables>& observable_table() {
  using O = Observables;
  static const QuantityTable<O> table =
      QuantityTable<O>()
          .add(&O::speed, "speed", "m/s",
               "progress of the centre of mass along the incline per second (> 0: uphill for "
               "profile_angle > 0)",
               "speed along the incline")
          .add(&O::speed_error, "speed_error", "m/s",
               "standard error of speed by batch means over the window's batches",
               "standard error of speed")
          .add(&O::height_rate, "height_rate", "m/s",
               "rise of the centre of mass against g_eff per second (table plane)",
               "rise rate against g_eff")
          .add(&O::altitude_rate, "altitude_rate", "m/s",
               "true altitude gained per second: height_rate g_eff / 9.80665",
               "true altitude gain rate")
          .add(&O::altitude_rate_error, "altitude_rate_error", "m/s",
               "standard error of altitude_rate by batch means over the window's batches",
               "standard error of altitude rate")
          .add(&O::roll_rate, "roll_rate", "rad/s",
               "turning of the hexagon per second (< 0: clockwise)", "rolling rate of the hexagon")
          .add(&O::amplitude, "amplitude", "rad", "window average of A = sqrt(S1^2 + S2^2)")
          .add(&O::phase_velocity, "phase_velocity", "rad/s",
               "<S1 S2' - S2 S1'> / <S1^2 + S2^2> over the window (< 0: (S1, S2) turns "
               "clockwise)",
               "phase velocity of (S1, S2)")
          .add(&O::rotation_sense, "rotation_sense", "1",
               "+1 counter-clockwise, -1 clockwise, 0 not cycling (< 0.1 rad/s)",
               "rotation sense of (S1, S2)")
          .add(&O::motor_work, "motor_work", "J", "work of the motors over the window")
          .add(&O::damper_work, "damper_work", "J",
               "energy dissipated by the hinge and bond dampers over the window",
               "work dissipated by the dampers")
          .add(&O::contact_work, "contact_work", "J",
               "energy dissipated by the contact dashpots over the window",
               "work dissipated by the contacts")
          .add(&O::friction_work, "friction_work", "J",
               "energy dissipated by friction over the window", "work dissipated by friction")
          .add(&O::potential_gain, "potential_gain", "J",
               "M g_eff times the rise of the centre of mass over the window",
               "potential energy gained")
          .add(&O::kinetic_change, "kinetic_change", "J",
               "change of the kinetic energy over the window", "change of kinetic energy")
          .add(&O::elastic_change, "elastic_change", "J",
               "change of the bond, hinge and contact energy over the window",
               "change of elastic energy")
          .add(&O::energy_residual, "energy_residual", "J",
               "motor work - dissipations - potential gain - kinetic and elastic changes (0)",
               "energy balance residual")
          .add(&O::contacts, "contacts", "1",
               "window average of the number of vertices touching the profile",
               "mean vertices in contact")
          .add(&O::max_bond_strain, "max_bond_strain", "1",
               "largest |l/a - 1| of a bond over the run");
  return table;
}

std::shared_ptr<const Lattice> climbing_lattice(const ClimbingWheelParameters& p) {
  const LatticeParameters lattice = wheel_lattice_parameters(p.material);
  // The bottom bond (vertices 0, 1) parallel to the incline, its vertices touching it at s = 0.
  const double alpha = p.profile_angle * kDegree;
  const Vec2 normal(-std::sin(alpha), std::cos(alpha));
  Geometry hexagon = ring(kSides, p.material.a, p.material.m, true);
  const double apothem = 0.5 * std::sqrt(3.0) * p.material.a;
  const Vec2 centre = (hexagon.vertices.front().radius + apothem) * normal;
  hexagon = ring(kSides, p.material.a, p.material.m, true, centre.x(), centre.y(),
                 ring_default_phase(kSides) + alpha);
  Environment environment;
  environment.gravity_y = -p.g_eff;
  return std::make_shared<const Lattice>(std::move(hexagon), lattice, std::move(environment));
}

/// Reduces one run to the observables (file comment).
class ClimbObserver final : public Observer {
 public:
  explicit ClimbObserver(const ClimbingWheel& wheel) : wheel_(wheel) {}

  bool sample(double t, std::span<const double> y) override {
    const Vec2 centre = wheel_.centre_of_mass(y);
    const std::array<double, 4> s = wheel_.shears(y);
    const double angle = wheel_.orientation(y);
    if (!late_.empty()) {
      turned_ += std::remainder(angle - last_angle_, 2.0 * std::numbers::pi);
    }
    last_angle_ = angle;
    Late late{t,
              centre.dot(wheel_.uphill()),
              centre.y(),
              turned_,
              std::hypot(s[0], s[1]),
              s[0] * s[3] - s[1] * s[2],
              s[0] * s[0] + s[1] * s[1],
              0.0,
              wheel_.energy(y),
              {}};
    for (int v = 0; v < kSides; ++v) late.touching += wheel_.contact(v, y, false).touching;
    for (std::size_t q = 0; q < kClimbQuadratures; ++q) {
      late.work[q] = y[wheel_.quadrature(static_cast<ClimbQuadrature>(q))];
    }
    largest_strain_ = std::max(largest_strain_, wheel_.lattice().max_bond_strain(y));
    late_.push_back(late);
    while (late_.front().t < t - wheel_.observation_window()) late_.pop_front();
    return true;
  }

  void finish(std::span<double> values) override {
    Observables out;
    out.max_bond_strain = largest_strain_;
    if (late_.size() < 2) return observable_table().write(out, values);
    const Late &first = late_.front(), &last = late_.back();
    const double to_altitude = wheel_.effective_gravity() / kStandardGravity;
    out.speed = slope(late_, &Late::progress);
    out.speed_error = slope_error(late_, &Late::progress, wheel_.rate_batches());
    out.height_rate = slope(late_, &Late::height);
    out.altitude_rate = out.height_rate * to_altitude;
    out.altitude_rate_error =
        slope_error(late_, &Late::height, wheel_.rate_batches()) * to_altitude;
    out.roll_rate = slope(late_, &Late::turned);
    out.amplitude = sample_mean(late_, &Late::amplitude);
    const double rate = sample_mean(late_, &Late::cross) / sample_mean(late_, &Late::squared);
    out.phase_velocity = rate;
    out.rotation_sense = std::abs(rate) < kStillPhaseRate ? 0.0 : rotation_sign(rate);
    const auto work = [&](ClimbQuadrature q) { return last.work[q] - first.work[q]; };
    out.motor_work = work(climb_motor_work);
    out.damper_work = work(climb_damper_work);
    out.contact_work = work(climb_contact_work);
    out.friction_work = work(climb_friction_work);
    out.potential_gain = last.energy.potential - first.energy.potential;
    out.kinetic_change = last.energy.kinetic - first.energy.kinetic;
    out.elastic_change = last.energy.elastic - first.energy.elastic;
    out.energy_residual = out.motor_work - out.damper_work - out.contact_work - out.friction_work -
                          out.potential_gain - out.kinetic_change - out.elastic_change;
    out.contacts = sample_mean(late_, &Late::touching);
    observable_table().write(out, values);
  }

 private:
  struct Late {
    double t, progress, height, turned, amplitude, cross, squared, touching;
    ClimbEnergy energy;
    std::array<double, kClimbQuadratures> work;
  };

  const ClimbingWheel& wheel_;
  std::deque<Late> late_;
  double turned_ = 0.0, last_angle_ = 0.0;
  double largest_strain_ = 0.0;
};

}  // namespace

std::vector<Vec2> climbing_profile(const ClimbingWheelParameters& p) {
  const double alpha = p.profile_angle * kDegree;
  const Vec2 along(std::cos(alpha), std::sin(alpha)), normal(-along.y(), along.x());
  const double behind = p.profile_behind, ahead = p.profile_ahead;
  const double height = p.terrain_height, wavelength = p.terrain_wavelength;
  const double start = p.terrain_start;
  if (!(behind > 0.0) || !(ahead > 0.0)) {
    throw ModelError("climbing_wheel: profile_behind and profile_ahead must be positive");
  }
  std::vector<Vec2> points{-behind * along};
  if (height > 0.0 && start < ahead) {
    if (!(wavelength > 0.0)) {
      throw ModelError(
          "climbing_wheel: terrain_wavelength must be positive when "
          "terrain_height > 0");
    }
    if (start > -behind) points.push_back(start * along);
    const double step = wavelength / kPointsPerBump;
    for (long k = 1; start + static_cast<double>(k) * step < ahead; ++k) {
      const double s = start + static_cast<double>(k) * step;
      const double bump = std::sin(std::numbers::pi * (s - start) / wavelength);
      points.push_back(s * along + height * bump * bump * normal);
    }
  }
  points.push_back(ahead * along);
  return points;
}

ClimbingWheel::ClimbingWheel(const ParameterValues& values)
    : ClimbingWheel(parameter_table().read(values)) {}

namespace {

/// The parameters with the motors' gain replaced by the launch's.
ClimbingWheelParameters at_launch(ClimbingWheelParameters p) {
  p.material.kappa_a = p.launch_kappa_a;
  return p;
}

}  // namespace

ClimbingWheel::ClimbingWheel(const ClimbingWheelParameters& p)
    : LatticeModel(climbing_lattice(p)),
      profile_(climbing_profile(p)),
      law_(p.contact),
      uphill_(std::cos(p.profile_angle * kDegree), std::sin(p.profile_angle * kDegree)),
      g_eff_(p.g_eff),
      window_(p.window),
      batches_(static_cast<std::size_t>(p.batches)),
      launch_(p.launch_time > 0.0 ? climbing_lattice(at_launch(p)) : nullptr),
      launch_time_(p.launch_time) {
  if (p.batches != std::round(p.batches)) {
    throw ModelError("climbing_wheel: batches must be a whole number");
  }
  const Lattice& l = lattice();
  start_.resize(l.state_size());
  l.rest_state(start_);
  const Vec2 centre = centre_of_mass(start_);
  if (p.start_speed != 0.0) {  // rigid rotation about the line under the bottom face
    const Vec2 normal(-uphill_.y(), uphill_.x());
    const double radius = l.geometry().vertices.front().radius;
    const Vec2 pivot = 0.5 * (l.position(0, start_) + l.position(1, start_)) - radius * normal;
    const double spin = -p.start_speed / (centre - pivot).norm();
    const auto P = l.coordinates();
    for (int v = 0; v < kSides; ++v) {
      const Vec2 r = l.position(v, start_) - pivot;
      start_[P + static_cast<std::size_t>(l.coordinate(v, 0))] = -spin * r.y();
      start_[P + static_cast<std::size_t>(l.coordinate(v, 1))] = spin * r.x();
    }
    start_spin_ = spin;
  }
  for (int v = 0; v < kSides; ++v) {
    const Vec2 r = l.position(v, start_) - centre;
    start_angle_.push_back(std::atan2(r.y(), r.x()));
  }
  discs_ = VertexDiscs(l, start_, l.state_size(), p.discs.inertia,
                       p.discs.checked_arm("climbing_wheel"));
  // The quadratures' columns stay empty: nothing depends on them.
  pattern_ = extend_pattern(l.sparsity(), state_size(), discs_.pattern_entries(l));
}

void ClimbingWheel::initial_state(std::span<double> y) const {
  std::copy(start_.begin(), start_.end(), y.begin());
  std::fill(y.begin() + static_cast<std::ptrdiff_t>(start_.size()), y.end(), 0.0);
  discs_.start(y, start_spin_);
}

void ClimbingWheel::apply_symmetry(std::size_t which, double s, std::span<const double> y,
                                   std::span<double> out) const {
  if (which != 0) throw ModelError("climbing_wheel has 1 symmetry");
  check_rolling_symmetry();
  std::copy(y.begin(), y.end(), out.begin());
  const Lattice& l = lattice();
  for (int v = 0; v < kSides; ++v) {
    for (int axis = 0; axis < 2; ++axis) {
      out[static_cast<std::size_t>(l.coordinate(v, axis))] += s * uphill_(axis);
    }
  }
}

void ClimbingWheel::apply_discrete_symmetry(int power, std::span<const double> y,
                                            std::span<double> out) const {
  check_rolling_symmetry();
  std::copy(y.begin(), y.end(), out.begin());
  const Lattice& l = lattice();
  const std::size_t P = l.coordinates();
  const int shift = ((power % kSides) + kSides) % kSides;
  for (int v = 0; v < kSides; ++v) {
    const int to = (v + shift) % kSides;
    for (int axis = 0; axis < 2; ++axis) {
      const auto from = static_cast<std::size_t>(l.coordinate(v, axis));
      const auto into = static_cast<std::size_t>(l.coordinate(to, axis));
      out[into] = y[from];
      out[P + into] = y[P + from];
    }
    if (disc_count() > 0) {
      out[disc_angle(to)] = y[disc_angle(v)] - power * std::numbers::pi / 3.0;
      out[disc_spin(to)] = y[disc_spin(v)];
    }
  }
}

void ClimbingWheel::check_rolling_symmetry() const {
  if (profile_.size() != 2) {
    throw ModelError("climbing_wheel: the terrain's bumps break the symmetries of rolling");
  }
  if (launch_time_ > 0.0) {
    throw ModelError("climbing_wheel: a launch makes the equations depend on time");
  }
  if (disc_count() > 0 && disc_arm_end(0) < 0) {
    throw ModelError(
        "climbing_wheel: discs on bearings turn freely, so their angles close on no roll");
  }
}

ProfileContact ClimbingWheel::contact(int vertex, std::span<const double> y,
                                      bool with_jacobian) const {
  const Lattice& l = lattice();
  const Vec2 r = l.position(vertex, y);
  const double radius = l.geometry().vertices[vertex].radius;
  const bool disc = disc_count() > 0;
  return rim_contact(law_, profile_geometry(profile_, r, radius), r, l.velocity(vertex, y), radius,
                     disc, disc ? y[disc_spin(vertex)] : 0.0, with_jacobian);
}

void ClimbingWheel::rhs(double t, std::span<const double> y, std::span<double> dydt) const {
  const Lattice& l = driven(t);
  const std::size_t n = l.state_size(), P = l.coordinates();
  std::array<HingeState, kSides> hinges{};
  l.rhs(y.first(n), dydt.first(n), hinges);  // the motor and damper powers reuse the states
  std::array<double, kClimbQuadratures> rate{};
  std::array<double, kSides> rim_torque{};
  for (int v = 0; v < kSides; ++v) {
    const ProfileContact c = contact(v, y, false);
    if (!c.touching) continue;
    const double inverse_mass = 1.0 / l.geometry().vertices[v].mass;
    for (int axis = 0; axis < 2; ++axis) {
      dydt[P + static_cast<std::size_t>(l.coordinate(v, axis))] += inverse_mass * c.force[axis];
    }
    rim_torque[static_cast<std::size_t>(v)] = c.torque;
    rate[climb_contact_work] += c.normal_loss;
    rate[climb_friction_work] += c.friction_loss;
  }
  rate[climb_damper_work] = discs_.add_rhs(l, y, dydt, rim_torque);
  const Lattice::Power power = l.power(y.first(n), hinges);
  rate[climb_motor_work] = power.motors;
  rate[climb_damper_work] += power.dampers;
  std::copy(rate.begin(), rate.end(),
            dydt.begin() + static_cast<std::ptrdiff_t>(quadrature(climb_motor_work)));
}

void ClimbingWheel::add_jacobian(std::span<const double> y, JacobianSink& sink) const {
  const Lattice& l = lattice();
  for (int v = 0; v < kSides; ++v) {
    const ProfileContact c = contact(v, y, true);
    if (c.touching) discs_.add_rim_jacobian(l, v, c.jacobian, sink);
  }
  discs_.add_jacobian(l, y, sink);
}

void ClimbingWheel::dense_jacobian(double t, std::span<const double> y,
                                   Eigen::Ref<Eigen::MatrixXd> jac) const {
  fill_dense(driven(t), y, jac, [&](JacobianSink& sink) { add_jacobian(y, sink); });
}

void ClimbingWheel::sparse_jacobian(double t, std::span<const double> y,
                                    std::span<double> values) const {
  pattern_.fill(driven(t), y, values, [&](JacobianSink& sink) { add_jacobian(y, sink); });
}

ClimbEnergy ClimbingWheel::energy(std::span<const double> y) const {
  const Lattice& l = lattice();
  ClimbEnergy e;
  double mass = 0.0;
  double lattice_kinetic = 0.0;
  for (int v = 0; v < kSides; ++v) {
    const double m = l.geometry().vertices[v].mass;
    mass += m;
    lattice_kinetic += 0.5 * m * l.velocity(v, y).squaredNorm();
    e.elastic += contact(v, y, false).energy;
  }
  e.kinetic = lattice_kinetic + discs_.kinetic(y);
  e.elastic += discs_.lock_energy(l, y);
  e.potential = mass * g_eff_ * centre_of_mass(y).y();
  // The lattice's energy holds kinetic, bond, hinge and gravitational terms.
  e.elastic += l.energy(y.first(l.state_size())) - lattice_kinetic - e.potential;
  return e;
}

Vec2 ClimbingWheel::centre_of_mass(std::span<const double> y) const {
  const Lattice& l = lattice();
  Vec2 sum = Vec2::Zero();
  double mass = 0.0;
  for (int v = 0; v < kSides; ++v) {
    const double m = l.geometry().vertices[v].mass;
    sum += m * l.position(v, y);
    mass += m;
  }
  return sum / mass;
}

std::array<double, 4> ClimbingWheel::shears(std::span<const double> y) const {
  std::array<HingeState, kSides> hinges{};
  lattice().hinge_states(y, hinges);
  std::array<double, kSides> d{}, rate{};
  for (int h = 0; h < kSides; ++h) {
    d[h] = hinges[h].deviation;
    rate[h] = hinges[h].rate;
  }
  const HexagonModes modes = hexagon_modes(d), rates = hexagon_modes(rate);
  return {modes.shear1, modes.shear2, rates.shear1, rates.shear2};
}

double ClimbingWheel::orientation(std::span<const double> y) const {
  const Vec2 centre = centre_of_mass(y);
  Vec2 sum = Vec2::Zero();
  for (int v = 0; v < kSides; ++v) {
    const Vec2 r = lattice().position(v, y) - centre;
    const double turn = std::atan2(r.y(), r.x()) - start_angle_[v];
    sum += Vec2(std::cos(turn), std::sin(turn));
  }
  return std::atan2(sum.y(), sum.x());
}

void ClimbingWheel::series(double, std::span<const double> y, std::span<double> values) const {
  const Vec2 centre = centre_of_mass(y);
  const std::array<double, 4> s = shears(y);
  values[0] = centre.x();
  values[1] = centre.y();
  values[2] = s[0];
  values[3] = s[1];
  values[4] = std::atan2(s[1], s[0]);
  values[5] = orientation(y);
}

std::unique_ptr<Observer> ClimbingWheel::observer() const {
  return std::make_unique<ClimbObserver>(*this);
}

ModelInfo climbing_wheel_info() {
  ModelInfo info;
  info.name = "climbing_wheel";
  info.summary =
      "the odd wheel pressed by gravity (g_eff) on an inclined or bumpy profile with "
      "friction: its S1-S2 cycle makes it climb (Fig. 2d-e, Extended Data terrain)";
  info.parameters = parameter_table().specs();
  info.observables = observable_table().specs();
  info.series = {
      {"centre", "m", "centre of mass (x, y)", 2, {"x", "y"}},
      {"shear", "rad", "shear modes (S1, S2)", 2, {"S1", "S2"}},
      {"phase", "rad", "phase of the cycle atan2(S2, S1)", 1},
      {"orientation",
       "rad",
       "orientation of the hexagon relative to its start, in (-pi, pi]",
       1,
       {},
       "orientation of the hexagon"},
  };
  info.symmetries = {
      {"along", "m", "every vertex moved by s along the incline (a straight profile)"}};
  info.discrete_symmetry =
      "the roll by one face: vertex v becomes vertex v + 1, its disc angle less pi/3";
  info.stiff = true;  // stiff bars and contacts
  // the observables reduced over the late-time window (file comment)
  info.late_windows = {
      {"window",
       {"speed", "height_rate", "altitude_rate", "roll_rate", "amplitude", "phase_velocity",
        "rotation_sense", "motor_work", "damper_work", "contact_work", "friction_work",
        "potential_gain", "kinetic_change", "elastic_change", "energy_residual", "contacts"}}};
  info.integrator.method = Method::cvode_bdf;
  info.integrator.rtol = 1e-7;
  info.integrator.atol = 1e-10;
  info.integrator.t_end = 10.0;
  info.integrator.sample_dt = 0.005;
  info.integrator.record_dt = 0.01;
  info.create = [](const ParameterValues& values) -> std::unique_ptr<Model> {
    return std::make_unique<ClimbingWheel>(values);
  };
  return info;
}

}  // namespace oddsweep::studies
