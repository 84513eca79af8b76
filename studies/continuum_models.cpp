// The continuum theory curves as models (docs/physics/continuum.md)
// ============================================================
//
// Each model is closed form (stateless_model.hpp): state_size() == 0, so the engine evaluates its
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

#include "stateless_model.hpp"
#include "continuum.hpp"
#include "declare.hpp"
#include "error.hpp"
#include "hardware.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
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

/// The ModelInfo of a closed-form model: its tables, no series, no events, the default
/// integrator settings (never used: nothing is integrated).
template <class P, class O>
ModelInfo closed_form_info(std::string name, std::string summary,
                           const ParameterTable<P>& parameters, const QuantityTable<O>& observables,
                           std::unique_ptr<Model> (*create)(const P&)) {
  ModelInfo info;
  info.name = std::move(name);
  info.summary = std::move(summary);
  info.parameters = parameters.specs();
  info.observables = observables.specs();
  info.create = [&parameters, create](const ParameterValues& values) {
    return create(parameters.read(values));
  };
  return info;
}

/// A closed form whose observables, collected in O, are known when it is built.
template <class O>
std::vector<double> row(const QuantityTable<O>& table, const O& values) {
  std::vector<double> out(table.specs().size());
  table.write(values, out);
  return out;
}

// ---- chain_dispersion ----------------------------------------------------------------------

struct ChainParameters {
  int N;
  double a, m, kappa, Gamma, kappa_a, q_tilde, t_c;
};

struct ChainObservables {
  double omega_plus_re, omega_plus_im, omega_minus_re, omega_minus_im, omega_tilde_plus_re,
      omega_tilde_plus_im, omega_tilde_minus_re, omega_tilde_minus_im, growth_rate, phase_rate,
      flux, kappa_a_tilde, Gamma_tilde, omega_0, kappa_a_threshold;
};

const ParameterTable<ChainParameters>& chain_parameters() {
  using P = ChainParameters;
  static const ParameterTable<P> table =
      ParameterTable<P>()
          .add(&P::N, "N", 12, "1", at_least(1),
               "number of unit cells, N = L/a (default: the ring projectile's)",
               "number of unit cells N")
          .add(&P::a, "a", hardware::kArm, "m", positive, "cell (arm) length")
          .add(&P::m, "vertex_mass", hardware::kVertexMass, "kg", positive, "vertex mass")
          .add(&P::kappa, "kappa", projectile_fit::kHingeStiffness, "N m/rad", positive,
               "hinge bending stiffness (the paper's projectile fit)",
               "hinge bending stiffness kappa")
          .add(&P::Gamma, "Gamma", projectile_fit::kHingeDamping, "N m s/rad", non_negative,
               "hinge damping (the paper's projectile fit)", "hinge damping Gamma")
          .add(&P::kappa_a, "kappa_a", 9.9e-3, "N m/rad", any_value,
               "odd stiffness of Eq. (M1) (+: the amplified wave travels towards increasing "
               "hinge index, counter-clockwise on a ring)",
               "odd stiffness kappa^a")
          .add(&P::q_tilde, "q_tilde", 4 * kPi, "1", any_value,
               "dimensionless wavenumber q L of the omega_* observables (4 pi: second harmonic)",
               "dimensionless wavenumber q L")
          .add(&P::t_c, "t_c", 1.0, "s", non_negative,
               "time scale of the flux exponent (default: Eq. (M17)'s)", "flux time scale t_c");
  return table;
}

const QuantityTable<ChainObservables>& chain_observables() {
  using O = ChainObservables;
  static const QuantityTable<O> table =
      QuantityTable<O>()
          .add(&O::omega_plus_re, "omega_plus_re", "rad/s", "Re omega_+ at q_tilde")
          .add(&O::omega_plus_im, "omega_plus_im", "1/s",
               "Im omega_+ at q_tilde (growth rate of that branch)", "Im omega_+ at q_tilde")
          .add(&O::omega_minus_re, "omega_minus_re", "rad/s", "Re omega_- at q_tilde")
          .add(&O::omega_minus_im, "omega_minus_im", "1/s", "Im omega_- at q_tilde")
          .add(&O::omega_tilde_plus_re, "omega_tilde_plus_re", "1",
               "Re omega~_+ = Re omega_+ / omega_0")
          .add(&O::omega_tilde_plus_im, "omega_tilde_plus_im", "1", "Im omega~_+")
          .add(&O::omega_tilde_minus_re, "omega_tilde_minus_re", "1", "Re omega~_-")
          .add(&O::omega_tilde_minus_im, "omega_tilde_minus_im", "1", "Im omega~_-")
          .add(&O::growth_rate, "growth_rate", "1/s",
               "max Im omega at q~ = sgn(kappa~_a) 4 pi (Eq. (M14))", "growth rate max Im omega")
          .add(&O::phase_rate, "phase_rate", "rad/s",
               "d phi/dt, phi = atan2(S2, S1), of the dominant second-harmonic mode",
               "phase rate d phi/dt")
          .add(&O::flux, "flux", "rad/s",
               "Psi = phase_rate exp(growth_rate t_c) (Eq. (M17) theory line)", "flux Psi (theory)")
          .add(&O::kappa_a_tilde, "kappa_a_tilde", "1", "kappa_a / (N kappa)")
          .add(&O::Gamma_tilde, "Gamma_tilde", "1", "Gamma / (N^2 a sqrt(kappa m))")
          .add(&O::omega_0, "omega_0", "rad/s", "sqrt(kappa / (m a^2)) / N^2")
          .add(&O::kappa_a_threshold, "kappa_a_threshold", "N m/rad",
               "|kappa_a| where growth_rate = 0: 2 pi Gamma sqrt(kappa/m) / (N a)",
               "threshold |kappa^a|");
  return table;
}

ChainObservables chain_values(const Chain& chain, double q_tilde, double t_c) {
  const double kappa_a_tilde = continuum::odd_stiffness_tilde(chain);
  const double Gamma_tilde = continuum::damping_tilde(chain);
  const double omega_0 = continuum::frequency_scale(chain);
  const continuum::Branches w = continuum::dispersion(q_tilde, kappa_a_tilde, Gamma_tilde);
  const continuum::FluxLine line = continuum::flux_line(chain, t_c);
  ChainObservables o;
  o.omega_plus_re = omega_0 * w.plus.real();
  o.omega_plus_im = omega_0 * w.plus.imag();
  o.omega_minus_re = omega_0 * w.minus.real();
  o.omega_minus_im = omega_0 * w.minus.imag();
  o.omega_tilde_plus_re = w.plus.real();
  o.omega_tilde_plus_im = w.plus.imag();
  o.omega_tilde_minus_re = w.minus.real();
  o.omega_tilde_minus_im = w.minus.imag();
  o.growth_rate = line.growth_rate;
  o.phase_rate = line.phase_rate;
  o.flux = line.flux;
  o.kappa_a_tilde = kappa_a_tilde;
  o.Gamma_tilde = Gamma_tilde;
  o.omega_0 = omega_0;
  o.kappa_a_threshold = continuum::threshold_kappa_a(chain);
  return o;
}

class ChainDispersion final : public StatelessModel {
 public:
  ChainDispersion(const Chain& chain, double q_tilde, double t_c)
      : StatelessModel(row(chain_observables(), chain_values(chain, q_tilde, t_c))),
        chain_(chain) {}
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

std::unique_ptr<Model> make_chain_dispersion(const ChainParameters& p) {
  const Chain chain{static_cast<double>(p.N), p.a, p.m, p.kappa, p.Gamma, p.kappa_a};
  return std::make_unique<ChainDispersion>(chain, p.q_tilde, p.t_c);
}

// ---- odd_moduli ----------------------------------------------------------------------------

struct ModuliObservables {
  double E, nu, nu_o, E_incompressible, nu_o_incompressible;
};

const ParameterTable<continuum::Moduli>& moduli_parameters() {
  using P = continuum::Moduli;
  static const ParameterTable<P> table =
      ParameterTable<P>()
          .add(&P::B, "B", 1000, "N/m", positive, "2D bulk modulus (sigma_kk / 2 = B u_kk)")
          .add(&P::mu, "mu", 10, "N/m", positive, "2D shear modulus")
          .add(&P::K_o, "K_o", 5, "N/m", any_value, "odd modulus K^o of Eq. (M26)");
  return table;
}

const QuantityTable<ModuliObservables>& moduli_observables() {
  using O = ModuliObservables;
  static const QuantityTable<O> table =
      QuantityTable<O>()
          .add(&O::E, "E", "N/m", "Young's modulus, Eq. (M31)")
          .add(&O::nu, "nu", "1", "Poisson ratio, Eq. (M32)")
          .add(&O::nu_o, "nu_o", "1", "odd ratio, Eq. (M33)")
          .add(&O::E_incompressible, "E_incompressible", "N/m",
               "B -> infinity limit of E: 4 mu (1 + (K_o/mu)^2)", "incompressible limit of E")
          .add(&O::nu_o_incompressible, "nu_o_incompressible", "1",
               "B -> infinity limit of nu_o: K_o / mu (nu -> 1)", "incompressible limit of nu_o");
  return table;
}

std::unique_ptr<Model> make_odd_moduli(const continuum::Moduli& p) {
  const continuum::Ratios finite = continuum::ratios(p);
  const continuum::Ratios limit =
      continuum::ratios({std::numeric_limits<double>::infinity(), p.mu, p.K_o});
  return std::make_unique<StatelessModel>(
      row(moduli_observables(), {.E = finite.E,
                                 .nu = finite.nu,
                                 .nu_o = finite.nu_o,
                                 .E_incompressible = limit.E,
                                 .nu_o_incompressible = limit.nu_o}));
}

// ---- rayleigh_wave -------------------------------------------------------------------------

struct RayleighParameters {
  double nu_o;
};

struct RayleighObservables {
  double k_right_re, k_right_im, k_left_re, k_left_im, q_x;
};

const ParameterTable<RayleighParameters>& rayleigh_parameters() {
  using P = RayleighParameters;
  static const ParameterTable<P> table = ParameterTable<P>().add(
      &P::nu_o, "nu_o", 0.2, "1", within(-1, 1),
      "odd ratio (nu = 1 fixed: the paper's incompressible limit, where Eq. (M62)/2 hold)",
      "odd ratio nu_o");
  return table;
}

const QuantityTable<RayleighObservables>& rayleigh_observables() {
  using O = RayleighObservables;
  static const QuantityTable<O> table =
      QuantityTable<O>()
          .add(&O::k_right_re, "k_right_re", "1",
               "Re k~_x of the right-travelling wave (Eq. (M63))", "Re k_x, right-travelling wave")
          .add(&O::k_right_im, "k_right_im", "1", "Im k~_x of the right-travelling wave")
          .add(&O::k_left_re, "k_left_re", "1", "Re k~_x of the left-travelling wave (Eq. (M62))",
               "Re k_x, left-travelling wave")
          .add(&O::k_left_im, "k_left_im", "1", "Im k~_x of the left-travelling wave")
          .add(&O::q_x, "q_x", "1", "q~_x = -Im k~_x = q_x sqrt(E/(rho omega^2)): |u| ~ exp(q_x x)",
               "decay rate q_x into the bulk");
  return table;
}

std::unique_ptr<Model> make_rayleigh_wave(const RayleighParameters& p) {
  using continuum::Travel;
  const std::complex<double> right = continuum::rayleigh_wavenumber(p.nu_o, Travel::right);
  const std::complex<double> left = continuum::rayleigh_wavenumber(p.nu_o, Travel::left);
  return std::make_unique<StatelessModel>(row(rayleigh_observables(), {.k_right_re = right.real(),
                                                                       .k_right_im = right.imag(),
                                                                       .k_left_re = left.real(),
                                                                       .k_left_im = left.imag(),
                                                                       .q_x = -right.imag()}));
}

// ---- point_force ---------------------------------------------------------------------------

struct PointForceParameters {
  continuum::PointForce load;
  double r, phi;
};

struct PointForceObservables {
  double u_x, u_y, slope, contact_tilt, alpha_specular;
};

const ParameterTable<continuum::PointForce>& load_parameters() {
  using P = continuum::PointForce;
  static const ParameterTable<P> table =
      ParameterTable<P>()
          .add(&P::E, "E", 10, "N/m", positive,
               "2D Young's modulus (illustrative; u scales as F/E)", "2D Young's modulus E")
          .add(&P::nu, "nu", 1, "1", within(-1, 1),
               "Poisson ratio (1: incompressible, the paper's case)", "Poisson ratio nu")
          .add(&P::nu_o, "nu_o", 0.2, "1", any_value, "odd ratio (default: the paper's Fig. 3f)")
          .add(&P::F, "F", 1, "N", any_value, "force, > 0 pushing into the half plane y < 0",
               "point force F");
  return table;
}

const ParameterTable<PointForceParameters>& point_force_parameters() {
  using P = PointForceParameters;
  static const ParameterTable<P> table =
      ParameterTable<P>()
          .include(load_parameters(), &P::load)
          .add(&P::r, "r", 0.1, "m", positive,
               "distance from the point of contact (and the contact half-width of contact_tilt)",
               "distance r from the contact")
          .add(&P::phi, "phi", 0, "rad", within(-kPi / 2, kPi / 2),
               "angle from the force direction -y towards +x: x = r sin phi, y = -r cos phi",
               "angle phi from the force");
  return table;
}

const QuantityTable<PointForceObservables>& point_force_observables() {
  using O = PointForceObservables;
  static const QuantityTable<O> table =
      QuantityTable<O>()
          .add(&O::u_x, "u_x", "m", "horizontal displacement at (r, phi)")
          .add(&O::u_y, "u_y", "m",
               "vertical displacement at (r, phi), Eq. (5) (log r as log(r / 1 m))",
               "vertical displacement u_y")
          .add(&O::slope, "slope", "1", "d u_y / d x at (r, phi)")
          .add(&O::contact_tilt, "contact_tilt", "1",
               "(u_y(r, pi/2) - u_y(r, -pi/2)) / (2 r) = nu_o F / (E r)", "tilt of the contact")
          .add(&O::alpha_specular, "alpha_specular", "rad",
               "-2 atan(contact_tilt): specular bounce angle from the vertical, + towards +x "
               "(its sign is the steering prediction)",
               "specular bounce angle");
  return table;
}

std::unique_ptr<Model> make_point_force(const PointForceParameters& p) {
  const Eigen::Vector2d u = continuum::displacement(p.load, p.r, p.phi);
  const double tilt = continuum::contact_tilt(p.load, p.r);
  return std::make_unique<StatelessModel>(
      row(point_force_observables(), {.u_x = u.x(),
                                      .u_y = u.y(),
                                      .slope = continuum::slope(p.load, p.r, p.phi),
                                      .contact_tilt = tilt,
                                      .alpha_specular = -2 * std::atan(tilt)}));
}

}  // namespace

ModelInfo chain_dispersion_info() {
  return closed_form_info(
      "chain_dispersion",
      "odd chain dispersion Eq. (M12), growth of the second harmonic (Eq. (M14)), "
      "flux theory line (Eq. (M17)); closed form (docs/physics/continuum.md#odd-chain)",
      chain_parameters(), chain_observables(), make_chain_dispersion);
}

ModelInfo odd_moduli_info() {
  return closed_form_info(
      "odd_moduli",
      "odd elastic moduli B, mu, K^o -> E, nu, nu^o (Eqs. (M31)-(M33)) and the "
      "incompressible limits; closed form (docs/physics/continuum.md#odd-moduli)",
      moduli_parameters(), moduli_observables(), make_odd_moduli);
}

ModelInfo rayleigh_wave_info() {
  return closed_form_info(
      "rayleigh_wave",
      "Rayleigh waves of the incompressible odd half plane: k~_x of Eqs. (M62), (M63) "
      "and the growth q~_x = -Im k~_x; closed form (docs/physics/continuum.md#rayleigh-waves)",
      rayleigh_parameters(), rayleigh_observables(), make_rayleigh_wave);
}

ModelInfo point_force_info() {
  return closed_form_info("point_force",
                          "static response of an odd half plane to a point force on its boundary "
                          "(Eq. (5)): displacement, slope, contact tilt; closed form "
                          "(docs/physics/continuum.md#point-force)",
                          point_force_parameters(), point_force_observables(), make_point_force);
}

}  // namespace oddsweep::studies
