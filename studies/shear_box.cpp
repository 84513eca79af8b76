// The shear-box model of the rebound (docs/physics/shear-box.md; paper Methods "Center of mass
// motion", Eqs. (M18)-(M25); Fig. 3f)
// =====================================================================================
//
// The projectile is a box whose only deformations are the two shears S1, S2; the odd coupling
// kappa_a turns the stress-strain relation by an angle theta. Its centre of mass (x, y), in
// contact with the floor, obeys (convention: the force is restoring; docs/physics/shear-box.md)
//
//     (x'', y'') = -w^2 R(theta) (x, y),   R(theta) = [[cos theta, -sin theta],
//                                                      [sin theta,  cos theta]],
//     theta = -arctan(8 pi kappa_a / (N kappa)),
//
// |theta| from equating Re/Im of the box's eigenfrequencies, w^2 (1 + i tan theta), with those
// of the ring's continuum model, 1 + i 8 pi kappa_a / (N kappa) (Methods); its sign from the
// sense of rotation of the amplified mode (below, "Handedness").
//
// Frame (a convention: docs/physics/shear-box.md#frame): x runs along the floor, y along
// the floor's normal pointing out of it into the free half space, (x, y) right-handed; for a
// lattice wall of inward normal n that is y = n, x = (n_y, -n_x). y < 0 while the box is
// pressed into the floor. At contact, t = 0, the centre of mass is at (0, 0) moving into the
// floor,
//
//     (x, y)(0) = (0, 0),   (x', y')(0) = (0, -v0),   v0 = Sigma p_y,in / M,
//
// with p_y,in > 0 the magnitude of the incoming normal momentum. Convention
// (docs/physics/shear-box.md#sigma): Sigma multiplies the incoming speed so that
// p_y,out/p_y,in = Sigma at kappa_a = 0. (The paper
// writes y'(0) = p_y,in/(M Sigma); at theta = 0 the box is a harmonic oscillator whose half
// period reverses the velocity exactly, so that would give p_y,out/p_y,in = 1/Sigma = 2.4 for
// the paper's Sigma = 0.42, the opposite of "the inelastic loss upon impact".) The contact
// ends, terminally, when y returns to 0 rising (event `leaves_floor`, g = y, direction +1).
// Outgoing momenta p_x,out = M x'(T), p_y,out = M y'(T): a rebound has p_y,out > 0, and the
// observables are signed in this frame.
//
// The event at t = 0. y(0) = 0 exactly, so g vanishes at the initial time. SUNDIALS handles
// this (CVODE cvRcheck1, ARKODE arkRootCheck1 in 6.4.1): a g_k exactly 0 at t0 is switched
// off, g is evaluated a small step along y'(0), and g_k is switched on with that value (here
// -v0 times the step) as its left end, so no root at t0 is ever reported. direction = +1 makes
// it doubly sure: only a rising y ends the contact, and the box starts falling. Roots are
// located on the integrator's interpolant to a time tolerance of 100 unit round-offs of
// (|t| + |h|), so the momenta at the event are as accurate as the integration itself.
//
// Closed form (the test oracle). With zeta = x + i y, R(theta) (x, y) is e^{i theta} zeta,
// so zeta'' = -Omega^2 zeta, Omega = w e^{i theta/2}, and
//
//     zeta(t) = -i v0 sin(Omega t) / Omega,   zeta'(t) = -i v0 cos(Omega t).
//
// Writing phi = w cos(theta/2) t and r = tan(theta/2) (so Omega t = phi (1 + i r)),
//
//     y(t) = -(v0/w) [cos(theta/2) sin(phi) cosh(r phi) + sin(theta/2) cos(phi) sinh(r phi)].
//
// Both terms are positive on (0, pi/2], and on (pi/2, pi] y = 0 means tan(phi) = -r tanh(r phi),
// whose left side rises from -inf to 0 while its right side falls from 0: the contact ends at
// the unique root phi* in (pi/2, pi] (phi* = pi at theta = 0), and
//
//     T = phi* / (w cos(theta/2)),
//     p_y,out / p_y,in = -Sigma cos(phi*) cosh(r phi*),
//     p_x,out / p_y,in = -Sigma sin(phi*) sinh(r phi*),
//
// which depend on theta and Sigma only (w, M and p_y,in drop out, as the paper says); phi*
// depends on |theta| only, so p_y,out is even and p_x,out odd in kappa_a. Since |theta| <
// pi/2 for every kappa_a, the box always leaves the floor, after at most sqrt(2) pi / w.
// Small theta: phi* = pi - pi theta^2/4 + O(theta^4), so
//
//     p_y,out / p_y,in = Sigma (1 + pi^2 theta^2 / 8) + O(theta^4),
//     p_x,out / p_y,in = -Sigma pi^2 theta^3 / 8 + O(theta^5)
//                      = +Sigma pi^2 theta_0^3 / 8 + O(theta_0^5),   theta_0 = -theta,
//
// theta_0 = arctan(8 pi kappa_a / (N kappa)) having the sign of kappa_a.
//
// The first agrees with the paper's leading order Sigma + O(theta^2). The paper's
// p_x,out/p_y,in = Sigma theta + O(theta^2) does not hold for this model: at first order in
// theta the shear force w^2 theta y drives x at resonance for exactly half a period, over
// which the impulse it gives averages out (int_0^pi sin s cos s ds = 0); x' is first left
// non-zero by the O(theta^2) lengthening of the contact. The floor is frictionless: the odd
// stiffness is the box's only tangential force. The lattice's p_x,out (ring_impact.cpp) is
// linear in kappa_a instead, because there the sideways impulse is the wall's Coulomb
// friction acting on the ring's travelling wave, first order in the wave's phase velocity.
// (The paper's leading-order claims are not an oracle; the model is integrated:
// docs/physics/shear-box.md#small-theta.)
//
// Handedness (docs/physics/shear-box.md#handedness). The matching of Re/Im of the
// eigenfrequencies fixes |theta| only; the sign comes from matching the sense of rotation of
// the amplified modes. The box's amplified mode zeta ~ exp(-i Omega t) turns (x, y) clockwise
// for theta > 0; the ring's amplified wave for kappa_a > 0 turns its elongation axis
// counter-clockwise (the lattice's S2 = (2/N) sum sin(4 pi j/N) dtheta_j is -2 u_xy of the
// box's shear, so the box's (x, y) with S1 = -2y/R, S2 = 2x/R turns as the ring's (S1, S2)
// does only for theta < 0). Equivalently, the Methods' shear stress-strain relations, Eqs.
// (M18) and (M19), with S1 = -2y/R, S2 = 2x/R give
// the force alpha (x, y) R(theta_0) with theta_0 = arctan(8 pi kappa_a / (N kappa)), i.e.
// R(theta) acting on (x, y) from the left with theta = -theta_0. With this sign the box's
// p_x,out has the lattice's sign (configs/rebound_momenta.yaml: p_x,out > 0 for kappa_a > 0,
// the counter-clockwise wave pushes down on the left and sends the centre of mass right,
// Fig. 3f inset); p_y,out, even in theta, is unchanged.
//
// Observables (at the event):
//   px_out_over_py_in  M x'(T) / p_y,in
//   py_out_over_py_in  M y'(T) / p_y,in, positive for a rebound
//   contact_time       T, s
//   outgoing_angle     atan2(p_x,out, p_y,out): angle of the outgoing momentum from the floor's
//                      normal, positive towards +x, rad
//   theta              -arctan(8 pi kappa_a / (N kappa)), rad (negative for kappa_a > 0)
// A run that ends before the box leaves the floor (t_end shorter than the contact) fails with
// status model_failure and a message saying so: there is no outgoing momentum to report.
//
// Series: position (x, y) and velocity (x', y') of the centre of mass, for trajectory plots.
#include "shear_box.hpp"

#include "declare.hpp"
#include "error.hpp"
#include "hardware.hpp"

#include <cmath>
#include <numbers>
#include <string>

namespace oddsweep::studies {

namespace {

/// The observables of one contact (their meaning: the top of this file).
struct Observables {
  double px_out_over_py_in = kNaN, py_out_over_py_in = kNaN, contact_time = kNaN,
         outgoing_angle = kNaN, theta = kNaN;
};

const ParameterTable<ShearBoxParameters>& parameter_table() {
  using P = ShearBoxParameters;
  constexpr double kRingSize = 12;
  constexpr double kSlowLaunch = 0.18;  // m/s, the slower of the two launch speeds
  static const ParameterTable<P> table =
      ParameterTable<P>()
          .add(&P::kappa_a, "kappa_a", 0.0, "N m/rad", any_value,
               "odd stiffness of the ring's motors (Eq. (M1)); sets theta", "odd stiffness kappa^a")
          .add(&P::kappa, "kappa", projectile_fit::kHingeStiffness, "N m/rad", positive,
               "hinge stiffness of the ring (Methods' ring fit)", "hinge stiffness kappa")
          .add(&P::N, "N", kRingSize, "1", at_least(3.0), "number of vertices of the ring")
          .add(&P::Sigma, "Sigma", 0.42, "1", positive,
               "incoming speed factor: p_y,out/p_y,in at kappa_a = 0 (Methods)",
               "incoming speed factor Sigma")
          .add(&P::w, "w", 4.0, "rad/s", positive,
               "contact frequency sqrt(2 alpha_1 alpha_2/(L M)) of Eq. (M20); sets only the "
               "contact time, not the momentum ratios",
               "contact frequency w")
          .add(&P::M, "M", kRingSize * hardware::kVertexMass, "kg", positive,
               "mass of the box (the hardware ring's); does not change the ratios", "box mass M")
          .add(&P::p_y_in, "p_y_in", kRingSize * hardware::kVertexMass * kSlowLaunch, "kg m/s",
               positive,
               "magnitude of the incoming normal momentum (M times the slower launch speed of the "
               "paper); does not change the ratios",
               "incoming normal momentum");
  return table;
}

const QuantityTable<Observables>& observable_table() {
  using O = Observables;
  static const QuantityTable<O> table =
      QuantityTable<O>()
          .add(&O::px_out_over_py_in, "px_out_over_py_in", "1",
               "outgoing tangential momentum over incoming normal momentum, M x'(T)/p_y,in",
               "p_x,out / p_y,in")
          .add(&O::py_out_over_py_in, "py_out_over_py_in", "1",
               "outgoing normal momentum over incoming normal momentum, M y'(T)/p_y,in (> 0: "
               "rebound)",
               "p_y,out / p_y,in")
          .add(&O::contact_time, "contact_time", "s",
               "time T from contact until the box leaves the floor", "contact time T")
          .add(&O::outgoing_angle, "outgoing_angle", "rad",
               "angle of the outgoing momentum from the floor's normal, positive towards +x",
               "outgoing angle")
          .add(&O::theta, "theta", "rad",
               "odd shear angle -arctan(8 pi kappa_a/(N kappa)), the ring's handedness",
               "odd shear angle theta");
  return table;
}

/// The one event: y rising through 0.
constexpr std::size_t kLeavesFloor = 0;

/// Reduces one contact to the outgoing momenta (table order of shear_box_info()).
class ShearBoxObserver final : public Observer {
 public:
  explicit ShearBoxObserver(const ShearBox& box, double mass, double py_in, double frequency)
      : box_(box), mass_(mass), py_in_(py_in), frequency_(frequency) {}

  bool sample(double t, std::span<const double>) override {
    last_time_ = t;
    return true;
  }

  void event(std::size_t which, double t, std::span<const double> y) override {
    if (which != kLeavesFloor) return;
    left_ = true;
    contact_time_ = t;
    px_ = mass_ * y[2];
    py_ = mass_ * y[3];
  }

  void finish(std::span<double> values) override {
    if (!left_) {
      throw ModelError("shear_box: the box has not left the floor by t = " +
                       std::to_string(last_time_) + " s (theta = " + std::to_string(box_.theta()) +
                       " rad; the contact lasts at most sqrt(2) pi / w = " +
                       std::to_string(std::sqrt(2.0) * std::numbers::pi / frequency_) +
                       " s): raise integrator.t_end");
    }
    Observables out;
    out.px_out_over_py_in = px_ / py_in_;
    out.py_out_over_py_in = py_ / py_in_;
    out.contact_time = contact_time_;
    out.outgoing_angle = std::atan2(px_, py_);
    out.theta = box_.theta();
    observable_table().write(out, values);
  }

 private:
  const ShearBox& box_;
  const double mass_, py_in_, frequency_;
  bool left_ = false;
  double last_time_ = 0, contact_time_ = 0, px_ = 0, py_ = 0;
};

}  // namespace

ShearBox::ShearBox(const ParameterValues& values) : ShearBox(parameter_table().read(values)) {}

// Sigma and p_y,in are positive (a zero one leaves the box at rest on the floor: it would
// never leave it).
ShearBox::ShearBox(const ShearBoxParameters& p)
    // + 0.0: the passive box has theta = +0, not the -0 of the negation.
    : theta_(-std::atan(8 * std::numbers::pi * p.kappa_a / (p.N * p.kappa)) + 0.0),
      frequency_(p.w),
      mass_(p.M),
      py_in_(p.p_y_in),
      sigma_(p.Sigma),
      incoming_speed_(p.Sigma * p.p_y_in / p.M),
      cos_theta_(std::cos(theta_)),
      sin_theta_(std::sin(theta_)) {}

void ShearBox::initial_state(std::span<double> y) const {
  y[0] = 0.0;
  y[1] = 0.0;
  y[2] = 0.0;
  y[3] = -incoming_speed_;
}

void ShearBox::rhs(double, std::span<const double> y, std::span<double> dydt) const {
  const double w2 = frequency_ * frequency_;
  dydt[0] = y[2];
  dydt[1] = y[3];
  dydt[2] = -w2 * (cos_theta_ * y[0] - sin_theta_ * y[1]);
  dydt[3] = -w2 * (sin_theta_ * y[0] + cos_theta_ * y[1]);
}

void ShearBox::dense_jacobian(double, std::span<const double>,
                              Eigen::Ref<Eigen::MatrixXd> jac) const {
  const double w2 = frequency_ * frequency_;
  jac.setZero();
  jac(0, 2) = 1.0;
  jac(1, 3) = 1.0;
  jac.block<2, 2>(2, 0) << -w2 * cos_theta_, w2 * sin_theta_, -w2 * sin_theta_, -w2 * cos_theta_;
}

void ShearBox::events(double, std::span<const double> y, std::span<double> g) const {
  g[kLeavesFloor] = y[1];
}

void ShearBox::series(double, std::span<const double> y, std::span<double> values) const {
  std::copy(y.begin(), y.end(), values.begin());
}

std::unique_ptr<Observer> ShearBox::observer() const {
  return std::make_unique<ShearBoxObserver>(*this, mass_, py_in_, frequency_);
}

ShearBoxRebound ShearBox::exact_rebound() const {
  const double r = std::tan(theta_ / 2);
  // y = 0 on (pi/2, pi]: F(phi) = sin(phi) cosh(r phi) + r cos(phi) sinh(r phi) = 0, with
  // F(pi/2) > 0 >= F(pi) and one root between (file comment). Bisection to the last bit.
  const auto height = [r](double phi) {
    return std::sin(phi) * std::cosh(r * phi) + r * std::cos(phi) * std::sinh(r * phi);
  };
  double lo = std::numbers::pi / 2, hi = std::numbers::pi;
  for (;;) {
    const double mid = 0.5 * (lo + hi);
    if (mid <= lo || mid >= hi) break;
    (height(mid) > 0 ? lo : hi) = mid;
  }
  const double phi = hi;
  return {phi / (frequency_ * std::cos(theta_ / 2)), -sigma_ * std::sin(phi) * std::sinh(r * phi),
          -sigma_ * std::cos(phi) * std::cosh(r * phi)};
}

ModelInfo shear_box_info() {
  ModelInfo info;
  info.name = "shear_box";
  info.summary =
      "centre of mass of a box that only shears, in contact with a floor: rebound "
      "momenta against theta = -arctan(8 pi kappa_a/(N kappa)) (Fig. 3f; "
      "docs/physics/shear-box.md)";
  info.parameters = parameter_table().specs();
  info.observables = observable_table().specs();
  info.series = {
      {"position",
       "m",
       "centre of mass (x, y); y < 0 while pressed into the floor",
       2,
       {"x", "y"},
       "centre of mass (x, y)"},
      {"velocity", "m/s", "centre-of-mass velocity (x', y')", 2, {"x'", "y'"}},
  };
  info.events = {
      {"leaves_floor", +1, true, "y rises through 0: the box leaves the floor (contact ends)"},
  };
  // Smooth, small and non-stiff: explicit Runge-Kutta. At rtol = 1e-12 the ratios and the
  // contact time match the closed form to ~1e-12 in ~300 steps per contact (Adams needs
  // atol = 1e-18 and BDF rtol = 1e-13 to come within 1e-11).
  info.integrator.method = Method::automatic;  // non-stiff, 4 unknowns: odeint_dopri5
  info.integrator.rtol = 1e-12;
  info.integrator.atol = 1e-14;
  // The contact lasts at most sqrt(2) pi / w = 1.1 s at the default w = 4 rad/s; the terminal
  // event ends every run there, so a long t_end costs nothing and covers w down to 0.45 rad/s.
  info.integrator.t_end = 10.0;
  info.integrator.sample_dt = 0.1;  // the observables come from the event, not the samples
  info.integrator.record_dt = 0.01;
  info.create = [](const ParameterValues& values) -> std::unique_ptr<Model> {
    return std::make_unique<ShearBox>(values);
  };
  return info;
}

}  // namespace oddsweep::studies
