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
// curvature of the response over the strain range (a test).
#include "odd_ratio.hpp"

#include "closed_form.hpp"
#include "error.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/SparseLU>

#include <algorithm>
#include <cmath>
#include <limits>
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
      lattice_(std::make_shared<const Lattice>(
          honeycomb(honeycomb_options(shape, material, false)), lattice_parameters(material))),
      kinematics_(lattice_->geometry(),
                  honeycomb_cells(honeycomb_options(shape, material, false))),
      rows_(boundary_rows(lattice_->geometry())), width_(wall_width(shape, material)) {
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
      throw ModelError("odd_ratio: no force balance at imposed strain " +
                       std::to_string(imposed) + " after " + std::to_string(iterations) +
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
    s.sigma_xy -= (constraint_ == RowConstraint::clamped
                       ? dq[driven_of_[lattice_->coordinate(v, 0)]]
                       : 0.0) / width_;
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
  const Eigen::VectorXcd lambda = Eigen::EigenSolver<Eigen::MatrixXd>(J, false).eigenvalues();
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

  const BalancedState t = sliding.tangent(), tc = clamped.tangent();
  c.nu_o_linear = -t.strain.xy / t.strain.yy;
  c.nu_linear = -t.strain.xx / t.strain.yy;
  c.E_linear = t.sigma_yy / t.strain.yy;
  c.K_o_linear = tc.sigma_xy / tc.strain.yy;
  c.relaxation_eigenvalue = sliding.relaxation_eigenvalue();
  return c;
}

double odd_ratio_of(const WallShape& shape, const WallMaterial& material) {
  const BalancedState t = QuasistaticWall(shape, material, RowConstraint::sliding).tangent();
  return -t.strain.xy / t.strain.yy;
}

// ---- the registered model --------------------------------------------------------------------

ModelInfo odd_ratio_info() {
  const CompressionSettings defaults;
  ModelInfo info = wall_model_info(
      "odd_ratio",
      "S2 calibration of the odd wall: quasistatic uniaxial compression by Newton force "
      "balance, nu^o, nu, E (sliding rows) and K^o (clamped rows) against kappa_a; closed form "
      "(docs/physics/odd-wall.md#odd-ratio)",
      {
          {"max_strain", defaults.max_strain, "1", 0, 0.5,
           "largest |imposed strain| dy_top/H of the compression (and of the tension)"},
          {"steps", static_cast<double>(defaults.steps), "1", 1, 1000,
           "quasistatic steps on each side of u_yy = 0", true},
          {"fit_degree", static_cast<double>(defaults.fit_degree), "1", 1, 10,
           "degree of the polynomial fits whose slope at u_yy = 0 is reported", true},
          {"force_tolerance", defaults.force_tolerance, "N", 0, kInfinity,
           "force balance: largest |force| on a free coordinate at the end of each step"},
          {"max_iterations", static_cast<double>(defaults.max_iterations), "1", 1, 1000,
           "Newton iterations allowed per step", true},
      });
  info.observables = {
      {"nu_o", "1", "odd ratio -d u_xy/d u_yy at u_yy = 0 (polynomial fit, sliding rows)"},
      {"nu", "1", "Poisson ratio -d u_xx/d u_yy at u_yy = 0 (polynomial fit, sliding rows)"},
      {"E", "N/m", "Young's modulus d sigma_yy/d u_yy at u_yy = 0 (fit, sliding rows)"},
      {"K_o", "N/m", "odd modulus d sigma_xy/d u_yy at u_yy = 0 (fit, clamped rows)"},
      {"nu_o_linear", "1", "nu_o from the exact tangent at rest"},
      {"nu_linear", "1", "nu from the exact tangent at rest"},
      {"E_linear", "N/m", "E from the exact tangent at rest"},
      {"K_o_linear", "N/m", "K_o from the exact tangent at rest (clamped rows)"},
      {"fit_residual", "1", "rms residual of the polynomial fit of u_xy against u_yy"},
      {"max_force_residual", "N", "largest |force| on a free coordinate over every step"},
      {"max_newton_iterations", "1", "most Newton iterations one step took"},
      {"max_bond_strain", "1", "largest |l/a - 1| over every step"},
      {"relaxation_eigenvalue", "N/m",
       "largest Re eigenvalue of dQ/dq at rest (sliding, translation excluded): < 0, the "
       "overdamped relaxation converges"},
  };
  info.create = [](const ParameterValues& p) -> std::unique_ptr<Model> {
    CompressionSettings s;
    s.max_strain = p("max_strain");
    s.steps = static_cast<int>(p("steps"));
    s.fit_degree = static_cast<int>(p("fit_degree"));
    s.force_tolerance = p("force_tolerance");
    s.max_iterations = static_cast<int>(p("max_iterations"));
    const WallMaterial material = wall_material(p);
    if (!(material.kappa > 0.0)) throw ModelError("odd_ratio: kappa must be positive");
    if (!(s.max_strain > 0.0)) throw ModelError("odd_ratio: max_strain must be positive");
    const WallShape shape = wall_shape(p);
    // The calibration runs in finish(), on the job's thread.
    return std::make_unique<ClosedForm>([shape, material, s](std::span<double> out) {
      const Calibration c = calibrate(shape, material, s);
      // In the order of the observable table above.
      const double values[] = {c.nu_o,         c.nu,
                               c.E,            c.K_o,
                               c.nu_o_linear,  c.nu_linear,
                               c.E_linear,     c.K_o_linear,
                               c.fit_residual, c.max_force_residual,
                               static_cast<double>(c.max_iterations),
                               c.max_bond_strain,
                               c.relaxation_eigenvalue};
      std::copy(std::begin(values), std::end(values), out.begin());
    });
  };
  return info;
}

}  // namespace oddsweep::studies
