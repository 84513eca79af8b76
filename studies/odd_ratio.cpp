// Calibration of the odd ratio (paper S2, Fig. S3; docs/physics/odd-wall.md#odd-ratio)
// =====================================================================
//
// The wall of honeycomb_wall.hpp (no anchors) is held between its highest and its lowest row
// of vertices. The bottom row stays at rest; the top row is moved along y by imposed x H,
// H the rest height between the rows, so imposed < 0 compresses. The rows are
//   sliding  y imposed, x free: uniaxial stress, the paper's compression for nu^o, nu, E;
//   clamped  x and y imposed: the compression from whose forces the paper takes K^o.
// Every other coordinate q is free and sits at force balance,
//
//     Q(q) = 0,   Q the lattice's forces (bonds, hinges, odd motors) at zero velocity,
//
// the fixed point of the paper's first-order relaxation eta q' = Q(q). We find it by Newton's
// method, J dq = -Q with J = dQ/dq the lattice's analytic Jacobian (sparse LU), rather than by
// integrating the relaxation: Newton converges quadratically to a stated force tolerance,
// while the relaxation approaches the same point only at its slowest rate, set by the soft
// hinges against the stiff bars (a stiffness ratio k a^2 / kappa ~ 10^3). The two agree
// whenever the relaxation converges at all, i.e. when every eigenvalue of J has a negative
// real part: `relaxation_eigenvalue` reports the largest (a sliding wall's rigid translation
// along x, an exact zero mode, excluded). Force balance: after each step every free
// coordinate carries |Q| <= force_tolerance (1e-10 N by default, about 1e-10 of the hinge force
// scale kappa/a = 0.64 N); `max_force_residual` is the largest over all steps.
//
// Sliding rows leave that translation free: Q sums to zero along x whatever q (internal forces,
// vertical constraints), so J c = 0 and c^T J = 0 for c = the uniform x-translation. We
// solve the bordered system [[J, c], [c^T, 0]] [dq, lambda] = [-Q, 0], which keeps the wall's
// mean x at rest (lambda = 0 at the solution).
//
// A compression runs from rest to imposed = -max_strain and, separately, to +max_strain in
// `steps` steps each, every step starting from the previous balance moved along the tangent
// (below) by the increment, so that Newton starts O(increment^2) from the balance. At each
// balance the strains are averaged over the hexagons (honeycomb_wall.cpp) and the reactions
// on the top row give the stresses per width L = sqrt(3) a columns:
//
//     sigma_yy = -sum_top Q_y / L,   sigma_xy = -sum_top Q_x / L   (the top row's traction).
//
// Observables, slopes at u_yy = 0 of least-squares polynomials of degree fit_degree through
// the 2 steps + 1 balanced states (rest included), u_yy the hexagon average:
//
//     nu^o = -d u_xy / d u_yy,   nu = -d u_xx / d u_yy,   E = d sigma_yy / d u_yy   (sliding)
//     K^o = d sigma_xy / d u_yy                                                  (clamped)
//
// With standard strains Eq. (M35) gives exactly these for a uniform odd solid under uniaxial
// stress (u_xx = -nu u_yy, u_xy = -nu^o u_yy, sigma_yy = E u_yy) and, for a uniform clamped
// compression, sigma_xy = K^o u_yy; the finite wall is not uniform near its free sides and its
// rows, which is why K^o from the clamped rows differs from nu^o mu of the sliding test.
// The *_linear observables are the same slopes from the exact tangent at rest: J dq = -J_d dd
// for the unit imposed displacement dd of the top row, one linear solve (strains and stresses
// are linear functionals of the displacements). The fits and the tangent agree to the
// curvature of the response over the strain range (a test). tangent_only runs the tangents
// alone: the dense relaxation spectrum costs O(n^3), too much for the large walls of
// configs/odd_ratio_sizes.yaml.
//
// The bulk (bulk_response(), model odd_ratio_bulk; docs/physics/odd-wall.md#bulk-limit). A
// material constant does not depend on the sample, and the wall's nu^o does (0.62 for 5 x 10
// hexagons, 0.58 for 23 x 46), so the calibration's limit is taken on the infinite honeycomb
// with the wall's active pattern: one colour class of the 3-colouring powered, rings
// counter-clockwise from the top vertex. It is periodic on a cell of three hexagons, one of
// each colour (centres i e1 + j e2, colour (i - j) mod 3, periods T1 = e1 + e2,
// T2 = 2 e2 - e1): 6 vertices, 9 bars, 18 hinges, one motor at every vertex. An instance of
// cell vertex v at rest position x moves by u_v + G x, u periodic and G the imposed
// macroscopic displacement gradient. At rest
// bars are unstretched and torques vanish, so the forces are linear in (u, G) to first order:
// bar tension k e.(d_j - d_i), hinge torque -kappa dtheta + kappa_a (dtheta_{j-1} -
// dtheta_{j+1}) with dtheta = sum_p g_p . d_p (lattice.hpp's gradient), forces tau g_p. For
// each unit strain u balances every force (the mean translation, a left and right null
// vector, held at 0 by a bordered solve), and the stress is the virial per cell area,
//     sigma = -(1/A) sum_interactions sum_p F_p (x) x_p,
// symmetric because every interaction's forces sum to zero with zero moment. The hexagon-
// averaged strain the walls measure equals the imposed one: each vertex is the centroid of its
// three hexagon centres, so the periodic part of u drops out of the hexagons' fits. From C,
// (sigma_xx, sigma_yy, sigma_xy) = C (u_xx, u_yy, u_xy): uniaxial stress along y (the sliding
// wall's conditions, exact for a uniform solid) gives nu^o, nu, E; u_xx = u_xy = 0 (an
// infinitely wide clamped wall) gives K_o; and the isotropic moduli B, mu, K^o are read off
// and the rest of C checked against them (three-fold symmetry makes a 2D elastic tensor
// isotropic).
#include "odd_ratio.hpp"

#include "eigen_decomposition.hpp"
#include "error.hpp"
#include "stateless_model.hpp"

#include <Eigen/SparseLU>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>
#include <utility>

namespace oddsweep::studies {

namespace {

using SparseMatrix = Eigen::SparseMatrix<double>;
using Triplets = std::vector<Eigen::Triplet<double>>;
/// Backtracking halvings of a Newton step before it is taken as it is.
constexpr int kMaxHalvings = 8;

double largest_magnitude(const Eigen::VectorXd& v) {
  return v.size() ? v.cwiseAbs().maxCoeff() : 0.0;
}

}  // namespace

QuasistaticWall::QuasistaticWall(const WallShape& shape, const WallMaterial& material,
                                 RowConstraint rows)
    : constraint_(rows),
      lattice_(
          std::make_shared<const Lattice>(honeycomb(honeycomb_options(shape, material, false)),
                                          lattice_parameters(material, material.bond_damping))),
      kinematics_(lattice_->geometry(), honeycomb_cells(honeycomb_options(shape, material, false))),
      rows_(boundary_rows(lattice_->geometry())),
      width_(wall_width(shape, material)) {
  const Geometry& g = lattice_->geometry();
  const std::size_t P = lattice_->coordinates();
  std::vector<char> driven(P, 0);
  for (const std::vector<int>* row : {&rows_.top, &rows_.bottom}) {
    for (int v : *row) {
      driven[lattice_->coordinate(v, 1)] = 1;
      if (constraint_ == RowConstraint::clamped) driven[lattice_->coordinate(v, 0)] = 1;
    }
  }
  free_of_.assign(P, -1);
  driven_of_.assign(P, -1);
  for (std::size_t p = 0; p < P; ++p) {
    if (driven[p]) {
      driven_of_[p] = static_cast<int>(driven_.size());
      driven_.push_back(static_cast<int>(p));
    } else {
      free_of_[p] = static_cast<int>(free_.size());
      free_.push_back(static_cast<int>(p));
    }
  }
  mass_.assign(P, 0.0);
  is_x_.assign(P, 0);
  for (std::size_t v = 0; v < g.vertices.size(); ++v) {
    for (int axis = 0; axis < 2; ++axis) {
      mass_[lattice_->coordinate(static_cast<int>(v), axis)] = g.vertices[v].mass;
    }
    is_x_[lattice_->coordinate(static_cast<int>(v), 0)] = 1;
  }
}

std::vector<double> QuasistaticWall::rest() const {
  std::vector<double> y(lattice_->state_size());
  lattice_->rest_state(y);
  std::vector<double> free(free_.size());
  for (std::size_t k = 0; k < free_.size(); ++k) free[k] = y[free_[k]];
  return free;
}

std::vector<double> QuasistaticWall::lattice_state(double imposed,
                                                   const std::vector<double>& free) const {
  std::vector<double> y(lattice_->state_size(), 0.0);
  lattice_->rest_state(y);  // driven coordinates at rest, velocities zero
  for (std::size_t k = 0; k < free_.size(); ++k) y[free_[k]] = free[k];
  for (int v : rows_.top) y[lattice_->coordinate(v, 1)] += imposed * rows_.height;
  return y;
}

std::vector<double> QuasistaticWall::forces(const std::vector<double>& state) const {
  std::vector<double> dydt(state.size());
  lattice_->rhs(state, dydt);
  const std::size_t P = lattice_->coordinates();
  std::vector<double> q(P);
  for (std::size_t p = 0; p < P; ++p) q[p] = mass_[p] * dydt[P + p];
  return q;
}

// dQ/dq over all coordinates, ordered free first, then driven: the lattice's Jacobian block
// d q'' / d q times the masses.
SparseMatrix QuasistaticWall::stiffness(const std::vector<double>& state) const {
  const SparsityPattern& pattern = lattice_->sparsity();
  std::vector<double> values(pattern.nonzeros());
  lattice_->sparse_jacobian(state, values);
  const auto P = static_cast<std::int64_t>(lattice_->coordinates());
  const auto nf = static_cast<int>(free_.size());
  auto order = [&](std::int64_t p) { return free_of_[p] >= 0 ? free_of_[p] : nf + driven_of_[p]; };
  Triplets entries;
  for (std::int64_t c = 0; c < P; ++c) {
    for (auto k = pattern.col_start[c]; k < pattern.col_start[c + 1]; ++k) {
      const std::int64_t r = pattern.row_index[static_cast<std::size_t>(k)];
      if (r < P) continue;
      entries.emplace_back(order(r - P), order(c), mass_[r - P] * values[k]);
    }
  }
  SparseMatrix K(P, P);
  K.setFromTriplets(entries.begin(), entries.end());
  return K;
}

// Solves J x = rhs over the free coordinates; a sliding wall's translation is removed by the
// bordered system (file comment).
Eigen::VectorXd QuasistaticWall::solve(const SparseMatrix& free_block,
                                       const Eigen::VectorXd& rhs) const {
  const Eigen::Index nf = free_block.rows();
  const bool bordered = constraint_ == RowConstraint::sliding;
  const Eigen::Index n = nf + (bordered ? 1 : 0);
  Triplets entries;
  for (Eigen::Index c = 0; c < free_block.outerSize(); ++c) {
    for (SparseMatrix::InnerIterator it(free_block, c); it; ++it) {
      entries.emplace_back(static_cast<int>(it.row()), static_cast<int>(it.col()), it.value());
    }
  }
  if (bordered) {
    for (std::size_t k = 0; k < free_.size(); ++k) {
      if (!is_x_[free_[k]]) continue;
      entries.emplace_back(static_cast<int>(k), static_cast<int>(nf), 1.0);
      entries.emplace_back(static_cast<int>(nf), static_cast<int>(k), 1.0);
    }
  }
  SparseMatrix A(n, n);
  A.setFromTriplets(entries.begin(), entries.end());
  Eigen::SparseLU<SparseMatrix> lu;
  lu.compute(A);
  if (lu.info() != Eigen::Success) {
    throw ModelError("odd_ratio: the stiffness matrix of the wall is singular (" +
                     lu.lastErrorMessage() + ")");
  }
  Eigen::VectorXd b = Eigen::VectorXd::Zero(n);
  b.head(nf) = rhs;
  return lu.solve(b).head(nf);
}

BalancedState QuasistaticWall::measure(double imposed, const std::vector<double>& state) const {
  BalancedState s;
  s.imposed = imposed;
  std::vector<double> u;
  kinematics_.displacements(*lattice_, state, u);
  s.strain = kinematics_.mean_strain(u);
  const std::vector<double> q = forces(state);
  for (int v : rows_.top) {
    s.sigma_xy -= q[lattice_->coordinate(v, 0)] / width_;
    s.sigma_yy -= q[lattice_->coordinate(v, 1)] / width_;
  }
  for (int p : free_) s.force_residual = std::max(s.force_residual, std::abs(q[p]));
  s.max_bond_strain = lattice_->max_bond_strain(state);
  return s;
}

BalancedState QuasistaticWall::balance(double imposed, std::vector<double>& free,
                                       const CompressionSettings& settings) const {
  const auto nf = static_cast<Eigen::Index>(free_.size());
  auto residual = [&](const std::vector<double>& x) {
    const std::vector<double> q = forces(lattice_state(imposed, x));
    Eigen::VectorXd r(nf);
    for (Eigen::Index k = 0; k < nf; ++k) r[k] = q[free_[k]];
    return r;
  };
  Eigen::VectorXd r = residual(free);
  int iterations = 0;
  while (largest_magnitude(r) > settings.force_tolerance) {
    if (iterations == settings.max_iterations) {
      throw ModelError("odd_ratio: no force balance at imposed strain " + std::to_string(imposed) +
                       " after " + std::to_string(iterations) +
                       " Newton iterations (largest force " + std::to_string(largest_magnitude(r)) +
                       " N, tolerance " + std::to_string(settings.force_tolerance) + " N)");
    }
    ++iterations;
    const SparseMatrix J = stiffness(lattice_state(imposed, free)).topLeftCorner(nf, nf);
    const Eigen::VectorXd step = solve(J, -r);
    // Backtracking: halve the step while it does not reduce the largest force.
    std::vector<double> trial(free.size());
    Eigen::VectorXd r_trial;
    double scale = 1.0;
    for (int halving = 0; halving <= kMaxHalvings; ++halving, scale *= 0.5) {
      for (Eigen::Index k = 0; k < nf; ++k) trial[k] = free[k] + scale * step[k];
      r_trial = residual(trial);
      if (largest_magnitude(r_trial) < largest_magnitude(r)) break;
    }
    free = trial;
    r = r_trial;
  }
  BalancedState s = measure(imposed, lattice_state(imposed, free));
  s.iterations = iterations;
  return s;
}

QuasistaticWall::Tangent QuasistaticWall::tangent_field() const {
  Tangent t;
  t.state = lattice_state(0.0, rest());
  t.K = stiffness(t.state);
  const auto nf = static_cast<Eigen::Index>(free_.size());
  const auto nd = static_cast<Eigen::Index>(driven_.size());
  // Unit imposed strain: the top row's y moves by H.
  t.driven = Eigen::VectorXd::Zero(nd);
  for (int v : rows_.top) t.driven[driven_of_[lattice_->coordinate(v, 1)]] = rows_.height;
  t.free = solve(t.K.topLeftCorner(nf, nf), -(SparseMatrix(t.K.topRightCorner(nf, nd)) * t.driven));
  return t;
}

BalancedState QuasistaticWall::tangent() const {
  const Tangent t = tangent_field();
  const auto nf = static_cast<Eigen::Index>(free_.size());
  const auto nd = static_cast<Eigen::Index>(driven_.size());
  // The tangent's displacement field as an offset from rest: strains are linear in it.
  std::vector<double> displaced = t.state;
  for (Eigen::Index k = 0; k < nf; ++k) displaced[free_[k]] += t.free[k];
  for (Eigen::Index k = 0; k < nd; ++k) displaced[driven_[k]] += t.driven[k];
  std::vector<double> u;
  kinematics_.displacements(*lattice_, displaced, u);
  BalancedState s;
  s.imposed = 1.0;
  s.strain = kinematics_.mean_strain(u);
  const Eigen::VectorXd dq = SparseMatrix(t.K.bottomLeftCorner(nd, nf)) * t.free +
                             SparseMatrix(t.K.bottomRightCorner(nd, nd)) * t.driven;
  for (int v : rows_.top) {
    s.sigma_xy -=
        (constraint_ == RowConstraint::clamped ? dq[driven_of_[lattice_->coordinate(v, 0)]] : 0.0) /
        width_;
    s.sigma_yy -= dq[driven_of_[lattice_->coordinate(v, 1)]] / width_;
  }
  return s;
}

std::vector<BalancedState> QuasistaticWall::compression(const CompressionSettings& settings) const {
  if (!(settings.max_strain > 0.0) || settings.steps < 1) {
    throw ModelError("odd_ratio: max_strain must be positive and steps >= 1");
  }
  const Eigen::VectorXd predictor = tangent_field().free;
  std::vector<BalancedState> states;
  for (int side : {-1, 1}) {
    std::vector<double> free = rest();
    std::vector<BalancedState> branch;
    double previous = 0.0;
    for (int k = side < 0 ? 0 : 1; k <= settings.steps; ++k) {
      const double imposed = side * settings.max_strain * k / settings.steps;
      for (std::size_t c = 0; c < free.size(); ++c) {
        free[c] += (imposed - previous) * predictor[static_cast<Eigen::Index>(c)];
      }
      branch.push_back(balance(imposed, free, settings));
      previous = imposed;
    }
    if (side < 0) std::reverse(branch.begin(), branch.end());
    states.insert(states.end(), branch.begin(), branch.end());
  }
  return states;
}

double QuasistaticWall::relaxation_eigenvalue() const {
  const auto nf = static_cast<Eigen::Index>(free_.size());
  Eigen::MatrixXd J = Eigen::MatrixXd(stiffness(lattice_state(0.0, rest())).topLeftCorner(nf, nf));
  if (constraint_ == RowConstraint::sliding) {
    // c is a left and a right null vector of J, so J + s c c^T / |c|^2 moves its eigenvalue
    // from 0 to s and leaves every other one: s far below the spectrum excludes it.
    Eigen::VectorXd c = Eigen::VectorXd::Zero(nf);
    for (Eigen::Index k = 0; k < nf; ++k) c[k] = is_x_[free_[k]] ? 1.0 : 0.0;
    c.normalize();
    const double shift = -2.0 * J.cwiseAbs().rowwise().sum().maxCoeff();
    J += shift * c * c.transpose();
  }
  const Eigen::VectorXcd lambda = eigen_decomposition(J, false).values;
  return lambda.real().maxCoeff();
}

// ---- the calibration -------------------------------------------------------------------------

PolynomialSlope slope_at_zero(const std::vector<double>& x, const std::vector<double>& y,
                              int degree) {
  const auto n = static_cast<Eigen::Index>(x.size());
  if (degree < 1 || n < degree + 1) {
    throw ModelError("odd_ratio: a polynomial of degree " + std::to_string(degree) + " needs " +
                     std::to_string(degree + 1) + " points, got " + std::to_string(n));
  }
  double scale = 0.0;
  for (double v : x) scale = std::max(scale, std::abs(v));
  if (!(scale > 0.0)) throw ModelError("odd_ratio: every abscissa of the fit is zero");
  Eigen::MatrixXd V(n, degree + 1);
  Eigen::VectorXd b(n);
  for (Eigen::Index k = 0; k < n; ++k) {
    double power = 1.0;
    for (int d = 0; d <= degree; ++d, power *= x[k] / scale) V(k, d) = power;
    b[k] = y[k];
  }
  const Eigen::VectorXd c = V.colPivHouseholderQr().solve(b);
  return {c[1] / scale, std::sqrt((V * c - b).squaredNorm() / static_cast<double>(n))};
}

Calibration calibrate(const WallShape& shape, const WallMaterial& material,
                      const CompressionSettings& settings) {
  Calibration c;
  const QuasistaticWall sliding(shape, material, RowConstraint::sliding);
  const QuasistaticWall clamped(shape, material, RowConstraint::clamped);
  std::vector<double> u_yy, u_xx, u_xy, s_yy, clamped_u_yy, clamped_s_xy;
  auto note = [&c](const BalancedState& s) {
    c.max_force_residual = std::max(c.max_force_residual, s.force_residual);
    c.max_iterations = std::max(c.max_iterations, s.iterations);
    c.max_bond_strain = std::max(c.max_bond_strain, s.max_bond_strain);
  };
  for (const BalancedState& s : sliding.compression(settings)) {
    u_yy.push_back(s.strain.yy);
    u_xx.push_back(s.strain.xx);
    u_xy.push_back(s.strain.xy);
    s_yy.push_back(s.sigma_yy);
    note(s);
  }
  for (const BalancedState& s : clamped.compression(settings)) {
    clamped_u_yy.push_back(s.strain.yy);
    clamped_s_xy.push_back(s.sigma_xy);
    note(s);
  }
  const int d = settings.fit_degree;
  const PolynomialSlope shear = slope_at_zero(u_yy, u_xy, d);
  c.nu_o = -shear.slope;
  c.fit_residual = shear.residual;
  c.nu = -slope_at_zero(u_yy, u_xx, d).slope;
  c.E = slope_at_zero(u_yy, s_yy, d).slope;
  c.K_o = slope_at_zero(clamped_u_yy, clamped_s_xy, d).slope;

  const WallTangents t = tangents(sliding, clamped);
  c.nu_o_linear = t.nu_o;
  c.nu_linear = t.nu;
  c.E_linear = t.E;
  c.K_o_linear = t.K_o;
  c.relaxation_eigenvalue = sliding.relaxation_eigenvalue();
  return c;
}

WallTangents tangents(const QuasistaticWall& sliding, const QuasistaticWall& clamped) {
  const BalancedState t = sliding.tangent(), tc = clamped.tangent();
  return {-t.strain.xy / t.strain.yy, -t.strain.xx / t.strain.yy, t.sigma_yy / t.strain.yy,
          tc.sigma_xy / tc.strain.yy};
}

double odd_ratio_of(const WallShape& shape, const WallMaterial& material) {
  const BalancedState t = QuasistaticWall(shape, material, RowConstraint::sliding).tangent();
  return -t.strain.xy / t.strain.yy;
}

// ---- the bulk ----------------------------------------------------------------------------------

namespace {

/// One interaction of the periodic cell: the cell vertices it acts on, with the unwrapped
/// rest positions of their instances.
struct CellBond {
  int i, j;
  Eigen::Vector2d xi, xj;
};
struct CellHinge {
  std::array<int, 3> v;              ///< previous, apex, next (counter-clockwise in its hexagon)
  std::array<Eigen::Vector2d, 3> x;  ///< their instances' rest positions
  int ring = -1, position = 0;       ///< motor ring (the active hexagon: 0) and place 0..5
};

/// The honeycomb of pointy-top hexagons of side a as a cell of three hexagons, one of each
/// colour (file comment): hexagon centres i e1 + j e2 with e1 = (sqrt 3 a, 0),
/// e2 = (sqrt 3 a / 2, 3 a / 2), colour (i - j) mod 3; the cell's periods T1 = e1 + e2 and
/// T2 = 2 e2 - e1 keep the colouring.
struct PeriodicCell {
  Eigen::Matrix2d periods;                ///< columns T1, T2
  std::vector<Eigen::Vector2d> vertices;  ///< rest positions of the cell's six vertices
  std::vector<CellBond> bonds;
  std::vector<CellHinge> hinges;
  double area = 0;
};

PeriodicCell periodic_cell(double a) {
  PeriodicCell cell;
  const Eigen::Vector2d e1(std::sqrt(3.0) * a, 0.0), e2(std::sqrt(3.0) * a / 2, 1.5 * a);
  cell.periods.col(0) = e1 + e2;
  cell.periods.col(1) = 2 * e2 - e1;
  cell.area = std::abs(cell.periods.determinant());
  const Eigen::Matrix2d to_cell = cell.periods.inverse();
  // The index of the cell vertex that the point x is an image of (adding it when new).
  const auto vertex_of = [&](const Eigen::Vector2d& x) {
    for (std::size_t v = 0; v < cell.vertices.size(); ++v) {
      const Eigen::Vector2d shift = to_cell * (x - cell.vertices[v]);
      if ((shift - shift.array().round().matrix()).norm() < 1e-9) return static_cast<int>(v);
    }
    cell.vertices.push_back(x);
    return static_cast<int>(cell.vertices.size() - 1);
  };
  // The three hexagons (0, 0), (1, 0), (2, 0), colours 0, 1, 2; corners counter-clockwise
  // from the top, as the wall's motor rings (geometry.hpp).
  for (int h = 0; h < 3; ++h) {
    const Eigen::Vector2d centre = h * e1;
    std::array<Eigen::Vector2d, 6> x;
    std::array<int, 6> v;
    for (int k = 0; k < 6; ++k) {
      const double angle = std::numbers::pi / 2 + k * std::numbers::pi / 3;
      x[k] = centre + a * Eigen::Vector2d(std::cos(angle), std::sin(angle));
      v[k] = vertex_of(x[k]);
    }
    for (int k = 0; k < 6; ++k) {
      const int prev = (k + 5) % 6, next = (k + 1) % 6;
      cell.hinges.push_back(
          {{v[prev], v[k], v[next]}, {x[prev], x[k], x[next]}, h == 0 ? 0 : -1, k});
      // Each edge belongs to two hexagons: keep it once, by its midpoint modulo the periods.
      const Eigen::Vector2d middle = 0.5 * (x[k] + x[next]);
      const bool seen = std::any_of(cell.bonds.begin(), cell.bonds.end(), [&](const CellBond& b) {
        const Eigen::Vector2d shift = to_cell * (middle - 0.5 * (b.xi + b.xj));
        return (shift - shift.array().round().matrix()).norm() < 1e-9;
      });
      if (!seen) cell.bonds.push_back({v[k], v[next], x[k], x[next]});
    }
  }
  return cell;
}

}  // namespace

BulkResponse bulk_response(const WallMaterial& material) {
  const PeriodicCell cell = periodic_cell(material.a);
  const auto nv = static_cast<Eigen::Index>(cell.vertices.size());
  // Unknowns z = (u_0, ..., u_5, G), the periodic displacements and the 4 entries of the
  // macroscopic displacement gradient G (column-major): an instance at rest position x moves
  // by u_v + G x. Forces and virial stress are linear in z: F = B_F z, sigma = B_S z.
  const Eigen::Index nz = 2 * nv + 4;
  const auto displacement_row = [&](int v, const Eigen::Vector2d& x) {
    Eigen::MatrixXd D = Eigen::MatrixXd::Zero(2, nz);  // d = D z
    D.block(0, 2 * v, 2, 2).setIdentity();
    for (int c = 0; c < 2; ++c)
      D.block(0, 2 * nv + 2 * c, 2, 2) = x[c] * Eigen::Matrix2d::Identity();
    return D;
  };
  Eigen::MatrixXd force = Eigen::MatrixXd::Zero(2 * nv, nz);  // on each cell vertex
  Eigen::MatrixXd stress = Eigen::MatrixXd::Zero(4, nz);      // sigma, column-major
  const auto apply = [&](int v, const Eigen::Vector2d& x, const Eigen::MatrixXd& f) {
    force.middleRows(2 * v, 2) += f;  // f: the force on this instance, 2 x nz
    for (int c = 0; c < 2; ++c) {     // sigma_rc -= f_r x_c / area
      stress.middleRows(2 * c, 2) -= x[c] * f / cell.area;
    }
  };
  for (const CellBond& b : cell.bonds) {  // tension k e.(d_j - d_i), on i along +e
    const Eigen::Vector2d e = (b.xj - b.xi).normalized();
    const Eigen::RowVectorXd tension = material.bond_stiffness * e.transpose() *
                                       (displacement_row(b.j, b.xj) - displacement_row(b.i, b.xi));
    apply(b.i, b.xi, e * tension);
    apply(b.j, b.xj, -e * tension);
  }
  // Linearised angle of each hinge, dtheta = sum_p g_p . d_p (the gradient of lattice.hpp).
  std::vector<Eigen::RowVectorXd> angle;
  std::vector<std::array<Eigen::Vector2d, 3>> gradient;
  for (const CellHinge& h : cell.hinges) {
    const Eigen::Vector2d u = h.x[2] - h.x[1], w = h.x[0] - h.x[1];
    const Eigen::Vector2d gi = Eigen::Vector2d(-w.y(), w.x()) / w.squaredNorm();
    const Eigen::Vector2d gl = -Eigen::Vector2d(-u.y(), u.x()) / u.squaredNorm();
    gradient.push_back({gi, -(gi + gl), gl});
    Eigen::RowVectorXd row = Eigen::RowVectorXd::Zero(nz);
    for (int p = 0; p < 3; ++p)
      row += gradient.back()[p].transpose() * displacement_row(h.v[p], h.x[p]);
    angle.push_back(row);
  }
  // The active hexagon's six hinges, in ring order.
  std::array<std::size_t, 6> ring{};
  for (std::size_t k = 0; k < cell.hinges.size(); ++k) {
    if (cell.hinges[k].ring == 0) ring[cell.hinges[k].position] = k;
  }
  for (std::size_t k = 0; k < cell.hinges.size(); ++k) {
    const CellHinge& h = cell.hinges[k];
    Eigen::RowVectorXd torque = -material.kappa * angle[k];
    // The motors, Eq. (M1) (docs/physics/lattice.md#motors), linear:
    // kappa_a (dtheta_{j-1} - dtheta_{j+1}).
    if (h.ring == 0) {
      torque += material.kappa_a *
                (angle[ring[(h.position + 5) % 6]] - angle[ring[(h.position + 1) % 6]]);
    }
    for (int p = 0; p < 3; ++p) apply(h.v[p], h.x[p], gradient[k][p] * torque);
  }
  // For each unit strain, the u that balances every force, the mean translation held at 0
  // (it is a left and right null vector of the force block: a bordered solve).
  const Eigen::MatrixXd K = force.leftCols(2 * nv), KG = force.rightCols(4);
  Eigen::MatrixXd bordered = Eigen::MatrixXd::Zero(2 * nv + 2, 2 * nv + 2);
  bordered.topLeftCorner(2 * nv, 2 * nv) = K;
  for (Eigen::Index v = 0; v < nv; ++v) {
    for (int c = 0; c < 2; ++c)
      bordered(2 * v + c, 2 * nv + c) = bordered(2 * nv + c, 2 * v + c) = 1;
  }
  const Eigen::FullPivLU<Eigen::MatrixXd> lu(bordered);
  BulkResponse r;
  const std::array<Eigen::Matrix2d, 3> units = {
      (Eigen::Matrix2d() << 1, 0, 0, 0).finished(), (Eigen::Matrix2d() << 0, 0, 0, 1).finished(),
      (Eigen::Matrix2d() << 0, 1, 1, 0).finished()};  // u_xx, u_yy, u_xy = (G_xy + G_yx)/2 = 1
  for (int s = 0; s < 3; ++s) {
    const Eigen::Vector4d g = Eigen::Map<const Eigen::Vector4d>(units[s].data());
    Eigen::VectorXd rhs = Eigen::VectorXd::Zero(2 * nv + 2);
    rhs.head(2 * nv) = -KG * g;
    Eigen::VectorXd z(nz);
    z.head(2 * nv) = lu.solve(rhs).head(2 * nv);
    z.tail(4) = g;
    r.force_residual = std::max(r.force_residual, largest_magnitude(force * z));
    const Eigen::Vector4d sigma = stress * z;  // (xx, yx, xy, yy)
    r.C.col(s) << sigma[0], sigma[3], 0.5 * (sigma[1] + sigma[2]);
  }
  // Uniaxial stress along y: sigma_xx = sigma_xy = 0 at u_yy = 1.
  Eigen::Matrix2d free_block;
  free_block << r.C(0, 0), r.C(0, 2), r.C(2, 0), r.C(2, 2);
  const Eigen::Vector2d lateral =
      free_block.fullPivLu().solve(-Eigen::Vector2d(r.C(0, 1), r.C(2, 1)));
  r.nu = -lateral[0];
  r.nu_o = -lateral[1];
  r.E = r.C(1, 0) * lateral[0] + r.C(1, 1) + r.C(1, 2) * lateral[1];
  r.K_o = r.C(2, 1);
  // Isotropic form: B = (C_xx,xx + C_xx,yy + C_yy,xx + C_yy,yy) / 4 from a dilation; mu and
  // K^o from the shears (u_xx - u_yy = 1 and 2 u_xy = 1).
  const auto response = [&](double xx, double yy, double xy) {
    return Eigen::Vector3d(r.C * Eigen::Vector3d(xx, yy, xy));
  };
  const Eigen::Vector3d dilation = response(0.5, 0.5, 0), shear1 = response(0.5, -0.5, 0),
                        shear2 = response(0, 0, 0.5);
  r.bulk_modulus = 0.5 * (dilation[0] + dilation[1]);
  r.shear_modulus = 0.5 * (shear1[0] - shear1[1]);
  r.odd_shear_modulus = 0.5 * (shear2[0] - shear2[1]);
  Eigen::Matrix3d M;  // rows ((sxx + syy)/2, (sxx - syy)/2, sxy), columns (e0, e1, e2)
  M << r.bulk_modulus, 0, 0, 0, r.shear_modulus, r.odd_shear_modulus, 0, -r.odd_shear_modulus,
      r.shear_modulus;
  Eigen::Matrix3d to_e, from_s;  // e = to_e u, sigma = from_s s
  to_e << 1, 1, 0, 1, -1, 0, 0, 0, 2;
  from_s << 1, 1, 0, 1, -1, 0, 0, 0, 1;
  const Eigen::Matrix3d isotropic = from_s * M * to_e;
  r.anisotropy = (r.C - isotropic).cwiseAbs().maxCoeff() / r.C.cwiseAbs().maxCoeff();
  return r;
}

// ---- the registered model --------------------------------------------------------------------

namespace {

struct OddRatioParameters {
  WallParameters wall;
  CompressionSettings settings;
  bool tangent_only;
};

/// The observables of the calibration; NaN where a run leaves one undefined.
struct OddRatioObservables {
  double nu_o = kNaN, nu = kNaN, E = kNaN, K_o = kNaN, nu_o_linear = kNaN, nu_linear = kNaN,
         E_linear = kNaN, K_o_linear = kNaN, fit_residual = kNaN, max_force_residual = kNaN,
         max_newton_iterations = kNaN, max_bond_strain = kNaN, relaxation_eigenvalue = kNaN;
};

const ParameterTable<CompressionSettings>& compression_parameters() {
  using P = CompressionSettings;
  const CompressionSettings d;
  static const ParameterTable<P> table =
      ParameterTable<P>()
          .add(&P::max_strain, "max_strain", d.max_strain, "1", within(0, 0.5),
               "largest |imposed strain| dy_top/H of the compression (and of the tension)",
               "largest imposed strain")
          .add(&P::steps, "steps", d.steps, "1", within(1, 1000),
               "quasistatic steps on each side of u_yy = 0", "quasistatic steps per side")
          .add(&P::fit_degree, "fit_degree", d.fit_degree, "1", within(1, 10),
               "degree of the polynomial fits whose slope at u_yy = 0 is reported",
               "degree of the polynomial fit")
          .add(&P::force_tolerance, "force_tolerance", d.force_tolerance, "N", non_negative,
               "force balance: largest |force| on a free coordinate at the end of each step",
               "force balance tolerance")
          .add(&P::max_iterations, "max_iterations", d.max_iterations, "1", within(1, 1000),
               "Newton iterations allowed per step");
  return table;
}

const ParameterTable<OddRatioParameters>& odd_ratio_parameters() {
  using P = OddRatioParameters;
  static const ParameterTable<P> table =
      ParameterTable<P>()
          .include(wall_table(), &P::wall)
          .include(compression_parameters(), &P::settings)
          .add(&P::tangent_only, "tangent_only", false,
               "1: only the exact tangents at rest (the *_linear observables, one linear solve "
               "per row constraint; the rest NaN): large walls, whose dense relaxation spectrum "
               "costs O(n^3)",
               "exact tangents only");
  return table;
}

const QuantityTable<OddRatioObservables>& odd_ratio_observables() {
  using O = OddRatioObservables;
  static const QuantityTable<O> table =
      QuantityTable<O>()
          .add(&O::nu_o, "nu_o", "1",
               "odd ratio -d u_xy/d u_yy at u_yy = 0 (polynomial fit, sliding rows)",
               "odd ratio nu_o")
          .add(&O::nu, "nu", "1",
               "Poisson ratio -d u_xx/d u_yy at u_yy = 0 (polynomial fit, sliding rows)",
               "Poisson ratio nu")
          .add(&O::E, "E", "N/m",
               "Young's modulus d sigma_yy/d u_yy at u_yy = 0 (fit, sliding rows)",
               "Young's modulus E")
          .add(&O::K_o, "K_o", "N/m",
               "odd modulus d sigma_xy/d u_yy at u_yy = 0 (fit, clamped rows)", "odd modulus K_o")
          .add(&O::nu_o_linear, "nu_o_linear", "1", "nu_o from the exact tangent at rest")
          .add(&O::nu_linear, "nu_linear", "1", "nu from the exact tangent at rest")
          .add(&O::E_linear, "E_linear", "N/m", "E from the exact tangent at rest")
          .add(&O::K_o_linear, "K_o_linear", "N/m",
               "K_o from the exact tangent at rest (clamped rows)",
               "odd modulus K_o (exact tangent)")
          .add(&O::fit_residual, "fit_residual", "1",
               "rms residual of the polynomial fit of u_xy against u_yy", "rms residual of the fit")
          .add(&O::max_force_residual, "max_force_residual", "N",
               "largest |force| on a free coordinate over every step", "largest force residual")
          .add(&O::max_newton_iterations, "max_newton_iterations", "1",
               "most Newton iterations one step took")
          .add(&O::max_bond_strain, "max_bond_strain", "1", "largest |l/a - 1| over every step")
          .add(&O::relaxation_eigenvalue, "relaxation_eigenvalue", "N/m",
               "largest Re eigenvalue of dQ/dq at rest (sliding, translation excluded): < 0, "
               "the overdamped relaxation converges",
               "largest relaxation eigenvalue");
  return table;
}

struct BulkObservables {
  double nu_o, nu, E, K_o, bulk_modulus, shear_modulus, odd_shear_modulus, anisotropy,
      force_residual;
};

const ParameterTable<WallMaterial>& bulk_parameters() {
  using P = WallMaterial;
  const WallMaterial m = hardware_wall();
  static const ParameterTable<P> table =
      ParameterTable<P>()
          .add(&P::a, "a", m.a, "m", non_negative, "bond (bar) length")
          .add(&P::kappa, "kappa", m.kappa, "N m/rad", non_negative,
               "passive hinge stiffness of every hinge")
          .add(&P::kappa_a, "kappa_a", 0.0, "N m/rad", any_value,
               "odd stiffness of the powered hinges (one hexagon of three, Eq. (M1))",
               "odd stiffness kappa^a")
          .add(&P::bond_stiffness, "bond_stiffness", m.bond_stiffness, "N/m", non_negative,
               "k of the bars");
  return table;
}

const QuantityTable<BulkObservables>& bulk_observables() {
  using O = BulkObservables;
  static const QuantityTable<O> table =
      QuantityTable<O>()
          .add(&O::nu_o, "nu_o", "1",
               "odd ratio -u_xy/u_yy under uniaxial stress along y (the sliding wall's)",
               "odd ratio nu_o")
          .add(&O::nu, "nu", "1", "Poisson ratio -u_xx/u_yy under uniaxial stress along y",
               "Poisson ratio nu")
          .add(&O::E, "E", "N/m", "Young's modulus sigma_yy/u_yy under uniaxial stress along y",
               "Young's modulus E")
          .add(&O::K_o, "K_o", "N/m", "sigma_xy/u_yy at u_xx = u_xy = 0 (the clamped wall's K^o)",
               "odd modulus K^o")
          .add(&O::bulk_modulus, "bulk_modulus", "N/m",
               "B: (sigma_xx + sigma_yy)/2 = B (u_xx + u_yy)", "bulk modulus B")
          .add(&O::shear_modulus, "shear_modulus", "N/m",
               "mu of the shear block [[mu, K^o], [-K^o, mu]]", "shear modulus mu")
          .add(&O::odd_shear_modulus, "odd_shear_modulus", "N/m",
               "K^o of the shear block (= K_o for an isotropic response)", "odd shear modulus K^o")
          .add(&O::anisotropy, "anisotropy", "1",
               "largest deviation of C from the isotropic form, relative",
               "relative anisotropy of C")
          .add(&O::force_residual, "force_residual", "N",
               "largest force left on a cell vertex per unit strain",
               "force residual per unit strain");
  return table;
}

}  // namespace

ModelInfo odd_ratio_info() {
  ModelInfo info;
  info.name = "odd_ratio";
  info.summary =
      "S2 calibration of the odd wall: quasistatic uniaxial compression by Newton force "
      "balance, nu^o, nu, E (sliding rows) and K^o (clamped rows) against kappa_a; closed form "
      "(docs/physics/odd-wall.md#odd-ratio)";
  info.parameters = odd_ratio_parameters().specs();
  info.observables = odd_ratio_observables().specs();
  info.create = [](const ParameterValues& values) -> std::unique_ptr<Model> {
    const OddRatioParameters p = odd_ratio_parameters().read(values);
    const CompressionSettings s = p.settings;
    const WallMaterial material = p.wall.material;
    if (!(material.kappa > 0.0)) throw ModelError("odd_ratio: kappa must be positive");
    if (!(s.max_strain > 0.0)) throw ModelError("odd_ratio: max_strain must be positive");
    const WallShape shape = p.wall.shape;
    if (p.tangent_only) {
      return std::make_unique<StatelessModel>([shape, material](std::span<double> out) {
        const WallTangents t = tangents(QuasistaticWall(shape, material, RowConstraint::sliding),
                                        QuasistaticWall(shape, material, RowConstraint::clamped));
        OddRatioObservables o;
        o.nu_o_linear = t.nu_o;
        o.nu_linear = t.nu;
        o.E_linear = t.E;
        o.K_o_linear = t.K_o;
        odd_ratio_observables().write(o, out);
      });
    }
    // The calibration runs in finish(), on the job's thread.
    return std::make_unique<StatelessModel>([shape, material, s](std::span<double> out) {
      const Calibration c = calibrate(shape, material, s);
      odd_ratio_observables().write({.nu_o = c.nu_o,
                                     .nu = c.nu,
                                     .E = c.E,
                                     .K_o = c.K_o,
                                     .nu_o_linear = c.nu_o_linear,
                                     .nu_linear = c.nu_linear,
                                     .E_linear = c.E_linear,
                                     .K_o_linear = c.K_o_linear,
                                     .fit_residual = c.fit_residual,
                                     .max_force_residual = c.max_force_residual,
                                     .max_newton_iterations = static_cast<double>(c.max_iterations),
                                     .max_bond_strain = c.max_bond_strain,
                                     .relaxation_eigenvalue = c.relaxation_eigenvalue},
                                    out);
    });
  };
  return info;
}

ModelInfo odd_ratio_bulk_info() {
  ModelInfo info;
  info.name = "odd_ratio_bulk";
  info.summary =
      "bulk limit of the odd wall's calibration: the honeycomb with the wall's active "
      "pattern as a periodic cell under imposed macroscopic strain; nu^o, nu, E, K^o "
      "and the isotropic moduli (linear response at rest)";
  info.parameters = bulk_parameters().specs();
  info.observables = bulk_observables().specs();
  info.create = [](const ParameterValues& values) -> std::unique_ptr<Model> {
    // The rest of the material keeps WallMaterial's defaults: the bulk response at rest
    // depends on a, kappa, kappa_a and k only.
    const WallMaterial material = bulk_parameters().read(values);
    if (!(material.a > 0.0 && material.kappa > 0.0 && material.bond_stiffness > 0.0)) {
      throw ModelError("odd_ratio_bulk: a, kappa and bond_stiffness must be positive");
    }
    return std::make_unique<StatelessModel>([material](std::span<double> out) {
      const BulkResponse r = bulk_response(material);
      bulk_observables().write({.nu_o = r.nu_o,
                                .nu = r.nu,
                                .E = r.E,
                                .K_o = r.K_o,
                                .bulk_modulus = r.bulk_modulus,
                                .shear_modulus = r.shear_modulus,
                                .odd_shear_modulus = r.odd_shear_modulus,
                                .anisotropy = r.anisotropy,
                                .force_residual = r.force_residual},
                               out);
    });
  };
  return info;
}

}  // namespace oddsweep::studies
