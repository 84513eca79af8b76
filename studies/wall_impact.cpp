// A passive projectile against the odd wall (paper Fig. 4, Methods "Impact of an odd wall",
// "Experimental strains and vibrations"; docs/physics/odd-wall.md#impact)
// =========================================================================================
//
// Set-up. The wall of honeycomb_wall.hpp with its lowest vertices anchored (the aluminium
// profile) and a floor (a half-plane through the anchored vertices' lower edges) that the
// other vertices cannot cross. A rigid disc (mass 8.2 kg, radius R, inertia M R^2 / 2) starts
// at rest in rotation, moving straight down at 0.5 m/s on the line x = x0 + offset, x0 the
// wall's mirror axis, its lowest gap to a vertex start_gap. Vertices touch the disc and the
// floor through the contact law of contact.hpp: a smoothed spring-dashpot normal force and a
// regularised Coulomb friction (mu, v_s), which lets the wall turn the disc. No gravity (a
// horizontal air table).
//
// Vertex discs (disc.hpp; docs/physics/odd-wall.md#impact). disc_inertia > 0 gives every
// vertex a disc of that moment of inertia, fixed to the arm lattice_arms picks for disc_arm
// (+1 / -1: the motor hinge's next / previous arm, 0: a bearing). The floor's and the
// projectile's friction then act at the rims (the slip and the reaction's lever at the rim
// point, contact.hpp) and put their torques on the discs. The lattice keeps the projectile's
// state and its pattern but not the contacts: its law is zero, and the model evaluates both
// contacts per vertex (the law's parameters, the same as the point vertices') and adds the
// discs' Jacobian entries to the lattice's pattern. The default, 0, is point vertices: every
// documented number of the wall is of point vertices, bit for bit. The mirror image of a
// motion with discs is the motion at (-kappa_a, -disc_arm).
//
// Mirror symmetry. The wall is mirror symmetric about x0 with its motor rings reversed
// (geometry.hpp), so the motion at -kappa_a is the mirror image x - x0 -> x0 - x of the motion
// at kappa_a for offset = 0: alpha, spin, ell, the S1-S2 loop area and the px transfer are odd
// in kappa_a; the restitution, contact time and indentation are even; at kappa_a = 0 the odd
// ones vanish to rounding (tests).
//
// Observables (t_c: the first sample with the disc touching a vertex; the window is
// [t_c, t_c + window]; the run ends at the first sample after the window with the disc free
// of the wall, or at t_end):
//   alpha        outgoing angle from the vertical, positive towards +x:
//                atan2(V_x, V_y) of the disc at the end of the run, once it has left the
//                wall moving up (V_y > 0); NaN if it is still touching or not rebounding.
//                After release no force acts on it, so this is its final direction.
//   spin         its angular velocity at the end, rad/s, counter-clockwise positive
//   restitution  |V_out| / speed
//   px_out_over_py_in  M V_x,out / (M speed): the transverse momentum transfer
//   ell          the centre of vibration (Eq. (M64)),
//                    ell = sum_h x_h Var_t[u_y,h] / sum_h Var_t[u_y,h],
//                u_y,h the mean vertical displacement of hexagon h, x_h its centre's x
//                measured from the mirror axis x0, Var_t the variance over the samples of the
//                window (equal weights: samples are evenly spaced). The spatial average of
//                Eq. (M64) runs over hexagons, which have equal areas.
//   shear_loop_area  (1/2) sum_k (S1_k S2_k+1 - S2_k S1_k+1) over the window's samples: the
//                signed area swept by the mean shear strains (S1, S2) (honeycomb_wall.cpp)
//                about the rest state (0, 0), where the path starts; > 0 counter-clockwise in
//                the (S1, S2) plane of Fig. 4d
//   contact_time from the first to the last sample with the disc touching the wall, s
//   max_indentation  how far the disc's centre went below its position at first touch, m
//   deepest_time the time of that deepest point, s (the sample for Fig. 4b)
//   max_bond_strain  largest |l/a - 1| over the samples (how rigid the bars stayed)
//   max_saturated_fraction  largest fraction of the powered hinges whose motor torque sits
//                at tau_max at one sample
//   nu_o         the wall's odd ratio at this kappa_a from the S2 calibration's exact tangent
//                (odd_ratio.hpp: nu_o_linear of the sliding compression of the same wall)
// Series (the default 5 x 10 wall only, whose widths the registered table states):
//   hexagon_u_y  u_y of each hexagon (the builder's order: bottom row first), m (Fig. 4b)
//   column_u_y   u_y averaged over each column of hexagon centres, left to right, m (Fig. 4c)
//   shear        (S1, S2) (Fig. 4d)
//   projectile   (X, Y, phi, V_x, V_y, Omega) of the disc
#include "wall_impact.hpp"

#include "declare.hpp"
#include "error.hpp"
#include "odd_ratio.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <utility>
#include <vector>

namespace oddsweep::studies {

namespace {

/// The shape whose series widths the registered table states.
const WallShape kRegisteredShape{};

double launch_height(const Geometry& g, const Projectile& p, double x) {
  double height = -kInfinity;
  for (const Vertex& v : g.vertices) {
    const double reach = p.radius + v.radius + p.start_gap;
    const double dx = std::abs(v.x - x);
    if (dx < reach) height = std::max(height, v.y + std::sqrt(reach * reach - dx * dx));
  }
  if (!std::isfinite(height)) {
    throw ModelError("wall_impact: the launch line x = " + std::to_string(x) +
                     " m misses the wall");
  }
  return height;
}

/// The floor: a half-plane through the anchored lowest vertices' lower edges.
Wall impact_floor(const Geometry& g) {
  const Vertex& anchor = g.vertices[boundary_rows(g).bottom.front()];
  return {0.0, anchor.y - anchor.radius, 0.0, 1.0};
}

std::shared_ptr<const Lattice> impact_lattice(const WallImpactSetup& s) {
  if (!(s.projectile.mass > 0.0) || !(s.projectile.radius > 0.0) || !(s.projectile.speed > 0.0) ||
      !(s.projectile.start_gap >= 0.0) || !(s.window > 0.0)) {
    throw ModelError(
        "wall_impact: projectile mass, radius, speed and the window must be "
        "positive, start_gap >= 0");
  }
  Geometry g = honeycomb(honeycomb_options(s.shape, s.material, true));
  s.discs.checked_arm("wall_impact");
  Environment env;
  env.contact = s.contact;
  if (s.discs.inertia == 0.0) {
    env.walls.push_back(impact_floor(g));
  } else {  // the model evaluates the contacts at the discs' rims (file comment)
    env.contact.stiffness = env.contact.damping = env.contact.friction = 0.0;
  }
  Body disc;
  disc.radius = s.projectile.radius;
  disc.mass = s.projectile.mass;
  disc.inertia = 0.5 * s.projectile.mass * s.projectile.radius * s.projectile.radius;
  disc.x = mirror_axis(s.shape, s.material) + s.projectile.offset;
  disc.y = launch_height(g, s.projectile, disc.x);
  disc.vy = -s.projectile.speed;
  env.bodies.push_back(disc);
  return std::make_shared<const Lattice>(
      std::move(g), lattice_parameters(s.material, s.material.bond_damping), std::move(env));
}

/// The observables of one impact (file comment); NaN until set.
struct Observables {
  double alpha = kNaN, spin = kNaN, restitution = kNaN, px_out_over_py_in = kNaN, ell = kNaN,
         shear_loop_area = kNaN, contact_time = kNaN, max_indentation = kNaN, deepest_time = kNaN,
         max_bond_strain = kNaN, max_saturated_fraction = kNaN, nu_o = kNaN;
};

const ParameterTable<Projectile>& projectile_table() {
  using P = Projectile;
  const Projectile d;
  static const ParameterTable<P> table =
      ParameterTable<P>()
          .add(&P::mass, "projectile_mass", d.mass, "kg", non_negative,
               "mass of the disc (Methods)")
          .add(&P::radius, "projectile_radius", d.radius, "m", non_negative,
               "radius of the disc (inertia M R^2/2)")
          .add(&P::speed, "projectile_speed", d.speed, "m/s", non_negative,
               "launch speed, straight down (Methods)")
          .add(&P::offset, "offset", d.offset, "m", any_value,
               "x of the launch line from the wall's mirror axis (0: the centre)",
               "offset of the launch line")
          .add(&P::start_gap, "start_gap", d.start_gap, "m", non_negative,
               "smallest gap between the disc and a vertex at t = 0", "initial gap");
  return table;
}

const ParameterTable<WallImpactSetup>& parameter_table() {
  using P = WallImpactSetup;
  static const ParameterTable<P> table =
      ParameterTable<P>()
          .include(wall_shape_table(), &P::shape)
          .include(wall_material_table(), &P::material)
          .include(projectile_table(), &P::projectile)
          .include(contact_law_table(
                       WallImpactSetup{}.contact,
                       {.stiffness = "the same for the vertex-disc and vertex-floor contacts",
                        .friction = "turns the disc"}),
                   &P::contact)
          .add(&P::window, "window", WallImpactSetup{}.window, "s", non_negative,
               "observation window of ell and the S1-S2 loop, from the first contact",
               "observation window")
          .include(vertex_disc_table(0.0,
                                     "+1 / -1: each disc fixed to its motor hinge's next / "
                                     "previous arm"),
                   &P::discs);
  return table;
}

const QuantityTable<Observables>& observable_table() {
  using O = Observables;
  static const QuantityTable<O> table =
      QuantityTable<O>()
          .add(&O::alpha, "alpha", "rad",
               "outgoing angle from the vertical, + towards +x; NaN if not released",
               "outgoing angle alpha")
          .add(&O::spin, "spin", "rad/s", "final angular velocity of the disc, counter-clockwise +",
               "final spin of the disc")
          .add(&O::restitution, "restitution", "1", "|V_out| / launch speed")
          .add(&O::px_out_over_py_in, "px_out_over_py_in", "1",
               "transverse momentum transfer M V_x,out / (M speed)", "transverse momentum transfer")
          .add(&O::ell, "ell", "m",
               "centre of vibration (Eq. (M64)) from the mirror axis, over the window",
               "centre of vibration ell")
          .add(&O::shear_loop_area, "shear_loop_area", "1",
               "(1/2) int (S1 dS2 - S2 dS1) over the window about rest, > 0 counter-clockwise",
               "area of the (S1, S2) loop")
          .add(&O::contact_time, "contact_time", "s",
               "first to last sample with the disc touching the wall", "contact time")
          .add(&O::max_indentation, "max_indentation", "m",
               "depth of the disc's centre below its position at first touch",
               "largest indentation")
          .add(&O::deepest_time, "deepest_time", "s",
               "time of the deepest point (the snapshot of Fig. 4b)", "time of the deepest point")
          .add(&O::max_bond_strain, "max_bond_strain", "1", "largest |l/a - 1| over the samples")
          .add(&O::max_saturated_fraction, "max_saturated_fraction", "1",
               "largest fraction of powered hinges at tau_max at once",
               "largest fraction of saturated motors")
          .add(&O::nu_o, "nu_o", "1",
               "odd ratio of this wall at this kappa_a (S2 calibration, exact tangent)",
               "odd ratio nu_o of the wall");
  return table;
}

/// The disc's coordinates in a lattice state.
struct DiscState {
  double X, Y, phi, VX, VY, spin;
};

DiscState disc_state(const Lattice& lattice, std::span<const double> y) {
  const std::size_t B = lattice.body_coordinate(0), P = lattice.coordinates();
  return {y[B], y[B + 1], y[B + 2], y[P + B], y[P + B + 1], y[P + B + 2]};
}

bool touching(const Lattice& lattice, std::span<const double> y) {
  const Body& body = lattice.environment().bodies[0];
  const DiscState d = disc_state(lattice, y);
  const auto nv = static_cast<int>(lattice.geometry().vertices.size());
  for (int v = 0; v < nv; ++v) {
    const ContactGeometry g =
        body_geometry(body, lattice.position(v, y), lattice.geometry().vertices[v].radius,
                      Eigen::Vector2d(d.X, d.Y), d.phi);
    if (g.gap < 0.0) return true;
  }
  return false;
}

class ImpactObserver final : public Observer {
 public:
  ImpactObserver(const WallImpact& model, std::vector<int> motor_hinges)
      : model_(model),
        lattice_(model.lattice()),
        kinematics_(model.kinematics()),
        motor_hinges_(std::move(motor_hinges)),
        mean_(kinematics_.hexagons(), 0.0),
        squares_(kinematics_.hexagons(), 0.0),
        u_y_(kinematics_.hexagons()) {}

  bool sample(double t, std::span<const double> y) override {
    const DiscState d = disc_state(lattice_, y);
    if (first_) {
      lowest_y_ = d.Y;
      first_ = false;
    }
    const bool contact = touching(lattice_, y);
    if (contact && !touched_) {
      touched_ = true;
      t_first_ = t;
      touch_y_ = d.Y;
    }
    if (contact) t_last_ = t;
    if (touched_ && d.Y < lowest_y_) {
      lowest_y_ = d.Y;
      deepest_t_ = t;
    }
    final_ = d;
    in_contact_ = contact;
    largest_bond_strain_ = std::max(largest_bond_strain_, lattice_.max_bond_strain(y));
    if (!motor_hinges_.empty()) {
      int saturated = 0;
      const double tau_max = lattice_.parameters().max_motor_torque;
      for (int h : motor_hinges_) {
        saturated += std::abs(lattice_.hinge(h, y).motor_torque) >= tau_max;
      }
      largest_saturated_ =
          std::max(largest_saturated_, saturated / static_cast<double>(motor_hinges_.size()));
    }

    const double window_end = t_first_ + model_.setup().window;
    if (touched_ && t <= window_end) {
      kinematics_.displacements(lattice_, y, u_);
      kinematics_.hexagon_u_y(u_, u_y_);
      ++window_samples_;
      for (std::size_t h = 0; h < u_y_.size(); ++h) {  // Welford's running variance
        const double delta = u_y_[h] - mean_[h];
        mean_[h] += delta / static_cast<double>(window_samples_);
        squares_[h] += delta * (u_y_[h] - mean_[h]);
      }
      const Strain s = kinematics_.mean_strain(u_);
      const double s1 = s.xy, s2 = 0.5 * (s.yy - s.xx);
      if (window_samples_ > 1) loop_area_ += 0.5 * (s1_ * s2 - s2_ * s1);
      s1_ = s1;
      s2_ = s2;
    }
    return !(touched_ && t > window_end && !contact);
  }

  void finish(std::span<double> values) override {
    Observables out;
    const Projectile& p = model_.setup().projectile;
    const double speed = std::hypot(final_.VX, final_.VY);
    if (touched_ && !in_contact_ && final_.VY > 0.0) out.alpha = std::atan2(final_.VX, final_.VY);
    out.spin = final_.spin;
    out.restitution = speed / p.speed;
    out.px_out_over_py_in = final_.VX / p.speed;
    if (touched_) {
      double weighted = 0.0, total = 0.0;
      for (std::size_t h = 0; h < mean_.size(); ++h) {
        const double variance = squares_[h] / static_cast<double>(window_samples_);
        weighted += (kinematics_.centre_x()[h] - model_.axis()) * variance;
        total += variance;
      }
      if (total > 0.0) out.ell = weighted / total;
      out.shear_loop_area = loop_area_;
      out.contact_time = t_last_ - t_first_;
      out.max_indentation = touch_y_ - lowest_y_;
      out.deepest_time = deepest_t_;
    }
    out.max_bond_strain = largest_bond_strain_;
    out.max_saturated_fraction = motor_hinges_.empty() ? 0.0 : largest_saturated_;
    out.nu_o = odd_ratio_of(model_.setup().shape, model_.setup().material);
    observable_table().write(out, values);
  }

 private:
  const WallImpact& model_;
  const Lattice& lattice_;
  const HexagonKinematics& kinematics_;
  std::vector<int> motor_hinges_;
  bool first_ = true, touched_ = false, in_contact_ = false;
  double touch_y_ = 0.0, lowest_y_ = 0.0;
  double t_first_ = 0.0, t_last_ = 0.0, deepest_t_ = 0.0;
  DiscState final_{};
  double largest_bond_strain_ = 0.0, largest_saturated_ = 0.0;
  std::vector<double> mean_, squares_, u_y_, u_;  ///< per hexagon over the window; scratch
  long window_samples_ = 0;
  double s1_ = 0.0, s2_ = 0.0, loop_area_ = 0.0;
};

}  // namespace

WallImpact::WallImpact(const WallImpactSetup& setup)
    : LatticeModel(impact_lattice(setup)),
      setup_(setup),
      kinematics_(lattice().geometry(),
                  honeycomb_cells(honeycomb_options(setup.shape, setup.material, true))),
      axis_(mirror_axis(setup.shape, setup.material)),
      floor_(impact_floor(lattice().geometry())) {
  for (const MotorRing& ring : lattice().geometry().motor_rings) {
    motor_hinges_.insert(motor_hinges_.end(), ring.hinges.begin(), ring.hinges.end());
  }
  const Lattice& l = lattice();
  std::vector<double> start(l.state_size());
  LatticeModel::initial_state(start);
  discs_ = VertexDiscs(l, start, l.state_size(), setup.discs.inertia,
                       lattice_arms(l.geometry(), setup.discs.checked_arm("wall_impact")));
  if (discs_.count() > 0) {
    pattern_ = extend_pattern(l.sparsity(), state_size(), discs_.pattern_entries(l));
  }
}

void WallImpact::initial_state(std::span<double> y) const {
  LatticeModel::initial_state(y.first(lattice().state_size()));
  discs_.start(y, 0.0);
}

void WallImpact::add_contacts(std::span<const double> y, std::span<double> dydt,
                              JacobianSink* sink) const {
  const Lattice& l = lattice();
  const std::size_t P = l.coordinates();
  const auto vertices = static_cast<int>(l.geometry().vertices.size());
  const Body& body = l.environment().bodies[0];
  const DiscState d = disc_state(l, y);
  const Eigen::Vector2d X(d.X, d.Y);
  const auto B = static_cast<std::size_t>(l.body_coordinate(0));
  thread_local std::vector<double> rim_torque;  // the calling thread's, reused
  rim_torque.assign(static_cast<std::size_t>(vertices), 0.0);
  ContactResponse response;
  for (int v = 0; v < vertices; ++v) {
    const Eigen::Vector2d r = l.position(v, y);
    const double radius = l.geometry().vertices[v].radius, spin = y[discs_.spin(v)];
    const RimContact floor = rim_contact(setup_.contact, wall_geometry(floor_, r, radius), r,
                                         l.velocity(v, y), radius, true, spin, sink != nullptr);
    if (floor.touching && sink) discs_.add_rim_jacobian(l, v, floor.jacobian, *sink);
    if (floor.touching && !sink) {
      const double inverse_mass = 1.0 / l.geometry().vertices[v].mass;
      for (int axis = 0; axis < 2; ++axis) {
        const int c = l.coordinate(v, axis);
        if (c >= 0) dydt[P + static_cast<std::size_t>(c)] += inverse_mass * floor.force[axis];
      }
      rim_torque[static_cast<std::size_t>(v)] += floor.torque;
    }
    if ((r - X).norm() > body.radius + radius) continue;  // the disc projectile's reach
    ContactMotion motion;
    motion.r = r;
    motion.v = l.velocity(v, y);
    motion.X = X;
    motion.V = Eigen::Vector2d(d.VX, d.VY);
    motion.spin = d.spin;
    motion.disc_radius = radius;
    motion.disc_spin = spin;
    contact_response(setup_.contact, body_geometry(body, r, radius, X, d.phi), motion,
                     sink != nullptr, response);
    if (!response.touching) continue;
    if (sink) {
      discs_.add_body_jacobian(l, v, 0, response, *sink);
      continue;
    }
    const double inverse_mass = 1.0 / l.geometry().vertices[v].mass;
    for (int axis = 0; axis < 2; ++axis) {
      const int c = l.coordinate(v, axis);
      if (c >= 0) dydt[P + static_cast<std::size_t>(c)] += inverse_mass * response.force[axis];
      dydt[P + B + static_cast<std::size_t>(axis)] += response.force[2 + axis] / body.mass;
    }
    dydt[P + B + 2] += response.force[4] / body.inertia;
    rim_torque[static_cast<std::size_t>(v)] += response.disc_torque;
  }
  if (sink) {
    discs_.add_jacobian(l, y, *sink);
  } else {
    discs_.add_rhs(l, y, dydt, rim_torque);
  }
}

void WallImpact::rhs(double t, std::span<const double> y, std::span<double> dydt) const {
  if (discs_.count() == 0) return LatticeModel::rhs(t, y, dydt);
  const std::size_t n = lattice().state_size();
  lattice().rhs(y.first(n), dydt.first(n));
  add_contacts(y, dydt, nullptr);
}

void WallImpact::dense_jacobian(double t, std::span<const double> y,
                                Eigen::Ref<Eigen::MatrixXd> jac) const {
  if (discs_.count() == 0) return LatticeModel::dense_jacobian(t, y, jac);
  fill_dense(lattice(), y, jac, [&](JacobianSink& sink) { add_contacts(y, {}, &sink); });
}

std::optional<SparsityPattern> WallImpact::sparsity() const {
  if (discs_.count() == 0) return LatticeModel::sparsity();
  return pattern_.pattern;
}

void WallImpact::sparse_jacobian(double t, std::span<const double> y,
                                 std::span<double> values) const {
  if (discs_.count() == 0) return LatticeModel::sparse_jacobian(t, y, values);
  pattern_.fill(lattice(), y, values, [&](JacobianSink& sink) { add_contacts(y, {}, &sink); });
}

double WallImpact::start_height() const { return lattice().environment().bodies[0].y; }

void WallImpact::series(double, std::span<const double> y, std::span<double> values) const {
  if (setup_.shape.rows != kRegisteredShape.rows ||
      setup_.shape.columns != kRegisteredShape.columns) {
    throw ModelError("wall_impact: recorded series have the widths of the " +
                     std::to_string(kRegisteredShape.rows) + " x " +
                     std::to_string(kRegisteredShape.columns) +
                     " wall; record no series for a wall of another shape");
  }
  std::vector<double> u;
  kinematics_.displacements(lattice(), y, u);
  const std::size_t nh = kinematics_.hexagons(), nc = kinematics_.column_x().size();
  kinematics_.hexagon_u_y(u, values.subspan(0, nh));
  kinematics_.column_u_y(u, values.subspan(nh, nc));
  const Strain s = kinematics_.mean_strain(u);
  values[nh + nc] = s.xy;
  values[nh + nc + 1] = 0.5 * (s.yy - s.xx);
  const DiscState d = disc_state(lattice(), y);
  const double disc[] = {d.X, d.Y, d.phi, d.VX, d.VY, d.spin};
  std::copy(std::begin(disc), std::end(disc),
            values.begin() + static_cast<std::ptrdiff_t>(nh + nc + 2));
}

std::unique_ptr<Observer> WallImpact::observer() const {
  return std::make_unique<ImpactObserver>(*this, motor_hinges_);
}

ModelInfo wall_impact_info() {
  const WallImpactSetup s;
  ModelInfo info;
  info.name = "wall_impact";
  info.summary =
      "a passive 8.2 kg disc against the odd wall (Fig. 4): outgoing angle alpha, spin, centre "
      "of vibration ell (Eq. (M64)), S1-S2 loop; series of Fig. 4b-d "
      "(docs/physics/odd-wall.md#impact)";
  info.parameters = parameter_table().specs();
  info.observables = observable_table().specs();
  const HoneycombOptions registered = honeycomb_options(kRegisteredShape, s.material, true);
  const HexagonKinematics kinematics(honeycomb(registered), honeycomb_cells(registered));
  info.series = {
      {"hexagon_u_y",
       "m",
       "u_y of each hexagon, bottom row first, left to right (Fig. 4b)",
       kinematics.hexagons(),
       {},
       "u_y of each hexagon"},
      {"column_u_y",
       "m",
       "u_y averaged over each column of hexagon centres, left to right "
       "(Fig. 4c)",
       kinematics.column_x().size(),
       {},
       "u_y of each column of hexagons"},
      {"shear",
       "1",
       "mean shear strains (S1, S2) = (u_xy, (u_yy - u_xx)/2) (Fig. 4d)",
       2,
       {"S1", "S2"},
       "mean shear strains (S1, S2)"},
      {"projectile",
       "m, rad, m/s, rad/s",
       "disc (X, Y, phi, V_x, V_y, Omega)",
       6,
       {"X", "Y", "phi", "V_x", "V_y", "Omega"}},
  };
  info.stiff = true;  // stiff bars and contacts
  info.integrator.method = Method::cvode_bdf;
  // rtol 1e-9: alpha, spin, ell of kappa_a and -kappa_a mirror each other to < 1e-7 relative
  // down to |kappa_a| = 2.2e-3, where alpha is 3.6e-3 rad (rtol 1e-8: 7.5e-7 there).
  // t_end: the disc leaves the wall after about 1.25 s; the 2 s window then ends the run.
  info.integrator.rtol = 1e-9;
  info.integrator.atol = 1e-11;
  info.integrator.t_end = 4.0;
  info.integrator.sample_dt = 2e-3;
  info.integrator.record_dt = 5e-3;
  info.create = [](const ParameterValues& values) -> std::unique_ptr<Model> {
    return std::make_unique<WallImpact>(parameter_table().read(values));
  };
  return info;
}

}  // namespace oddsweep::studies
