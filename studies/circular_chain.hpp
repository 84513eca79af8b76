// The circular chain's dispersion (docs/physics/ring-and-flux.md#circular-chain; the paper's
// Supplementary S1 "Geometry 2: circle" and its figure of the ring's modes): mode n of the
// lattice ring's linearisation against the closed forms of continuum.hpp (ring_mode,
// circle_mode). The reduction by the ring's rotation symmetry is described in
// circular_chain.cpp.
#pragma once

#include "continuum.hpp"
#include "lattice.hpp"
#include "registry.hpp"

#include <Eigen/Dense>

namespace oddsweep::studies {

/// Mode n of a lattice built on geometry::ring(N, ...): the lattice's Jacobian at rest
/// restricted to the displacements e^{i n 2 pi j / N} (radial, tangential; positions then
/// velocities), 4 x 4 complex, and its two hinge roots.
struct LatticeRingMode {
  Eigen::Matrix4cd jacobian;     ///< B^H J B / N, B the four Fourier columns
  double symmetry_residual = 0;  ///< |J B - B jacobian| / |J B|: 0 for an exact symmetry
  continuum::Branches omega;     ///< omega = i lambda of the two hinge roots (smallest |lambda|),
                                 ///< plus with the larger Re omega, rad/s
  std::complex<double> omega2;   ///< -omega_+ omega_-, rad^2/s^2
};
LatticeRingMode lattice_ring_mode(const Lattice& ring, int n);

/// `circular_chain`: the lattice ring of N (bonds of finite stiffness) and the closed forms of
/// its mode n, side by side.
ModelInfo circular_chain_info();

}  // namespace oddsweep::studies
