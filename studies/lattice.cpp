// The vertex lattice (equations, state layout and Jacobian in lattice.hpp).
//
// Hinge Hessian. With H(w) = d(z x w / |w|^2)/dw
//     H(w) = [[2 w_x w_y, w_y^2 - w_x^2], [w_y^2 - w_x^2, -2 w_x w_y]] / |w|^4
// (symmetric: it is the Hessian of the polar angle of w), A = H(w) and B = -H(u), the Hessian
// of theta with respect to (r_i, r_j, r_l) is
//     [[ A, -A,    0],
//      [-A,  A + B, -B],
//      [ 0, -B,     B]].
// The hinge force F = tau g (g = grad theta) then has
//     dF/dr = g (d tau/dr)^T + tau H,   d tau/dr = -kappa g - Gamma H v,
//     dF/dv = -Gamma g g^T,
// and the motor adds kappa_a g g_prev^T on the previous hinge's vertices and
// -kappa_a g g_next^T on the next one's (linear branch of clip only).
// Bond (i, j), d = r_j - r_i, e = d / L, P = I - e e^T, dv = v_j - v_i:
//     dF_i/dd = k (e e^T + (1 - a / L) P) + c_b (e dv^T + (dv.e) I) P / L,
//     dF_i/d dv = c_b e e^T,   F_j = -F_i.
#include "lattice.hpp"

#include "error.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <utility>

namespace oddsweep::studies {

namespace {

using Vec2 = Eigen::Vector2d;
using Mat2 = Eigen::Matrix2d;
using Vec6 = Eigen::Matrix<double, 6, 1>;
using Mat6 = Eigen::Matrix<double, 6, 6>;

/// d(z x w / |w|^2) / dw.
Mat2 polar_hessian(const Vec2& w) {
  const double s2 = w.squaredNorm() * w.squaredNorm();
  Mat2 h;
  h << 2.0 * w.x() * w.y(), w.y() * w.y() - w.x() * w.x(), w.y() * w.y() - w.x() * w.x(),
      -2.0 * w.x() * w.y();
  return h / s2;
}

Mat6 hinge_hessian(const Vec2& u, const Vec2& w) {
  const Mat2 A = polar_hessian(w), B = -polar_hessian(u);
  Mat6 h = Mat6::Zero();
  h.block<2, 2>(0, 0) = A;
  h.block<2, 2>(0, 2) = -A;
  h.block<2, 2>(2, 0) = -A;
  h.block<2, 2>(2, 2) = A + B;
  h.block<2, 2>(2, 4) = -B;
  h.block<2, 2>(4, 2) = -B;
  h.block<2, 2>(4, 4) = B;
  return h;
}

/// dtheta = theta - theta0 wrapped into (-pi, pi]: the signed angle from the arm u turned by
/// theta0 (rest_turn = (cos, sin) theta0) to the arm w. Computed so rather than as
/// atan2(cross(u, w), u.w) - theta0, it keeps relative precision near rest: that difference
/// of two angles near theta0 lies on a grid of ulp(theta0) (4.4e-16 rad at 2 pi/3), where a
/// small deviation stalls and a root finder on it meets exact zeros.
double deviation_from_rest(const Vec2& u, const Vec2& w, const Vec2& rest_turn) {
  const Vec2 turned(rest_turn.x() * u.x() - rest_turn.y() * u.y(),
                    rest_turn.y() * u.x() + rest_turn.x() * u.y());
  return std::atan2(cross(turned, w), turned.dot(w));
}

/// Adds a local block, row-major, into the Jacobian entries named by `slots`.
template <class Block, class Sink>
void scatter(const Block& block, const std::int64_t* slots, Sink& sink) {
  for (Eigen::Index r = 0; r < block.rows(); ++r) {
    for (Eigen::Index c = 0; c < block.cols(); ++c, ++slots) {
      if (*slots >= 0) sink(*slots, block(r, c));
    }
  }
}

/// Jacobian entries into the pattern's value array (scaled by 1/m afterwards).
struct SparseSink {
  std::span<double> values;
  void operator()(std::int64_t slot, double value) const { values[slot] += value; }
};

/// Jacobian entries straight into a dense matrix (scaled by 1/m afterwards, as the sparse
/// values are, so both give bit-identical entries).
struct DenseSink {
  Eigen::Ref<Eigen::MatrixXd> jac;
  const std::vector<std::int64_t>& rows;
  const std::vector<std::int64_t>& cols;
  void operator()(std::int64_t slot, double value) { jac(rows[slot], cols[slot]) += value; }
};

class MaxBondStrainObserver final : public Observer {
 public:
  explicit MaxBondStrainObserver(std::shared_ptr<const Lattice> lattice)
      : lattice_(std::move(lattice)) {}
  bool sample(double, std::span<const double> y) override {
    largest_ = std::max(largest_, lattice_->max_bond_strain(y));
    return true;
  }
  void finish(std::span<double> values) override { values[0] = largest_; }

 private:
  std::shared_ptr<const Lattice> lattice_;
  double largest_ = 0.0;
};

}  // namespace

struct Lattice::HingeFrame {
  std::array<int, 3> vertex{};
  Vec2 u, w;      ///< arms to l and to i
  Vec6 grad;      ///< d theta / d (r_i, r_j, r_l)
  Vec6 velocity;  ///< (v_i, v_j, v_l)
  double deviation = 0.0, rate = 0.0;
};

// ---- construction ----------------------------------------------------------------------------

Lattice::Lattice(Geometry geometry, const LatticeParameters& parameters, Environment environment)
    : geometry_(std::move(geometry)),
      parameters_(parameters),
      environment_(std::move(environment)) {
  validate(geometry_);
  validate(environment_);
  const LatticeParameters& p = parameters_;
  if (!(p.bond_stiffness >= 0.0) || !(p.bond_damping >= 0.0) || !(p.hinge_stiffness >= 0.0) ||
      !(p.hinge_damping >= 0.0) || !(p.max_motor_torque >= 0.0) ||
      !std::isfinite(p.odd_stiffness)) {
    throw ModelError("lattice: k, c_b, kappa, Gamma, tau_max must be >= 0 and kappa_a finite");
  }
  for (Wall& wall : environment_.walls) {
    const double norm = std::hypot(wall.nx, wall.ny);
    wall.nx /= norm;
    wall.ny /= norm;
  }
  const std::size_t nv = geometry_.vertices.size();
  slot_.assign(2 * nv, -1);
  for (std::size_t v = 0; v < nv; ++v) {
    const Vertex& vertex = geometry_.vertices[v];
    for (int axis = 0; axis < 2; ++axis) {
      if (axis == 0 ? vertex.fixed_x : vertex.fixed_y) continue;
      slot_[2 * v + axis] = static_cast<int>(inverse_mass_.size());
      inverse_mass_.push_back(1.0 / vertex.mass);
    }
  }
  for (const Body& body : environment_.bodies) {
    double reach = body.radius;
    for (std::size_t c = 0; c + 1 < body.corners.size(); c += 2) {
      reach = std::max(reach, std::hypot(body.corners[c], body.corners[c + 1]));
    }
    body_reach_.push_back(reach);
    body_slot_.push_back(static_cast<int>(inverse_mass_.size()));
    inverse_mass_.insert(inverse_mass_.end(),
                         {1.0 / body.mass, 1.0 / body.mass, 1.0 / body.inertia});
  }
  const std::size_t nh = geometry_.hinges.size();
  for (const Hinge& g : geometry_.hinges) {
    rest_turn_.emplace_back(std::cos(g.rest_angle), std::sin(g.rest_angle));
  }
  motor_prev_.assign(nh, -1);
  motor_next_.assign(nh, -1);
  motorized_.assign(nh, 0);
  for (const MotorRing& ring : geometry_.motor_rings) {
    const std::size_t n = ring.hinges.size();
    for (std::size_t k = 0; k < n; ++k) {
      const int h = ring.hinges[k];
      motorized_[h] = 1;
      if (ring.closed || k > 0) motor_prev_[h] = ring.hinges[(k + n - 1) % n];
      if (ring.closed || k + 1 < n) motor_next_[h] = ring.hinges[(k + 1) % n];
    }
  }
  build_pattern();
}

void Lattice::build_pattern() {
  const auto P = static_cast<std::int64_t>(coordinates());
  auto pos = [&](int v, int axis) -> std::int64_t { return coordinate(v, axis); };
  auto vel = [&](int v, int axis) -> std::int64_t {
    return coordinate(v, axis) < 0 ? -1 : P + coordinate(v, axis);
  };
  // Every local block: its rows (state rows of dq'/dt) and columns (state columns), row-major.
  struct Block {
    std::vector<std::int64_t>* table;
    std::vector<std::int64_t> rows, cols;
  };
  std::vector<Block> blocks;
  for (const Bond& b : geometry_.bonds) {
    blocks.push_back({&bond_slots_,
                      {vel(b.i, 0), vel(b.i, 1), vel(b.j, 0), vel(b.j, 1)},
                      {pos(b.i, 0), pos(b.i, 1), pos(b.j, 0), pos(b.j, 1), vel(b.i, 0), vel(b.i, 1),
                       vel(b.j, 0), vel(b.j, 1)}});
  }
  auto hinge_positions = [&](int h) {
    const Hinge& g = geometry_.hinges[h];
    return std::vector<std::int64_t>{pos(g.i, 0), pos(g.i, 1), pos(g.j, 0),
                                     pos(g.j, 1), pos(g.l, 0), pos(g.l, 1)};
  };
  for (std::size_t h = 0; h < geometry_.hinges.size(); ++h) {
    const Hinge& g = geometry_.hinges[h];
    const std::vector<std::int64_t> rows{vel(g.i, 0), vel(g.i, 1), vel(g.j, 0),
                                         vel(g.j, 1), vel(g.l, 0), vel(g.l, 1)};
    std::vector<std::int64_t> cols = hinge_positions(static_cast<int>(h));
    cols.insert(cols.end(), rows.begin(), rows.end());
    blocks.push_back({&hinge_slots_, rows, cols});
    if (!motorized_[h]) continue;
    for (int neighbour : {motor_prev_[h], motor_next_[h]}) {  // a missing one: all -1
      blocks.push_back(
          {&hinge_slots_, rows,
           neighbour >= 0 ? hinge_positions(neighbour) : std::vector<std::int64_t>(6, -1)});
    }
  }
  const auto nv = static_cast<int>(geometry_.vertices.size());
  for (std::size_t w = 0; w < environment_.walls.size(); ++w) {
    for (int v = 0; v < nv; ++v) {
      blocks.push_back(
          {&wall_slots_, {vel(v, 0), vel(v, 1)}, {pos(v, 0), pos(v, 1), vel(v, 0), vel(v, 1)}});
    }
  }
  for (std::size_t b = 0; b < environment_.bodies.size(); ++b) {
    const std::int64_t B = body_slot_[b];
    for (int v = 0; v < nv; ++v) {
      blocks.push_back({&body_slots_,
                        {vel(v, 0), vel(v, 1), P + B, P + B + 1, P + B + 2},
                        {pos(v, 0), pos(v, 1), B, B + 1, B + 2, vel(v, 0), vel(v, 1), P + B,
                         P + B + 1, P + B + 2}});
    }
  }

  // Pattern: union of the blocks and the identity block d q'/d q' (the integrator adds the
  // diagonal its Newton matrix needs), gathered column by column: a count, a fill, then each
  // column sorted on its own. One sort of all the blocks' (column, row) pairs, ~10^6 on the
  // largest wall of configs/odd_ratio_sizes.yaml, took half of that study's time.
  const auto n = static_cast<std::size_t>(2 * P);
  auto for_each_entry = [&](auto&& visit) {
    for (std::int64_t p = 0; p < P; ++p) visit(p, P + p);
    for (const Block& block : blocks) {
      for (std::int64_t r : block.rows) {
        for (std::int64_t c : block.cols) {
          if (r >= 0 && c >= 0) visit(r, c);
        }
      }
    }
  };
  std::vector<std::int64_t> start(n + 1, 0);
  for_each_entry([&](std::int64_t, std::int64_t c) { ++start[static_cast<std::size_t>(c) + 1]; });
  for (std::size_t c = 0; c < n; ++c) start[c + 1] += start[c];
  std::vector<std::int64_t> rows(static_cast<std::size_t>(start[n]));
  std::vector<std::int64_t> next(start.begin(), start.end() - 1);
  for_each_entry([&](std::int64_t r, std::int64_t c) {
    rows[static_cast<std::size_t>(next[static_cast<std::size_t>(c)]++)] = r;
  });
  pattern_.size = n;
  pattern_.col_start.assign(n + 1, 0);
  auto kept = rows.begin();  // each column's distinct rows, moved to the front in place
  for (std::size_t c = 0; c < n; ++c) {
    const auto begin = rows.begin() + start[c], end = rows.begin() + start[c + 1];
    std::sort(begin, end);
    kept = std::copy(begin, std::unique(begin, end), kept);
    pattern_.col_start[c + 1] = kept - rows.begin();
  }
  pattern_.row_index.assign(rows.begin(), kept);

  auto slot_of = [&](std::int64_t r, std::int64_t c) -> std::int64_t {
    if (r < 0 || c < 0) return -1;
    const auto begin = pattern_.row_index.begin() + pattern_.col_start[c];
    const auto end = pattern_.row_index.begin() + pattern_.col_start[c + 1];
    return std::lower_bound(begin, end, r) - pattern_.row_index.begin();
  };
  for (std::vector<std::int64_t>* table :
       {&bond_slots_, &hinge_slots_, &wall_slots_, &body_slots_}) {
    std::size_t entries = 0;
    for (const Block& block : blocks) {
      if (block.table == table) entries += block.rows.size() * block.cols.size();
    }
    table->reserve(entries);
  }
  for (const Block& block : blocks) {
    if (block.table == &hinge_slots_ && block.cols.size() == 12) {
      hinge_offset_.push_back(hinge_slots_.size());
    }
    for (std::int64_t r : block.rows) {
      for (std::int64_t c : block.cols) block.table->push_back(slot_of(r, c));
    }
  }
  identity_slot_.clear();
  for (std::int64_t p = 0; p < P; ++p) identity_slot_.push_back(slot_of(p, P + p));
  value_scale_.assign(pattern_.nonzeros(), 1.0);
  slot_column_.assign(pattern_.nonzeros(), 0);
  for (std::size_t c = 0; c < n; ++c) {
    for (auto k = pattern_.col_start[c]; k < pattern_.col_start[c + 1]; ++k) {
      slot_column_[static_cast<std::size_t>(k)] = static_cast<std::int64_t>(c);
      const std::int64_t r = pattern_.row_index[static_cast<std::size_t>(k)];
      if (r >= P) value_scale_[static_cast<std::size_t>(k)] = inverse_mass_[r - P];
    }
  }
}

// ---- state -----------------------------------------------------------------------------------

void Lattice::rest_state(std::span<double> y) const {
  const std::size_t P = coordinates();
  std::fill(y.begin(), y.end(), 0.0);
  for (std::size_t v = 0; v < geometry_.vertices.size(); ++v) {
    const int vi = static_cast<int>(v);
    if (coordinate(vi, 0) >= 0) y[coordinate(vi, 0)] = geometry_.vertices[v].x;
    if (coordinate(vi, 1) >= 0) y[coordinate(vi, 1)] = geometry_.vertices[v].y;
  }
  for (std::size_t b = 0; b < environment_.bodies.size(); ++b) {
    const Body& body = environment_.bodies[b];
    const std::size_t B = body_slot_[b];
    y[B] = body.x;
    y[B + 1] = body.y;
    y[B + 2] = body.angle;
    y[P + B] = body.vx;
    y[P + B + 1] = body.vy;
    y[P + B + 2] = body.spin;
  }
}

// ---- hinges ----------------------------------------------------------------------------------

double Lattice::hinge_deviation(int h, std::span<const double> y) const {
  const Hinge& g = geometry_.hinges[h];
  const Vec2 rj = position(g.j, y);
  return deviation_from_rest(position(g.l, y) - rj, position(g.i, y) - rj, rest_turn_[h]);
}

Lattice::HingeFrame Lattice::hinge_frame(int h, std::span<const double> y) const {
  const Hinge& g = geometry_.hinges[h];
  HingeFrame f;
  f.vertex = {g.i, g.j, g.l};
  const Vec2 rj = position(g.j, y);
  f.u = position(g.l, y) - rj;
  f.w = position(g.i, y) - rj;
  f.deviation = deviation_from_rest(f.u, f.w, rest_turn_[h]);
  const Vec2 gi = Vec2(-f.w.y(), f.w.x()) / f.w.squaredNorm();
  const Vec2 gl = Vec2(f.u.y(), -f.u.x()) / f.u.squaredNorm();
  f.grad << gi, -(gi + gl), gl;
  for (int p = 0; p < 3; ++p) f.velocity.segment<2>(2 * p) = velocity(f.vertex[p], y);
  f.rate = f.grad.dot(f.velocity);
  return f;
}

double Lattice::motor_torque(int h, std::span<const double> y, bool& linear_branch) const {
  linear_branch = false;
  if (!motorized_[h]) return 0.0;
  const double prev = motor_prev_[h] >= 0 ? hinge_deviation(motor_prev_[h], y) : 0.0;
  const double next = motor_next_[h] >= 0 ? hinge_deviation(motor_next_[h], y) : 0.0;
  return clipped_drive(prev, next, linear_branch);
}

double Lattice::motor_torque(int h, std::span<const HingeFrame> frames, bool& linear_branch) const {
  linear_branch = false;
  if (!motorized_[h]) return 0.0;
  const double prev = motor_prev_[h] >= 0 ? frames[motor_prev_[h]].deviation : 0.0;
  const double next = motor_next_[h] >= 0 ? frames[motor_next_[h]].deviation : 0.0;
  return clipped_drive(prev, next, linear_branch);
}

double Lattice::clipped_drive(double prev, double next, bool& linear_branch) const {
  const double drive = parameters_.odd_stiffness * (prev - next);
  linear_branch = std::abs(drive) <= parameters_.max_motor_torque;
  return linear_branch ? drive : std::copysign(parameters_.max_motor_torque, drive);
}

std::span<const Lattice::HingeFrame> Lattice::hinge_frames(std::span<const double> y) const {
  // Each hinge's angle (one atan2) and gradient once per evaluation: a motor reads its
  // neighbours' angles, and the Jacobian their gradients, from here instead of computing
  // them again (three atan2 per motorised hinge). The buffer belongs to the calling thread
  // and only grows, so after the first call an evaluation allocates nothing.
  thread_local std::vector<HingeFrame> frames;
  frames.resize(geometry_.hinges.size());
  for (std::size_t h = 0; h < frames.size(); ++h) frames[h] = hinge_frame(static_cast<int>(h), y);
  return frames;
}

void Lattice::hinge_states(std::span<const double> y, std::span<HingeState> hinges) const {
  const std::span<const HingeFrame> frames = hinge_frames(y);
  for (std::size_t h = 0; h < frames.size(); ++h) {
    bool linear = false;
    HingeState& s = hinges[h];
    s.deviation = frames[h].deviation;
    s.rate = frames[h].rate;
    s.motor_torque = motor_torque(static_cast<int>(h), frames, linear);
    s.torque = -parameters_.hinge_stiffness * s.deviation - parameters_.hinge_damping * s.rate +
               s.motor_torque;
  }
}

HingeState Lattice::hinge(int h, std::span<const double> y) const {
  const HingeFrame f = hinge_frame(h, y);
  bool linear = false;
  HingeState s;
  s.deviation = f.deviation;
  s.rate = f.rate;
  s.motor_torque = motor_torque(h, y, linear);
  s.torque = -parameters_.hinge_stiffness * f.deviation - parameters_.hinge_damping * f.rate +
             s.motor_torque;
  return s;
}

// ---- forces and Jacobian ---------------------------------------------------------------------

template <class Sink>
void Lattice::assemble(std::span<const double> y, std::span<double> forces, Sink* jacobian,
                       std::span<HingeState> hinges) const {
  const bool with_forces = !forces.empty(), with_jacobian = jacobian != nullptr;
  const std::size_t P = coordinates();
  auto add_force = [&](int vertex, const Vec2& f) {
    for (int axis = 0; axis < 2; ++axis) {
      const int s = coordinate(vertex, axis);
      if (s >= 0) forces[s] += f[axis];
    }
  };
  if (with_forces) std::fill(forces.begin(), forces.end(), 0.0);
  const Vec2 gravity(environment_.gravity_x, environment_.gravity_y);
  const auto nv = static_cast<int>(geometry_.vertices.size());
  if (with_forces) {
    for (int v = 0; v < nv; ++v) add_force(v, geometry_.vertices[v].mass * gravity);
    for (std::size_t b = 0; b < environment_.bodies.size(); ++b) {
      forces[body_slot_[b]] += environment_.bodies[b].mass * gravity.x();
      forces[body_slot_[b] + 1] += environment_.bodies[b].mass * gravity.y();
    }
  }

  const double k = parameters_.bond_stiffness, cb = parameters_.bond_damping;
  for (std::size_t b = 0; b < geometry_.bonds.size(); ++b) {
    const Bond& bond = geometry_.bonds[b];
    const Vec2 d = position(bond.j, y) - position(bond.i, y);
    const Vec2 dv = velocity(bond.j, y) - velocity(bond.i, y);
    const double length = d.norm();
    const Vec2 e = d / length;
    const double tension = k * (length - bond.rest_length) + cb * dv.dot(e);
    if (with_forces) {
      add_force(bond.i, tension * e);
      add_force(bond.j, -tension * e);
    }
    if (with_jacobian) {
      const Mat2 ee = e * e.transpose();
      const Mat2 across = Mat2::Identity() - ee;
      const Mat2 stiff = k * (ee + (1.0 - bond.rest_length / length) * across) +
                         cb * (e * dv.transpose() + dv.dot(e) * Mat2::Identity()) * across / length;
      const Mat2 damp = cb * ee;
      Eigen::Matrix<double, 4, 8> block;
      block << -stiff, stiff, -damp, damp, stiff, -stiff, damp, -damp;
      scatter(block, &bond_slots_[32 * b], *jacobian);
    }
  }

  const double kappa = parameters_.hinge_stiffness, gamma = parameters_.hinge_damping;
  const std::span<const HingeFrame> frames = hinge_frames(y);
  for (std::size_t h = 0; h < geometry_.hinges.size(); ++h) {
    const int hi = static_cast<int>(h);
    const HingeFrame& f = frames[h];
    bool linear = false;
    const double tau_a = motor_torque(hi, frames, linear);
    const double tau = -kappa * f.deviation - gamma * f.rate + tau_a;
    if (!hinges.empty()) hinges[h] = {f.deviation, f.rate, tau_a, tau};
    if (with_forces) {
      for (int p = 0; p < 3; ++p) add_force(f.vertex[p], tau * f.grad.segment<2>(2 * p));
    }
    if (!with_jacobian) continue;
    const Mat6 hess = hinge_hessian(f.u, f.w);
    const Vec6 dtau = -kappa * f.grad - gamma * (hess * f.velocity);
    Eigen::Matrix<double, 6, 12> own;
    own << f.grad * dtau.transpose() + tau * hess, -gamma * f.grad * f.grad.transpose();
    const std::int64_t* slots = &hinge_slots_[hinge_offset_[h]];
    scatter(own, slots, *jacobian);
    if (!motorized_[h] || !linear) continue;
    const double kappa_a = parameters_.odd_stiffness;
    slots += 72;
    for (const auto& [neighbour, sign] :
         {std::pair{motor_prev_[h], 1.0}, std::pair{motor_next_[h], -1.0}}) {
      if (neighbour >= 0) {
        const Mat6 coupling = sign * kappa_a * f.grad * frames[neighbour].grad.transpose();
        scatter(coupling, slots, *jacobian);
      }
      slots += 36;
    }
  }

  const ContactLaw& law = environment_.contact;
  ContactResponse response;
  ContactMotion motion;
  motion.X.setZero();
  motion.V.setZero();
  motion.spin = 0.0;
  for (std::size_t w = 0; w < environment_.walls.size(); ++w) {
    for (int v = 0; v < nv; ++v) {
      if (geometry_.vertices[v].anchored()) continue;
      motion.r = position(v, y);
      const ContactGeometry g =
          wall_geometry(environment_.walls[w], motion.r, geometry_.vertices[v].radius);
      if (g.gap >= 0.0) continue;
      motion.v = velocity(v, y);
      contact_response(law, g, motion, with_jacobian, response);
      if (with_forces) add_force(v, response.force.head<2>());
      if (with_jacobian) {
        Eigen::Matrix<double, 2, 4> block;
        block << response.jacobian.block<2, 2>(0, 0), response.jacobian.block<2, 2>(0, 5);
        scatter(block, &wall_slots_[8 * (w * nv + v)], *jacobian);
      }
    }
  }
  for (std::size_t b = 0; b < environment_.bodies.size(); ++b) {
    const Body& body = environment_.bodies[b];
    const std::size_t B = body_slot_[b];
    motion.X = Vec2(y[B], y[B + 1]);
    motion.V = Vec2(y[P + B], y[P + B + 1]);
    motion.spin = y[P + B + 2];
    for (int v = 0; v < nv; ++v) {
      motion.r = position(v, y);
      const double radius = geometry_.vertices[v].radius;
      if ((motion.r - motion.X).squaredNorm() >= std::pow(body_reach_[b] + radius, 2)) continue;
      const ContactGeometry g = body_geometry(body, motion.r, radius, motion.X, y[B + 2]);
      if (g.gap >= 0.0) continue;
      motion.v = velocity(v, y);
      contact_response(law, g, motion, with_jacobian, response);
      if (with_forces) {
        add_force(v, response.force.head<2>());
        for (int c = 0; c < 3; ++c) forces[B + c] += response.force[2 + c];
      }
      if (with_jacobian) scatter(response.jacobian, &body_slots_[50 * (b * nv + v)], *jacobian);
    }
  }
}

void Lattice::rhs(std::span<const double> y, std::span<double> dydt,
                  std::span<HingeState> hinges) const {
  const std::size_t P = coordinates();
  std::copy(y.begin() + P, y.begin() + 2 * P, dydt.begin());
  const std::span<double> accelerations = dydt.subspan(P, P);
  assemble<SparseSink>(y, accelerations, nullptr, hinges);
  for (std::size_t p = 0; p < P; ++p) accelerations[p] *= inverse_mass_[p];
}

void Lattice::sparse_jacobian(std::span<const double> y, std::span<double> values) const {
  std::fill(values.begin(), values.end(), 0.0);
  SparseSink sink{values};
  assemble(y, {}, &sink);
  for (std::size_t s = 0; s < values.size(); ++s) values[s] *= value_scale_[s];
  for (std::int64_t s : identity_slot_) values[s] = 1.0;
}

void Lattice::dense_jacobian(std::span<const double> y, Eigen::Ref<Eigen::MatrixXd> jac) const {
  jac.setZero();
  DenseSink sink{jac, pattern_.row_index, slot_column_};
  assemble(y, {}, &sink);
  for (std::size_t s = 0; s < value_scale_.size(); ++s) {
    jac(pattern_.row_index[s], slot_column_[s]) *= value_scale_[s];
  }
  const auto P = static_cast<Eigen::Index>(coordinates());
  for (Eigen::Index p = 0; p < P; ++p) jac(p, P + p) = 1.0;
}

// ---- observables -----------------------------------------------------------------------------

double Lattice::max_bond_strain(std::span<const double> y) const {
  double largest = 0.0;
  for (const Bond& b : geometry_.bonds) {
    const double length = (position(b.j, y) - position(b.i, y)).norm();
    largest = std::max(largest, std::abs(length / b.rest_length - 1.0));
  }
  return largest;
}

Vec2 Lattice::momentum(std::span<const double> y) const {
  Vec2 p = Vec2::Zero();
  for (std::size_t v = 0; v < geometry_.vertices.size(); ++v) {
    p += geometry_.vertices[v].mass * velocity(static_cast<int>(v), y);
  }
  const std::size_t P = coordinates();
  for (std::size_t b = 0; b < environment_.bodies.size(); ++b) {
    p += environment_.bodies[b].mass * Vec2(y[P + body_slot_[b]], y[P + body_slot_[b] + 1]);
  }
  return p;
}

double Lattice::angular_momentum(std::span<const double> y) const {
  double l = 0.0;
  for (std::size_t v = 0; v < geometry_.vertices.size(); ++v) {
    const int vi = static_cast<int>(v);
    l += geometry_.vertices[v].mass * cross(position(vi, y), velocity(vi, y));
  }
  const std::size_t P = coordinates();
  for (std::size_t b = 0; b < environment_.bodies.size(); ++b) {
    const Body& body = environment_.bodies[b];
    const std::size_t B = body_slot_[b];
    l += body.mass * cross(Vec2(y[B], y[B + 1]), Vec2(y[P + B], y[P + B + 1])) +
         body.inertia * y[P + B + 2];
  }
  return l;
}

Lattice::Power Lattice::power(std::span<const double> y, std::span<const HingeState> hinges) const {
  std::vector<HingeState> computed;
  if (hinges.empty()) {
    computed.resize(geometry_.hinges.size());
    hinge_states(y, computed);
    hinges = computed;
  }
  Power power;
  for (const HingeState& s : hinges) {
    power.motors += s.motor_torque * s.rate;
    power.dampers += parameters_.hinge_damping * s.rate * s.rate;
  }
  if (parameters_.bond_damping > 0.0) {
    for (const Bond& b : geometry_.bonds) {
      const Vec2 e = (position(b.j, y) - position(b.i, y)).normalized();
      const double stretch_rate = (velocity(b.j, y) - velocity(b.i, y)).dot(e);
      power.dampers += parameters_.bond_damping * stretch_rate * stretch_rate;
    }
  }
  return power;
}

double Lattice::energy(std::span<const double> y, std::span<const HingeState> hinges) const {
  const Vec2 gravity(environment_.gravity_x, environment_.gravity_y);
  const std::size_t P = coordinates();
  double e = 0.0;
  for (std::size_t v = 0; v < geometry_.vertices.size(); ++v) {
    const int vi = static_cast<int>(v);
    const double m = geometry_.vertices[v].mass;
    e += 0.5 * m * velocity(vi, y).squaredNorm() - m * gravity.dot(position(vi, y));
  }
  for (const Bond& b : geometry_.bonds) {
    const double stretch = (position(b.j, y) - position(b.i, y)).norm() - b.rest_length;
    e += 0.5 * parameters_.bond_stiffness * stretch * stretch;
  }
  for (std::size_t h = 0; h < geometry_.hinges.size(); ++h) {
    const double d = hinges.empty() ? hinge_deviation(static_cast<int>(h), y) : hinges[h].deviation;
    e += 0.5 * parameters_.hinge_stiffness * d * d;
  }
  const auto nv = static_cast<int>(geometry_.vertices.size());
  for (const Wall& wall : environment_.walls) {
    for (int v = 0; v < nv; ++v) {
      e += contact_energy(environment_.contact,
                          wall_geometry(wall, position(v, y), geometry_.vertices[v].radius).gap);
    }
  }
  for (std::size_t b = 0; b < environment_.bodies.size(); ++b) {
    const Body& body = environment_.bodies[b];
    const std::size_t B = body_slot_[b];
    const Vec2 X(y[B], y[B + 1]);
    e += 0.5 * body.mass * Vec2(y[P + B], y[P + B + 1]).squaredNorm() +
         0.5 * body.inertia * y[P + B + 2] * y[P + B + 2] - body.mass * gravity.dot(X);
    for (int v = 0; v < nv; ++v) {
      e += contact_energy(
          environment_.contact,
          body_geometry(body, position(v, y), geometry_.vertices[v].radius, X, y[B + 2]).gap);
    }
  }
  return e;
}

// ---- linear stability ------------------------------------------------------------------------

Eigen::VectorXd Lattice::rigid_rotation() const {
  const auto nv = static_cast<int>(geometry_.vertices.size());
  double mass = 0.0;
  Vec2 centre = Vec2::Zero();
  for (int v = 0; v < nv; ++v) {
    mass += geometry_.vertices[v].mass;
    centre += geometry_.vertices[v].mass * Vec2(geometry_.vertices[v].x, geometry_.vertices[v].y);
  }
  if (nv > 0) centre /= mass;
  Eigen::VectorXd rot = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(coordinates()));
  for (int v = 0; v < nv; ++v) {
    const Vec2 r = Vec2(geometry_.vertices[v].x, geometry_.vertices[v].y) - centre;
    if (coordinate(v, 0) >= 0) rot[coordinate(v, 0)] = -r.y();
    if (coordinate(v, 1) >= 0) rot[coordinate(v, 1)] = r.x();
  }
  return rot;
}

Eigen::MatrixXd Lattice::rigid_modes() const {
  const std::size_t P = coordinates(), n = state_size();
  std::vector<double> y(n);
  rest_state(y);
  std::fill(y.begin() + static_cast<std::ptrdiff_t>(P), y.end(), 0.0);
  Eigen::MatrixXd jac(n, n);
  dense_jacobian(y, jac);
  const auto Pi = static_cast<Eigen::Index>(P);
  const Eigen::MatrixXd stiffness = jac.bottomLeftCorner(Pi, Pi);
  const Eigen::MatrixXd damping = jac.bottomRightCorner(Pi, Pi);
  const double scale = std::max(stiffness.cwiseAbs().maxCoeff(), damping.cwiseAbs().maxCoeff());

  std::vector<Eigen::VectorXd> candidates;
  const auto nv = static_cast<int>(geometry_.vertices.size());
  Eigen::VectorXd tx = Eigen::VectorXd::Zero(Pi), ty = tx;
  for (int v = 0; v < nv; ++v) {
    if (coordinate(v, 0) >= 0) tx[coordinate(v, 0)] = 1.0;
    if (coordinate(v, 1) >= 0) ty[coordinate(v, 1)] = 1.0;
  }
  candidates = {tx, ty, rigid_rotation()};
  for (int B : body_slot_) {
    for (int c = 0; c < 3; ++c) candidates.push_back(Eigen::VectorXd::Unit(Pi, B + c));
  }
  std::vector<Eigen::VectorXd> kept;
  for (const Eigen::VectorXd& xi : candidates) {
    const double size = xi.cwiseAbs().maxCoeff();
    if (!(size > 0.0)) continue;
    const double residual =
        std::max((stiffness * xi).cwiseAbs().maxCoeff(), (damping * xi).cwiseAbs().maxCoeff());
    if (residual <= 1e-8 * scale * size) kept.push_back(xi);
  }
  Eigen::MatrixXd modes(Pi, static_cast<Eigen::Index>(kept.size()));
  for (std::size_t c = 0; c < kept.size(); ++c) modes.col(static_cast<Eigen::Index>(c)) = kept[c];
  return modes;
}

std::optional<Linearisation> Lattice::linearisation() const {
  const std::size_t P = coordinates(), n = state_size();
  const auto Pi = static_cast<Eigen::Index>(P), ni = static_cast<Eigen::Index>(n);
  std::vector<double> y(n), dydt(n);
  rest_state(y);
  std::fill(y.begin() + static_cast<std::ptrdiff_t>(P), y.end(), 0.0);

  // Equilibrium check: generalised forces small on the scale of the bond and hinge forces.
  rhs(y, dydt);
  double residual = 0.0;
  for (std::size_t p = 0; p < P; ++p) {
    residual = std::max(residual, std::abs(dydt[P + p]) / inverse_mass_[p]);
  }
  double shortest = std::numeric_limits<double>::infinity();
  for (const Bond& b : geometry_.bonds) shortest = std::min(shortest, b.rest_length);
  if (!std::isfinite(shortest)) shortest = 1.0;
  const double force_scale =
      parameters_.bond_stiffness * shortest + parameters_.hinge_stiffness / shortest;
  if (residual > 1e-9 * force_scale) return std::nullopt;

  Linearisation lin;
  lin.jacobian.resize(ni, ni);
  dense_jacobian(y, lin.jacobian);

  const Eigen::MatrixXd rigid = rigid_modes();
  const Eigen::Index nr = rigid.cols();
  lin.zero_modes = Eigen::MatrixXd::Zero(ni, 2 * nr);
  lin.zero_modes.topLeftCorner(Pi, nr) = rigid;
  lin.zero_modes.bottomRightCorner(Pi, nr) = rigid;

  // Observed: each hinge angle as a functional of the positions, and its rate (the same
  // gradient on the velocities).
  std::vector<Eigen::VectorXd> rows;
  for (std::size_t h = 0; h < geometry_.hinges.size(); ++h) {
    const HingeFrame f = hinge_frame(static_cast<int>(h), y);
    Eigen::VectorXd angle = Eigen::VectorXd::Zero(ni), rate = Eigen::VectorXd::Zero(ni);
    for (int p = 0; p < 3; ++p) {
      for (int axis = 0; axis < 2; ++axis) {
        const int s = coordinate(f.vertex[p], axis);
        if (s >= 0) {
          angle[s] += f.grad[2 * p + axis];
          rate[Pi + s] += f.grad[2 * p + axis];
        }
      }
    }
    if (angle.norm() > 0.0) {
      rows.push_back(angle.normalized());
      rows.push_back(rate.normalized());
    }
  }
  lin.observed.resize(static_cast<Eigen::Index>(rows.size()), ni);
  for (std::size_t r = 0; r < rows.size(); ++r) {
    lin.observed.row(static_cast<Eigen::Index>(r)) = rows[r].transpose();
  }
  lin.min_projection = kHingeFreeProjection;
  lin.rest_state = Eigen::Map<const Eigen::VectorXd>(y.data(), ni);
  // A free lattice (its rotation a zero mode, no rigid bodies) conserves its angular momentum
  // L = sum m (r - c) x v about the rest centre c: gradient sum m ((X - c_x) dv_y - (Y - c_y)
  // dv_x) at rest, Hessian m (dx dv_y - dy dv_x) twice, symmetrised.
  const Eigen::VectorXd rotation = rigid_rotation();  // (-(Y - c_y), X - c_x) per vertex
  bool rotates = false;
  for (Eigen::Index c = 0; c < nr; ++c) rotates = rotates || rigid.col(c) == rotation;
  if (rotates && body_slot_.empty()) {
    lin.conserved_gradients = Eigen::MatrixXd::Zero(1, ni);
    Eigen::MatrixXd hessian = Eigen::MatrixXd::Zero(ni, ni);
    for (int v = 0; v < static_cast<int>(geometry_.vertices.size()); ++v) {
      const int sx = coordinate(v, 0), sy = coordinate(v, 1);
      if (sx < 0 || sy < 0) continue;
      const double mass = 1.0 / inverse_mass_[static_cast<std::size_t>(sx)];
      lin.conserved_gradients(0, Pi + sx) = mass * rotation[sx];
      lin.conserved_gradients(0, Pi + sy) = mass * rotation[sy];
      hessian(sx, Pi + sy) = hessian(Pi + sy, sx) = mass;
      hessian(sy, Pi + sx) = hessian(Pi + sx, sy) = -mass;
    }
    lin.conserved_hessians = {hessian};
  }
  return lin;
}

// ---- the engine model ------------------------------------------------------------------------

LatticeModel::LatticeModel(std::shared_ptr<const Lattice> lattice,
                           std::vector<double> initial_state)
    : lattice_(std::move(lattice)), initial_state_(std::move(initial_state)) {
  if (!initial_state_.empty() && initial_state_.size() != lattice_->state_size()) {
    throw ModelError("lattice model: initial state has " + std::to_string(initial_state_.size()) +
                     " entries, the layout needs " + std::to_string(lattice_->state_size()));
  }
}

void LatticeModel::initial_state(std::span<double> y) const {
  if (initial_state_.empty()) {
    lattice_->rest_state(y);
  } else {
    std::copy(initial_state_.begin(), initial_state_.end(), y.begin());
  }
}

void LatticeModel::rhs(double, std::span<const double> y, std::span<double> dydt) const {
  lattice_->rhs(y, dydt);
}

void LatticeModel::dense_jacobian(double, std::span<const double> y,
                                  Eigen::Ref<Eigen::MatrixXd> jac) const {
  lattice_->dense_jacobian(y, jac);
}

void LatticeModel::sparse_jacobian(double, std::span<const double> y,
                                   std::span<double> values) const {
  lattice_->sparse_jacobian(y, values);
}

std::unique_ptr<Observer> LatticeModel::observer() const {
  return std::make_unique<MaxBondStrainObserver>(lattice_);
}

}  // namespace oddsweep::studies
