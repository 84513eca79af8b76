// Vertex discs (equations in disc.hpp).
#include "disc.hpp"

#include "error.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <iterator>
#include <string>
#include <utility>

namespace oddsweep::studies {

namespace {

using Vec2 = Eigen::Vector2d;
using Vec5 = Eigen::Matrix<double, 5, 1>;
using Mat5 = Eigen::Matrix<double, 5, 5>;

/// Hessian of the polar angle of d (its gradient is z x d / |d|^2), as in lattice.cpp.
Eigen::Matrix2d polar_hessian(const Vec2& d) {
  const double q = d.squaredNorm(), xy = 2.0 * d.x() * d.y(), yx = d.y() * d.y() - d.x() * d.x();
  Eigen::Matrix2d h;
  h << xy, yx, yx, -xy;
  return h / (q * q);
}

/// z x d / |d|^2: the gradient of the polar angle of d.
Vec2 polar_gradient(const Vec2& d) { return Vec2(-d.y(), d.x()) / d.squaredNorm(); }

}  // namespace

void PatternSink::add(std::size_t row, std::size_t col, double value) {
  const auto begin = pattern_.row_index.begin() + pattern_.col_start[col];
  const auto end = pattern_.row_index.begin() + pattern_.col_start[col + 1];
  const auto at = std::lower_bound(begin, end, static_cast<std::int64_t>(row));
  if (at == end || *at != static_cast<std::int64_t>(row)) {
    throw ModelError("a Jacobian entry outside the model's sparsity pattern");
  }
  values_[static_cast<std::size_t>(at - pattern_.row_index.begin())] += value;
}

void ExtendedPattern::spread_base(std::span<double> values) const {
  // base_slots increases and base_slots[k] >= k: moving from the last entry down never
  // overwrites a base value not yet moved.
  std::size_t next = values.size();
  for (std::size_t k = base_slots.size(); k-- > 0;) {
    const auto to = static_cast<std::size_t>(base_slots[k]);
    std::fill(values.begin() + static_cast<std::ptrdiff_t>(to) + 1,
              values.begin() + static_cast<std::ptrdiff_t>(next), 0.0);
    values[to] = values[k];
    next = to;
  }
  std::fill(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(next), 0.0);
}

ExtendedPattern extend_pattern(const SparsityPattern& base, std::size_t size,
                               std::vector<std::pair<std::size_t, std::size_t>> entries) {
  if (base.size > size) throw ModelError("extend_pattern: the base pattern is the larger");
  for (std::size_t c = 0; c < base.size; ++c) {
    for (auto k = base.col_start[c]; k < base.col_start[c + 1]; ++k) {
      entries.emplace_back(static_cast<std::size_t>(base.row_index[k]), c);
    }
  }
  for (const auto& [row, col] : entries) {
    if (row >= size || col >= size) throw ModelError("extend_pattern: an entry outside the matrix");
  }
  // column-major order, each entry once
  std::sort(entries.begin(), entries.end(), [](const auto& a, const auto& b) {
    return a.second != b.second ? a.second < b.second : a.first < b.first;
  });
  entries.erase(std::unique(entries.begin(), entries.end()), entries.end());
  ExtendedPattern out;
  out.pattern.size = size;
  out.pattern.col_start.assign(size + 1, 0);
  for (const auto& [row, col] : entries) {
    out.pattern.row_index.push_back(static_cast<std::int64_t>(row));
    ++out.pattern.col_start[col + 1];
  }
  for (std::size_t c = 0; c < size; ++c) out.pattern.col_start[c + 1] += out.pattern.col_start[c];
  const auto& rows = out.pattern.row_index;
  for (std::size_t c = 0; c < base.size; ++c) {
    for (auto k = base.col_start[c]; k < base.col_start[c + 1]; ++k) {
      const auto at =
          std::lower_bound(rows.begin() + out.pattern.col_start[c],
                           rows.begin() + out.pattern.col_start[c + 1], base.row_index[k]);
      out.base_slots.push_back(at - rows.begin());
    }
  }
  return out;
}

RimContact rim_contact(const ContactLaw& law, const ContactGeometry& g, const Vec2& r,
                       const Vec2& v, double radius, bool disc, double spin, bool with_jacobian) {
  ContactMotion motion;
  motion.r = r;
  motion.v = v;
  motion.X = motion.V = Vec2::Zero();
  if (disc) {
    motion.disc_radius = radius;
    motion.disc_spin = spin;
  }
  ContactResponse response;
  contact_response(law, g, motion, with_jacobian, response);
  RimContact c;
  c.touching = response.touching;
  if (!c.touching) return c;
  c.force = response.force.head<2>();
  c.torque = response.disc_torque;
  const Vec2 tangent(-g.normal.y(), g.normal.x());
  const double closing = -g.normal.dot(v);  // delta'
  c.normal_loss = (c.force.dot(g.normal) - contact_load(law, g.gap)) * closing;
  // The rim's slip: -F.t v_t = -F.t (t.v) - torque omega (contact.hpp).
  c.friction_loss = -c.force.dot(tangent) * tangent.dot(v) - c.torque * motion.disc_spin;
  c.energy = contact_energy(law, g.gap);
  if (with_jacobian) {
    c.jacobian.block<2, 2>(0, 0) = response.jacobian.block<2, 2>(0, 0);
    c.jacobian.block<2, 2>(0, 2) = response.jacobian.block<2, 2>(0, kContactCoordinates);
    c.jacobian.block<2, 1>(0, 4) = response.force_by_spin.head<2>();
    c.jacobian.block<1, 2>(2, 0) = response.disc_torque_jacobian.segment<2>(0);
    c.jacobian.block<1, 2>(2, 2) = response.disc_torque_jacobian.segment<2>(kContactCoordinates);
    c.jacobian(2, 4) = response.disc_torque_by_spin;
  }
  return c;
}

std::vector<int> ring_arms(int vertices, int arm) {
  if (arm < -1 || arm > 1) throw ModelError("vertex discs: the arm must be -1, 0 or 1");
  std::vector<int> ends(static_cast<std::size_t>(vertices), -1);
  if (arm == 0) return ends;
  for (int v = 0; v < vertices; ++v) ends[v] = (v + (arm > 0 ? 1 : vertices - 1)) % vertices;
  return ends;
}

std::vector<int> lattice_arms(const Geometry& geometry, int arm) {
  if (arm < -1 || arm > 1) throw ModelError("vertex discs: the arm must be -1, 0 or 1");
  const auto& vertices = geometry.vertices;
  std::vector<int> ends(vertices.size(), -1);
  if (arm == 0) return ends;
  std::vector<double> best(vertices.size(), 0.0);
  const auto consider = [&](int v, int end) {
    const Vec2 d(vertices[end].x - vertices[v].x, vertices[end].y - vertices[v].y);
    // a vertical arm (to rounding of the rest positions) is its own mirror image
    if (std::abs(d.x()) <= 1e-9 * d.norm()) return;
    const double phi = arm * std::atan2(-d.x(), d.y());  // +1: largest phi, -1: smallest
    if (ends[v] < 0 || phi > best[v]) {
      ends[v] = end;
      best[v] = phi;
    }
  };
  for (const Bond& b : geometry.bonds) {
    consider(b.i, b.j);
    consider(b.j, b.i);
  }
  for (const MotorRing& ring : geometry.motor_rings) {  // a motor's own hinge decides
    for (const int h : ring.hinges) {
      const Hinge& hinge = geometry.hinges[static_cast<std::size_t>(h)];
      ends[static_cast<std::size_t>(hinge.j)] = arm > 0 ? hinge.l : hinge.i;
    }
  }
  return ends;
}

int VertexDiscChoice::checked_arm(const std::string& model) const {
  if (!(inertia >= 0.0) || (arm != -1.0 && arm != 0.0 && arm != 1.0)) {
    throw ModelError(model + ": disc_inertia must be >= 0 and disc_arm -1, 0 or 1");
  }
  return static_cast<int>(arm);
}

ParameterTable<VertexDiscChoice> vertex_disc_table(double default_inertia,
                                                   const std::string& arm_doc) {
  using P = VertexDiscChoice;
  return ParameterTable<P>()
      .add(&P::inertia, "disc_inertia", default_inertia, "kg m^2", non_negative,
           "I_d: a vertex disc's moment of inertia about its axis (0: point vertices; the "
           "hardware's uniform cylinder m r_v^2 / 2 = 6.25e-5)",
           "disc moment of inertia")
      .add(&P::arm, "disc_arm", 1.0, "1", within(-1.0, 1.0),
           arm_doc + "; 0: on a bearing (must be -1, 0 or 1)", "arm the disc is fixed to");
}

VertexDiscs::VertexDiscs(const Lattice& lattice, std::span<const double> start, std::size_t first,
                         double inertia, int arm)
    : VertexDiscs(lattice, start, first, inertia,
                  ring_arms(static_cast<int>(lattice.geometry().vertices.size()), arm)) {}

VertexDiscs::VertexDiscs(const Lattice& lattice, std::span<const double> start, std::size_t first,
                         double inertia, std::vector<int> arm_ends)
    : first_(first), inertia_(inertia), arm_end_(std::move(arm_ends)) {
  const auto& geometry = lattice.geometry();
  const auto& vertices = geometry.vertices;
  if (!(inertia >= 0.0)) throw ModelError("vertex discs: the moment of inertia must be >= 0");
  if (arm_end_.size() != vertices.size()) {
    throw ModelError("vertex discs: one arm end per vertex");
  }
  for (std::size_t v = 0; v < vertices.size(); ++v) {
    const int end = arm_end_[v];
    const bool bonded = std::any_of(geometry.bonds.begin(), geometry.bonds.end(), [&](auto& b) {
      return (b.i == static_cast<int>(v) && b.j == end) ||
             (b.j == static_cast<int>(v) && b.i == end);
    });
    if (end != -1 && !bonded) {
      throw ModelError("vertex discs: vertex " + std::to_string(v) +
                       "'s disc is fixed to a vertex it has no bond to");
    }
  }
  if (inertia == 0.0) return;
  count_ = vertices.size();
  // The locks ring at the bonds' own frequency sqrt(k / m), critically damped (file comment).
  lock_stiffness_ = lattice.parameters().bond_stiffness * inertia / vertices.front().mass;
  lock_damping_ = 2.0 * std::sqrt(lock_stiffness_ * inertia);
  for (int v = 0; v < static_cast<int>(count_); ++v) {
    const int end = arm_end(v);
    const Vec2 d =
        end < 0 ? Vec2(1.0, 0.0) : Vec2(lattice.position(end, start) - lattice.position(v, start));
    arm_start_.push_back(std::atan2(d.y(), d.x()));
  }
}

int VertexDiscs::arm_end(int vertex) const {
  return count_ == 0 ? -1 : arm_end_[static_cast<std::size_t>(vertex)];
}

void VertexDiscs::start(std::span<double> y, double spin) const {
  for (int v = 0; v < static_cast<int>(count_); ++v) {
    y[angle(v)] = 0.0;
    y[this->spin(v)] = spin;
  }
}

DiscLock VertexDiscs::lock(const Lattice& l, int vertex, std::span<const double> y) const {
  DiscLock lock;
  const int end = arm_end(vertex);
  if (end < 0) return lock;
  const Vec2 d = l.position(end, y) - l.position(vertex, y);
  const double held = arm_start_[static_cast<std::size_t>(vertex)] + y[angle(vertex)];
  const Vec2 e(std::cos(held), std::sin(held));  // where the disc holds the arm
  lock.twist = std::atan2(cross(e, d), e.dot(d));
  lock.rate = polar_gradient(d).dot(l.velocity(end, y) - l.velocity(vertex, y)) - y[spin(vertex)];
  lock.torque = lock_stiffness_ * lock.twist + lock_damping_ * lock.rate;
  return lock;
}

double VertexDiscs::add_rhs(const Lattice& l, std::span<const double> y, std::span<double> dydt,
                            std::span<const double> rim_torque) const {
  const std::size_t P = l.coordinates();
  const auto push = [&](int v, const Vec2& force) {
    const double inverse_mass = 1.0 / l.geometry().vertices[v].mass;
    for (int axis = 0; axis < 2; ++axis) {
      const int c = l.coordinate(v, axis);
      if (c >= 0) dydt[P + static_cast<std::size_t>(c)] += inverse_mass * force[axis];
    }
  };
  double dissipated = 0.0;
  for (int v = 0; v < static_cast<int>(count_); ++v) {
    double torque = rim_torque[static_cast<std::size_t>(v)];
    const int end = arm_end(v);
    if (end >= 0) {  // T on the disc, -T on its arm: the couple -/+ T grad on its two ends
      const DiscLock k = lock(l, v, y);
      const Vec2 grad = polar_gradient(l.position(end, y) - l.position(v, y));
      push(end, -k.torque * grad);
      push(v, k.torque * grad);
      torque += k.torque;
      dissipated += lock_damping_ * k.rate * k.rate;
    }
    dydt[angle(v)] = y[spin(v)];
    dydt[spin(v)] = torque / inertia_;
  }
  return dissipated;
}

double VertexDiscs::kinetic(std::span<const double> y) const {
  double sum = 0.0;
  for (int v = 0; v < static_cast<int>(count_); ++v)
    sum += 0.5 * inertia_ * y[spin(v)] * y[spin(v)];
  return sum;
}

double VertexDiscs::lock_energy(const Lattice& l, std::span<const double> y) const {
  double sum = 0.0;
  for (int v = 0; v < static_cast<int>(count_); ++v) {
    const double twist = lock(l, v, y).twist;
    sum += 0.5 * lock_stiffness_ * twist * twist;
  }
  return sum;
}

void VertexDiscs::add_jacobian(const Lattice& l, std::span<const double> y,
                               JacobianSink& sink) const {
  const std::size_t P = l.coordinates();
  for (int v = 0; v < static_cast<int>(count_); ++v) {
    sink.add(angle(v), spin(v), 1.0);
    const int end = arm_end(v);
    if (end < 0) continue;
    // Q = -T B over z = (r_v, r_end, psi), B = d beta / d z = (-g, g, -1), with
    // dQ/dz = -B (k_r B + c_r Hb z')^T - T Hb and dQ/dz' = -c_r B B^T (file comment).
    const Vec2 d = l.position(end, y) - l.position(v, y);
    const Vec2 grad = polar_gradient(d);
    const Eigen::Matrix2d h = polar_hessian(d);
    Vec5 B;
    B << -grad, grad, -1.0;
    Mat5 Hb = Mat5::Zero();
    Hb.block<2, 2>(0, 0) = h;
    Hb.block<2, 2>(0, 2) = -h;
    Hb.block<2, 2>(2, 0) = -h;
    Hb.block<2, 2>(2, 2) = h;
    Vec5 zdot;
    zdot << l.velocity(v, y), l.velocity(end, y), y[spin(v)];
    const DiscLock k = lock(l, v, y);
    const Vec5 dT = lock_stiffness_ * B + lock_damping_ * (Hb * zdot);
    const Mat5 by_position = -B * dT.transpose() - k.torque * Hb;
    const Mat5 by_velocity = -lock_damping_ * B * B.transpose();
    std::array<int, 5> positions{};  // in q, -1 where fixed; the disc's angle last
    for (int axis = 0; axis < 2; ++axis) {
      positions[axis] = l.coordinate(v, axis);
      positions[2 + axis] = l.coordinate(end, axis);
    }
    for (int r = 0; r < 5; ++r) {
      if (r < 4 && positions[r] < 0) continue;
      const std::size_t row = r < 4 ? P + static_cast<std::size_t>(positions[r]) : spin(v);
      const double inverse =
          r < 4 ? 1.0 / l.geometry().vertices[r < 2 ? v : end].mass : 1.0 / inertia_;
      for (int c = 0; c < 5; ++c) {
        if (c < 4 && positions[c] < 0) continue;
        const std::size_t position = c < 4 ? static_cast<std::size_t>(positions[c]) : angle(v);
        const std::size_t velocity = c < 4 ? P + position : spin(v);
        sink.add(row, position, inverse * by_position(r, c));
        sink.add(row, velocity, inverse * by_velocity(r, c));
      }
    }
  }
}

void VertexDiscs::add_rim_jacobian(const Lattice& l, int vertex, const RimJacobian& block,
                                   JacobianSink& sink) const {
  const std::size_t P = l.coordinates();
  const bool disc = count_ > 0;
  const double inverse_mass = 1.0 / l.geometry().vertices[vertex].mass;
  for (int row = 0; row < (disc ? 3 : 2); ++row) {
    if (row < 2 && l.coordinate(vertex, row) < 0) continue;
    const std::size_t r =
        row < 2 ? P + static_cast<std::size_t>(l.coordinate(vertex, row)) : spin(vertex);
    const double inverse = row < 2 ? inverse_mass : 1.0 / inertia_;
    for (int col = 0; col < 4; ++col) {
      const int c = l.coordinate(vertex, col % 2);
      if (c < 0) continue;
      sink.add(r, (col < 2 ? 0 : P) + static_cast<std::size_t>(c), inverse * block(row, col));
    }
    if (disc) sink.add(r, spin(vertex), inverse * block(row, 4));
  }
}

void VertexDiscs::add_body_jacobian(const Lattice& l, int vertex, int body,
                                    const ContactResponse& c, JacobianSink& sink) const {
  const std::size_t P = l.coordinates();
  const Body& b = l.environment().bodies[static_cast<std::size_t>(body)];
  const int X = l.body_coordinate(body);
  const std::array<int, kContactCoordinates> slot{l.coordinate(vertex, 0), l.coordinate(vertex, 1),
                                                  X, X + 1, X + 2};
  const double inverse_mass = 1.0 / l.geometry().vertices[vertex].mass;
  const std::array<double, kContactCoordinates> inverse{inverse_mass, inverse_mass, 1.0 / b.mass,
                                                        1.0 / b.mass, 1.0 / b.inertia};
  const bool disc = count_ > 0;
  for (int row = 0; row < kContactCoordinates + (disc ? 1 : 0); ++row) {
    const bool spin_row = row == kContactCoordinates;
    if (!spin_row && slot[row] < 0) continue;
    const std::size_t r = spin_row ? spin(vertex) : P + static_cast<std::size_t>(slot[row]);
    const double scale = spin_row ? 1.0 / inertia_ : inverse[row];
    for (int col = 0; col < 2 * kContactCoordinates; ++col) {
      const int q = slot[col % kContactCoordinates];
      if (q < 0) continue;
      const double value = spin_row ? c.disc_torque_jacobian(col) : c.jacobian(row, col);
      sink.add(r, (col < kContactCoordinates ? 0 : P) + static_cast<std::size_t>(q), scale * value);
    }
    if (disc) {
      sink.add(r, spin(vertex), scale * (spin_row ? c.disc_torque_by_spin : c.force_by_spin(row)));
    }
  }
}

std::vector<std::pair<std::size_t, std::size_t>> VertexDiscs::pattern_entries(
    const Lattice& l) const {
  const std::size_t P = l.coordinates();
  std::vector<std::pair<std::size_t, std::size_t>> entries;
  const auto n = static_cast<int>(l.geometry().vertices.size());
  for (int v = 0; v < n; ++v) {
    // the rim: the vertex's position, velocity and spin (its own block)
    std::vector<std::size_t> rows, cols;
    for (int axis = 0; axis < 2; ++axis) {
      const int c = l.coordinate(v, axis);
      if (c < 0) continue;
      rows.push_back(P + static_cast<std::size_t>(c));
      cols.push_back(static_cast<std::size_t>(c));
      cols.push_back(P + static_cast<std::size_t>(c));
    }
    if (count_ > 0) {
      rows.push_back(spin(v));
      cols.push_back(spin(v));
      entries.emplace_back(angle(v), spin(v));
      const int end = arm_end(v);
      if (end >= 0) {  // the lock: both ends and the disc's angle
        for (int axis = 0; axis < 2; ++axis) {
          const int c = l.coordinate(end, axis);
          if (c < 0) continue;
          rows.push_back(P + static_cast<std::size_t>(c));
          cols.push_back(static_cast<std::size_t>(c));
          cols.push_back(P + static_cast<std::size_t>(c));
        }
        cols.push_back(angle(v));
      }
    }
    for (const std::size_t r : rows) {
      for (const std::size_t c : cols) entries.emplace_back(r, c);
    }
    if (count_ == 0) continue;
    // the bodies: the vertex's and the body's rows and columns with the disc's spin
    for (int b = 0; b < static_cast<int>(l.environment().bodies.size()); ++b) {
      std::vector<std::size_t> body_rows{spin(v)}, body_cols{spin(v)};
      for (int axis = 0; axis < 2; ++axis) {
        const int c = l.coordinate(v, axis);
        if (c < 0) continue;
        body_rows.push_back(P + static_cast<std::size_t>(c));
      }
      for (int k = 0; k < 3; ++k) {
        const auto q = static_cast<std::size_t>(l.body_coordinate(b) + k);
        body_rows.push_back(P + q);
        body_cols.push_back(q);
        body_cols.push_back(P + q);
      }
      for (const std::size_t r : body_rows) entries.emplace_back(r, spin(v));
      for (const std::size_t c : body_cols) entries.emplace_back(spin(v), c);
    }
  }
  return entries;
}

}  // namespace oddsweep::studies
