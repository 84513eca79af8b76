// The continuum theory of the paper's Methods as plain functions: the odd chain's dispersion
// (Eqs. (M5)-(M14), (M17)), odd elastic moduli (Eqs. (M26)-(M33), (M35)), the response of
// an odd half plane to a point force (Eq. (5)) and its Rayleigh waves (Eqs. (M43)-(M63)).
// The equations, their derivations and the conventions chosen where the paper is silent or
// inconsistent are written out at the top of continuum.cpp. SI units; 2D elasticity, so
// moduli and stresses are forces per length (N/m) and a point force is a force (N).
#pragma once

#include "hardware.hpp"

#include <Eigen/Dense>

#include <array>
#include <complex>

namespace oddsweep::studies::continuum {

// ---- the odd chain (Eqs. (M5), (M6), (M12), (M14), (M17)) ---------------------------------

/// A chain of N hinged cells of length a, total length L = N a; by default the hardware's
/// cells with the paper's projectile fit of the hinges.
struct Chain {
  double N = 12.0;                                 ///< number of unit cells, N = L / a
  double a = hardware::kArm;                       ///< cell (arm) length, m
  double m = hardware::kVertexMass;                ///< vertex mass, kg
  double kappa = projectile_fit::kHingeStiffness;  ///< hinge bending stiffness, N m/rad
  double Gamma = projectile_fit::kHingeDamping;    ///< hinge damping, N m s/rad
  double kappa_a = 0.0;                            ///< odd stiffness of Eq. (M1), N m/rad
};

/// kappa~_a = kappa_a / (N kappa).
double odd_stiffness_tilde(const Chain& chain);
/// Gamma~ = Gamma / (N^2 a sqrt(kappa m)).
double damping_tilde(const Chain& chain);
/// omega_0 = sqrt(kappa / (m a^2)) / N^2, rad/s: omega = omega_0 omega~.
double frequency_scale(const Chain& chain);

/// The two branches of Eq. (M12), dimensionless, for h ~ exp(i (q~ lambda - omega~ tau)):
/// omega~_+- = -i Gamma~ q~^4 / 2 +- sqrt(-(Gamma~/2)^2 q~^8 + q~^4 + 2 i kappa~_a q~^5),
/// principal square root (real part >= 0).
struct Branches {
  std::complex<double> plus, minus;
};
Branches dispersion(double q_tilde, double kappa_a_tilde, double Gamma_tilde);

/// q~ = sgn(kappa~_a) 4 pi, the ring's second harmonic taken along the direction the odd
/// term amplifies (Eq. (M14)); +4 pi for kappa~_a = 0.
double bifurcation_wavenumber(double kappa_a_tilde);

/// |kappa~_a| at which Im omega~_+ at q~ = sgn(kappa~_a) 4 pi vanishes: 2 pi Gamma~.
double threshold_kappa_a_tilde(double Gamma_tilde);
/// The same in N m/rad: kappa_a,c = N kappa 2 pi Gamma~ = 2 pi Gamma sqrt(kappa/m) / (N a).
double threshold_kappa_a(const Chain& chain);

/// Real first-order form of the Fourier mode h = H(t) e^{i q x}, q = q~ / L, in the state
/// (Re H, Im H, Re H', Im H'): its eigenvalues are -i omega_+-, in 1/s, and their complex
/// conjugates (see continuum.cpp).
Eigen::Matrix4d mode_jacobian(const Chain& chain, double q_tilde);

/// The flux theory line (Eq. (M17)) of the dominant linear mode of the ring's second harmonic.
struct FluxLine {
  double phase_rate = 0;   ///< rad/s: d phi/dt of (S1, S2) (docs/physics/ring-and-flux.md)
  double growth_rate = 0;  ///< d A / dt / A, 1/s
  double flux = 0;         ///< Psi = phase_rate exp(growth_rate t_c), rad/s
};
FluxLine flux_line(const Chain& chain, double t_c);

// ---- the circular chain (Supplementary S1 "Geometry 2: circle"; continuum.cpp, section 5) --

/// Mode n of a closed ring of N inextensible bonds, hinge deviations dtheta_j ~
/// e^{i (n 2 pi j / N - omega t)} (towards increasing j, counter-clockwise, for Re omega > 0):
/// the roots of
///     omega^2 + i (Gamma / kappa) Omega_n^2 omega - Omega_n^2 (1 + i rho_n) = 0,
/// Omega_n the passive frequency, rho_n the motors' share of the mode's stiffness.
struct RingMode {
  double Omega2 = 0;            ///< Omega_n^2, rad^2/s^2
  double rho = 0;               ///< rho_n, dimensionless
  std::complex<double> omega2;  ///< -omega_+ omega_- = Omega_n^2 (1 + i rho_n), rad^2/s^2
  Branches omega;               ///< the roots, rad/s (principal square root: Re plus >= 0)
};
/// The ring of N discrete cells, exact for every N and 2 <= n <= N/2:
/// Omega_n^2 = 32 kappa sin^2(n pi/N) / (m a^2 [csc^2((n+1) pi/N) + csc^2((n-1) pi/N)]),
/// rho_n = 2 (kappa_a / kappa) sin(2 pi n / N).
RingMode ring_mode(const Chain& chain, int n);
/// Its continuum limit at fixed n, R = N a / (2 pi):
/// Omega_n^2 = kappa a^2 n^2 (n^2 - 1)^2 / (m R^4 (n^2 + 1)), rho_n = 2 (kappa_a/kappa) n a / R.
RingMode circle_mode(const Chain& chain, int n);
/// Im omega^2 of the Supplementary's printed circle spectrum,
/// 2 a^3 kappa_a n^3 (n^2 - 1)(n^2 + 5) / (m R^5 (n^2 + 1)): (n^2 + 5)/(n^2 - 1) times
/// circle_mode's (3 times at n = 2); its real part is circle_mode's.
double circle_omega2_im_printed(const Chain& chain, int n);
/// |kappa_a| at which mode n of the discrete ring stops decaying (Im omega_+ = 0):
/// Gamma Omega_n / (2 sin(2 pi n / N)), a Hopf pair at omega = Omega_n.
double ring_threshold_kappa_a(const Chain& chain, int n);

// ---- odd elastic moduli (Eqs. (M26), (M31)-(M33), (M35)) ----------------------------------

/// Coefficients of Eq. (M26), N/m. B = +infinity is the incompressible solid.
struct Moduli {
  double B = 0.0;    ///< bulk modulus
  double mu = 0.0;   ///< shear modulus
  double K_o = 0.0;  ///< odd modulus K^o
};

/// Young's modulus (N/m), Poisson ratio and odd ratio.
struct Ratios {
  double E = 0.0;
  double nu = 0.0;
  double nu_o = 0.0;
};

/// Eqs. (M31)-(M33); B = +infinity gives the limits E = 4 mu (1 + (K^o/mu)^2), nu = 1,
/// nu^o = K^o / mu.
Ratios ratios(const Moduli& moduli);
/// The inverse map: B = E / (2 (1 - nu)) (+infinity at nu = 1), mu = E / (2 (1 + nu) (1 +
/// rho^2)), K^o = rho mu with rho = 2 nu^o / (1 + nu). Needs E > 0, -1 < nu <= 1.
Moduli moduli(const Ratios& ratios);

// ---- point force on the boundary of an odd half plane (Eq. (5)) ------------------------------

/// A force F (N) pushing into the half plane y < 0 at the origin, along -y.
struct PointForce {
  double E = 1.0;     ///< Young's modulus, N/m
  double nu = 1.0;    ///< Poisson ratio (1: incompressible, the paper's case)
  double nu_o = 0.0;  ///< odd ratio
  double F = 1.0;     ///< N, > 0 pushes into the medium
};

/// (u_x, u_y) in m at polar coordinates (r in m, phi in [-pi/2, pi/2] from -y towards +x):
/// x = r sin phi, y = -r cos phi. The logarithm is log(r / 1 m): the field of a point force
/// on a half plane is defined up to a rigid translation (see continuum.cpp).
Eigen::Vector2d displacement(const PointForce& load, double r, double phi);
/// d u_y / d x at (r, phi), dimensionless.
double slope(const PointForce& load, double r, double phi);
/// Mean slope of the surface across a contact of half-width w:
/// (u_y(w, pi/2) - u_y(w, -pi/2)) / (2 w) = nu^o F / (E w).
double contact_tilt(const PointForce& load, double w);

// ---- Rayleigh waves of the incompressible odd half plane (Eqs. (M43)-(M63), nu = 1) -----

/// Which of the paper's two secular cubics: sigma = -1 for Eq. (M62), +1 for Eq. (M63), i.e.
/// K^3 - (6 + 4 i sigma nu^o) K^2 + 4 (1 + i sigma nu^o)(2 + i sigma nu^o) K
///     - 4 (1 + i sigma nu^o)^2 = 0,   K = k~_x^2.
enum class Secular { sec1 = -1, sec2 = +1 };
/// Direction of travel of a surface wave exp(i (k_x x - omega t)), omega > 0.
enum class Travel { left = -1, right = +1 };

/// The three roots K = k~_x^2 of a secular cubic (companion-matrix eigenvalues).
std::array<std::complex<double>, 3> secular_roots(double nu_o, Secular which);

/// Decay exponents beta of the two partial waves exp(i k~ x~ + beta y~) that a wavenumber
/// k~ (with Re k~ != 0) admits, each taken with Re beta >= 0 (decaying into y -> -infinity):
/// the harmonic "pressure" wave (beta^2 = k~^2) and the shear wave (beta^2 = k~^2 - k~_T^2,
/// k~_T^2 = 4 (1 + nu^o^2)). Lengths in units of sqrt(E / (rho omega^2)).
struct DecayExponents {
  std::complex<double> pressure, shear;
};
DecayExponents decay_exponents(std::complex<double> k_tilde, double nu_o);

/// |det S| / (|S11 S22| + |S12 S21|) of the stress-free boundary condition at y = 0 for the
/// decaying pair of partial waves of k~: zero exactly for a Rayleigh wave.
double boundary_residual(std::complex<double> k_tilde, double nu_o);

/// The Rayleigh wavenumber k~_x travelling in the given direction: the root of the secular
/// cubic whose decaying partial waves satisfy the boundary condition (Eq. (M63) for right,
/// Eq. (M62) for left travel). Throws ModelError if no root passes.
std::complex<double> rayleigh_wavenumber(double nu_o, Travel travel);

/// q~_x = -Im k~_x: the surface amplitude grows as exp(q~_x x~). The same for both directions.
double rayleigh_growth(double nu_o);

}  // namespace oddsweep::studies::continuum
