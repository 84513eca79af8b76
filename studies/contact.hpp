// The environment of a vertex lattice: rigid walls, rigid bodies (projectiles), gravity, and
// the contact law between a vertex disc and either obstacle.
//
// Geometry of a contact. A vertex is a disc of radius r_v centred at r. Each obstacle gives a
// signed gap s (distance between surfaces, negative when they overlap) and the unit normal n
// pointing from the obstacle towards the vertex (n = d s / d r):
//   wall (point p, inward normal n):      s = n.(r - p) - r_v
//   disc body (centre X, radius R):       s = |r - X| - R - r_v,        n = (r - X)/|r - X|
//   convex polygon body (corners P_k = X + R(phi) p_k): s = signed distance from r to the
//       polygon minus r_v; the nearest feature is an edge (n = R(phi) n_k, the edge normal)
//       or a corner (n = (r - P_k)/|r - P_k|). For a centre r inside the polygon the edge of
//       largest signed distance is used. The gap is C1 in r outside the polygon.
//
// Contact law (penetration delta = -s, penetration rate delta' = -n.v_rel):
//   F_n = k_c f(delta) + c_c f'(delta) delta'          normal force, along +n on the vertex
//   f(delta) = 0 (delta <= 0), eps F(delta/eps) (0 < delta < eps), delta - eps/2 (delta >= eps)
//   F(u) = 5/2 u^4 - 3 u^5 + u^6,   so f'(delta) = S(delta/eps),
//   S(u) = 10 u^3 - 15 u^4 + 6 u^5  (the smoothstep whose first 2 derivatives vanish at
//                                     u = 0 and u = 1)
// a linear spring and dashpot whose onset is smoothed over the length eps: the elastic force
// is C3 in the position, the dashpot's C2, so there is no force jump for a vertex arriving at
// speed and the Jacobian is continuous too. The normal force only pushes: with the elastic part
// E = k_c f(delta) and the dashpot's D = c_c f'(delta) delta',
//   N = E sigma(1 + D/E),   sigma(u) = R(u + 1/2),  R(x) = F(x) on (0, 1), x - 1/2 beyond, 0 below,
// so N = E + D wherever the dashpot removes less than half the elastic force (sigma(u) = u for
// u >= 1/2), N = 0 where it would remove more than 3/2 of it, and N >= 0, C1 in (delta,
// delta') in between; at lift-off (E -> 0 while opening) N vanishes with E instead of pulling.
// N - E has the sign of delta', so the normal force still only dissipates. The smoothness is
// for the integrator: with the former quadratic onset (f C1, f'' jumping at 0 and eps) BDF
// failed its error test at every touch; this onset takes 7-25% fewer steps and is nearer the
// hard limit eps -> 0 (bench/README.md#contact-onset). For eps much smaller than the
// penetration, the restitution lies just above that of the spring-dashpot clamped at N = 0
// (the contact ends where k_c delta + c_c delta' = 0; docs/physics/lattice.md#contacts), and
// above the bare spring-dashpot's e = exp(-pi zeta / sqrt(1 - zeta^2)), zeta =
// c_c / (2 sqrt(k_c m)), which counts the pull at the end of a contact.
//   F_t = -mu N tanh(v_t / v_s)                          regularised Coulomb friction
// along the tangent t = z x n, with v_t the slip velocity of the contact point. Friction
// always dissipates: F_t v_t <= 0.
//
// Vertex discs. A vertex that is a disc of radius r_d spinning at omega touches the obstacle
// at its rim, c = r - r_d n, whose velocity is v + omega z x (c - r) = v - r_d omega t, over
// the body point under it, moving at V + Omega z x (c - X) = V + Omega z x (r - X) - r_d
// Omega t: the slip is v_t = t.v_rel - r_d (omega - Omega) (v_rel below, taken at r; the
// normal rate n.v_rel is the same at c and at r), and friction, acting at c, puts the torque
// (c - r) x F = r_d F_t on the disc and the reaction's torque -(c - X) x F = -(r - X) x F -
// r_d F_t on the body. The contact's power, F.v + r_d F_t omega - F.V - torque Omega =
// -(N - k_c f) delta' - F_t v_t <= 0, and the total angular momentum, the discs' spin
// included, is conserved. A point vertex has r_d = 0; a fixed obstacle (wall, profile) has
// V = 0, Omega = 0.
//
// Relative velocity and the reaction on a body. The reaction -F on a body acts along a line
// through the vertex centre r, so the torque about the body's centre of mass X is
// -(r - X) x F, and v_rel = v - V - Omega z x (r - X) is the velocity of r relative to the
// body point under it. With these two choices the contact conserves the total linear and
// angular momentum of lattice + body exactly, its elastic part is the gradient of the energy
// k_c U(delta) (U' = f), and its power is -(N - k_c f) delta' - F_t v_t <= 0. The lattice's
// vertices carry no spin of their own (point vertices on hinges, r_d = 0); a model with vertex
// discs (disc.hpp: climbing_wheel, ring_impact, wall_impact) passes their radius and spin, and
// the reaction's lever and the slip are then taken at the rim point c (above).
//
// Walls are fixed in space, so wall forces are external: they change the lattice momentum.
// Bodies do not touch walls or each other.
#pragma once

#include "declare.hpp"

#include <Eigen/Dense>

#include <string>
#include <vector>

namespace oddsweep::studies {

/// A half-plane obstacle: vertices stay on the side the normal points to.
struct Wall {
  double x = 0.0, y = 0.0;    ///< a point of the wall surface, m
  double nx = 0.0, ny = 1.0;  ///< normal into the free side (normalised by the model)
};

enum class BodyShape { disc, polygon };

/// A rigid projectile moving in the plane: 3 degrees of freedom (X, Y, phi).
struct Body {
  BodyShape shape = BodyShape::disc;
  double radius = 0.0;  ///< disc radius, m
  /// Polygon corners in the body frame relative to the centre of mass, counter-clockwise,
  /// convex: x0, y0, x1, y1, ... (m).
  std::vector<double> corners;
  double mass = 0.0;          ///< kg
  double inertia = 0.0;       ///< moment of inertia about the centre of mass, kg m^2
  double x = 0.0, y = 0.0;    ///< initial centre of mass, m
  double angle = 0.0;         ///< initial orientation phi, rad
  double vx = 0.0, vy = 0.0;  ///< initial velocity, m/s
  double spin = 0.0;          ///< initial angular velocity Omega, rad/s
};

/// Parameters of the vertex-obstacle contact law (file comment).
struct ContactLaw {
  double stiffness = 0.0;       ///< k_c, N/m
  double damping = 0.0;         ///< c_c, N s/m
  double smoothing = 1e-4;      ///< eps, m: length over which the contact force switches on
  double friction = 0.0;        ///< mu, 1
  double slip_velocity = 1e-3;  ///< v_s, m/s: slip speed at which friction reaches tanh(1) mu N
};

/// What a model says of its contacts beyond the law's meaning of each parameter: the
/// obstacle, the reason for its default. An empty note adds nothing; the initialisers let a
/// model name only the notes it has (`{.friction = "..."}`).
struct ContactNotes {
  std::string stiffness{}, damping{}, smoothing{}, friction{}, slip_velocity{};
};

/// The contact law's parameters, each bound to its ContactLaw member, at the model's
/// `defaults`: contact_stiffness, contact_damping, contact_smoothing, friction and
/// slip_velocity, in this order, with the units, the bounds (those validate() and tanh(v_t/v_s)
/// need) and the law's meaning declared here once, each doc followed by the model's note.
/// A model includes it: `.include(contact_law_table(defaults, notes), &P::contact)`.
ParameterTable<ContactLaw> contact_law_table(const ContactLaw& defaults, const ContactNotes& notes);

struct Environment {
  std::vector<Wall> walls;
  std::vector<Body> bodies;
  ContactLaw contact;
  double gravity_x = 0.0, gravity_y = 0.0;  ///< uniform acceleration of gravity, m/s^2
};

/// Throws ModelError for an unusable environment (zero wall normal, non-positive body mass or
/// inertia, a disc of non-positive radius, a polygon that is not convex and counter-clockwise,
/// negative contact parameters, eps <= 0, friction without a positive slip velocity).
void validate(const Environment& environment);

/// Local position coordinates of a contact: z = (r_x, r_y, X, Y, phi) (vertex, then body; a
/// wall contact uses only r). Velocities are ordered the same way.
inline constexpr int kContactCoordinates = 5;

/// Gap, normal and their derivatives with respect to z.
struct ContactGeometry {
  double gap = 0.0;
  Eigen::Vector2d normal = Eigen::Vector2d::Zero();
  Eigen::Matrix<double, 1, kContactCoordinates> dgap;
  Eigen::Matrix<double, 2, kContactCoordinates> dnormal;
};

ContactGeometry wall_geometry(const Wall& wall, const Eigen::Vector2d& r, double vertex_radius);
/// Body at centre X and orientation phi.
ContactGeometry body_geometry(const Body& body, const Eigen::Vector2d& r, double vertex_radius,
                              const Eigen::Vector2d& X, double phi);

/// A fixed profile given as a polyline p_0, p_1, ..., p_{n-1} (x, y pairs, n >= 2 distinct
/// points): the obstacle lies on the right of its direction, so a profile listed left to right
/// holds vertices above it. The nearest feature of the polyline to the vertex centre r sets
/// the geometry: a segment's interior acts as a wall (n its left normal, s = n.(r - p_k) -
/// r_v), a point as a rounded point of radius 0 (n = (r - p)/|r - p|), so the gap is C1
/// across a convex corner. At a concave corner the nearest segment switches on the bisector,
/// where the normal turns by the corner's angle: small for a finely sampled smooth profile.
/// Body columns of the derivatives are zero (the profile does not move).
ContactGeometry profile_geometry(const std::vector<Eigen::Vector2d>& points,
                                 const Eigen::Vector2d& r, double vertex_radius);

/// The velocities of a contact's coordinates (a wall has X = V = 0, Omega = 0).
struct ContactMotion {
  Eigen::Vector2d r, v;      ///< vertex centre and velocity
  Eigen::Vector2d X, V;      ///< body centre of mass and velocity
  double spin = 0.0;         ///< body angular velocity Omega
  double disc_radius = 0.0;  ///< r_d, m: the vertex disc's rim (0: a point vertex)
  double disc_spin = 0.0;    ///< omega, rad/s: the vertex disc's angular velocity
};

/// Generalised forces on z (vertex F_x, F_y; body F_X, F_Y, torque) and their derivatives:
/// columns 0..4 with respect to z, 5..9 with respect to its velocities.
struct ContactResponse {
  bool touching = false;
  Eigen::Matrix<double, kContactCoordinates, 1> force;
  Eigen::Matrix<double, kContactCoordinates, 2 * kContactCoordinates> jacobian;
  /// The torque r_d F_t on the vertex disc, N m, its derivatives with respect to (z, z'), and
  /// those of `force` and of the torque with respect to the disc's spin (file comment).
  double disc_torque = 0.0;
  Eigen::Matrix<double, 1, 2 * kContactCoordinates> disc_torque_jacobian;
  Eigen::Matrix<double, kContactCoordinates, 1> force_by_spin;
  double disc_torque_by_spin = 0.0;
};

/// Evaluates the contact law; the Jacobian only when `with_jacobian`.
void contact_response(const ContactLaw& law, const ContactGeometry& geometry,
                      const ContactMotion& motion, bool with_jacobian, ContactResponse& out);

/// Elastic part k_c f(-gap) of the normal force of one contact, N.
double contact_load(const ContactLaw& law, double gap);

/// Elastic energy k_c U(-gap) stored in one contact, J.
double contact_energy(const ContactLaw& law, double gap);

}  // namespace oddsweep::studies
