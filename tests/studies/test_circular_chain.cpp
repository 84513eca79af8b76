// The circular chain's dispersion (studies/circular_chain.*, continuum.* section 5) against
// facts derived independently of the lattice code:
//   closed form   mode n of the lattice ring's Jacobian (Fourier-reduced by the ring's rotation
//                 symmetry, residual at rounding) is the inextensible ring of N's
//                 omega^2 + i (Gamma/kappa) Omega_n^2 omega - Omega_n^2 (1 + i rho_n) = 0, for
//                 every n, N, kappa_a and Gamma tried, the gap closing as 1 / k;
//   motors        Im omega^2 / Re omega^2 = 2 (kappa_a/kappa) sin(2 pi n/N) exactly; the
//                 Supplementary's printed odd term is (n^2 + 5)/(n^2 - 1) times the lattice's;
//   mirror        kappa_a -> -kappa_a: omega_+ -> -conj(omega_-);
//   continuum     Omega_n^2 of the ring of N tends to the circle's as 1 / N^2;
//   threshold     the closed form Gamma Omega_2 / (2 sin(4 pi/N)) is the free ring's threshold
//                 that the engine locates (6.693808e-3 N m/rad at N = 12, flux_kappa_a.yaml) and
//                 its ratios to the straight chain's (docs/physics/ring-and-flux.md).
#include "circular_chain.hpp"
#include "continuum.hpp"
#include "geometry.hpp"
#include "lattice.hpp"
#include "model_run.hpp"
#include "registry.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>
#include <vector>

namespace oddsweep::studies {
namespace {

constexpr double kPi = std::numbers::pi;

continuum::Chain chain(int N, double kappa_a, double Gamma) {
  continuum::Chain c;
  c.N = N;
  c.kappa_a = kappa_a;
  c.Gamma = Gamma;
  return c;
}

LatticeRingMode lattice_mode(const continuum::Chain& c, int n, double bond_stiffness) {
  LatticeParameters material;
  material.bond_stiffness = bond_stiffness;
  material.hinge_stiffness = c.kappa;
  material.hinge_damping = c.Gamma;
  material.odd_stiffness = c.kappa_a;
  const Lattice lattice(ring(static_cast<int>(c.N), c.a, c.m, true), material);
  return lattice_ring_mode(lattice, n);
}

double relative(std::complex<double> x, std::complex<double> reference) {
  return std::abs(x - reference) / std::abs(reference);
}

TEST(CircularChain, TheLatticeRingsModesAreTheInextensibleRingsClosedForm) {
  double worst = 0;
  for (int N : {5, 12, 13, 24}) {
    for (int n = 2; 2 * n <= N; ++n) {
      for (double kappa_a : {0.0, 9.9e-3, -22e-3}) {
        for (double Gamma : {0.0, 4e-3}) {
          const continuum::Chain c = chain(N, kappa_a, Gamma);
          const LatticeRingMode lattice = lattice_mode(c, n, 1e7);
          const continuum::RingMode closed = continuum::ring_mode(c, n);
          EXPECT_LT(lattice.symmetry_residual, 1e-13) << N << " " << n;
          const double gap = std::max({relative(lattice.omega.plus, closed.omega.plus),
                                       relative(lattice.omega.minus, closed.omega.minus),
                                       relative(lattice.omega2, closed.omega2)});
          worst = std::max(worst, gap);
          EXPECT_LT(gap, 2e-6) << "N " << N << " n " << n << " kappa_a " << kappa_a;
        }
      }
    }
  }
  // The gap is the bonds' compliance: a hundred times stiffer bonds, a hundred times closer.
  const continuum::Chain c = chain(12, 9.9e-3, 4e-3);
  const double soft = relative(lattice_mode(c, 2, 1e5).omega2, continuum::ring_mode(c, 2).omega2);
  const double stiff = relative(lattice_mode(c, 2, 1e7).omega2, continuum::ring_mode(c, 2).omega2);
  EXPECT_NEAR(soft / stiff, 100.0, 1.0);
  EXPECT_GT(worst, 0.0);
}

TEST(CircularChain, TheMotorsShareIsTwoSinOfTheModesStepNotThePrintedOne) {
  for (int N : {12, 48, 96}) {
    for (int n : {2, 3, 6}) {
      const continuum::Chain c = chain(N, 9.9e-3, 0.0);
      const LatticeRingMode lattice = lattice_mode(c, n, 1e7);
      const double rho = lattice.omega2.imag() / lattice.omega2.real();
      // exact up to the bonds' compliance (k = 1e7 N/m); zero for the zig-zag n = N/2
      EXPECT_NEAR(rho, 2 * c.kappa_a / c.kappa * std::sin(2 * kPi * n / N), 1e-5 * rho + 1e-15);
      // Undamped: the two roots are -+ each other, omega^2 their square.
      EXPECT_LT(relative(lattice.omega.plus * lattice.omega.plus, lattice.omega2), 1e-9);
    }
  }
  // The printed (S1) Im omega^2 over the lattice's tends to (n^2 + 5)/(n^2 - 1) (3 at n = 2):
  // the lattice follows rho_n, the printed term would triple the motors' share of n = 2.
  for (int n : {2, 3, 4}) {
    const continuum::Chain c = chain(96, 9.9e-3, 0.0);
    const double ratio =
        continuum::circle_omega2_im_printed(c, n) / lattice_mode(c, n, 1e7).omega2.imag();
    EXPECT_NEAR(ratio, (n * n + 5.0) / (n * n - 1.0), 0.03 * ratio) << n;  // O((n/N)^2) off
  }
}

TEST(CircularChain, MirrorImageExchangesTheBranches) {
  for (int n : {2, 3, 5}) {
    const LatticeRingMode right = lattice_mode(chain(12, 9.9e-3, 4e-3), n, 1e7);
    const LatticeRingMode left = lattice_mode(chain(12, -9.9e-3, 4e-3), n, 1e7);
    EXPECT_LT(relative(left.omega.plus, -std::conj(right.omega.minus)), 1e-9) << n;
    EXPECT_LT(relative(left.omega.minus, -std::conj(right.omega.plus)), 1e-9) << n;
    // for kappa_a > 0 the counter-clockwise wave (Re omega > 0) is the amplified one
    EXPECT_GT(right.omega.plus.imag(), right.omega.minus.imag());
  }
}

TEST(CircularChain, TheRingOfNTendsToTheContinuumCircleAsOneOverNSquared) {
  for (int n : {2, 3}) {
    double previous = 0;
    for (int N : {48, 96, 192, 384}) {
      const continuum::Chain c = chain(N, 9.9e-3, 4e-3);
      const double error =
          continuum::ring_mode(c, n).Omega2 / continuum::circle_mode(c, n).Omega2 - 1.0;
      EXPECT_LT(error, 0.0);  // the discrete ring is softer
      if (previous != 0) {
        EXPECT_NEAR(previous / error, 4.0, 0.1) << n << " " << N;
      }
      previous = error;
      const double rho_error = continuum::ring_mode(c, n).rho / continuum::circle_mode(c, n).rho;
      EXPECT_NEAR(rho_error, 1.0, 2.0 * std::pow(2 * kPi * n / N, 2) / 6.0);
    }
  }
}

TEST(CircularChain, TheClosedFormThresholdIsTheFreeRingsThreshold) {
  const continuum::Chain c = chain(12, 0.0, 4e-3);
  const double threshold = continuum::ring_threshold_kappa_a(c, 2);
  EXPECT_NEAR(std::sqrt(continuum::ring_mode(c, 2).Omega2), 2.8985, 5e-5);
  // The engine's threshold search on the ring of flux_kappa_a.yaml (k = 1e5 N/m) finds
  // 6.693808e-3 (tests/postprocess/test_flux_kappa_a.py): the closed form at k -> infinity.
  EXPECT_NEAR(threshold, 6.693808e-3, 2e-5 * threshold);
  // at the threshold the lattice's mode neither grows nor decays, a Hopf pair at Omega_2
  const LatticeRingMode at = lattice_mode(chain(12, threshold, 4e-3), 2, 1e7);
  EXPECT_NEAR(std::max(at.omega.plus.imag(), at.omega.minus.imag()), 0.0, 1e-6);
  EXPECT_NEAR(at.omega.plus.real(), 2.8985, 5e-4);
  // Its ratio to the straight chain's 2 pi Gamma sqrt(kappa/m) / (N a), tending to the
  // continuum ring's 3 / (2 sqrt 5) (docs/physics/ring-and-flux.md#free-ring-threshold).
  const std::vector<std::pair<int, double>> ratios{
      {12, 0.758}, {24, 0.691}, {48, 0.676}, {96, 0.672}};
  for (const auto& [N, ratio] : ratios) {
    const continuum::Chain ring_of_N = chain(N, 0.0, 4e-3);
    EXPECT_NEAR(
        continuum::ring_threshold_kappa_a(ring_of_N, 2) / continuum::threshold_kappa_a(ring_of_N),
        ratio, 5e-4)
        << N;
  }
  EXPECT_NEAR(3 / (2 * std::sqrt(5.0)), 0.671, 5e-4);
}

TEST(CircularChain, TheRegisteredModelReportsTheLatticeBesideTheClosedForms) {
  const ModelInfo info = circular_chain_info();
  const std::vector<double> o = test_support::closed_form_observables(
      info, {{"N", 24}, {"n", 3}, {"kappa_a", 9.9e-3}, {"Gamma", 4e-3}});
  const auto value = [&](const char* name) {
    return o[static_cast<std::size_t>(info.observable_index(name))];
  };
  EXPECT_NEAR(value("omega2_re"), value("ring_omega2_re"), 2e-6 * value("ring_omega2_re"));
  EXPECT_NEAR(value("omega2_im"), value("ring_omega2_im"), 2e-6 * value("ring_omega2_im"));
  EXPECT_NEAR(value("growth_rate"), value("ring_plus_im"), 2e-6 * std::abs(value("ring_plus_im")));
  EXPECT_LT(value("symmetry_residual"), 1e-13);
  EXPECT_THROW(info.create(test_support::with_overrides(info, {{"N", 12}, {"n", 7}})), ModelError);
}

}  // namespace
}  // namespace oddsweep::studies
