// The odd chain's wave equation in time (docs/physics/continuum.md#time-evolution)
// ==========================================================================
//
// Eq. (4) (Eq. (M6)) in the variables of continuum.cpp, lambda = x / L, tau = omega_0 t,
//     h_tautau + h_llll + 2 kappa~_a h_lllll + Gamma~ h_llllt = 0,
// on the periodic chain lambda in [0, 1), integrated in physical time t:
//     h'' = -omega_0^2 (D4 + 2 kappa~_a D5) h - omega_0 Gamma~ D4 h'.
// Method of lines: h at M points lambda_j = j / M, state y = (h_0..h_{M-1}, h'_0..h'_{M-1}),
// the derivatives D^p the spectral ones of the Fourier series truncated at |n| < M/2 (the
// Nyquist mode dropped, so odd derivatives stay real and antisymmetric):
//     D^p_{jk} = (1/M) [delta_{p0} + sum_{n=1}^{M/2-1} 2 Re((i 2 pi n)^p e^{i 2 pi n (j-k)/M})].
// They are exact on every resolved mode: h = e^{i (q~ lambda - omega~ tau)}, q~ = 2 pi n,
// evolves by exactly the dispersion relation (*) of continuum.cpp, so the integration tests
// the engine's time stepping against the closed form, not a truncation error. The Jacobian is
// constant and dense (2M x 2M); modes |n| >= 3 decay fast (Gamma~ q~^4 omega_0 up to 1e4 1/s at
// M = 32), so the default method is BDF.
//
// Hinge angles. The lattice's dtheta_j = (h_{j+1} - 2 h_j + h_{j-1}) / a (continuum.md, s = +1)
// is the field dtheta = a h_xx = h_ll / (N^2 a). Its second harmonic, with the ring's
// convention (docs/physics/ring-and-flux.md#second-harmonic, N -> M points),
//     S1 = -(2/M) sum_j cos(4 pi lambda_j) dtheta_j,  S2 = (2/M) sum_j sin(4 pi lambda_j) dtheta_j,
// rates from h' exactly. A wave travelling towards increasing lambda turns (S1, S2) clockwise.
//
// Initial condition (`travelling`):
//   0  the paper's inset: the second harmonic, its two branches at q~ = 4 pi with equal
//      weight, h = A [e^{i (q~ lambda - omega_+ t)} + e^{i (q~ lambda - omega_- t)} + c.c.]
//      (Methods, after Eq. (M12)): h(0) = h0 cos(4 pi lambda), h'(0) = -(Gamma~ q~^4 omega_0 / 2)
//      h(0) (omega_+ + omega_- = -i Gamma~ q~^4 omega_0), h0 = 4 A; a nearly standing wave.
//   1  the dominant travelling branch alone, h = h0 Re e^{i (q~ lambda - omega_0 omega~_+ t)} at
//      q~ = sgn(kappa~_a) 4 pi: the growth rate and phase velocity are exactly the dispersion
//      relation's (continuum.md#flux-line).
// h0 = amplitude N^2 a / (4 pi)^2: `amplitude` is the initial dtheta of the second harmonic.
//
// Observables over the run [0, t_end] (the ring's estimators, ring-and-flux.md#flux):
//   growth_rate     ln(A(t_end) / A(0)) / t_end, A = sqrt(S1^2 + S2^2), 1/s
//   phase_rate      <S1 S2' - S2 S1'> / <S1^2 + S2^2> (trapezoidal sums at the samples), rad/s
//   unweighted_phase_rate  the unwrapped phase change of (S1, S2) over t_end (the paper's
//                   <phi'>; increments between samples taken in (-pi, pi]), rad/s
//   flux            phase_rate exp(growth_rate t_c), rad/s
//   phase_velocity  -phase_rate L / (4 pi): the speed of the second harmonic along +x, m/s
//   dominant_growth_rate, dominant_phase_rate, dominant_phase_velocity
//                   the closed form of the dominant mode (continuum::flux_line), beside them
// Series: `modes` (S1, S2) and `dtheta`, the hinge-angle field at lambda = k / 48 (the spectral
// interpolant, whatever M: the inset's colour map).
#include "chain_wave.hpp"

#include "continuum.hpp"
#include "declare.hpp"
#include "error.hpp"
#include "hardware.hpp"
#include "model.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <complex>
#include <memory>
#include <numbers>
#include <span>
#include <string>
#include <vector>

namespace oddsweep::studies {

namespace {

constexpr double kPi = std::numbers::pi;

struct ChainWaveParameters {
  int N, points;
  bool travelling;
  double a, m, kappa, Gamma, kappa_a, amplitude, t_c;
};

/// Points of the recorded field dtheta(lambda), lambda = k / kFieldPoints.
constexpr int kFieldPoints = 48;

struct ChainWaveObservables {
  double growth_rate, phase_rate, unweighted_phase_rate, flux, phase_velocity, dominant_growth_rate,
      dominant_phase_rate, dominant_phase_velocity;
};

const ParameterTable<ChainWaveParameters>& chain_wave_parameters() {
  using P = ChainWaveParameters;
  static const ParameterTable<P> table =
      ParameterTable<P>()
          .add(&P::N, "N", 12, "1", at_least(1),
               "number of unit cells, N = L/a (default: the ring projectile's)",
               "unit cells N = L/a")
          .add(&P::a, "a", hardware::kArm, "m", positive, "cell (arm) length")
          .add(&P::m, "vertex_mass", hardware::kVertexMass, "kg", positive, "vertex mass")
          .add(&P::kappa, "kappa", projectile_fit::kHingeStiffness, "N m/rad", positive,
               "hinge bending stiffness (the paper's projectile fit)", "hinge bending stiffness")
          .add(&P::Gamma, "Gamma", projectile_fit::kHingeDamping, "N m s/rad", non_negative,
               "hinge damping (the paper's projectile fit)", "hinge damping")
          .add(&P::kappa_a, "kappa_a", 9.9e-3, "N m/rad", any_value,
               "odd stiffness of Eq. (M1) (+: waves towards increasing lambda grow)",
               "odd stiffness kappa_a")
          .add(&P::points, "points", 32, "1", within(8, 256),
               "grid points M of the method of lines (Fourier modes |n| < M/2)", "grid points M")
          .add(&P::travelling, "travelling", false,
               "initial wave: 0 the paper's second harmonic (both branches at q~ = 4 pi), 1 "
               "the dominant travelling branch alone",
               "start: dominant branch alone")
          .add(&P::amplitude, "amplitude", 0.05, "rad", positive,
               "initial amplitude of the second harmonic of dtheta = a h_xx",
               "initial second-harmonic amplitude")
          .add(&P::t_c, "t_c", 1.0, "s", non_negative,
               "time scale of the flux exponent (default: Eq. (M17)'s)",
               "flux exponent time scale");
  return table;
}

const QuantityTable<ChainWaveObservables>& chain_wave_observables() {
  using O = ChainWaveObservables;
  static const QuantityTable<O> table =
      QuantityTable<O>()
          .add(&O::growth_rate, "growth_rate", "1/s", "ln(A(t_end) / A(0)) / t_end")
          .add(&O::phase_rate, "phase_rate", "rad/s",
               "<S1 S2' - S2 S1'> / <S1^2 + S2^2> over the run (ratio of averages)",
               "phase rate (ratio of averages)")
          .add(&O::unweighted_phase_rate, "unweighted_phase_rate", "rad/s",
               "unwrapped phase change of (S1, S2) / t_end (the paper's <phi'>)",
               "phase rate (unweighted)")
          .add(&O::flux, "flux", "rad/s", "Psi = phase_rate exp(growth_rate t_c)")
          .add(&O::phase_velocity, "phase_velocity", "m/s",
               "-phase_rate L / (4 pi): speed of the second harmonic along +x",
               "phase velocity along +x")
          .add(&O::dominant_growth_rate, "dominant_growth_rate", "1/s",
               "closed form: omega_0 Im omega~_+ at q~ = sgn(kappa~_a) 4 pi",
               "growth rate, closed form")
          .add(&O::dominant_phase_rate, "dominant_phase_rate", "rad/s",
               "closed form: -sgn(kappa~_a) omega_0 Re omega~_+ (0 at kappa_a = 0)",
               "phase rate, closed form")
          .add(&O::dominant_phase_velocity, "dominant_phase_velocity", "m/s",
               "closed form: -dominant_phase_rate L / (4 pi)", "phase velocity, closed form");
  return table;
}

/// The spectral derivative of order p of the values at the M points, evaluated at `targets`
/// (file comment; targets = the M points themselves: D^p).
Eigen::MatrixXd spectral_derivative(int M, int p, const Eigen::VectorXd& targets) {
  Eigen::MatrixXd D(targets.size(), M);
  for (Eigen::Index r = 0; r < targets.size(); ++r) {
    for (int k = 0; k < M; ++k) {
      double sum = p == 0 ? 1.0 : 0.0;
      for (int n = 1; 2 * n < M; ++n) {
        const std::complex<double> symbol = std::pow(std::complex<double>(0.0, 2 * kPi * n), p);
        const double shift = targets(r) - static_cast<double>(k) / M;
        sum += 2.0 * (symbol * std::polar(1.0, 2 * kPi * n * shift)).real();
      }
      D(r, k) = sum / M;
    }
  }
  return D;
}

Eigen::VectorXd grid(int M) { return Eigen::VectorXd::LinSpaced(M, 0.0, (M - 1.0) / M); }

struct Harmonic {
  double S1 = 0, S2 = 0, dS1 = 0, dS2 = 0;
};

class ChainWave final : public Model {
 public:
  explicit ChainWave(const ChainWaveParameters& p)
      : p_(p),
        chain_{static_cast<double>(p.N), p.a, p.m, p.kappa, p.Gamma, p.kappa_a},
        M_(p.points) {
    const double omega_0 = continuum::frequency_scale(chain_);
    const double kappa_a_tilde = continuum::odd_stiffness_tilde(chain_);
    const double Gamma_tilde = continuum::damping_tilde(chain_);
    const Eigen::MatrixXd D4 = spectral_derivative(M_, 4, grid(M_));
    stiffness_ =
        -omega_0 * omega_0 * (D4 + 2 * kappa_a_tilde * spectral_derivative(M_, 5, grid(M_)));
    damping_ = -omega_0 * Gamma_tilde * D4;
    const double to_angle = 1.0 / (p.N * static_cast<double>(p.N) * p.a);  // h_ll -> a h_xx
    curvature_ = to_angle * spectral_derivative(M_, 2, grid(M_));
    field_ = to_angle * spectral_derivative(M_, 2, grid(kFieldPoints));
    cos_.resize(M_);
    sin_.resize(M_);
    for (int j = 0; j < M_; ++j) {
      cos_(j) = std::cos(4 * kPi * j / M_);
      sin_(j) = std::sin(4 * kPi * j / M_);
    }
    const double q = p.travelling ? continuum::bifurcation_wavenumber(kappa_a_tilde) : 4 * kPi;
    const double h0 = p.amplitude * p.N * static_cast<double>(p.N) * p.a / (16 * kPi * kPi);
    h0_.resize(M_);
    v0_.resize(M_);
    const continuum::Branches w = continuum::dispersion(q, kappa_a_tilde, Gamma_tilde);
    for (int j = 0; j < M_; ++j) {
      const double x = q * j / M_;
      h0_(j) = h0 * std::cos(x);
      // travelling: h' = h0 omega_0 Re(-i omega~_+ e^{i x}); both branches: h' = -(Gamma~ q~^4
      // omega_0 / 2) h
      v0_(j) = p.travelling
                   ? h0 * omega_0 * (w.plus.imag() * std::cos(x) + w.plus.real() * std::sin(x))
                   : -0.5 * Gamma_tilde * std::pow(q, 4) * omega_0 * h0_(j);
    }
    const continuum::FluxLine line = continuum::flux_line(chain_, p.t_c);
    dominant_.growth_rate = line.growth_rate;
    dominant_.phase_rate = line.phase_rate;
  }

  std::size_t state_size() const override { return 2 * static_cast<std::size_t>(M_); }
  void initial_state(std::span<double> y) const override {
    Eigen::Map<Eigen::VectorXd>(y.data(), M_) = h0_;
    Eigen::Map<Eigen::VectorXd>(y.data() + M_, M_) = v0_;
  }
  void rhs(double, std::span<const double> y, std::span<double> dydt) const override {
    const Eigen::Map<const Eigen::VectorXd> h(y.data(), M_), v(y.data() + M_, M_);
    Eigen::Map<Eigen::VectorXd>(dydt.data(), M_) = v;
    Eigen::Map<Eigen::VectorXd>(dydt.data() + M_, M_) = stiffness_ * h + damping_ * v;
  }
  bool has_dense_jacobian() const override { return true; }
  void dense_jacobian(double, std::span<const double>,
                      Eigen::Ref<Eigen::MatrixXd> jac) const override {
    jac.setZero();
    jac.topRightCorner(M_, M_).setIdentity();
    jac.bottomLeftCorner(M_, M_) = stiffness_;
    jac.bottomRightCorner(M_, M_) = damping_;
  }
  void series(double, std::span<const double> y, std::span<double> values) const override {
    const Harmonic s = harmonic(y);
    values[0] = s.S1;
    values[1] = s.S2;
    const Eigen::Map<const Eigen::VectorXd> h(y.data(), M_);
    Eigen::Map<Eigen::VectorXd>(values.data() + 2, kFieldPoints) = field_ * h;
  }
  std::unique_ptr<Observer> observer() const override;

  Harmonic harmonic(std::span<const double> y) const {
    const Eigen::Map<const Eigen::VectorXd> h(y.data(), M_), v(y.data() + M_, M_);
    const Eigen::VectorXd dtheta = curvature_ * h, rate = curvature_ * v;
    const double scale = 2.0 / M_;
    return {-scale * cos_.dot(dtheta), scale * sin_.dot(dtheta), -scale * cos_.dot(rate),
            scale * sin_.dot(rate)};
  }
  double length() const { return p_.N * p_.a; }
  double t_c() const { return p_.t_c; }
  const continuum::FluxLine& dominant() const { return dominant_; }

 private:
  ChainWaveParameters p_;
  continuum::Chain chain_;
  int M_;
  Eigen::MatrixXd stiffness_, damping_, curvature_, field_;
  Eigen::VectorXd cos_, sin_, h0_, v0_;
  continuum::FluxLine dominant_;
};

class ChainWaveObserver final : public Observer {
 public:
  explicit ChainWaveObserver(const ChainWave& wave) : wave_(wave) {}

  bool sample(double t, std::span<const double> y) override {
    const Harmonic s = wave_.harmonic(y);
    const double circulation = s.S1 * s.dS2 - s.S2 * s.dS1;
    const double square = s.S1 * s.S1 + s.S2 * s.S2;
    const double phase = std::atan2(s.S2, s.S1);
    if (!started_) {
      started_ = true;
      first_amplitude_ = std::sqrt(square);
    } else {
      const double half = 0.5 * (t - last_t_);
      circulation_ += half * (circulation + last_circulation_);
      squares_ += half * (square + last_square_);
      phase_change_ += std::remainder(phase - last_phase_, 2 * kPi);
    }
    last_t_ = t;
    last_circulation_ = circulation;
    last_square_ = square;
    last_phase_ = phase;
    last_amplitude_ = std::sqrt(square);
    return true;
  }

  void finish(std::span<double> values) override {
    ChainWaveObservables o{};
    const double window = last_t_;
    o.growth_rate = window > 0 ? std::log(last_amplitude_ / first_amplitude_) / window : 0.0;
    o.phase_rate = squares_ > 0 ? circulation_ / squares_ : 0.0;
    o.unweighted_phase_rate = window > 0 ? phase_change_ / window : 0.0;
    o.flux = o.phase_rate * std::exp(o.growth_rate * wave_.t_c());
    const double to_velocity = -wave_.length() / (4 * kPi);
    o.phase_velocity = to_velocity * o.phase_rate;
    o.dominant_growth_rate = wave_.dominant().growth_rate;
    o.dominant_phase_rate = wave_.dominant().phase_rate;
    o.dominant_phase_velocity = to_velocity * wave_.dominant().phase_rate;
    chain_wave_observables().write(o, values);
  }

 private:
  const ChainWave& wave_;
  bool started_ = false;
  double first_amplitude_ = 0, last_amplitude_ = 0, last_t_ = 0, last_circulation_ = 0,
         last_square_ = 0, last_phase_ = 0, circulation_ = 0, squares_ = 0, phase_change_ = 0;
};

std::unique_ptr<Observer> ChainWave::observer() const {
  return std::make_unique<ChainWaveObserver>(*this);
}

}  // namespace

ModelInfo chain_wave_info() {
  ModelInfo info;
  info.name = "chain_wave";
  info.summary =
      "the odd chain's wave equation (Eq. (4)) integrated in time by the method of lines "
      "(spectral, periodic): its second harmonic's growth and phase rate against the "
      "dispersion relation (Fig. 3e inset; docs/physics/continuum.md#time-evolution)";
  info.parameters = chain_wave_parameters().specs();
  info.observables = chain_wave_observables().specs();
  info.series = {
      {"modes",
       "rad",
       "second harmonic (S1, S2) of the hinge-angle field",
       2,
       {"S1", "S2"},
       "second harmonic (S1, S2)"},
      {"dtheta",
       "rad",
       "hinge-angle field a h_xx at lambda = k/48, k = 0..47",
       kFieldPoints,
       {},
       "hinge-angle field"},
  };
  info.integrator.method = Method::cvode_bdf;
  info.integrator.rtol = 1e-9;
  info.integrator.atol = 1e-12;
  info.integrator.t_end = 2.0;  // about the lattice's flux window (1.2-1.5 s) and a period more
  info.integrator.sample_dt = 0.01;
  info.integrator.record_dt = 0.02;
  info.create = [](const ParameterValues& values) -> std::unique_ptr<Model> {
    return std::make_unique<ChainWave>(chain_wave_parameters().read(values));
  };
  return info;
}

}  // namespace oddsweep::studies
