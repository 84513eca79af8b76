// The circular chain's dispersion from the lattice (docs/physics/ring-and-flux.md#circular-chain)
// =====================================================================================
//
// The lattice ring (lattice.hpp: geometry::ring(N, a, m), a closed motor ring, bonds of
// stiffness k, no bond damping, no motor saturation) at rest is the regular N-gon. The rotation
// by 2 pi/N about its centre maps it onto itself and vertex j onto j + 1, so its Jacobian J
// (4 N x 4 N, state [q, q'], q = (x_0, y_0, x_1, ...)) commutes with that map: a displacement
//     u_j = e^{i n 2 pi j/N} (rho e_r(phi_j) + t e_phi(phi_j)),
// phi_j the polar angle of vertex j, is carried into one of the same index n. With B the four
// columns (rho, t) of positions and of velocities, J B = B J_n exactly, J_n = B^H J B / N
// (B^H B = N I). The residual |J B - B J_n| / |J B| measures that symmetry (rounding only).
// Each vertex's hinge deviation has the same index n (theta is invariant under rotations).
// J_n's four eigenvalues lambda are the mode's two hinge roots (|lambda| of the hinge
// frequencies) and two bond-stretching roots (|lambda| ~ sqrt(k/m)); omega = i lambda
// (e^{lambda t} = e^{-i omega t}), so a hinge root with Re omega > 0 is a wave towards
// increasing j, counter-clockwise. omega^2 := -omega_+ omega_- (Vieta: the mode's stiffness,
// the plain omega^2 at Gamma = 0). Closed forms: continuum.cpp section 5, exact for the ring of
// N inextensible bonds (ring_mode) and the continuum circle (circle_mode); the lattice
// approaches ring_mode as the bonds stiffen (relative error of order kappa / (k a^2)).
//
// Observables (rad/s, rad^2/s^2; imaginary parts of omega are growth rates, 1/s):
//   omega2_re, omega2_im, omega_plus_re, ..., omega_minus_im   the lattice's
//   ring_omega2_re, ring_omega2_im, ring_plus_re, ..., ring_minus_im   ring_mode's
//   circle_omega2_re, circle_omega2_im   circle_mode's (N -> infinity at fixed n)
//   printed_omega2_im   the Supplementary's printed odd term (its real part is circle_omega2_re)
//   growth_rate         the lattice's max Im omega of the mode
//   ring_kappa_a_threshold  Gamma Omega_n / (2 sin(2 pi n/N)): where ring_mode stops decaying
//   symmetry_residual   |J B - B J_n| / |J B|
// plus is the root with the larger Re omega; of an overdamped pair (Re omega = 0 up to
// rounding) the less damped one, as the principal square root of the closed forms orders them.
#include "circular_chain.hpp"

#include "declare.hpp"
#include "error.hpp"
#include "geometry.hpp"
#include "hardware.hpp"
#include "stateless_model.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <array>
#include <cmath>
#include <complex>
#include <memory>
#include <numbers>
#include <string>
#include <vector>

namespace oddsweep::studies {

LatticeRingMode lattice_ring_mode(const Lattice& ring, int n) {
  const Geometry& g = ring.geometry();
  const auto N = static_cast<int>(g.vertices.size());
  const auto size = static_cast<Eigen::Index>(ring.state_size());
  const auto P = static_cast<Eigen::Index>(ring.coordinates());
  if (P != 2 * N) throw ModelError("circular chain: the ring must have no fixed coordinate");
  std::vector<double> rest(ring.state_size());
  ring.rest_state(rest);
  Eigen::MatrixXd J(size, size);
  ring.dense_jacobian(rest, J);

  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  for (const Vertex& v : g.vertices) centre += Eigen::Vector2d(v.x, v.y) / N;
  Eigen::MatrixXcd B = Eigen::MatrixXcd::Zero(size, 4);
  for (int j = 0; j < N; ++j) {
    const Vertex& v = g.vertices[static_cast<std::size_t>(j)];
    const double phi = std::atan2(v.y - centre.y(), v.x - centre.x());
    const std::complex<double> phase = std::polar(1.0, 2.0 * std::numbers::pi * n * j / N);
    const std::array<Eigen::Vector2d, 2> frame{Eigen::Vector2d(std::cos(phi), std::sin(phi)),
                                               Eigen::Vector2d(-std::sin(phi), std::cos(phi))};
    for (int axis = 0; axis < 2; ++axis) {
      const Eigen::Index row = ring.coordinate(j, axis);
      for (int c = 0; c < 2; ++c) {
        B(row, c) = phase * frame[static_cast<std::size_t>(c)](axis);
        B(P + row, 2 + c) = B(row, c);
      }
    }
  }
  LatticeRingMode mode;
  const Eigen::MatrixXcd JB = J.cast<std::complex<double>>() * B;
  mode.jacobian = B.adjoint() * JB / static_cast<double>(N);
  mode.symmetry_residual = (JB - B * mode.jacobian).norm() / JB.norm();

  Eigen::ComplexEigenSolver<Eigen::Matrix4cd> solver(mode.jacobian, false);
  std::array<std::complex<double>, 4> lambda;
  for (int k = 0; k < 4; ++k) lambda[static_cast<std::size_t>(k)] = solver.eigenvalues()(k);
  std::sort(lambda.begin(), lambda.end(), [](std::complex<double> x, std::complex<double> y) {
    return std::abs(x) < std::abs(y);
  });
  const std::complex<double> i(0.0, 1.0);
  std::complex<double> plus = i * lambda[0], minus = i * lambda[1];
  // plus: the larger Re omega, as the principal root of the closed forms; an overdamped pair
  // (Re omega = 0 up to rounding) is ordered as they order it, the less damped one first
  const double tie = 1e-9 * std::abs(plus - minus);
  if (plus.real() < minus.real() - tie ||
      (std::abs(plus.real() - minus.real()) <= tie && plus.imag() < minus.imag())) {
    std::swap(plus, minus);
  }
  mode.omega = {plus, minus};
  mode.omega2 = -plus * minus;
  return mode;
}

namespace {

struct CircularChainParameters {
  int N, n;
  double a, m, kappa, Gamma, kappa_a, bond_stiffness;
};

struct CircularChainObservables {
  double omega2_re, omega2_im, omega_plus_re, omega_plus_im, omega_minus_re, omega_minus_im,
      ring_omega2_re, ring_omega2_im, ring_plus_re, ring_plus_im, ring_minus_re, ring_minus_im,
      circle_omega2_re, circle_omega2_im, printed_omega2_im, growth_rate, ring_kappa_a_threshold,
      symmetry_residual;
};

const ParameterTable<CircularChainParameters>& circular_chain_parameters() {
  using P = CircularChainParameters;
  static const ParameterTable<P> table =
      ParameterTable<P>()
          .add(&P::N, "N", 12, "1", at_least(4), "vertices of the ring (default: the projectile's)",
               "vertices of the ring")
          .add(&P::n, "n", 2, "1", at_least(2),
               "mode: hinge deviations ~ e^{i n 2 pi j / N}, 2 <= n <= N/2", "mode number n")
          .add(&P::a, "a", hardware::kArm, "m", positive, "bond rest length (arm)")
          .add(&P::m, "vertex_mass", hardware::kVertexMass, "kg", positive, "vertex mass")
          .add(&P::kappa, "kappa", projectile_fit::kHingeStiffness, "N m/rad", positive,
               "hinge bending stiffness (the paper's projectile fit)", "hinge bending stiffness")
          .add(&P::Gamma, "Gamma", projectile_fit::kHingeDamping, "N m s/rad", non_negative,
               "hinge damping (the paper's projectile fit)", "hinge damping")
          .add(&P::kappa_a, "kappa_a", 0.0, "N m/rad", any_value,
               "odd stiffness of Eq. (M1) (+: waves towards increasing j grow)",
               "odd stiffness kappa_a")
          .add(&P::bond_stiffness, "bond_stiffness", 1e7, "N/m", positive,
               "bond stiffness k (the closed forms are its k -> infinity limit)", "bond stiffness");
  return table;
}

const QuantityTable<CircularChainObservables>& circular_chain_observables() {
  using O = CircularChainObservables;
  static const QuantityTable<O> table =
      QuantityTable<O>()
          .add(&O::omega2_re, "omega2_re", "rad^2/s^2", "lattice: Re(-omega_+ omega_-)")
          .add(&O::omega2_im, "omega2_im", "rad^2/s^2", "lattice: Im(-omega_+ omega_-)")
          .add(&O::omega_plus_re, "omega_plus_re", "rad/s", "lattice: Re omega_+")
          .add(&O::omega_plus_im, "omega_plus_im", "1/s", "lattice: Im omega_+")
          .add(&O::omega_minus_re, "omega_minus_re", "rad/s", "lattice: Re omega_-")
          .add(&O::omega_minus_im, "omega_minus_im", "1/s", "lattice: Im omega_-")
          .add(&O::ring_omega2_re, "ring_omega2_re", "rad^2/s^2",
               "inextensible ring of N: Omega_n^2")
          .add(&O::ring_omega2_im, "ring_omega2_im", "rad^2/s^2",
               "inextensible ring of N: Omega_n^2 rho_n")
          .add(&O::ring_plus_re, "ring_plus_re", "rad/s", "inextensible ring of N: Re omega_+")
          .add(&O::ring_plus_im, "ring_plus_im", "1/s", "inextensible ring of N: Im omega_+")
          .add(&O::ring_minus_re, "ring_minus_re", "rad/s", "inextensible ring of N: Re omega_-")
          .add(&O::ring_minus_im, "ring_minus_im", "1/s", "inextensible ring of N: Im omega_-")
          .add(&O::circle_omega2_re, "circle_omega2_re", "rad^2/s^2",
               "continuum circle (N -> infinity at fixed n): Re omega^2",
               "Re omega^2, continuum circle")
          .add(&O::circle_omega2_im, "circle_omega2_im", "rad^2/s^2",
               "continuum circle: Im omega^2")
          .add(&O::printed_omega2_im, "printed_omega2_im", "rad^2/s^2",
               "Im omega^2 as the Supplementary prints it (S1, circle)",
               "Im omega^2 as printed (Supp.)")
          .add(&O::growth_rate, "growth_rate", "1/s", "lattice: max Im omega of mode n")
          .add(&O::ring_kappa_a_threshold, "ring_kappa_a_threshold", "N m/rad",
               "Gamma Omega_n / (2 sin(2 pi n/N)): mode n of the ring of N stops decaying",
               "threshold kappa_a of the ring")
          .add(&O::symmetry_residual, "symmetry_residual", "1",
               "|J B - B J_n| / |J B| of the Fourier reduction (rounding)",
               "rotation-symmetry residual");
  return table;
}

std::unique_ptr<Model> make_circular_chain(const CircularChainParameters& p) {
  const continuum::Chain chain{static_cast<double>(p.N), p.a, p.m, p.kappa, p.Gamma, p.kappa_a};
  const continuum::RingMode discrete = continuum::ring_mode(chain, p.n);  // checks n against N
  const continuum::RingMode circle = continuum::circle_mode(chain, p.n);
  LatticeParameters material;
  material.bond_stiffness = p.bond_stiffness;
  material.hinge_stiffness = p.kappa;
  material.hinge_damping = p.Gamma;
  material.odd_stiffness = p.kappa_a;
  const Lattice lattice(ring(p.N, p.a, p.m, true), material);
  const LatticeRingMode mode = lattice_ring_mode(lattice, p.n);
  CircularChainObservables o{};
  o.omega2_re = mode.omega2.real();
  o.omega2_im = mode.omega2.imag();
  o.omega_plus_re = mode.omega.plus.real();
  o.omega_plus_im = mode.omega.plus.imag();
  o.omega_minus_re = mode.omega.minus.real();
  o.omega_minus_im = mode.omega.minus.imag();
  o.ring_omega2_re = discrete.omega2.real();
  o.ring_omega2_im = discrete.omega2.imag();
  o.ring_plus_re = discrete.omega.plus.real();
  o.ring_plus_im = discrete.omega.plus.imag();
  o.ring_minus_re = discrete.omega.minus.real();
  o.ring_minus_im = discrete.omega.minus.imag();
  o.circle_omega2_re = circle.omega2.real();
  o.circle_omega2_im = circle.omega2.imag();
  o.printed_omega2_im = continuum::circle_omega2_im_printed(chain, p.n);
  o.growth_rate = std::max(mode.omega.plus.imag(), mode.omega.minus.imag());
  o.ring_kappa_a_threshold = continuum::ring_threshold_kappa_a(chain, p.n);
  o.symmetry_residual = mode.symmetry_residual;
  std::vector<double> values(circular_chain_observables().specs().size());
  circular_chain_observables().write(o, values);
  return std::make_unique<StatelessModel>(std::move(values));
}

}  // namespace

ModelInfo circular_chain_info() {
  ModelInfo info;
  info.name = "circular_chain";
  info.summary =
      "the circular chain's dispersion omega^2(n): mode n of the lattice ring's linearisation "
      "beside the closed forms of the ring of N and of the continuum circle (Supplementary S1; "
      "docs/physics/ring-and-flux.md#circular-chain)";
  info.parameters = circular_chain_parameters().specs();
  info.observables = circular_chain_observables().specs();
  info.create = [](const ParameterValues& values) {
    return make_circular_chain(circular_chain_parameters().read(values));
  };
  return info;
}

}  // namespace oddsweep::studies
