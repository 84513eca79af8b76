// Tests of the continuum theory (studies/continuum.*, studies/continuum_models.cpp) against
// facts derived independently of the code under test:
//   chain     the roots of the quadratic (*) through Vieta's relations; the 4 x 4 mode matrix
//             built from Eq. (M5)'s dimensional coefficients against omega_0 omega~; the threshold
//             located by the engine (locate_threshold, growth_rate criterion) against the closed
//             form 2 pi Gamma sqrt(kappa/m) / (N a); kappa_a -> -kappa_a; the sign of the flux
//             from the ring's S1, S2 (Eqs. (M15)-(M16)) evaluated on a travelling wave of the
//             12 hinges;
//   moduli    round trips; E, nu, nu^o measured as a uniaxial test of the stiffness tensor
//             Eq. (M26) built index by index; the B -> infinity limits;
//   point     Eq. (5) at nu = 1; the log r law; the strains of the displacement (finite
//   force     differences) against the compliance of Eq. (M26) applied to the Flamant stress; the
//             slope by finite differences; the contact tilt;
//   Rayleigh  the classical incompressible root at nu^o = 0 (x^3 - 8 x^2 + 24 x - 16 = 0); the
//             paper's own boundary functions g^{--}, g^{+-}; the uniqueness of the kept root;
//             q~_x odd in nu^o; left = -conj(right).
#include "continuum.hpp"
#include "continuum_models.hpp"
#include "error.hpp"
#include "integrate.hpp"
#include "model_run.hpp"
#include "plan.hpp"
#include "registry.hpp"
#include "search.hpp"
#include "study.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <numbers>
#include <vector>

namespace oddsweep::studies::continuum {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr std::complex<double> kI{0.0, 1.0};

/// The paper's projectile fit (Methods): N = 12, a = 0.075 m, m = 0.2 kg, kappa = 20e-3,
/// Gamma = 4e-3.
Chain paper_chain(double kappa_a) {
  Chain chain;
  chain.kappa_a = kappa_a;
  return chain;
}

/// Observables of a registered closed-form model at the given parameter overrides, evaluated
/// the way the engine evaluates one job.
std::vector<double> evaluate(const ModelInfo& info, const test_support::Overrides& overrides) {
  const std::unique_ptr<Model> model = info.create(test_support::with_overrides(info, overrides));
  Integrator integrator(info.integrator);
  const RunResult run = integrator.run(*model, info, false);
  EXPECT_EQ(run.status, JobStatus::ok) << run.message;
  EXPECT_EQ(run.stats.steps, 0);
  return run.observables;
}

double observable(const ModelInfo& info, const std::vector<double>& values, const char* name) {
  return values[static_cast<std::size_t>(info.observable_index(name))];
}

// ---- chain -------------------------------------------------------------------------------

TEST(ChainDispersion, BranchesAreTheRootsOfTheQuadratic) {
  // omega^2 + i G q^4 omega - q^4 - 2 i k q^5 = 0: sum -i G q^4, product -(q^4 + 2 i k q^5).
  for (const double q : {4 * kPi, -4 * kPi, 2 * kPi, 1.3}) {
    for (const double k : {0.0, 0.03, -0.05, 0.2}) {
      for (const double G : {0.0, 0.0058560697410525555, 0.05}) {
        const Branches w = dispersion(q, k, G);
        const double q4 = std::pow(q, 4);
        const std::complex<double> sum = -kI * G * q4;
        const std::complex<double> product = -(q4 + 2.0 * kI * k * q4 * q);
        const double scale = std::max(std::abs(w.plus), std::abs(w.minus));
        EXPECT_LT(std::abs(w.plus + w.minus - sum), 1e-12 * scale);
        EXPECT_LT(std::abs(w.plus * w.minus - product), 1e-12 * scale * scale);
        EXPECT_GE(w.plus.real(), w.minus.real());  // principal square root: Re >= 0
      }
    }
  }
}

TEST(ChainDispersion, ModeMatrixEigenvaluesAreMinusIOmegaAndTheirConjugates) {
  // The 4 x 4 matrix uses Eq. (M5)'s dimensional coefficients; Eq. (M12) uses the
  // dimensionless groups: they agree only if kappa~_a, Gamma~ and omega_0 are right.
  for (const double kappa_a : {9.9e-3, -9.9e-3, 3e-3, 0.0}) {
    const Chain chain = paper_chain(kappa_a);
    for (const double q : {4 * kPi, -4 * kPi, 6 * kPi}) {
      const Branches w = dispersion(q, odd_stiffness_tilde(chain), damping_tilde(chain));
      const double omega_0 = frequency_scale(chain);
      std::vector<std::complex<double>> expected = {-kI * omega_0 * w.plus, -kI * omega_0 * w.minus,
                                                    std::conj(-kI * omega_0 * w.plus),
                                                    std::conj(-kI * omega_0 * w.minus)};
      const Eigen::Vector4cd lambda =
          Eigen::EigenSolver<Eigen::Matrix4d>(mode_jacobian(chain, q)).eigenvalues();
      const double scale = lambda.cwiseAbs().maxCoeff();
      for (Eigen::Index k = 0; k < 4; ++k) {
        const auto nearest = std::min_element(
            expected.begin(), expected.end(), [&](std::complex<double> a, std::complex<double> b) {
              return std::abs(a - lambda(k)) < std::abs(b - lambda(k));
            });
        EXPECT_LT(std::abs(*nearest - lambda(k)), 1e-12 * scale)
            << "kappa_a " << kappa_a << " q " << q << " lambda " << lambda(k);
        expected.erase(nearest);
      }
    }
  }
}

TEST(ChainDispersion, EngineThresholdMatchesTheClosedForm) {
  ModelRegistry registry;
  registry.add(chain_dispersion_info());
  const ModelInfo& info = registry.find("chain_dispersion");
  const Chain chain = paper_chain(0.0);
  // omega~ real in (*): omega~^2 = q~^4 and Gamma~ q~^4 omega~ = 2 kappa~_a q~^5, so at
  // q~ = 4 pi kappa~_a = 2 pi Gamma~, omega~ = 16 pi^2; in SI units:
  const double expected =
      2 * kPi * chain.Gamma * std::sqrt(chain.kappa / chain.m) / (chain.N * chain.a);
  const double hopf_frequency = 16 * kPi * kPi * frequency_scale(chain);
  for (const double sign : {+1.0, -1.0}) {
    Study study;
    study.path = "test_continuum";
    study.name = "chain threshold";
    study.model = info.name;
    study.integrator = info.integrator;
    ThresholdSpec spec;
    spec.parameter = "kappa_a";
    spec.lower = sign > 0 ? 1e-3 : -20e-3;
    spec.upper = sign > 0 ? 20e-3 : -1e-3;
    spec.criterion = ThresholdCriterion::growth_rate;
    spec.xtol = 1e-14;
    study.threshold = spec;
    const Plan plan(study, info);
    const ThresholdResult result = locate_threshold(study, info, plan, 1);
    ASSERT_EQ(result.points.size(), 1u);
    const ThresholdPoint& point = result.points.front();
    ASSERT_TRUE(point.found) << point.message;
    EXPECT_NEAR(point.value, sign * expected, 1e-10);
    EXPECT_TRUE(point.hopf);
    EXPECT_NEAR(point.frequency, hopf_frequency, 1e-8 * hopf_frequency);
    EXPECT_NEAR(threshold_kappa_a(chain), expected, 1e-15);
  }
}

TEST(ChainDispersion, GrowthRateVanishesAtTheThresholdAndIsAmplifiedAbove) {
  const ModelInfo info = chain_dispersion_info();
  const double threshold = threshold_kappa_a(paper_chain(0.0));
  const auto growth = [&](double kappa_a) {
    return observable(info, evaluate(info, {{"kappa_a", kappa_a}}), "growth_rate");
  };
  EXPECT_NEAR(growth(threshold), 0.0, 1e-13);
  EXPECT_NEAR(growth(-threshold), 0.0, 1e-13);
  EXPECT_GT(growth(1.1 * threshold), 0.0);
  EXPECT_LT(growth(0.9 * threshold), 0.0);
  EXPECT_NEAR(observable(info, evaluate(info, {}), "kappa_a_threshold"), threshold, 1e-18);
}

TEST(ChainDispersion, MirrorSymmetryKappaA) {
  const double G = damping_tilde(paper_chain(0.0));
  for (const double k : {0.01, 0.0367, 0.1}) {
    // At q~ = sgn(kappa~_a) 4 pi: (kappa~_a, q~) -> (-kappa~_a, -q~) leaves (*) unchanged.
    const Branches up = dispersion(bifurcation_wavenumber(k), k, G);
    const Branches down = dispersion(bifurcation_wavenumber(-k), -k, G);
    EXPECT_EQ(up.plus, down.plus);
    EXPECT_EQ(up.minus, down.minus);
    // At fixed q~ = 4 pi: omega_+-(-kappa) = -conj(omega_-+(kappa)): Re odd, Im even.
    const Branches fixed_up = dispersion(4 * kPi, k, G);
    const Branches fixed_down = dispersion(4 * kPi, -k, G);
    EXPECT_NEAR(fixed_down.plus.real(), -fixed_up.minus.real(), 1e-12 * std::abs(up.plus));
    EXPECT_NEAR(fixed_down.plus.imag(), fixed_up.minus.imag(), 1e-12 * std::abs(up.plus));
    EXPECT_NEAR(fixed_down.minus.real(), -fixed_up.plus.real(), 1e-12 * std::abs(up.plus));
    EXPECT_NEAR(fixed_down.minus.imag(), fixed_up.plus.imag(), 1e-12 * std::abs(up.plus));
  }
  // The flux line: growth even, phase rate and flux odd in kappa_a.
  for (const double kappa_a : {2e-3, 9.9e-3, 15e-3}) {
    const FluxLine plus = flux_line(paper_chain(kappa_a), 1.0);
    const FluxLine minus = flux_line(paper_chain(-kappa_a), 1.0);
    EXPECT_EQ(plus.growth_rate, minus.growth_rate);
    EXPECT_EQ(plus.phase_rate, -minus.phase_rate);
    EXPECT_EQ(plus.flux, -minus.flux);
  }
}

TEST(ChainDispersion, FluxSignFromTheHingeAnglesOfATravellingWave) {
  // kappa_a > 0 amplifies the wave travelling towards increasing hinge index j (Eq. (M5) with x
  // along j). Sample dtheta_j = e^{g t} cos(j pi/3 - W t) with the dominant mode's W, g and
  // reduce it as the lattice does (docs/physics/ring-and-flux.md#flux): S1 = -(1/6) sum
  // cos(j pi/3) dtheta_j, S2 = (1/6) sum sin(j pi/3) dtheta_j, dphi/dt = (S1 S2' - S2 S1') / A^2,
  // dA/dt / A.
  const Chain chain = paper_chain(9.9e-3);
  const Branches w = dispersion(4 * kPi, odd_stiffness_tilde(chain), damping_tilde(chain));
  const std::complex<double> dominant = w.plus.imag() > w.minus.imag() ? w.plus : w.minus;
  ASSERT_GT(dominant.real(), 0.0);  // travels towards +j
  const double W = frequency_scale(chain) * dominant.real();
  const double g = frequency_scale(chain) * dominant.imag();
  const auto shear = [&](double t) {
    double s1 = 0, s2 = 0;
    for (int j = 1; j <= 12; ++j) {
      const double dtheta = std::exp(g * t) * std::cos(j * kPi / 3 - W * t);
      s1 -= std::cos(j * kPi / 3) * dtheta / 6;
      s2 += std::sin(j * kPi / 3) * dtheta / 6;
    }
    return std::complex<double>(s1, s2);
  };
  const double t = 0.7, h = 1e-6;
  const std::complex<double> s = shear(t);
  const std::complex<double> ds = (shear(t + h) - shear(t - h)) / (2 * h);
  const double phase_rate = (s.real() * ds.imag() - s.imag() * ds.real()) / std::norm(s);
  const double amplitude_rate = (s.real() * ds.real() + s.imag() * ds.imag()) / std::norm(s);
  const FluxLine line = flux_line(chain, 1.0);
  EXPECT_NEAR(line.phase_rate, phase_rate, 1e-6 * std::abs(phase_rate));
  EXPECT_NEAR(line.growth_rate, amplitude_rate, 1e-6 * std::abs(phase_rate));
  EXPECT_LT(line.flux, 0.0);
  EXPECT_NEAR(line.flux, phase_rate * std::exp(amplitude_rate * 1.0), 1e-6 * std::abs(line.flux));
  EXPECT_EQ(flux_line(paper_chain(0.0), 1.0).phase_rate, 0.0);  // standing wave
}

// ---- odd moduli ----------------------------------------------------------------------------

TEST(OddModuli, RoundTrips) {
  for (const Moduli m :
       {Moduli{1000, 10, 5}, Moduli{3, 2, -1.5}, Moduli{1, 1, 0}, Moduli{50, 0.3, 2}}) {
    const Moduli back = moduli(ratios(m));
    EXPECT_NEAR(back.B, m.B, 1e-12 * m.B);
    EXPECT_NEAR(back.mu, m.mu, 1e-12 * m.mu);
    EXPECT_NEAR(back.K_o, m.K_o, 1e-12 * std::max(m.mu, std::abs(m.K_o)));
  }
  for (const Ratios r : {Ratios{40, 0.3, 0.5}, Ratios{2, -0.6, -0.2}, Ratios{7, 1.0, 0.58}}) {
    const Ratios back = ratios(moduli(r));
    EXPECT_NEAR(back.E, r.E, 1e-12 * r.E);
    EXPECT_NEAR(back.nu, r.nu, 1e-12);
    EXPECT_NEAR(back.nu_o, r.nu_o, 1e-12);
  }
  EXPECT_EQ(moduli({7, 1.0, 0.58}).B, std::numeric_limits<double>::infinity());
}

/// Eq. (M26) built index by index, C_ijkl = B d_ij d_kl + mu (d_il d_jk + d_ik d_jl - d_ij d_kl)
/// + K^o E_ijkl, as the 3 x 3 map (u_xx, u_yy, u_xy) -> (s_xx, s_yy, s_xy).
Eigen::Matrix3d stiffness(const Moduli& m) {
  const auto d = [](int i, int j) { return i == j ? 1.0 : 0.0; };
  const auto eps = [](int i, int j) { return i == j ? 0.0 : (i == 0 ? 1.0 : -1.0); };
  const auto c = [&](int i, int j, int k, int l) {
    const double odd = 0.5 * (eps(i, l) * d(j, k) + eps(i, k) * d(j, l) + eps(j, l) * d(i, k) +
                              eps(j, k) * d(i, l));
    return m.B * d(i, j) * d(k, l) +
           m.mu * (d(i, l) * d(j, k) + d(i, k) * d(j, l) - d(i, j) * d(k, l)) + m.K_o * odd;
  };
  const int pairs[3][2] = {{0, 0}, {1, 1}, {0, 1}};
  Eigen::Matrix3d map;
  for (int row = 0; row < 3; ++row) {
    const int i = pairs[row][0], j = pairs[row][1];
    // u_xy enters twice (u_xy = u_yx).
    map(row, 0) = c(i, j, 0, 0);
    map(row, 1) = c(i, j, 1, 1);
    map(row, 2) = c(i, j, 0, 1) + c(i, j, 1, 0);
  }
  return map;
}

TEST(OddModuli, RatiosAreTheUniaxialResponseOfEqEl) {
  // Under uniaxial stress sigma_xx: E = sigma_xx / u_xx, nu = -u_yy / u_xx, and (Eq. (M35) with
  // its factor 1/(2E)) nu^o = u_xy / u_xx; under sigma_yy, nu^o = -u_xy / u_yy (Fig. S3).
  for (const Moduli m : {Moduli{1000, 10, 5}, Moduli{3, 2, -1.5}, Moduli{50, 0.3, 2}}) {
    const Eigen::Matrix3d compliance = stiffness(m).inverse();
    const Eigen::Vector3d along_x = compliance * Eigen::Vector3d(1, 0, 0);
    const Eigen::Vector3d along_y = compliance * Eigen::Vector3d(0, 1, 0);
    const Ratios r = ratios(m);
    EXPECT_NEAR(r.E, 1 / along_x(0), 1e-12 * r.E);
    EXPECT_NEAR(r.nu, -along_x(1) / along_x(0), 1e-12);
    EXPECT_NEAR(r.nu_o, along_x(2) / along_x(0), 1e-12);
    EXPECT_NEAR(r.nu_o, -along_y(2) / along_y(1), 1e-12);
  }
}

TEST(OddModuli, IncompressibleLimits) {
  const double mu = 10, K = 5;
  const Ratios limit = ratios({std::numeric_limits<double>::infinity(), mu, K});
  EXPECT_DOUBLE_EQ(limit.E, 4 * mu * (1 + (K / mu) * (K / mu)));
  EXPECT_DOUBLE_EQ(limit.nu, 1.0);
  EXPECT_DOUBLE_EQ(limit.nu_o, K / mu);
  const Ratios stiff = ratios({1e9, mu, K});  // converges to the limit as 1/B
  EXPECT_NEAR(stiff.E, limit.E, 1e-6);
  EXPECT_NEAR(stiff.nu, 1.0, 1e-7);
  EXPECT_NEAR(stiff.nu_o, limit.nu_o, 1e-7);

  const ModelInfo info = odd_moduli_info();
  const std::vector<double> v = evaluate(info, {{"B", 1e3}, {"mu", mu}, {"K_o", K}});
  EXPECT_DOUBLE_EQ(observable(info, v, "E_incompressible"), 50.0);
  EXPECT_DOUBLE_EQ(observable(info, v, "nu_o_incompressible"), 0.5);
  EXPECT_NEAR(observable(info, v, "nu_o"), 1e3 * K / (mu * (1e3 + mu) + K * K), 1e-15);
}

// ---- point force ---------------------------------------------------------------------------

TEST(PointForce, EqUyAtNuOne) {
  // Eq. (5) with its typos corrected (continuum.cpp): (F/(pi E)) [2 log r + 1 - cos 2 phi +
  // nu^o (sin 2 phi + 2 phi)].
  const PointForce load{12.0, 1.0, 0.2, 3.0};
  for (const auto& [r, phi] : {std::pair{0.1, 0.0}, std::pair{0.37, 0.9}, std::pair{2.0, -1.2}}) {
    const double expected =
        load.F / (kPi * load.E) *
        (2 * std::log(r) + 1 - std::cos(2 * phi) + load.nu_o * (std::sin(2 * phi) + 2 * phi));
    EXPECT_NEAR(displacement(load, r, phi).y(), expected, 1e-15);
  }
  // Directly below the contact the odd term vanishes: u_y = (2F/(pi E)) log r.
  EXPECT_NEAR(displacement(load, 0.5, 0.0).y(), 2 * load.F / (kPi * load.E) * std::log(0.5), 1e-15);
}

TEST(PointForce, LogarithmicInDistance) {
  for (const PointForce load : {PointForce{12, 1, 0.2, 3}, PointForce{5, 0.3, -0.4, 1}}) {
    for (const double phi : {-1.4, -0.3, 0.0, 0.8, kPi / 2}) {
      const Eigen::Vector2d near = displacement(load, 0.05, phi);
      const Eigen::Vector2d far = displacement(load, 0.05 * std::exp(1.0), phi);
      EXPECT_NEAR(far.y() - near.y(), 2 * load.F / (kPi * load.E), 1e-14);
      EXPECT_NEAR(far.x() - near.x(), 0.0, 1e-14);  // u_x depends on phi only
    }
  }
}

TEST(PointForce, StrainsAreTheComplianceOfTheFlamantStress) {
  // sigma = sigma_rr r^ r^, sigma_rr = -2 F cos phi / (pi r); strain from central differences
  // of (u_x, u_y) in Cartesian coordinates, x = r sin phi, y = -r cos phi.
  for (const PointForce load :
       {PointForce{12, 1, 0.2, 3}, PointForce{5, 0.3, -0.4, 1}, PointForce{8, -0.5, 0.7, -2}}) {
    const Moduli m = moduli({load.E, load.nu, load.nu_o});
    const auto u = [&](double x, double y) {
      return displacement(load, std::hypot(x, y), std::atan2(x, -y));
    };
    for (const auto& [r, phi] : {std::pair{0.3, 0.2}, std::pair{1.1, -0.9}, std::pair{0.6, 1.3}}) {
      const double x = r * std::sin(phi), y = -r * std::cos(phi), h = 1e-5;
      const Eigen::Vector2d dx = (u(x + h, y) - u(x - h, y)) / (2 * h);
      const Eigen::Vector2d dy = (u(x, y + h) - u(x, y - h)) / (2 * h);
      const Eigen::Vector3d strain(dx.x(), dy.y(), 0.5 * (dx.y() + dy.x()));
      const double s_rr = -2 * load.F * std::cos(phi) / (kPi * r);
      const Eigen::Vector2d n(std::sin(phi), -std::cos(phi));
      const Eigen::Vector3d stress(s_rr * n.x() * n.x(), s_rr * n.y() * n.y(),
                                   s_rr * n.x() * n.y());
      const double tol = 1e-7 * std::abs(s_rr) / load.E;
      if (std::isinf(m.B)) {  // incompressible: no dilation, deviatoric law of Eq. (M26)
        // On trace-free strains Eq. (M26) without its B term gives the deviatoric stress.
        const Eigen::Vector3d deviatoric =
            stress - 0.5 * (stress(0) + stress(1)) * Eigen::Vector3d(1, 1, 0);
        EXPECT_NEAR(strain(0) + strain(1), 0.0, tol);
        EXPECT_LT((stiffness({0.0, m.mu, m.K_o}) * strain - deviatoric).norm(),
                  1e-7 * std::abs(s_rr));
      } else {
        EXPECT_LT((stiffness(m).inverse() * stress - strain).norm(), tol);
      }
    }
  }
}

TEST(PointForce, SlopeAndContactTilt) {
  for (const PointForce load : {PointForce{12, 1, 0.2, 3}, PointForce{5, 0.3, -0.4, 1}}) {
    for (const auto& [r, phi] : {std::pair{0.3, 0.2}, std::pair{1.1, -0.9}, std::pair{0.6, 0.0}}) {
      const double x = r * std::sin(phi), y = -r * std::cos(phi), h = 1e-6;
      const auto u_y = [&](double px) {
        return displacement(load, std::hypot(px, y), std::atan2(px, -y)).y();
      };
      EXPECT_NEAR(slope(load, r, phi), (u_y(x + h) - u_y(x - h)) / (2 * h), 1e-7);
    }
    // Below the contact the slope is 4 nu^o F / (pi E r): its sign is that of nu^o F.
    EXPECT_NEAR(slope(load, 0.25, 0.0), 4 * load.nu_o * load.F / (kPi * load.E * 0.25), 1e-14);
    EXPECT_NEAR(contact_tilt(load, 0.04), load.nu_o * load.F / (load.E * 0.04), 1e-12);
  }
  const ModelInfo info = point_force_info();
  const std::vector<double> v = evaluate(info, {{"nu_o", 0.2}, {"F", 1.0}, {"r", 0.1}});
  EXPECT_GT(observable(info, v, "contact_tilt"), 0.0);
  EXPECT_LT(observable(info, v, "alpha_specular"), 0.0);  // deflected towards -x
}

// ---- Rayleigh waves ------------------------------------------------------------------------

TEST(RayleighWave, ClassicalIncompressibleRootAtZeroOddRatio) {
  // x = (c_R/c_T)^2 solves x^3 - 8 x^2 + 24 x - 16 = 0 in (0, 1), the classical incompressible
  // Rayleigh equation (a textbook value, 0.912622...): Newton from 0.9.
  double x = 0.9;
  for (int k = 0; k < 50; ++k) x -= (((x - 8) * x + 24) * x - 16) / ((3 * x - 16) * x + 24);
  EXPECT_NEAR(x, 0.912622, 1e-6);
  EXPECT_NEAR(std::sqrt(x), 0.955313, 1e-6);
  // k~ = k sqrt(E/(rho w^2)) with E = 4 mu: k~ = 2 c_T / c_R.
  const std::complex<double> k = rayleigh_wavenumber(0.0, Travel::right);
  EXPECT_NEAR(k.real(), 2 / std::sqrt(x), 1e-9);
  EXPECT_NEAR(k.imag(), 0.0, 1e-12);
  EXPECT_NEAR(rayleigh_wavenumber(0.0, Travel::left).real(), -2 / std::sqrt(x), 1e-9);
}

TEST(RayleighWave, GrowthAtTheSteeringWallsOddRatio) {
  // docs/physics/continuum.md#known-answers and configs/rayleigh_growth.yaml: q~_x at the
  // steering study's largest nu^o (0.283; regression pin): the waves grow towards -x.
  EXPECT_NEAR(rayleigh_growth(0.283), -0.167, 5e-4);
  EXPECT_NEAR(rayleigh_growth(-0.283), 0.167, 5e-4);
}

TEST(RayleighWave, KeptRootsSatisfyThePapersBoundaryFunctions) {
  // Right travel needs r_1 = -i (Im(r k~) < 0 for Re k~ > 0): the paper's g^{--}; left
  // travel r_1 = +i: g^{+-}. Both with the principal square root.
  for (const double n : {-1.0, -0.5, 0.2, 0.5, 1.0}) {
    const auto root = [n](std::complex<double> k) { return std::sqrt(k * k - 4 * (1 + n * n)); };
    const auto g_minus_minus = [&](std::complex<double> k) {
      return 4 * (1 + n * n) + std::pow(k, 4) + 2.0 * (kI * n - 2.0) * k * k +
             (2.0 * kI * n * k - std::pow(k, 3)) * root(k);
    };
    const auto g_plus_minus = [&](std::complex<double> k) {
      return 4 * (1 + n * n) + std::pow(k, 4) - 2.0 * (kI * n + 2.0) * k * k +
             (2.0 * kI * n * k + std::pow(k, 3)) * root(k);
    };
    const std::complex<double> right = rayleigh_wavenumber(n, Travel::right);
    const std::complex<double> left = rayleigh_wavenumber(n, Travel::left);
    EXPECT_LT(std::abs(g_minus_minus(right)), 1e-12 * std::pow(std::abs(right), 4));
    EXPECT_LT(std::abs(g_plus_minus(left)), 1e-12 * std::pow(std::abs(left), 4));
    EXPECT_GT(right.real(), 0.0);
    EXPECT_LT(left.real(), 0.0);
  }
}

TEST(RayleighWave, ExactlyOneRootOfEachCubicIsASurfaceWave) {
  for (int step = -20; step <= 20; ++step) {
    const double n = step / 20.0;
    for (const Travel travel : {Travel::right, Travel::left}) {
      const double s = static_cast<double>(travel);
      for (const Secular which : {Secular::sec1, Secular::sec2}) {
        int passing = 0;
        for (const std::complex<double>& K : secular_roots(n, which)) {
          const std::complex<double> k = s * std::sqrt(K);
          const DecayExponents beta = decay_exponents(k, n);
          if (boundary_residual(k, n) < 1e-10) {
            ++passing;
            EXPECT_GT(beta.pressure.real(), 0.0);
            EXPECT_GT(beta.shear.real(), 0.0);
          }
        }
        // Eq. (M63) carries the right-travelling wave, Eq. (M62) the left one (except at
        // nu^o = 0, where the two cubics coincide).
        const bool carries = (which == Secular::sec2) == (travel == Travel::right);
        EXPECT_EQ(passing, carries || step == 0 ? 1 : 0) << "nu_o " << n;
      }
    }
  }
}

TEST(RayleighWave, GrowthIsOddInTheOddRatio) {
  EXPECT_NEAR(rayleigh_growth(0.0), 0.0, 1e-14);
  for (int step = 1; step <= 20; ++step) {
    const double n = step / 20.0;
    EXPECT_NEAR(rayleigh_growth(-n), -rayleigh_growth(n), 1e-12) << n;
    EXPECT_LT(rayleigh_growth(n), 0.0) << n;  // nu^o > 0: waves grow towards -x
    const std::complex<double> right = rayleigh_wavenumber(n, Travel::right);
    const std::complex<double> left = rayleigh_wavenumber(n, Travel::left);
    EXPECT_NEAR(std::abs(left + std::conj(right)), 0.0, 1e-12) << n;
  }
  const ModelInfo info = rayleigh_wave_info();
  const std::vector<double> v = evaluate(info, {{"nu_o", 0.5}});
  EXPECT_EQ(observable(info, v, "q_x"), rayleigh_growth(0.5));
  EXPECT_EQ(observable(info, v, "k_left_im"), observable(info, v, "k_right_im"));
}

// ---- registration --------------------------------------------------------------------------

TEST(ContinuumModels, AreClosedFormAndRegisterCleanly) {
  ModelRegistry registry;
  for (ModelInfo info :
       {chain_dispersion_info(), odd_moduli_info(), rayleigh_wave_info(), point_force_info()}) {
    const std::vector<double> defaults = info.default_values();
    const ParameterValues values(info.parameters, defaults);
    EXPECT_EQ(info.create(values)->state_size(), 0u) << info.name;
    registry.add(std::move(info));
  }
  EXPECT_EQ(registry.names().size(), 4u);
  const ModelInfo& chain = registry.find("chain_dispersion");
  std::vector<double> values = chain.default_values();
  values[static_cast<std::size_t>(chain.parameter_index("a"))] = 0.0;
  EXPECT_THROW(chain.create(ParameterValues(chain.parameters, values)), ModelError);
}

}  // namespace
}  // namespace oddsweep::studies::continuum
