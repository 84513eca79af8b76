// The odd block (docs/physics/odd-block.md; paper Eqs. (1)-(3), Fig. 1)
// ====================================================================
//
// Two hinge angles dtheta1, dtheta2 measured from rest, combined into z = dtheta1 + i dtheta2,
// obey (Eq. (2))
//
//     I z'' = -kappa z + f(z) - Gamma z'
//
// with the odd motor torque, linear until the motor saturates,
//
//     f(z) = i kappa_a z                        if |kappa_a z| < tau_max
//          = i tau_max sgn(kappa_a) z / |z|     otherwise.
//
// Convention (docs/physics/odd-block.md#motor-sign): f = +i kappa_a z, Eq. (1) (tau_1 = -kappa_a
// dtheta2, tau_2 = +kappa_a dtheta1), not the -i of the paper's text. So for kappa_a > 0 the
// motion turns counter-clockwise in the (dtheta1, dtheta2) plane. f is continuous where the
// motor saturates, its derivative is not; adaptive explicit Runge-Kutta steps resolve the
// kink by shortening the few steps that straddle it (on the limit cycle the motor stays
// saturated, so a settled run never crosses it).
//
// The state is y = (dtheta1, dtheta2, dtheta1', dtheta2').
//
// Linear modes of z = 0. z ~ e^{s t} gives I s^2 + Gamma s + kappa - i kappa_a = 0,
//
//     s_+- = (-Gamma +- sqrt(Gamma^2 - 4 I (kappa - i kappa_a))) / (2 I)
//
// (principal square root, whose real part is >= 0, so s_+ leads). The real 4 x 4 Jacobian has
// the eigenvalues s_+, s_-, conj(s_+), conj(s_-). Re s_+ = 0 at s_+ = i omega needs
// omega^2 = kappa / I and Gamma omega = kappa_a: a Hopf bifurcation at |xi| = 1 with
//
//     xi = kappa_a / Gamma * sqrt(I / kappa),   kappa_a,c = Gamma sqrt(kappa / I),
//
// crossing as a complex pair at omega_0 = sqrt(kappa / I).
//
// Limit cycle (Eq. (3)). On a circle z = R e^{i omega t} with the motor saturated, the real
// part of Eq. (2) gives omega = sqrt(kappa / I) and the imaginary part tau_max = Gamma omega R:
//
//     R = z_lim = tau_max / Gamma * sqrt(I / kappa),
//
// turning with sgn(kappa_a); the motor is saturated on it (|kappa_a| z_lim >= tau_max) exactly
// when |xi| >= 1. With E = (I |z'|^2 + kappa |z|^2) / 2, dE/dt = Re(conj(z') f) - Gamma |z'|^2
// = tau_max omega R - Gamma omega^2 R^2 on a saturated circle: its radius relaxes to z_lim at
// the rate Gamma / (2 I). For |xi| < 1 there is no saturated circle and z = 0 attracts.
//
// Observables, reduced online from the samples (T0 = 2 pi sqrt(I / kappa), the natural
// period; "the window" is the last window_periods T0 of the run; averages are trapezoidal
// time averages over the samples in it):
//
//   amplitude            average of |z| over the window
//   amplitude_variation  (max - min) / average of |z| over the window
//   frequency            |average angular velocity| over the window, the angular velocity
//                        being (dtheta1 dtheta2' - dtheta2 dtheta1') / |z|^2 (0 where z = 0);
//                        NaN at rest
//   rotation_sense       sign of that average: +1 counter-clockwise, -1 clockwise, 0 at rest
//   regime               1 limit cycle: the motor saturated at every sample of the window and
//                          amplitude_variation < 1e-3 (settled on a saturated orbit);
//                        0 rest: the energy amplitude e = sqrt(|z|^2 + |z'|^2 / omega_0^2)
//                          (e^2 = 2 E / kappa), averaged over the window, below 1/10 of its
//                          initial value, with the motor unsaturated throughout the window;
//                        2 transient: neither; the run ended before the motion settled, as
//                          near |xi| = 1 where the growth rate vanishes (critical slowing
//                          down)
//   linear_growth_rate   Re s_+ (closed form above), 1/s
//   linear_frequency     |Im s_+|, rad/s
//   fitted_growth_rate   measured from the simulation: while the motor is unsaturated the
//   fitted_frequency     motion is linear, y_{k+1} = exp(J dt) y_k between samples. The
//                        one-step map is fitted by least squares (exact dynamic mode
//                        decomposition, each sample pair weighted by 1/|y_k|, rank cut at
//                        kRankCut of the largest singular value) over a stretch of linear
//                        samples (unsaturated, energy amplitude above fit_floor, evenly
//                        spaced): the last fit_periods T0 of the longest such stretch (the
//                        latest of equally long ones, so a decay after a saturated start
//                        counts, and the brief unsaturated moments while the motion settles
//                        on the cycle do not). Reported: log|mu| / dt and |arg mu| / dt of
//                        the fitted eigenvalue mu of largest modulus; NaN when no stretch
//                        lasts one period T0 (e.g. a run that starts saturated outside the
//                        limit cycle for |xi| > 1).
//                        Why not the slope of the log of an envelope: the two modes of z,
//                        s_+ and s_-, decay at rates that differ by only about Gamma xi / I,
//                        so for small xi the trailing mode biases such a slope for many
//                        periods; the one-step map resolves both modes exactly, so the fit
//                        agrees with Re s_+ for every xi, limited only by the integrator.
//                        A pair of samples with both ends unsaturated is taken as a linear
//                        step; fit_floor keeps the fit well above the integrator's atol.
//
// Series: z = (dtheta1, dtheta2) and dz_dt = (dtheta1', dtheta2'), for phase portraits.
#include "odd_block.hpp"

#include "declare.hpp"
#include "eigen_decomposition.hpp"
#include "error.hpp"
#include "hardware.hpp"
#include "reductions.hpp"

#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

namespace oddsweep::studies {

namespace {

/// regime rules (see the top of this file).
constexpr double kSteadyVariation = 1e-3;
constexpr double kDecayedFraction = 0.1;
/// Singular values of the fit below this fraction of the largest are integration noise, not
/// a mode (rtol ~ 1e-9 leaves far less; a trailing mode decayed below it no longer matters).
constexpr double kRankCut = 1e-7;
/// Two sample intervals are the same if they differ by less than this fraction: sample
/// times are k sample_dt, so only the final sample at t_end breaks the spacing.
constexpr double kSpacingTolerance = 1e-9;

/// The observables of one run (their meaning: the top of this file).
struct Observables {
  double amplitude = kNaN, amplitude_variation = kNaN, frequency = kNaN, rotation_sense = kNaN,
         regime = kNaN, linear_growth_rate = kNaN, linear_frequency = kNaN,
         fitted_growth_rate = kNaN, fitted_frequency = kNaN;
};

const ParameterTable<OddBlockParameters>& parameter_table() {
  using P = OddBlockParameters;
  static const ParameterTable<P> table =
      ParameterTable<P>()
          .add(&P::kappa, "kappa", hardware::kHingeStiffness, "N m/rad", positive,
               "hinge bending stiffness (calibrated)")
          .add(&P::tau_max, "tau_max", hardware::kMotorSaturation, "N m", positive,
               "motor saturation torque (calibrated)")
          .add(&P::inertia, "I", hardware::kHingeInertia, "kg m^2", positive,
               "moment of inertia of a hinge: m a^2 of the hardware", "hinge moment of inertia I")
          .add(&P::gamma, "Gamma",
               std::sqrt(hardware::kHingeInertia * hardware::kHingeStiffness) / hardware::kQuality,
               "N m s/rad", non_negative,
               "angular damping: sqrt(I kappa)/Q with the hardware's quality factor Q",
               "angular damping Gamma")
          .add(&P::kappa_a, "kappa_a", 20e-3, "N m/rad", any_value,
               "odd stiffness of the motor feedback (+: counter-clockwise, Eq. (1)); "
               "xi = kappa_a/Gamma*sqrt(I/kappa)",
               "odd stiffness kappa^a")
          .add(&P::z0, "z0", 0.05, "rad", non_negative, "initial displacement |z(0)|")
          .add(&P::z0_angle, "z0_angle", 0.0, "rad", any_value,
               "direction of z(0) in the (dtheta1, dtheta2) plane", "direction of z(0)")
          .add(&P::v0, "v0", 0.0, "rad/s", non_negative, "initial angular speed |z'(0)|")
          .add(&P::v0_angle, "v0_angle", 0.0, "rad", any_value,
               "direction of z'(0) in the (dtheta1', dtheta2') plane", "direction of z'(0)")
          .add(&P::window_periods, "window_periods", 5.0, "1", at_least(1.0),
               "late-time window of amplitude, frequency, sense, regime, in natural periods "
               "2 pi sqrt(I/kappa)",
               "late-time window (natural periods)")
          .add(&P::fit_periods, "fit_periods", 10.0, "1", at_least(1.0),
               "span of the fitted-growth-rate window of linear motion, in natural periods",
               "fit span (natural periods)")
          .add(&P::fit_floor, "fit_floor", 1e-6, "rad", non_negative,
               "smallest energy amplitude sqrt(|z|^2 + |z'|^2 I/kappa) used by the fit (keep it "
               ">> atol)",
               "smallest amplitude of the fit");
  return table;
}

const QuantityTable<Observables>& observable_table() {
  using O = Observables;
  static const QuantityTable<O> table =
      QuantityTable<O>()
          .add(&O::amplitude, "amplitude", "rad",
               "late-time average of |z| over the last window_periods", "amplitude |z|")
          .add(&O::amplitude_variation, "amplitude_variation", "1",
               "(max - min)/average of |z| over the late window", "relative variation of |z|")
          .add(&O::frequency, "frequency", "rad/s",
               "late-time average angular velocity of z, magnitude; NaN at rest",
               "angular frequency")
          .add(&O::rotation_sense, "rotation_sense", "1",
               "+1 counter-clockwise, -1 clockwise, 0 at rest", "rotation sense")
          .add(&O::regime, "regime", "1",
               "0 rest, 1 limit cycle, 2 transient (not settled by t_end)",
               "regime (0 rest, 1 cycle, 2 transient)")
          .add(&O::linear_growth_rate, "linear_growth_rate", "1/s",
               "Re of the leading root of I s^2 + Gamma s + kappa - i kappa_a",
               "linear growth rate")
          .add(&O::linear_frequency, "linear_frequency", "rad/s", "|Im| of that root")
          .add(&O::fitted_growth_rate, "fitted_growth_rate", "1/s",
               "growth rate fitted to the simulated linear motion (one-step map least squares)",
               "fitted growth rate")
          .add(&O::fitted_frequency, "fitted_frequency", "rad/s",
               "angular frequency of the same fitted mode", "fitted angular frequency");
  return table;
}

/// The eigenvalue of largest modulus of the least-squares one-step map of evenly spaced
/// states, as a growth rate and an angular frequency; NaN for fewer than two sample pairs per
/// state dimension.
struct FittedMode {
  double growth_rate = kNaN;
  double frequency = kNaN;
};

FittedMode fit_one_step_map(const std::vector<Eigen::Vector4d>& states, double dt) {
  if (states.size() < 2 * 4 + 1) return {};
  const auto pairs = static_cast<Eigen::Index>(states.size() - 1);
  Eigen::MatrixXd before(4, pairs), after(4, pairs);
  for (Eigen::Index k = 0; k < pairs; ++k) {
    const double weight = 1.0 / states[static_cast<std::size_t>(k)].norm();
    before.col(k) = weight * states[static_cast<std::size_t>(k)];
    after.col(k) = weight * states[static_cast<std::size_t>(k) + 1];
  }
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(before, Eigen::ComputeThinU | Eigen::ComputeThinV);
  const Eigen::VectorXd& sigma = svd.singularValues();
  Eigen::Index rank = 0;
  while (rank < sigma.size() && sigma(rank) > kRankCut * sigma(0)) ++rank;
  const Eigen::MatrixXd u = svd.matrixU().leftCols(rank);
  const Eigen::MatrixXd reduced = u.transpose() * after * svd.matrixV().leftCols(rank) *
                                  sigma.head(rank).cwiseInverse().asDiagonal();
  const Eigen::VectorXcd mu = eigen_decomposition(reduced, false).values;
  Eigen::Index lead = 0;
  for (Eigen::Index k = 1; k < mu.size(); ++k) {
    if (std::abs(mu(k)) > std::abs(mu(lead))) lead = k;
  }
  return {std::log(std::abs(mu(lead))) / dt, std::abs(std::arg(mu(lead))) / dt};
}

/// Reduces one run of an OddBlock to its observables (table order of odd_block_info()).
class OddBlockObserver final : public Observer {
 public:
  OddBlockObserver(const OddBlock& block, double period, double window, double fit_span,
                   double fit_floor)
      : block_(block),
        period_(period),
        window_(window),
        fit_span_(fit_span),
        fit_floor_(fit_floor) {}

  bool sample(double t, std::span<const double> y) override {
    const std::complex<double> z{y[0], y[1]};
    const std::complex<double> dz{y[2], y[3]};
    const double r = std::abs(z);
    const double energy_amplitude =
        std::sqrt(std::norm(z) + std::norm(dz) / std::pow(block_.natural_frequency(), 2));
    const bool saturated = block_.saturated(z);
    if (!started_) {
      initial_energy_amplitude_ = energy_amplitude;
      started_ = true;
    }
    const double angular_velocity = r > 0 ? (y[0] * y[3] - y[1] * y[2]) / (r * r) : 0.0;
    late_.push_back({t, r, angular_velocity, energy_amplitude, saturated});
    while (late_.front().t < t - window_) late_.pop_front();

    const bool linear = !saturated && energy_amplitude > fit_floor_;
    const bool evenly_spaced =
        linear_.size() < 2 ||
        std::abs((t - linear_.back().t) - linear_dt_) <= kSpacingTolerance * linear_dt_;
    if (!linear || !evenly_spaced) close_linear_stretch();
    if (linear) {
      if (linear_.size() == 1) linear_dt_ = t - linear_.front().t;
      linear_.push_back({t, Eigen::Vector4d(y[0], y[1], y[2], y[3])});
      while (linear_.front().t < t - fit_span_) linear_.pop_front();
    }
    return true;
  }

  void finish(std::span<double> values) override {
    close_linear_stretch();
    const double mean_r = time_average(late_, &Late::r);
    const auto [smallest_r, largest_r] = extremes(late_, &Late::r);
    const double variation = (largest_r - smallest_r) / mean_r;
    const double angular_velocity = time_average(late_, &Late::angular_velocity);
    const double energy_amplitude = time_average(late_, &Late::energy_amplitude);
    const bool all_saturated =
        std::all_of(late_.begin(), late_.end(), [](const Late& s) { return s.saturated; });
    const bool none_saturated =
        std::none_of(late_.begin(), late_.end(), [](const Late& s) { return s.saturated; });

    Regime regime = transient;
    if (all_saturated && variation < kSteadyVariation) {
      regime = limit_cycle;
    } else if (none_saturated && energy_amplitude <= kDecayedFraction * initial_energy_amplitude_) {
      regime = rest;
    }
    const double sense = regime == rest ? 0.0 : rotation_sign(angular_velocity);
    const std::complex<double> s = block_.leading_root();

    Observables out;
    out.amplitude = mean_r;
    out.amplitude_variation = variation;
    out.frequency = regime == rest ? kNaN : std::abs(angular_velocity);
    out.rotation_sense = sense;
    out.regime = regime;
    out.linear_growth_rate = s.real();
    out.linear_frequency = std::abs(s.imag());
    out.fitted_growth_rate = fitted_.growth_rate;
    out.fitted_frequency = fitted_.frequency;
    observable_table().write(out, values);
  }

 private:
  struct Late {
    double t, r, angular_velocity, energy_amplitude;
    bool saturated;
  };
  struct Linear {
    double t;
    Eigen::Vector4d y;
  };

  /// Ends the current stretch of linear samples (already cut to its last fit span): it
  /// becomes the fit if it lasts a period and at least as long as the stretch fitted before.
  void close_linear_stretch() {
    const double span = linear_.empty() ? 0.0 : linear_.back().t - linear_.front().t;
    if (span >= period_ && span >= fitted_span_ * (1 - kSpacingTolerance)) {
      std::vector<Eigen::Vector4d> states;
      states.reserve(linear_.size());
      for (const auto& s : linear_) states.push_back(s.y);
      fitted_ = fit_one_step_map(states, linear_dt_);
      fitted_span_ = span;
    }
    linear_.clear();
  }

  const OddBlock& block_;
  const double period_, window_, fit_span_, fit_floor_;
  bool started_ = false;
  double initial_energy_amplitude_ = 0.0;
  std::deque<Late> late_;
  std::deque<Linear> linear_;
  double linear_dt_ = 0.0;
  double fitted_span_ = 0.0;
  FittedMode fitted_;
};

}  // namespace

OddBlock::OddBlock(const ParameterValues& values) : OddBlock(parameter_table().read(values)) {}

OddBlock::OddBlock(const OddBlockParameters& parameters)
    : p_(parameters), natural_frequency_(std::sqrt(p_.kappa / p_.inertia)) {}

bool OddBlock::saturated(std::complex<double> z) const {
  return std::abs(p_.kappa_a) * std::abs(z) >= p_.tau_max;
}

std::complex<double> OddBlock::motor_torque(std::complex<double> z) const {
  constexpr std::complex<double> i{0.0, 1.0};
  if (!saturated(z)) return i * p_.kappa_a * z;
  return i * std::copysign(p_.tau_max, p_.kappa_a) * z / std::abs(z);
}

void OddBlock::initial_state(std::span<double> y) const {
  y[0] = p_.z0 * std::cos(p_.z0_angle);
  y[1] = p_.z0 * std::sin(p_.z0_angle);
  y[2] = p_.v0 * std::cos(p_.v0_angle);
  y[3] = p_.v0 * std::sin(p_.v0_angle);
}

void OddBlock::rhs(double, std::span<const double> y, std::span<double> dydt) const {
  const std::complex<double> f = motor_torque({y[0], y[1]});
  dydt[0] = y[2];
  dydt[1] = y[3];
  dydt[2] = (-p_.kappa * y[0] + f.real() - p_.gamma * y[2]) / p_.inertia;
  dydt[3] = (-p_.kappa * y[1] + f.imag() - p_.gamma * y[3]) / p_.inertia;
}

// d f / d(dtheta1, dtheta2), writing z = x + i y. Linear: f = (-kappa_a y, kappa_a x).
// Saturated, with c = tau_max sgn(kappa_a) and r = |z|: f = (-c y / r, c x / r), so
//   d f1/dx = c x y / r^3,   d f1/dy = -c x^2 / r^3,
//   d f2/dx = c y^2 / r^3,   d f2/dy = -c x y / r^3.
void OddBlock::dense_jacobian(double, std::span<const double> y,
                              Eigen::Ref<Eigen::MatrixXd> jac) const {
  const double dtheta1 = y[0], dtheta2 = y[1];
  Eigen::Matrix2d df;  // row i: d f_i / d(dtheta1, dtheta2)
  if (!saturated({dtheta1, dtheta2})) {
    df << 0.0, -p_.kappa_a, p_.kappa_a, 0.0;
  } else {
    const double c = std::copysign(p_.tau_max, p_.kappa_a);
    const double r3 = std::pow(std::hypot(dtheta1, dtheta2), 3);
    df << c * dtheta1 * dtheta2 / r3, -c * dtheta1 * dtheta1 / r3, c * dtheta2 * dtheta2 / r3,
        -c * dtheta1 * dtheta2 / r3;
  }
  jac.setZero();
  jac(0, 2) = 1.0;
  jac(1, 3) = 1.0;
  jac.block<2, 2>(2, 0) = (df - p_.kappa * Eigen::Matrix2d::Identity()) / p_.inertia;
  jac.block<2, 2>(2, 2) = -p_.gamma / p_.inertia * Eigen::Matrix2d::Identity();
}

void OddBlock::series(double, std::span<const double> y, std::span<double> values) const {
  std::copy(y.begin(), y.end(), values.begin());
}

std::unique_ptr<Observer> OddBlock::observer() const {
  const double period = 2 * std::numbers::pi / natural_frequency_;
  return std::make_unique<OddBlockObserver>(*this, period, p_.window_periods * period,
                                            p_.fit_periods * period, p_.fit_floor);
}

std::optional<Linearisation> OddBlock::linearisation() const {
  Linearisation lin;
  lin.jacobian.resize(4, 4);
  const double rest[4] = {0.0, 0.0, 0.0, 0.0};
  dense_jacobian(0.0, rest, lin.jacobian);
  lin.zero_modes.resize(4, 0);  // a block has no rigid motions among its hinge angles
  lin.rest_state = Eigen::VectorXd::Zero(4);
  return lin;
}

std::complex<double> OddBlock::discriminant_root() const {
  return std::sqrt(std::complex<double>(p_.gamma * p_.gamma - 4 * p_.inertia * p_.kappa,
                                        4 * p_.inertia * p_.kappa_a));
}

std::complex<double> OddBlock::leading_root() const {
  return (-p_.gamma + discriminant_root()) / (2 * p_.inertia);
}

std::complex<double> OddBlock::trailing_root() const {
  return (-p_.gamma - discriminant_root()) / (2 * p_.inertia);
}

double OddBlock::limit_cycle_radius() const { return p_.tau_max / (p_.gamma * natural_frequency_); }

ModelInfo odd_block_info() {
  ModelInfo info;
  info.name = "odd_block";
  info.summary =
      "two hinges with a saturating odd motor torque: Hopf bifurcation at |xi| = 1 "
      "to a limit cycle of radius tau_max/Gamma*sqrt(I/kappa) "
      "(docs/physics/odd-block.md)";
  info.parameters = parameter_table().specs();
  info.observables = observable_table().specs();
  info.series = {
      {"z", "rad", "hinge angles (dtheta1, dtheta2)", 2, {"dtheta1", "dtheta2"}},
      {"dz_dt",
       "rad/s",
       "hinge angular velocities (dtheta1', dtheta2')",
       2,
       {"dtheta1'", "dtheta2'"},
       "hinge angular velocities"},
  };
  info.integrator.method = Method::automatic;  // non-stiff, 4 unknowns: odeint_dopri5
  info.integrator.rtol = 1e-9;
  info.integrator.atol = 1e-12;
  // From z0 = 0.05 at xi = 1.1 (Re s_+ = 0.12/s) the motor saturates after ~30 s and the
  // radius then settles at the rate Gamma/(2I) = 1.26/s; 100 s leaves room for kicks down to
  // z0 = 1e-4 (~75 s to saturate).
  info.integrator.t_end = 100.0;
  info.integrator.sample_dt = 0.02;  // T0 / 48 at the hardware values
  info.integrator.record_dt = 0.02;
  info.create = [](const ParameterValues& values) -> std::unique_ptr<Model> {
    return std::make_unique<OddBlock>(values);
  };
  return info;
}

}  // namespace oddsweep::studies
