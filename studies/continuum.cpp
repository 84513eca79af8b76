// The continuum theory of the paper (Methods; docs/physics/continuum.md)
// ==================================================================
//
// 1. The odd chain (Eqs. (M5)-(M14), (M17))
// ----------------------------------------------
// A straight chain of hinged cells of length a, transverse deflection h(x, t), obeys to order
// a^3 (Eq. (M5))
//
//     m h_tt + a^2 kappa h_xxxx + 2 a^3 kappa_a h_xxxxx + a^2 Gamma h_xxxxt = 0,
//
// with x increasing along the hinge index j of the motor law Eq. (M1),
// tau_j = kappa_a (dtheta_{j-1} - dtheta_{j+1}) (docs/physics/lattice.md#motors). Derivation of
// that orientation: with dtheta_j = s (h_{j+1} - 2 h_j + h_{j-1}) / a (s = +-1, the sign
// convention of the angle), F_k = sum_j tau_j d theta_j / d h_k = (s/a) (tau_{k-1} - 2 tau_k +
// tau_{k+1}), so m h_k'' = (kappa_a/a^2) D(h_{k-1} - h_{k+1}) - (kappa/a^2) D h_k + ..., D the
// second difference (s^2 = 1: independent of the angle convention). With h_{k-1} - h_{k+1}
// -> -2 a h_x and D -> a^2 d_x^2 this is Eq. (M5). In Eq. (M6)'s variables lambda = x / L,
// tau = omega_0 t, L = N a,
//
//     kappa~_a = kappa_a / (N kappa),  Gamma~ = Gamma / (N^2 a sqrt(kappa m)),
//     omega_0 = sqrt(kappa / (m a^2)) / N^2,
//
// and h ~ exp(i (q~ lambda - omega~ tau)) gives
//
//     omega~^2 + i Gamma~ q~^4 omega~ - q~^4 - 2 i kappa~_a q~^5 = 0,          (*)
//
// whose roots are Eq. (M12) (principal square root: Re omega~_+ >= 0). At
// q~ = sgn(kappa~_a) 4 pi the radicand has Im = 2 |kappa~_a| (4 pi)^5 >= 0, so Im omega~_+ >=
// Im omega~_-: omega~_+ is the mode Eq. (M14) follows. Symmetries: (*) is invariant under
// (kappa~_a, q~) -> (-kappa~_a, -q~), so omega~_+- at sgn(kappa~_a) 4 pi are even in kappa_a
// and the phase velocity Re omega~ / q~ is odd; at fixed q~, omega~_+-(-kappa~_a) =
// -conj(omega~_-+(kappa~_a)): Re odd, Im even, branches exchanged.
//
// Threshold (closed form). omega~ real in (*): the real part gives omega~^2 = q~^4, the
// imaginary part Gamma~ q~^4 omega~ = 2 kappa~_a q~^5, so omega~ = 2 kappa~_a q~ / Gamma~ and
// kappa~_a^2 = Gamma~^2 q~^2 / 4: at q~ = sgn(kappa~_a) 4 pi
//
//     |kappa~_a,c| = 2 pi Gamma~,   kappa_a,c = 2 pi Gamma sqrt(kappa / m) / (N a),
//
// crossing at omega~ = q~^2 = 16 pi^2 (a Hopf pair at omega = 16 pi^2 omega_0).
//
// Linearisation. The Fourier mode h = H(t) e^{i q x}, q = q~ / L, obeys the complex ODE
//     H'' + c H' + (k_r + i k_i) H = 0,
//     c = a^2 Gamma q^4 / m,  k_r = a^2 kappa q^4 / m,  k_i = 2 a^3 kappa_a q^5 / m,
// which in the real state y = (Re H, Im H, Re H', Im H') reads
//     y1' = y3,  y2' = y4,
//     y3' = -k_r y1 + k_i y2 - c y3,
//     y4' = -k_i y1 - k_r y2 - c y4.
// H = e^{lambda t} with lambda = -i omega gives omega^2 + i c omega - (k_r + i k_i) = 0,
// i.e. (*) times omega_0^2: the eigenvalues are -i omega_0 omega~_+-. A real 4 x 4 matrix that
// realifies a complex 2 x 2 one has, besides those, their conjugates conj(-i omega) =
// -i (-conj omega): the frequencies -conj(omega~_+-) solve (*) at -q~, i.e. they are the
// e^{-i q x} halves (H-bar) of the same real wave h = H e^{i q x} + c.c. and carry the same
// growth rates. So the spectrum is even in q~ (hence in kappa_a), every growth rate appears
// twice, and the largest Re(lambda) is max Im omega, in 1/s.
//
// Flux (Eq. (M17)) and its sign. On the ring of N = 12 hinges listed counter-clockwise
// (docs/physics/lattice.md#hinges), j increases counter-clockwise, and lambda = j / N, so
// q~ = 4 pi is the ring's second harmonic e^{i j pi / 3}. A travelling wave
// dtheta_j = A cos(j pi/3 - chi(t)) has (Eqs. (M15)-(M16):
// S1 = -(1/6) sum cos(j pi/3) dtheta_j, S2 = (1/6) sum sin(j pi/3) dtheta_j; sum cos^2 = 6,
// sum sin cos = 0) S1 = -A cos chi, S2 = A sin chi, so phi = atan2(S2, S1) = pi - chi:
//
//     a wave travelling towards increasing j (counter-clockwise) turns phi clockwise,
//     d phi / dt = -d chi / dt.
//
// The mode e^{i (q~ lambda - omega~ tau)} with q~ = 4 pi s (s = +-1) has chi = s omega_0
// Re(omega~) t (up to a constant), so d phi / dt = -s omega_0 Re omega~ and
// d A / dt / A = omega_0 Im omega~. The theory line is that of the dominant mode (the larger
// Im omega~ at q~ = +-4 pi, which is omega~_+ at s = sgn(kappa~_a)): the limit of the window
// averages of Eq. (M17) once the decaying partner of the initial standing wave has died out:
//
//     phase_rate = -sgn(kappa~_a) omega_0 Re omega~_+(sgn(kappa~_a) 4 pi),
//     growth_rate = omega_0 Im omega~_+(sgn(kappa~_a) 4 pi),
//     Psi = phase_rate exp(growth_rate t_c).
//
// For kappa_a > 0 the amplified wave travels counter-clockwise (the paper's Fig. 3c), so with
// the paper's S1 (its minus sign included) Psi < 0 for kappa_a > 0 and Psi is odd in kappa_a.
// At kappa_a = 0 both travelling waves are equally damped and the standing wave has
// d phi / dt = 0 (docs/physics/ring-and-flux.md#flux): phase_rate = 0 there, the line jumps
// across kappa_a = 0.
//
// 2. Odd moduli (Eqs. (M26)-(M33), (M35))
// ---------------------------------------
// sigma_ij = C_ijkl u_kl with C = B d_ij d_kl + mu (d_il d_jk + d_ik d_jl - d_ij d_kl) +
// K^o E_ijkl, i.e. (p, s1, s2) = 2 [[B, 0, 0], [0, mu, K^o], [0, -K^o, mu]] (d, u1, u2) with
// p = sigma_xx + sigma_yy, s1 = sigma_xx - sigma_yy, s2 = 2 sigma_xy, d = u_kk,
// u1 = u_xx - u_yy, u2 = 2 u_xy. Its inverse, d = p / (2B) and (u1, u2) =
// [[mu, -K^o], [K^o, mu]] (s1, s2) / (2 (mu^2 + K^o^2)), written as
//
//     u_ij = (1 / (2E)) { (1 - nu) d_ij d_mn + (1 + nu)(d_im d_jn + d_in d_jm - d_ij d_mn)
//                         - 2 nu^o E_ijmn } sigma_mn,
//
// gives Eqs. (M31)-(M33) (E = 2 B (1 - nu), (1 + nu)/E = mu / (2 (mu^2 + K^o^2)),
// 2 nu^o / E = K^o / (2 (mu^2 + K^o^2))). Note the factor 1/(2E): the paper's Eq. (M35) prints
// 1/E, which is twice the inverse of Eq. (M26) with E of Eq. (M31) (check the trace: it would give
// E = 4 B (1 - nu), not Eq. (M31)'s 2 B (1 - nu); at K^o = 0 Eq. (M31) is the standard 2D Young's
// modulus 4 B mu / (B + mu)). We keep Eq. (M31) and use the true inverse. The forward map is
// evaluated in the form E = 4 (mu^2 + K^o^2) / (mu + (mu^2 + K^o^2)/B) etc., exact also at
// B = +infinity (the incompressible limits). The inverse map: B = E / (2 (1 - nu)),
// K^o / mu = 2 nu^o / (1 + nu), mu = E / (2 (1 + nu)(1 + (K^o/mu)^2)).
//
// 3. Point force on an odd half plane (Eq. (5))
// -------------------------------------------
// A force F pushes along -y at the origin on the boundary of y < 0. Polar coordinates about
// it: phi from the direction of the force (-y) towards +x, x = r sin phi, y = -r cos phi,
// r^ = (sin phi, -cos phi), phi^ = (cos phi, sin phi) ((r, phi) right-handed, eps_rphi = 1).
// The Flamant stress sigma_rr = -2 F cos phi / (pi r), sigma_rphi = sigma_phiphi = 0 (from
// chi = -F r phi cos phi / pi) is independent of the moduli. The compliance above gives
// u_rr = sigma_rr / E, u_phiphi = -nu sigma_rr / E, u_rphi = nu^o sigma_rr / E, solved with
// c = 2 F / (pi E) by
//
//     u_r   = c [ -log r cos phi + (nu - 1)/2 phi sin phi - nu^o (sin phi + phi cos phi) ]
//     u_phi = c [ (1 + nu + 2 log r)/2 sin phi + (nu - 1)/2 phi cos phi + nu^o phi sin phi ]
//
// (substitute to check), hence u_y = -u_r cos phi + u_phi sin phi and u_x = u_r sin phi +
// u_phi cos phi:
//
//     u_y = (F / (pi E)) [ 2 log r + (1 + nu) sin^2 phi + nu^o (sin 2 phi + 2 phi) ],
//     u_x = (F / (pi E)) [ (1 + nu)/2 sin 2 phi + (nu - 1) phi - 2 nu^o sin^2 phi ],
//
// at nu = 1: u_y = (F / (pi E)) [2 log r + 1 - cos 2 phi + nu^o (sin 2 phi + 2 phi)]. Two
// differences from Eq. (5) as printed, both typos: (i) the odd term is nu^o (sin 2 phi + 2 phi),
// not nu^o (sin 2 phi + 2) (the Methods' own u_r, u_phi give 2 phi; a constant 2 nu^o would be
// a rigid shift); (ii) the prefactor is F / (pi E), not 2 F / (pi E): the paper's strains
// (u_rr = -4 F cos phi / (pi E r), ...) come from its Eq. (M35), twice the true compliance; with
// E of Eq. (M31) the Flamant log term is the standard (2 F / (pi E)) log r. (The Methods' u_r
// also drops the phi of its (nu - 1)/2 phi sin phi term; it vanishes at nu = 1.)
// Gauges: log r is log(r / 1 m), a rigid translation; the local rotation of this field,
// (curl u)/2 = c (sin phi + nu^o cos phi) / r, vanishes at infinity, which fixes the rigid
// rotation (a rotation would shift d u_y / d x by a constant and could flip its sign).
//
// Slope, from d_x = sin phi d_r + (cos phi / r) d_phi:
//
//     d u_y / d x = (c / r) [ sin phi + (1 + nu) sin phi cos^2 phi + 2 nu^o cos^3 phi ],
//
// 2 nu^o c / r directly below the contact (phi = 0): the slope is proportional to nu^o. On the
// surface (phi = +-pi/2) u_y = c [log |x| + (1 + nu)/2 +- nu^o pi / 2]: the side x > 0 stands
// higher by pi nu^o c, so across a contact of half-width w the surface tilts by
// (u_y(w, pi/2) - u_y(w, -pi/2)) / (2 w) = nu^o F / (E w). Steering: a contact surface rising
// towards +x (tilt > 0) has its outward normal (-tilt, 1) leaning towards -x; the contact
// force on the projectile, along that normal, pushes it towards -x. So nu^o > 0 deflects the
// projectile towards -x: with alpha the angle of the outgoing velocity from the vertical,
// positive towards +x, sgn(alpha) = -sgn(slope) = -sgn(nu^o). A specular bounce off the
// tilted contact would leave at alpha = -2 atan(tilt) (a sign estimate, not a prediction of
// the inelastic impact); the projectile itself is turned the other way, counter-clockwise for
// tilt > 0, as it settles on the tilted surface.
//
// 4. Rayleigh waves of the incompressible odd half plane (Eqs. (M43)-(M63))
// ----------------------------------------------------------------------------
// rho u_tt = div sigma in y < 0, sigma_yi(0) = 0, u -> 0 as y -> -infinity. nu = 1 (B -> inf),
// the paper's incompressible limit (its honeycomb wall): the sigma^o, the secular cubics and
// the explicit partial waves below hold there only. Then u = (psi_y, -psi_x) and
// sigma_ij = -P d_ij + mu (d_i u_j + d_j u_i) + K^o E_ijkl u_kl, with
// K^o E_ijkl u_kl: sigma^o_xx = -sigma^o_yy = K^o u2, sigma^o_xy = -K^o u1, u1 = 2 psi_xy,
// u2 = psi_yy - psi_xx. Its divergence is -K^o grad(lap psi), a gradient: in the bulk the odd
// modulus only renormalises the pressure, Pi = P + K^o lap psi, and
//     rho u_tt = -grad Pi + mu lap u.
// Units: lengths in sqrt(E / (rho omega^2)) (so k~ = k_x sqrt(E / (rho omega^2))), stresses in
// mu; E = 4 mu (1 + nu^o^2) and K^o / mu = nu^o, so rho omega^2 / mu = k~_T^2 = 4 (1 + nu^o^2).
// For psi ~ exp(i k~ x - i omega t) the partial waves are exp(beta y):
//     "pressure" wave: lap psi = 0, beta_p^2 = k~^2 (the paper's r_1 = +-i), with
//                      Pi = -i k~_T^2 beta_p psi / k~ (from grad Pi = rho omega^2 u);
//     shear wave:      lap psi = -k~_T^2 psi, beta_s^2 = k~^2 - k~_T^2 (the paper's r_2),
//                      Pi = 0, so P = K^o k~_T^2 psi.
// In the paper's notation beta = i k_y = i r k~, so "Im(r k~) < 0" is Re beta > 0: every
// partial wave decays into y -> -infinity exactly when Re beta_p > 0 and Re beta_s > 0, so for a
// given k~ (Re k~ != 0) the decaying pair is unique: beta_p = sgn(Re k~) k~ and beta_s the
// principal square root. Per unit amplitude at y = 0, the boundary tractions (sigma_xy,
// sigma_yy) of the two waves are the columns of
//     S = [[ 2 k~^2 - 2 i nu^o k~ beta_p,                2 k~^2 - k~_T^2 - 2 i nu^o k~ beta_s ],
//          [ i beta_p (k~_T^2 - 2 k~^2)/k~ - 2 nu^o k~^2,  -2 i k~ beta_s - 2 nu^o k~^2        ]]
// and a Rayleigh wave is a zero of det S. det S is linear in beta_s; the product of det S over
// the two signs of beta_s, with beta_p = s k~, is (checked symbolically)
//     -64 (1 + nu^o^2)^2 [K^3 - (6 + 4 i s nu^o) K^2 + 4 (1 + i s nu^o)(2 + i s nu^o) K
//                         - 4 (1 + i s nu^o)^2],   K = k~^2,
// which is Eq. (M63) for s = +1 (right travel, Re k~ > 0) and Eq. (M62) for s = -1 (left travel).
// (The paper's last sentence assigns them the other way round; its own g^{--}, g^{-+}, the
// branches with r_1 = -i that decay for Re k~ > 0, are the ones equivalent to Eq. (M63).)
// Squaring admits roots at which the decaying shear wave fails the boundary condition (only
// the growing one would satisfy it); so the kept root is the root K of the cubic whose
// k~ = s sqrt(K) has det S = 0 with the decaying pair: relative residual below kKeepResidual
// (true roots reach ~1e-15, the other two roots stay at order one for |nu^o| <= 1).
// Right and left waves are related by k~_left = -conj(k~_right) (the equations contain omega
// only as omega^2, and the conjugate of a solution at omega is one at -omega): both have the
// same q~_x = -Im k~_x, and |u| ~ exp(q~_x x~). Mirror symmetry x -> -x, nu^o -> -nu^o makes
// q~_x odd in nu^o. At nu^o = 0, det S = 0 is (2 k~^2 - k~_T^2)^2 = 4 k~^3 beta_s, the
// incompressible Rayleigh equation: x = (c_R / c_T)^2 = k~_T^2 / k~^2 solves
// x^3 - 8 x^2 + 24 x - 16 = 0, x = 0.912622..., so k~ = 2 / sqrt(x) = 2.09355...
// For nu^o > 0 the waves grow towards -x (q~_x < 0): the odd wall vibrates more on its left,
// as observed for kappa_a > 0 (nu^o ~ 0.58 kappa_a / kappa).
//
// 5. The circular chain (Supplementary S1 "Geometry 2: circle")
// ---------------------------------------------------------------
// The closed ring of N vertices (mass m) and N bonds of length a, a hinge at every vertex,
// linearised about the regular N-gon, where no bond is stretched and no hinge loaded (so there
// is no geometric stiffness). In the limit of inextensible bonds each bond j (from vertex j to
// j + 1) only turns, by alpha_j, and the hinge deviation at vertex j is dtheta_j = -(alpha_j -
// alpha_{j-1}) (the interior angle closes as the turning angle grows). The rotation by 2 pi/N
// that maps the ring onto itself makes every linear operator circulant: a Fourier index n of
// the bonds' turns, alpha_j = Re(A e^{i n phi (j + 1/2)}), phi = 2 pi/N, is one of the hinges'.
// For n != 0, +-1 (mod N) the turns close the ring by themselves (sum_j alpha_j d_j = 0).
// Vertex displacements w_j (complex plane) follow from w_{j+1} - w_j = i alpha_j d_j,
// d_j = a e^{i (phi (j + 1/2) + pi/2)}:
//     w_j = P e^{i (n + 1) phi j} + Q e^{-i (n - 1) phi j},
//     |P| = a |A| / (4 sin((n + 1) phi/2)),  |Q| = a |A| / (4 sin((n - 1) phi/2)),
// so the kinetic energy is (m/2) N (a^2 |A'|^2 / 16) S_n, S_n = csc^2((n + 1) pi/N) +
// csc^2((n - 1) pi/N), and the hinges' (kappa/2) sum_j dtheta_j^2 = (kappa/2) N |A|^2 2
// sin^2(n pi/N). The passive frequency is
//     Omega_n^2 = 32 kappa sin^2(n pi / N) / (m a^2 S_n),
// exact at every N. Damping Gamma dtheta' has the hinges' quadratic form, so it adds
// i (Gamma/kappa) Omega_n^2 omega. The motors, tau_a_j = kappa_a (dtheta_{j-1} - dtheta_{j+1}),
// act on the hinge mode dtheta_j ~ e^{i n phi j} as -2 i kappa_a sin(n phi) dtheta_j: the
// mode's stiffness kappa becomes kappa (1 + i rho_n), rho_n = 2 (kappa_a/kappa) sin(2 pi n/N),
// whatever the geometry that turns displacements into hinge angles (the mode's hinge angles
// see the same circulant motor matrix as the straight chain's). With e^{-i omega t}:
//     omega^2 + i (Gamma/kappa) Omega_n^2 omega - Omega_n^2 (1 + i rho_n) = 0,
// and -omega_+ omega_- = Omega_n^2 (1 + i rho_n) (Vieta) is the mode's omega^2 at any Gamma.
// At N = 12, n = 2 with the projectile's fit, Omega_2 = 2.8985 rad/s and the mode stops
// decaying at kappa_a = Gamma Omega_n / (2 sin(2 pi n/N)) = 6.694e-3 N m/rad (Im omega = 0:
// omega = Omega_n and Gamma Omega_n^2 omega / kappa = Omega_n^2 rho_n): the free ring's
// threshold of docs/physics/ring-and-flux.md#free-ring-threshold.
// Continuum limit, N -> infinity at fixed n, R = N a / (2 pi): sin(n pi/N) -> n a / (2 R),
// S_n -> 8 (n^2 + 1) R^2 / (a^2 (n^2 - 1)^2), so
//     Omega_n^2 -> kappa a^2 n^2 (n^2 - 1)^2 / (m R^4 (n^2 + 1)),  rho_n -> 2 (kappa_a/kappa) n
//     a/R,
// which is the Supplementary's real part kappa (q^2 - 2 q^4 + q^6)/(1 + q^2) (lengths in R,
// q = n; the chain's a^2 kappa q^4/m for n >> 1). Its printed imaginary part,
// -a kappa_a (10 q^3 - 8 q^5 - 2 q^7)/(1 + q^2) = 2 a kappa_a q^3 (q^2 - 1)(q^2 + 5)/(1 + q^2),
// has (q^2 + 5)/(q^2 - 1) in place of this (q^2 - 1)/(q^2 - 1) = 1: three times the motors'
// share at n = 2. The lattice's own linearisation decides (tests/studies/test_circular_chain.cpp):
// it follows rho_n, not the printed form. (Neither is "exactly that of the straight chain" at
// q = 2, as the Supplementary says: the curvature and the tangential motion make the n = 2
// frequency 3/(2 sqrt 5) of the chain's.)
#include "continuum.hpp"

#include "error.hpp"

#include <cmath>
#include <limits>
#include <numbers>
#include <string>

namespace oddsweep::studies::continuum {

namespace {

constexpr double kPi = std::numbers::pi;
constexpr std::complex<double> kI{0.0, 1.0};
/// The second harmonic of the ring, q~ = 4 pi (wavelength L / 2).
constexpr double kSecondHarmonic = 4 * kPi;
/// A root of a secular cubic is a Rayleigh wave when its boundary residual is below this.
constexpr double kKeepResidual = 1e-8;

double sign_or_plus(double x) { return x < 0 ? -1.0 : 1.0; }

}  // namespace

// ---- the odd chain -----------------------------------------------------------------------

double odd_stiffness_tilde(const Chain& chain) { return chain.kappa_a / (chain.N * chain.kappa); }

double damping_tilde(const Chain& chain) {
  return chain.Gamma / (chain.N * chain.N * chain.a * std::sqrt(chain.kappa * chain.m));
}

double frequency_scale(const Chain& chain) {
  return std::sqrt(chain.kappa / (chain.m * chain.a * chain.a)) / (chain.N * chain.N);
}

Branches dispersion(double q, double kappa_a_tilde, double Gamma_tilde) {
  const double q4 = std::pow(q, 4);
  // + 0.0 turns a negative zero imaginary part into +0: the overdamped radicand of
  // kappa_a = 0 then lies on the upper side of the branch cut whatever the sign of q.
  const std::complex<double> radicand{-std::pow(Gamma_tilde / 2, 2) * q4 * q4 + q4,
                                      2 * kappa_a_tilde * q4 * q + 0.0};
  const std::complex<double> root = std::sqrt(radicand);
  const std::complex<double> centre = -kI * Gamma_tilde / 2.0 * q4;
  return {centre + root, centre - root};
}

double bifurcation_wavenumber(double kappa_a_tilde) {
  return sign_or_plus(kappa_a_tilde) * kSecondHarmonic;
}

double threshold_kappa_a_tilde(double Gamma_tilde) { return 2 * kPi * Gamma_tilde; }

double threshold_kappa_a(const Chain& chain) {
  return chain.N * chain.kappa * threshold_kappa_a_tilde(damping_tilde(chain));
}

Eigen::Matrix4d mode_jacobian(const Chain& chain, double q_tilde) {
  const double q = q_tilde / (chain.N * chain.a);
  const double a2_q4_over_m = chain.a * chain.a * std::pow(q, 4) / chain.m;
  const double c = chain.Gamma * a2_q4_over_m;
  const double k_r = chain.kappa * a2_q4_over_m;
  const double k_i = 2 * chain.a * chain.kappa_a * q * a2_q4_over_m;
  Eigen::Matrix4d j;
  j << 0, 0, 1, 0, 0, 0, 0, 1, -k_r, k_i, -c, 0, -k_i, -k_r, 0, -c;
  return j;
}

FluxLine flux_line(const Chain& chain, double t_c) {
  const double kappa_a_tilde = odd_stiffness_tilde(chain);
  const double s = sign_or_plus(kappa_a_tilde);
  const std::complex<double> w =
      dispersion(bifurcation_wavenumber(kappa_a_tilde), kappa_a_tilde, damping_tilde(chain)).plus;
  const double omega_0 = frequency_scale(chain);
  FluxLine line;
  line.phase_rate = kappa_a_tilde == 0 ? 0.0 : -s * omega_0 * w.real();
  line.growth_rate = omega_0 * w.imag();
  line.flux = line.phase_rate * std::exp(line.growth_rate * t_c);
  return line;
}

// ---- the circular chain ----------------------------------------------------------------------

namespace {

void require_ring_mode(const Chain& chain, int n) {
  if (!(chain.N >= 4) || chain.N != std::floor(chain.N) || n < 2 || 2 * n > chain.N) {
    throw ModelError("circular chain: needs a whole N >= 4 and 2 <= n <= N/2 (got N = " +
                     std::to_string(chain.N) + ", n = " + std::to_string(n) + ")");
  }
}

/// The roots of omega^2 + i (Gamma/kappa) Omega^2 omega - Omega^2 (1 + i rho) = 0.
RingMode ring_mode_roots(const Chain& chain, double Omega2, double rho) {
  RingMode mode;
  mode.Omega2 = Omega2;
  mode.rho = rho;
  mode.omega2 = Omega2 * std::complex<double>(1.0, rho);
  const std::complex<double> damping(0.0, chain.Gamma / chain.kappa * Omega2);
  std::complex<double> root = std::sqrt(damping * damping + 4.0 * mode.omega2);
  // an overdamped pair (root on the imaginary axis): the less damped one first, whatever the
  // sign of a rounding-level real part
  if (std::abs(root.real()) <= 1e-12 * std::abs(root)) root = {0.0, std::abs(root.imag())};
  mode.omega = {(-damping + root) / 2.0, (-damping - root) / 2.0};
  return mode;
}

double csc2(double x) { return 1.0 / (std::sin(x) * std::sin(x)); }

}  // namespace

RingMode ring_mode(const Chain& chain, int n) {
  require_ring_mode(chain, n);
  const double step = kPi / chain.N;
  const double s = std::sin(n * step);
  const double S = csc2((n + 1) * step) + csc2((n - 1) * step);
  // the zig-zag n = N/2 is not driven: sin(pi) = 0 exactly
  const double drive = 2 * n == static_cast<int>(chain.N) ? 0.0 : std::sin(2.0 * n * step);
  return ring_mode_roots(chain, 32.0 * chain.kappa * s * s / (chain.m * chain.a * chain.a * S),
                         2.0 * chain.kappa_a / chain.kappa * drive);
}

RingMode circle_mode(const Chain& chain, int n) {
  require_ring_mode(chain, n);
  const double R = chain.N * chain.a / (2.0 * kPi);
  const double n2 = static_cast<double>(n) * n;
  const double Omega2 = chain.kappa * chain.a * chain.a * n2 * (n2 - 1) * (n2 - 1) /
                        (chain.m * std::pow(R, 4) * (n2 + 1));
  return ring_mode_roots(chain, Omega2, 2.0 * chain.kappa_a / chain.kappa * n * chain.a / R);
}

double circle_omega2_im_printed(const Chain& chain, int n) {
  require_ring_mode(chain, n);
  const double R = chain.N * chain.a / (2.0 * kPi);
  const double n2 = static_cast<double>(n) * n;
  return 2.0 * std::pow(chain.a, 3) * chain.kappa_a * n2 * n * (n2 - 1) * (n2 + 5) /
         (chain.m * std::pow(R, 5) * (n2 + 1));
}

double ring_threshold_kappa_a(const Chain& chain, int n) {
  const RingMode mode = ring_mode(chain, n);
  return chain.Gamma * std::sqrt(mode.Omega2) / (2.0 * std::sin(2.0 * kPi * n / chain.N));
}

// ---- odd moduli --------------------------------------------------------------------------

Ratios ratios(const Moduli& m) {
  const double shear_sq = m.mu * m.mu + m.K_o * m.K_o;
  const double denominator = m.mu + shear_sq / m.B;  // (mu (mu + B) + K^o^2) / B
  return {4 * shear_sq / denominator, (m.mu - shear_sq / m.B) / denominator, m.K_o / denominator};
}

Moduli moduli(const Ratios& r) {
  if (!(r.E > 0) || !(r.nu > -1) || !(r.nu <= 1)) {
    throw ModelError("odd moduli: need E > 0 and -1 < nu <= 1 (got E = " + std::to_string(r.E) +
                     ", nu = " + std::to_string(r.nu) + ")");
  }
  const double odd_to_shear = 2 * r.nu_o / (1 + r.nu);
  const double mu = r.E / (2 * (1 + r.nu) * (1 + odd_to_shear * odd_to_shear));
  const double B = r.nu == 1 ? std::numeric_limits<double>::infinity() : r.E / (2 * (1 - r.nu));
  return {B, mu, odd_to_shear * mu};
}

// ---- point force -------------------------------------------------------------------------

Eigen::Vector2d displacement(const PointForce& p, double r, double phi) {
  const double scale = p.F / (kPi * p.E);
  const double sin_phi = std::sin(phi);
  const double u_y = scale * (2 * std::log(r) + (1 + p.nu) * sin_phi * sin_phi +
                              p.nu_o * (std::sin(2 * phi) + 2 * phi));
  const double u_x = scale * ((1 + p.nu) / 2 * std::sin(2 * phi) + (p.nu - 1) * phi -
                              2 * p.nu_o * sin_phi * sin_phi);
  return {u_x, u_y};
}

double slope(const PointForce& p, double r, double phi) {
  const double c = 2 * p.F / (kPi * p.E);
  const double s = std::sin(phi), co = std::cos(phi);
  return c / r * (s + (1 + p.nu) * s * co * co + 2 * p.nu_o * co * co * co);
}

double contact_tilt(const PointForce& p, double w) {
  return (displacement(p, w, kPi / 2).y() - displacement(p, w, -kPi / 2).y()) / (2 * w);
}

// ---- Rayleigh waves ----------------------------------------------------------------------

std::array<std::complex<double>, 3> secular_roots(double nu_o, Secular which) {
  const std::complex<double> z = 1.0 + kI * (static_cast<double>(which) * nu_o);  // 1 + i s nu^o
  // K^3 + c2 K^2 + c1 K + c0 with c2 = -(6 + 4 i s nu^o) = -(2 + 4 z).
  const std::complex<double> c2 = -(2.0 + 4.0 * z);
  const std::complex<double> c1 = 4.0 * z * (z + 1.0);
  const std::complex<double> c0 = -4.0 * z * z;
  Eigen::Matrix3cd companion;
  companion << -c2, -c1, -c0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0;
  const Eigen::Vector3cd roots =
      Eigen::ComplexEigenSolver<Eigen::Matrix3cd>(companion, false).eigenvalues();
  std::array<std::complex<double>, 3> polished;
  for (int k = 0; k < 3; ++k) {
    std::complex<double> K = roots(k);
    for (int step = 0; step < 2; ++step) {  // Newton polish of the backward-stable eigenvalues
      const std::complex<double> value = ((K + c2) * K + c1) * K + c0;
      const std::complex<double> derivative = (3.0 * K + 2.0 * c2) * K + c1;
      if (derivative != 0.0) K -= value / derivative;
    }
    polished[static_cast<std::size_t>(k)] = K;
  }
  return polished;
}

DecayExponents decay_exponents(std::complex<double> k, double nu_o) {
  const double k_t_sq = 4 * (1 + nu_o * nu_o);
  return {sign_or_plus(k.real()) * k, std::sqrt(k * k - k_t_sq)};
}

double boundary_residual(std::complex<double> k, double nu_o) {
  const double k_t_sq = 4 * (1 + nu_o * nu_o);
  const DecayExponents beta = decay_exponents(k, nu_o);
  const std::complex<double> k_sq = k * k;
  const std::complex<double> s11 = 2.0 * k_sq - 2.0 * kI * nu_o * k * beta.pressure;
  const std::complex<double> s12 = 2.0 * k_sq - k_t_sq - 2.0 * kI * nu_o * k * beta.shear;
  const std::complex<double> s21 =
      kI * beta.pressure * (k_t_sq - 2.0 * k_sq) / k - 2.0 * nu_o * k_sq;
  const std::complex<double> s22 = -2.0 * kI * k * beta.shear - 2.0 * nu_o * k_sq;
  return std::abs(s11 * s22 - s12 * s21) / (std::abs(s11 * s22) + std::abs(s12 * s21));
}

std::complex<double> rayleigh_wavenumber(double nu_o, Travel travel) {
  const double s = static_cast<double>(travel);
  const Secular which = travel == Travel::right ? Secular::sec2 : Secular::sec1;
  std::complex<double> kept;
  double best = std::numeric_limits<double>::infinity();
  for (const std::complex<double>& K : secular_roots(nu_o, which)) {
    const std::complex<double> k = s * std::sqrt(K);  // the square root travelling that way
    const DecayExponents beta = decay_exponents(k, nu_o);
    if (!(beta.pressure.real() > 0 && beta.shear.real() > 0)) continue;  // not a surface wave
    const double residual = boundary_residual(k, nu_o);
    if (residual < best) best = residual, kept = k;
  }
  if (!(best < kKeepResidual)) {
    throw ModelError(
        "rayleigh wave: no root of the secular cubic satisfies the boundary "
        "condition with decaying partial waves at nu_o = " +
        std::to_string(nu_o) + " (best residual " + std::to_string(best) + ")");
  }
  return kept;
}

double rayleigh_growth(double nu_o) { return -rayleigh_wavenumber(nu_o, Travel::right).imag(); }

}  // namespace oddsweep::studies::continuum
