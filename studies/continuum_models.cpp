// The continuum theory curves as models (docs/physics/continuum.md)
// ============================================================
//
// Each model is closed form (closed_form.hpp): state_size() == 0, so the engine evaluates its
// observables once per job without integrating (the values are computed when the model is
// built). The
// equations, derivations and sign conventions are at the top of continuum.cpp.
//
// chain_dispersion   the odd chain of Eq. (M5) with N, a, m, kappa, Gamma, kappa_a; the mode
//                    q_tilde (default 4 pi) and the flux time scale t_c.
//   omega_plus_re, omega_plus_im, omega_minus_re, omega_minus_im
//                    omega_+- = omega_0 omega~_+-(q_tilde) of Eq. (M12) (rad/s; the
//                    imaginary parts are growth rates, 1/s; principal square root)
//   omega_tilde_plus_re, ... omega_tilde_minus_im   the same, dimensionless
//   growth_rate      omega_0 Im omega~_+ at q~ = sgn(kappa~_a) 4 pi (Eq. (M14)), 1/s: the
//                    largest growth rate of the second harmonic; > 0 amplified
//   phase_rate       d phi/dt of the dominant second-harmonic mode, phi = atan2(S2, S1) of
//                    the ring: -sgn(kappa~_a) omega_0 Re omega~_+ (0 at kappa_a = 0), rad/s
//   flux             Psi = phase_rate exp(growth_rate t_c) (Eq. (M17)), rad/s: the theory line
//                    of the paper's flux figure; odd in kappa_a, < 0 for kappa_a > 0
//   kappa_a_tilde, Gamma_tilde, omega_0   the dimensionless groups and the frequency scale
//   kappa_a_threshold  2 pi Gamma sqrt(kappa/m) / (N a), N m/rad: growth_rate = 0 at
//                    kappa_a = +-kappa_a_threshold (the dashed lines of Eq. (M14))
//   linearisation()  the real 4 x 4 form of the mode q~ = sgn(kappa~_a) 4 pi: its largest
//                    Re(lambda) is growth_rate, so a growth_rate threshold search over kappa_a
//                    finds +-kappa_a_threshold, a Hopf pair at 16 pi^2 omega_0.
//
// odd_moduli         B, mu, K_o (N/m, 2D moduli) -> E (N/m), nu, nu_o (Eqs. (M31)-(M33))
//                    and E_incompressible = 4 mu (1 + (K_o/mu)^2), nu_o_incompressible =
//                    K_o / mu, their B -> infinity limits (nu -> 1).
//
// rayleigh_wave      nu_o in [-1, 1], nu = 1 (the paper's incompressible limit, in which
//                    Eqs. (M62), (M63) hold):
//   k_right_re, k_right_im   k~_x of the right-travelling wave (Eq. (M63))
//   k_left_re, k_left_im     k~_x of the left-travelling wave (Eq. (M62)), = -conj(k~_right)
//   q_x                      q~_x = -Im k~_x (the same for both): |u| ~ exp(q~_x x~),
//                            x~ = x sqrt(rho omega^2 / E)
//
// point_force        E, nu, nu_o, F, r, phi:
//   u_x, u_y         displacement at (r, phi), m (log r as log(r / 1 m))
//   slope            d u_y / d x at (r, phi): 4 nu^o F / (pi E r) below the contact (phi = 0)
//   contact_tilt     (u_y(r, pi/2) - u_y(r, -pi/2)) / (2 r) = nu^o F / (E r): mean slope of the
//                    surface across a contact of half-width r
//   alpha_specular   -2 atan(contact_tilt), rad: outgoing angle from the vertical (positive
//                    towards +x) of a specular bounce off the tilted contact. Its sign is the
//                    steering prediction, sgn(alpha) = -sgn(nu^o); its size is not a model of
//                    the inelastic impact.
#include "continuum_models.hpp"

#include "closed_form.hpp"
#include "continuum.hpp"
#include "error.hpp"
#include "parameter_checks.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <initializer_list>
#include <limits>
#include <memory>
#include <numbers>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

namespace oddsweep::studies {

namespace {

using continuum::Chain;

constexpr double kPi = std::numbers::pi;

// ---- chain_dispersion ----------------------------------------------------------------------

std::vector<double> chain_observables(const Chain& chain, double q_tilde, double t_c) {
  const double kappa_a_tilde = continuum::odd_stiffness_tilde(chain);
  const double Gamma_tilde = continuum::damping_tilde(chain);
  const double omega_0 = continuum::frequency_scale(chain);
  const continuum::Branches w = continuum::dispersion(q_tilde, kappa_a_tilde, Gamma_tilde);
  const continuum::FluxLine line = continuum::flux_line(chain, t_c);
  return {omega_0 * w.plus.real(),  omega_0 * w.plus.imag(),  omega_0 * w.minus.real(),
          omega_0 * w.minus.imag(), w.plus.real(),            w.plus.imag(),
          w.minus.real(),           w.minus.imag(),           line.growth_rate,
          line.phase_rate,          line.flux,                kappa_a_tilde,
          Gamma_tilde,              omega_0,                  continuum::threshold_kappa_a(chain)};
}

class ChainDispersion final : public ClosedForm {
 public:
  ChainDispersion(const Chain& chain, double q_tilde, double t_c)
      : ClosedForm(chain_observables(chain, q_tilde, t_c)), chain_(chain) {}

  std::optional<Linearisation> linearisation() const override {
    Linearisation lin;
    lin.jacobian = continuum::mode_jacobian(
        chain_, continuum::bifurcation_wavenumber(continuum::odd_stiffness_tilde(chain_)));
    lin.zero_modes.resize(4, 0);  // a single Fourier mode of finite q has no rigid motion
    return lin;
  }

 private:
  Chain chain_;
};

std::unique_ptr<Model> make_chain_dispersion(const ParameterValues& p) {
  require_positive("chain_dispersion", p);
  Chain chain;
  chain.N = p("N");
  chain.a = p("a");
  chain.m = p("m");
  chain.kappa = p("kappa");
  chain.Gamma = p("Gamma");
  chain.kappa_a = p("kappa_a");
  return std::make_unique<ChainDispersion>(chain, p("q_tilde"), p("t_c"));
}

// ---- odd_moduli ----------------------------------------------------------------------------

std::unique_ptr<Model> make_odd_moduli(const ParameterValues& p) {
  require_positive("odd_moduli", p);
  const continuum::Ratios finite = continuum::ratios({p("B"), p("mu"), p("K_o")});
  const continuum::Ratios limit =
      continuum::ratios({std::numeric_limits<double>::infinity(), p("mu"), p("K_o")});
  return std::make_unique<ClosedForm>(
      std::vector<double>{finite.E, finite.nu, finite.nu_o, limit.E, limit.nu_o});
}

// ---- rayleigh_wave -------------------------------------------------------------------------

std::unique_ptr<Model> make_rayleigh_wave(const ParameterValues& p) {
  const double nu_o = p("nu_o");
  using continuum::Travel;
  const std::complex<double> right = continuum::rayleigh_wavenumber(nu_o, Travel::right);
  const std::complex<double> left = continuum::rayleigh_wavenumber(nu_o, Travel::left);
  return std::make_unique<ClosedForm>(
      std::vector<double>{right.real(), right.imag(), left.real(), left.imag(), -right.imag()});
}

// ---- point_force ---------------------------------------------------------------------------

std::unique_ptr<Model> make_point_force(const ParameterValues& p) {
  require_positive("point_force", p);
  const continuum::PointForce load{p("E"), p("nu"), p("nu_o"), p("F")};
  const double r = p("r"), phi = p("phi");
  const Eigen::Vector2d u = continuum::displacement(load, r, phi);
  const double tilt = continuum::contact_tilt(load, r);
  return std::make_unique<ClosedForm>(std::vector<double>{
      u.x(), u.y(), continuum::slope(load, r, phi), tilt, -2 * std::atan(tilt)});
}

/// The table of a closed-form model: no series, no events, the default integrator settings
/// (never used: nothing is integrated).
ModelInfo closed_form_info(std::string name, std::string summary,
                           std::vector<ParameterSpec> parameters,
                           std::vector<QuantitySpec> observables,
                           std::unique_ptr<Model> (*create)(const ParameterValues&),
                           std::initializer_list<const char*> positive = {}) {
  ModelInfo info;
  info.name = std::move(name);
  info.summary = std::move(summary);
  info.parameters = std::move(parameters);
  info.observables = std::move(observables);
  info.create = create;
  open_lower_bounds(info, positive);
  return info;
}

}  // namespace

ModelInfo chain_dispersion_info() {
  return closed_form_info(
      "chain_dispersion",
      "odd chain dispersion Eq. (M12), growth of the second harmonic (Eq. (M14)), "
      "flux theory line (Eq. (M17)); closed form (docs/physics/continuum.md#odd-chain)",
      {
          {"N", 12, "1", 1, kInfinity, "number of unit cells, N = L/a (the ring projectile: 12)",
           true},
          {"a", 0.075, "m", 0, kInfinity, "cell (arm) length"},
          {"m", 0.2, "kg", 0, kInfinity, "vertex mass"},
          {"kappa", 20e-3, "N m/rad", 0, kInfinity,
           "hinge bending stiffness (the paper's projectile fit: 20e-3)"},
          {"Gamma", 4e-3, "N m s/rad", 0, kInfinity,
           "hinge damping (the paper's projectile fit: 4e-3)"},
          {"kappa_a", 9.9e-3, "N m/rad", -kInfinity, kInfinity,
           "odd stiffness of Eq. (M1) (+: the amplified wave travels towards increasing hinge "
           "index, "
           "counter-clockwise on a ring)"},
          {"q_tilde", 4 * kPi, "1", -kInfinity, kInfinity,
           "dimensionless wavenumber q L of the omega_* observables (4 pi: second harmonic)"},
          {"t_c", 1.0, "s", 0, kInfinity, "time scale of the flux exponent (Eq. (M17): 1 s)"},
      },
      {
          {"omega_plus_re", "rad/s", "Re omega_+ at q_tilde"},
          {"omega_plus_im", "1/s", "Im omega_+ at q_tilde (growth rate of that branch)"},
          {"omega_minus_re", "rad/s", "Re omega_- at q_tilde"},
          {"omega_minus_im", "1/s", "Im omega_- at q_tilde"},
          {"omega_tilde_plus_re", "1", "Re omega~_+ = Re omega_+ / omega_0"},
          {"omega_tilde_plus_im", "1", "Im omega~_+"},
          {"omega_tilde_minus_re", "1", "Re omega~_-"},
          {"omega_tilde_minus_im", "1", "Im omega~_-"},
          {"growth_rate", "1/s", "max Im omega at q~ = sgn(kappa~_a) 4 pi (Eq. (M14))"},
          {"phase_rate", "rad/s",
           "d phi/dt, phi = atan2(S2, S1), of the dominant second-harmonic mode"},
          {"flux", "rad/s", "Psi = phase_rate exp(growth_rate t_c) (Eq. (M17) theory line)"},
          {"kappa_a_tilde", "1", "kappa_a / (N kappa)"},
          {"Gamma_tilde", "1", "Gamma / (N^2 a sqrt(kappa m))"},
          {"omega_0", "rad/s", "sqrt(kappa / (m a^2)) / N^2"},
          {"kappa_a_threshold", "N m/rad",
           "|kappa_a| where growth_rate = 0: 2 pi Gamma sqrt(kappa/m) / (N a)"},
      },
      make_chain_dispersion, {"a", "m", "kappa"});
}

ModelInfo odd_moduli_info() {
  return closed_form_info(
      "odd_moduli",
      "odd elastic moduli B, mu, K^o -> E, nu, nu^o (Eqs. (M31)-(M33)) and the "
      "incompressible limits; closed form (docs/physics/continuum.md#odd-moduli)",
      {
          {"B", 1000, "N/m", 0, kInfinity, "2D bulk modulus (sigma_kk / 2 = B u_kk)"},
          {"mu", 10, "N/m", 0, kInfinity, "2D shear modulus"},
          {"K_o", 5, "N/m", -kInfinity, kInfinity, "odd modulus K^o of Eq. (M26)"},
      },
      {
          {"E", "N/m", "Young's modulus, Eq. (M31)"},
          {"nu", "1", "Poisson ratio, Eq. (M32)"},
          {"nu_o", "1", "odd ratio, Eq. (M33)"},
          {"E_incompressible", "N/m", "B -> infinity limit of E: 4 mu (1 + (K_o/mu)^2)"},
          {"nu_o_incompressible", "1", "B -> infinity limit of nu_o: K_o / mu (nu -> 1)"},
      },
      make_odd_moduli, {"B", "mu"});
}

ModelInfo rayleigh_wave_info() {
  return closed_form_info(
      "rayleigh_wave",
      "Rayleigh waves of the incompressible odd half plane: k~_x of Eqs. (M62), (M63) "
      "and the growth q~_x = -Im k~_x; closed form (docs/physics/continuum.md#rayleigh-waves)",
      {
          {"nu_o", 0.2, "1", -1, 1,
           "odd ratio (nu = 1 fixed: the paper's incompressible limit, where Eq. (M62)/2 hold)"},
      },
      {
          {"k_right_re", "1", "Re k~_x of the right-travelling wave (Eq. (M63))"},
          {"k_right_im", "1", "Im k~_x of the right-travelling wave"},
          {"k_left_re", "1", "Re k~_x of the left-travelling wave (Eq. (M62))"},
          {"k_left_im", "1", "Im k~_x of the left-travelling wave"},
          {"q_x", "1", "q~_x = -Im k~_x = q_x sqrt(E/(rho omega^2)): |u| ~ exp(q_x x)"},
      },
      make_rayleigh_wave);
}

ModelInfo point_force_info() {
  return closed_form_info(
      "point_force",
      "static response of an odd half plane to a point force on its boundary "
      "(Eq. (5)): displacement, slope, contact tilt; closed form "
      "(docs/physics/continuum.md#point-force)",
      {
          {"E", 10, "N/m", 0, kInfinity, "2D Young's modulus (illustrative; u scales as F/E)"},
          {"nu", 1, "1", -1, 1, "Poisson ratio (1: incompressible, the paper's case)"},
          {"nu_o", 0.2, "1", -kInfinity, kInfinity, "odd ratio (the paper's Fig. 3f: 0.2)"},
          {"F", 1, "N", -kInfinity, kInfinity, "force, > 0 pushing into the half plane y < 0"},
          {"r", 0.1, "m", 0, kInfinity,
           "distance from the point of contact (and the contact half-width of contact_tilt)"},
          {"phi", 0, "rad", -kPi / 2, kPi / 2,
           "angle from the force direction -y towards +x: x = r sin phi, y = -r cos phi"},
      },
      {
          {"u_x", "m", "horizontal displacement at (r, phi)"},
          {"u_y", "m", "vertical displacement at (r, phi), Eq. (5) (log r as log(r / 1 m))"},
          {"slope", "1", "d u_y / d x at (r, phi)"},
          {"contact_tilt", "1", "(u_y(r, pi/2) - u_y(r, -pi/2)) / (2 r) = nu_o F / (E r)"},
          {"alpha_specular", "rad",
           "-2 atan(contact_tilt): specular bounce angle from the vertical, + towards +x "
           "(its sign is the steering prediction)"},
      },
      make_point_force, {"E", "r"});
}

}  // namespace oddsweep::studies
