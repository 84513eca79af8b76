// Vertex-obstacle contacts (equations in contact.hpp).
//
// Derivatives. With J the rotation by +90 degrees (J a = z x a) and P = I - n n^T:
//   wall:           ds/dr = n^T, dn = 0
//   rounded point of radius R at body point p (disc: p = 0; polygon corner: R = 0),
//   C = X + R(phi) p, d = r - C, L = |d|:
//                   ds/dz = n^T [I, -I, -J (C - X)],   dn/dz = (P / L) [I, -I, -J (C - X)]
//   polygon edge (body normal n_k, offset h_k = n_k . p_k), n = R(phi) n_k,
//   s = n.(r - X) - h_k - r_v:
//                   ds/dz = [n^T, -n^T, (J n).(r - X)],  dn/dz = [0, 0, J n]
// The response differentiates F = F_n n - F_t t through delta, delta', t = J n and
// v_t = t.v_rel by the chain rule; every factor is a fixed-size Eigen product.
#include "contact.hpp"

#include "error.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

namespace oddsweep::studies {

namespace {

using Vec2 = Eigen::Vector2d;
using Mat2 = Eigen::Matrix2d;
using Row5 = Eigen::Matrix<double, 1, kContactCoordinates>;
using Row10 = Eigen::Matrix<double, 1, 2 * kContactCoordinates>;
using Mat2x10 = Eigen::Matrix<double, 2, 2 * kContactCoordinates>;

Mat2 quarter_turn() {
  Mat2 j;
  j << 0.0, -1.0, 1.0, 0.0;
  return j;
}

Mat2 rotation(double phi) {
  Mat2 r;
  r << std::cos(phi), -std::sin(phi), std::sin(phi), std::cos(phi);
  return r;
}

/// Disc of radius `rounding` centred at the body point `offset` (body frame).
ContactGeometry rounded_point(const Vec2& r, double vertex_radius, const Vec2& X, double phi,
                              const Vec2& offset, double rounding) {
  const Vec2 lever = rotation(phi) * offset;  // C - X
  const Vec2 d = r - X - lever;
  const double length = d.norm();
  ContactGeometry g;
  g.gap = length - rounding - vertex_radius;
  g.normal = d / length;
  Eigen::Matrix<double, 2, kContactCoordinates> dd;  // d d / d z
  dd << Mat2::Identity(), -Mat2::Identity(), -(quarter_turn() * lever);
  g.dgap = g.normal.transpose() * dd;
  g.dnormal = (Mat2::Identity() - g.normal * g.normal.transpose()) / length * dd;
  return g;
}

ContactGeometry polygon_edge(const Vec2& r, double vertex_radius, const Vec2& X, double phi,
                             const Vec2& body_normal, double offset) {
  ContactGeometry g;
  g.normal = rotation(phi) * body_normal;
  const Vec2 turned = quarter_turn() * g.normal;
  g.gap = g.normal.dot(r - X) - offset - vertex_radius;
  g.dgap << g.normal.transpose(), -g.normal.transpose(), turned.dot(r - X);
  g.dnormal.setZero();
  g.dnormal.col(4) = turned;
  return g;
}

Vec2 corner(const Body& body, std::size_t k) {
  const std::size_t n = body.corners.size() / 2;
  return {body.corners[2 * (k % n)], body.corners[2 * (k % n) + 1]};
}

Vec2 outward_normal(const Vec2& from, const Vec2& to) {
  const Vec2 e = to - from;
  return Vec2(e.y(), -e.x()) / e.norm();
}

/// The smoothed onset f(delta) of the contact force and its first two derivatives: f' is the
/// smoothstep S(u) = 10 u^3 - 15 u^4 + 6 u^5 of u = delta / eps, whose first two derivatives
/// vanish at u = 0 and u = 1 (contact.hpp).
struct Ramp {
  double f = 0.0, df = 0.0, ddf = 0.0;
  Ramp(double delta, double eps) {
    if (delta >= eps) {
      f = delta - 0.5 * eps;
      df = 1.0;
    } else if (delta > 0.0) {
      const double u = delta / eps, u2 = u * u, w = 1.0 - u;
      f = eps * u2 * u2 * (2.5 + u * (u - 3.0));
      df = u2 * u * (10.0 + u * (6.0 * u - 15.0));
      ddf = 30.0 * u2 * w * w / eps;
    }
  }
};

/// The non-negative normal force N = E sigma(1 + D/E) of the elastic part E = k_c f(delta) > 0
/// and the dashpot's D = c_c f'(delta) delta' (contact.hpp), with its two partial
/// derivatives: sigma(u) = R(u + 1/2), R the onset ramp at unit length, is u for u >= 1/2 (the
/// dashpot unchanged while it removes less than half the elastic force) and 0 for u <= -1/2.
/// The branches compare D with E, so no ratio overflows as E -> 0 at lift-off.
struct NormalForce {
  double value = 0.0, d_elastic = 0.0, d_dashpot = 0.0;
  NormalForce(double elastic, double dashpot) {
    if (dashpot >= -0.5 * elastic) {
      value = elastic + dashpot;
      d_elastic = d_dashpot = 1.0;
    } else if (dashpot > -1.5 * elastic) {
      const double u = 1.0 + dashpot / elastic;
      const Ramp sigma(u + 0.5, 1.0);
      value = elastic * sigma.f;
      d_elastic = sigma.f - sigma.df * (u - 1.0);
      d_dashpot = sigma.df;
    }
  }
};

/// The law's meaning of a parameter, then the model's note on it.
std::string with_note(std::string meaning, const std::string& note) {
  return note.empty() ? meaning : meaning + "; " + note;
}

}  // namespace

ParameterTable<ContactLaw> contact_law_table(const ContactLaw& defaults,
                                             const ContactNotes& notes) {
  using P = ContactLaw;
  return ParameterTable<P>()
      .add(&P::stiffness, "contact_stiffness", defaults.stiffness, "N/m", non_negative,
           with_note("k_c: normal contact stiffness per vertex", notes.stiffness),
           "contact stiffness k_c")
      .add(&P::damping, "contact_damping", defaults.damping, "N s/m", non_negative,
           with_note("c_c: normal contact damping per vertex", notes.damping),
           "contact damping c_c")
      .add(&P::smoothing, "contact_smoothing", defaults.smoothing, "m", positive,
           with_note("eps: penetration over which the contact force switches on", notes.smoothing),
           "contact smoothing eps")
      .add(&P::friction, "friction", defaults.friction, "1", non_negative,
           with_note("mu: Coulomb friction coefficient", notes.friction), "friction coefficient mu")
      .add(&P::slip_velocity, "slip_velocity", defaults.slip_velocity, "m/s", positive,
           with_note("v_s: slip speed of the tanh-regularised friction (tanh(1) mu N at v_s)",
                     notes.slip_velocity),
           "friction slip speed v_s");
}

void validate(const Environment& env) {
  for (std::size_t w = 0; w < env.walls.size(); ++w) {
    const Wall& wall = env.walls[w];
    if (!(std::hypot(wall.nx, wall.ny) > 0.0) || !std::isfinite(wall.x) || !std::isfinite(wall.y)) {
      throw ModelError("environment: wall " + std::to_string(w) +
                       " needs a finite point and a non-zero normal");
    }
  }
  for (std::size_t b = 0; b < env.bodies.size(); ++b) {
    const Body& body = env.bodies[b];
    const std::string name = "environment: body " + std::to_string(b);
    if (!(body.mass > 0.0) || !(body.inertia > 0.0)) {
      throw ModelError(name + " needs a positive mass and moment of inertia");
    }
    if (body.shape == BodyShape::disc && !(body.radius > 0.0)) {
      throw ModelError(name + " is a disc of non-positive radius");
    }
    if (body.shape == BodyShape::polygon) {
      const std::size_t n = body.corners.size() / 2;
      if (body.corners.size() % 2 != 0 || n < 3) {
        throw ModelError(name + " is a polygon with fewer than 3 corners (give x, y pairs)");
      }
      for (std::size_t k = 0; k < n; ++k) {
        const Vec2 e1 = corner(body, k + 1) - corner(body, k);
        const Vec2 e2 = corner(body, k + 2) - corner(body, k + 1);
        if (!(e1.x() * e2.y() - e1.y() * e2.x() > 0.0)) {
          throw ModelError(name + " is not a convex polygon listed counter-clockwise (corner " +
                           std::to_string((k + 1) % n) + ")");
        }
      }
    }
  }
  const ContactLaw& c = env.contact;
  if (!(c.stiffness >= 0.0) || !(c.damping >= 0.0) || !(c.friction >= 0.0)) {
    throw ModelError("environment: contact stiffness, damping and friction must be >= 0");
  }
  if (!(c.smoothing > 0.0)) {
    throw ModelError("environment: contact smoothing length must be positive");
  }
  if (c.friction > 0.0 && !(c.slip_velocity > 0.0)) {
    throw ModelError("environment: friction needs a positive slip velocity");
  }
}

ContactGeometry wall_geometry(const Wall& wall, const Vec2& r, double vertex_radius) {
  ContactGeometry g;
  g.normal = Vec2(wall.nx, wall.ny).normalized();
  g.gap = g.normal.dot(r - Vec2(wall.x, wall.y)) - vertex_radius;
  g.dgap.setZero();
  g.dgap.head<2>() = g.normal.transpose();
  g.dnormal.setZero();
  return g;
}

ContactGeometry body_geometry(const Body& body, const Vec2& r, double vertex_radius, const Vec2& X,
                              double phi) {
  if (body.shape == BodyShape::disc) {
    return rounded_point(r, vertex_radius, X, phi, Vec2::Zero(), body.radius);
  }
  const std::size_t n = body.corners.size() / 2;
  const Vec2 rho = rotation(-phi) * (r - X);  // vertex centre in the body frame
  double deepest = -std::numeric_limits<double>::infinity();
  std::size_t deepest_edge = 0;
  double nearest = std::numeric_limits<double>::infinity();
  std::size_t nearest_edge = 0;
  double nearest_t = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    const Vec2 p = corner(body, k), e = corner(body, k + 1) - p;
    const double signed_distance = outward_normal(p, p + e).dot(rho - p);
    if (signed_distance > deepest) {
      deepest = signed_distance;
      deepest_edge = k;
    }
    const double t = std::clamp((rho - p).dot(e) / e.squaredNorm(), 0.0, 1.0);
    const double distance = (rho - p - t * e).norm();
    if (distance < nearest) {
      nearest = distance;
      nearest_edge = k;
      nearest_t = t;
    }
  }
  std::size_t edge = nearest_edge;
  if (deepest <= 0.0) {
    edge = deepest_edge;  // centre inside: push out through the closest face
  } else if (nearest_t <= 0.0 || nearest_t >= 1.0) {
    const Vec2 tip = corner(body, nearest_t <= 0.0 ? edge : edge + 1);
    return rounded_point(r, vertex_radius, X, phi, tip, 0.0);
  }
  const Vec2 p = corner(body, edge);
  const Vec2 normal = outward_normal(p, corner(body, edge + 1));
  return polygon_edge(r, vertex_radius, X, phi, normal, normal.dot(p));
}

ContactGeometry profile_geometry(const std::vector<Vec2>& points, const Vec2& r,
                                 double vertex_radius) {
  if (points.size() < 2) throw ModelError("profile: a polyline needs at least 2 points");
  double nearest = std::numeric_limits<double>::infinity();
  std::size_t segment = 0;
  double nearest_t = 0.0;
  for (std::size_t k = 0; k + 1 < points.size(); ++k) {
    const Vec2 e = points[k + 1] - points[k];
    const double t = std::clamp((r - points[k]).dot(e) / e.squaredNorm(), 0.0, 1.0);
    const double distance = (r - points[k] - t * e).squaredNorm();
    if (distance < nearest) {
      nearest = distance;
      segment = k;
      nearest_t = t;
    }
  }
  if (nearest_t <= 0.0 || nearest_t >= 1.0) {
    const Vec2& tip = points[nearest_t <= 0.0 ? segment : segment + 1];
    ContactGeometry g = rounded_point(r, vertex_radius, Vec2::Zero(), 0.0, tip, 0.0);
    g.dgap.tail<3>().setZero();
    g.dnormal.rightCols<3>().setZero();
    return g;
  }
  const Vec2 e = (points[segment + 1] - points[segment]).normalized();
  return wall_geometry({points[segment].x(), points[segment].y(), -e.y(), e.x()}, r, vertex_radius);
}

void contact_response(const ContactLaw& law, const ContactGeometry& geometry,
                      const ContactMotion& m, bool with_jacobian, ContactResponse& out) {
  const double delta = -geometry.gap;
  out.touching = delta > 0.0;
  out.disc_torque = 0.0;
  if (!out.touching) {
    out.force.setZero();
    if (with_jacobian) {
      out.jacobian.setZero();
      out.disc_torque_jacobian.setZero();
      out.force_by_spin.setZero();
      out.disc_torque_by_spin = 0.0;
    }
    return;
  }
  const Ramp ramp(delta, law.smoothing);
  const Mat2 J = quarter_turn();
  const Vec2 lever = m.r - m.X;
  const Vec2 v_rel = m.v - m.V - m.spin * (J * lever);
  const Vec2& n = geometry.normal;
  const Vec2 t = J * n;
  const double rate = -n.dot(v_rel);
  // the rim point c = r - r_d n slips at t.v_rel - r_d (omega - Omega) (contact.hpp)
  const double slip = t.dot(v_rel) - m.disc_radius * (m.disc_spin - m.spin);
  const double elastic = law.stiffness * ramp.f;
  const NormalForce normal(elastic, law.damping * ramp.df * rate);
  const double normal_force = normal.value;
  const double slide = law.friction > 0.0 ? std::tanh(slip / law.slip_velocity) : 0.0;
  const double friction_force = law.friction * normal_force * slide;
  const Vec2 F = normal_force * n - friction_force * t;
  // -(c - X) x F, c - X = lever - r_d n, n x F = -F_t
  const double torque = -(lever.x() * F.y() - lever.y() * F.x()) - m.disc_radius * friction_force;
  out.force << F, -F, torque;
  out.disc_torque = m.disc_radius * friction_force;
  if (!with_jacobian) return;

  // Derivatives of the intermediate quantities with respect to (z, z').
  Mat2x10 dv_rel = Mat2x10::Zero();
  dv_rel.block<2, 2>(0, 0) = -m.spin * J;
  dv_rel.block<2, 2>(0, 2) = m.spin * J;
  dv_rel.block<2, 2>(0, 5) = Mat2::Identity();
  dv_rel.block<2, 2>(0, 7) = -Mat2::Identity();
  dv_rel.col(9) = -(J * lever);
  Row10 d_delta = Row10::Zero();
  d_delta.head<kContactCoordinates>() = -geometry.dgap;
  Mat2x10 dn = Mat2x10::Zero();
  dn.leftCols<kContactCoordinates>() = geometry.dnormal;
  const Mat2x10 dt = J * dn;
  const Row10 d_rate = -(v_rel.transpose() * dn + n.transpose() * dv_rel);
  Row10 d_slip = v_rel.transpose() * dt + t.transpose() * dv_rel;
  d_slip(9) += m.disc_radius;
  const Row10 d_normal =
      normal.d_elastic * law.stiffness * ramp.df * d_delta +
      normal.d_dashpot * law.damping * (ramp.ddf * rate * d_delta + ramp.df * d_rate);
  Row10 d_friction = Row10::Zero();
  if (law.friction > 0.0) {
    d_friction = law.friction * (slide * d_normal +
                                 normal_force * (1.0 - slide * slide) / law.slip_velocity * d_slip);
  }
  const Mat2x10 dF = n * d_normal + normal_force * dn - t * d_friction - friction_force * dt;
  Mat2x10 d_lever = Mat2x10::Zero();
  d_lever.block<2, 2>(0, 0) = Mat2::Identity();
  d_lever.block<2, 2>(0, 2) = -Mat2::Identity();
  out.jacobian.topRows<2>() = dF;
  out.jacobian.middleRows<2>(2) = -dF;
  out.jacobian.row(4) = -(lever.x() * dF.row(1) - lever.y() * dF.row(0) + F.y() * d_lever.row(0) -
                          F.x() * d_lever.row(1)) -
                        m.disc_radius * d_friction;
  // The disc's spin enters through the slip alone (d slip / d omega = -r_d), the body's
  // spin through the slip too (+r_d) and through v_rel.
  out.disc_torque_jacobian = m.disc_radius * d_friction;
  const double friction_by_spin =
      law.friction > 0.0
          ? -law.friction * normal_force * (1.0 - slide * slide) / law.slip_velocity * m.disc_radius
          : 0.0;
  const Vec2 F_by_spin = -friction_by_spin * t;
  out.force_by_spin << F_by_spin, -F_by_spin,
      -(lever.x() * F_by_spin.y() - lever.y() * F_by_spin.x()) - m.disc_radius * friction_by_spin;
  out.disc_torque_by_spin = m.disc_radius * friction_by_spin;
}

double contact_load(const ContactLaw& law, double gap) {
  return law.stiffness * Ramp(-gap, law.smoothing).f;
}

double contact_energy(const ContactLaw& law, double gap) {
  const double delta = -gap, eps = law.smoothing;
  if (delta <= 0.0) return 0.0;
  if (delta < eps) {  // eps^2 (u^5 / 2 - u^6 / 2 + u^7 / 7): eps^2 / 7 at u = 1
    const double u = delta / eps, u5 = u * u * u * u * u;
    return law.stiffness * eps * eps * u5 * (0.5 + u * (u / 7.0 - 0.5));
  }
  return law.stiffness * (0.5 * delta * delta - 0.5 * eps * delta + eps * eps / 7.0);
}

}  // namespace oddsweep::studies
