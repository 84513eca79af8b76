// Planar normal forms with closed-form cycles, for the orbit tests (no physics of studies/):
//
//     z' = (mu + i w) z + a |z|^2 z + b |z|^4 z,   z = x + i y,   (u' = |z|^2 optionally)
//
// In polar form r' = mu r + a r^3 + b r^5, theta' = w: every cycle is a circle |z| = R with
// mu + a R^2 + b R^4 = 0, of period 2 pi / w, and its nontrivial Floquet multiplier is
// exp(T d/dr(r'/1)|_R) = exp(2 pi (mu + 3 a R^2 + 5 b R^4) / w).
//   Hopf (a = -1, b = 0): R = sqrt(mu) for mu > 0, multiplier exp(-4 pi mu / w).
//   Bautin (a = +1, b = -1): R^2 = (1 +- sqrt(1 + 4 mu)) / 2 for -1/4 < mu < 0, the outer
//     cycle stable and the inner unstable, joined at the fold of cycles mu = -1/4, R^2 = 1/2
//     (a multiplier 1 beyond the trivial one); for mu > 0 the outer one alone.
// The drifting variant carries u' = |z|^2, which nothing depends on and which the flow
// translates: a relative periodic orbit closing up to u -> u + s, with s = R^2 T, a drift
// speed s / T = R^2 exactly (apply_symmetry).
// The quarter turn G z = i z (a signed permutation of x, y: apply_discrete_symmetry) maps
// solutions to solutions and commutes with the drift; the cycle closes on it after a quarter
// period, z(T/4) = G z(0): a relative periodic orbit of a discrete symmetry, with k quarter
// turns per period T_k = k T / 4 (k = 1, 2, 3), shift R^2 T_k, speed R^2, and nontrivial
// multiplier of D(G^-k) Phi(T_k), exp(T_k d/dr(r')|_R): exp(-k pi mu / w) for Hopf.
//
// The Hopf circle with a transverse pair (u, v), for the bifurcations of cycles that a
// multiplier of the transverse directions makes (theta = arg z, mu_t = mu - mu_c):
//
//     z' = (mu + i w) z - |z|^2 z,
//     (u, v)' = [C + B S(theta)] (u, v),
//     S(theta) = [cos theta  sin theta; sin theta  -cos theta]   (the reflection across the
//                                                                 line at angle theta / 2).
// The cycle is |z|^2 = mu, u = v = 0, of period T = 2 pi / w; (u, v) enters nothing else and
// its equations are linear in it, so the monodromy is block diagonal: the Hopf block's
// multipliers 1 and exp(-4 pi mu / w), and the transverse block's.
//   Moebius (C = A I + (w / 2) J, J = [0 -1; 1 0], A = (mu_t - lambda) / 2,
//     B = (mu_t + lambda) / 2): in the frame eta = R(-theta / 2) (u, v), which turns by half
//     a turn per period, eta' = diag(mu_t, -lambda) eta (R(-phi) S(2 phi) R(phi) = S(0), and
//     theta' = w), and R(theta / 2) comes back as R(pi) = -I: the multipliers -exp(mu_t T)
//     and -exp(-lambda T). The first passes -1 at mu = mu_c: a period doubling there, stable
//     below, unstable above.
//   Focus (C = mu_t I + beta J, B = 0): (u, v) turns at the rate beta whatever z does: the
//     pair exp((mu_t +- i beta) T), on the unit circle at mu = mu_c with the angle beta T (a
//     torus bifurcation there; beta / w irrational, no strong resonance).
//   Node-focus (C = [-lambda 1; mu_t -lambda], B = 0, lambda > 0): the eigenvalues
//     -lambda +- sqrt(mu_t): two real multipliers exp((-lambda +- sqrt(mu_t)) T) above mu_c,
//     meeting at exp(-lambda T) inside the unit circle at mu_c, and the complex pair
//     exp((-lambda +- i sqrt(-mu_t)) T) below: no bifurcation (stable throughout while
//     sqrt(mu_t) < lambda), though a complex pair appears there.
#pragma once

#include "model.hpp"
#include "registry.hpp"

#include <algorithm>
#include <cmath>
#include <memory>
#include <numbers>
#include <span>

namespace oddsweep::test_models {

/// radius: mean |z| = |(y0, y1)| over the samples; turns: events seen.
struct RadiusObserver final : Observer {
  double sum = 0;
  int count = 0, turns = 0;
  bool sample(double, std::span<const double> y) override {
    sum += std::hypot(y[0], y[1]);
    ++count;
    return true;
  }
  void event(std::size_t, double, std::span<const double>) override { ++turns; }
  void finish(std::span<double> values) override {
    values[0] = sum / count;
    values[1] = turns;
  }
};

class PolarNormalForm final : public Model {
 public:
  PolarNormalForm(double mu, double w, double a, double b, double r0, bool drift)
      : mu_(mu), w_(w), a_(a), b_(b), r0_(r0), drift_(drift) {}

  std::size_t state_size() const override { return drift_ ? 3 : 2; }
  void initial_state(std::span<double> y) const override {
    y[0] = r0_;
    y[1] = 0;
    if (drift_) y[2] = 0;
  }
  void rhs(double, std::span<const double> y, std::span<double> f) const override {
    const double r2 = y[0] * y[0] + y[1] * y[1];
    const double g = mu_ + a_ * r2 + b_ * r2 * r2;
    f[0] = g * y[0] - w_ * y[1];
    f[1] = w_ * y[0] + g * y[1];
    if (drift_) f[2] = r2;
  }
  bool has_dense_jacobian() const override { return true; }
  void dense_jacobian(double, std::span<const double> y,
                      Eigen::Ref<Eigen::MatrixXd> jac) const override {
    const double r2 = y[0] * y[0] + y[1] * y[1];
    const double g = mu_ + a_ * r2 + b_ * r2 * r2;
    const double dg = a_ + 2 * b_ * r2;  // dg / d(r^2)
    jac.setZero();
    jac(0, 0) = g + 2 * dg * y[0] * y[0];
    jac(0, 1) = -w_ + 2 * dg * y[0] * y[1];
    jac(1, 0) = w_ + 2 * dg * y[0] * y[1];
    jac(1, 1) = g + 2 * dg * y[1] * y[1];
    if (drift_) {
      jac(2, 0) = 2 * y[0];
      jac(2, 1) = 2 * y[1];
    }
  }
  void events(double, std::span<const double> y, std::span<double> g) const override {
    g[0] = y[1];  // y rising through 0: once per turn
  }
  std::unique_ptr<Observer> observer() const override { return std::make_unique<RadiusObserver>(); }
  /// u -> u + s (the drifting variant's one symmetry).
  void apply_symmetry(std::size_t, double s, std::span<const double> y,
                      std::span<double> out) const override {
    std::copy(y.begin(), y.end(), out.begin());
    out[2] += s;
  }
  /// z -> i^power z, exactly.
  void apply_discrete_symmetry(int power, std::span<const double> y,
                               std::span<double> out) const override {
    std::copy(y.begin(), y.end(), out.begin());
    switch (((power % 4) + 4) % 4) {
      case 1:
        out[0] = -y[1];
        out[1] = y[0];
        break;
      case 2:
        out[0] = -y[0];
        out[1] = -y[1];
        break;
      case 3:
        out[0] = y[1];
        out[1] = -y[0];
        break;
      default:
        break;
    }
  }
  /// The rest state z = 0 (the planar form only): the Hopf point's linearisation.
  std::optional<Linearisation> linearisation() const override {
    if (drift_) return std::nullopt;
    Linearisation lin;
    lin.jacobian.resize(2, 2);
    lin.jacobian << mu_, -w_, w_, mu_;
    lin.rest_state = Eigen::VectorXd::Zero(2);
    return lin;
  }

 private:
  double mu_, w_, a_, b_, r0_;
  bool drift_;
};

/// The Hopf circle with its transverse pair (the header's Moebius, focus or node-focus form).
class TransverseHopfForm final : public Model {
 public:
  enum class Transverse { moebius, focus, node_focus };
  /// Moebius: rates mu - mu_c and -lambda (beta = w / 2); focus: rate mu - mu_c, turning at
  /// beta; node-focus: C = [-lambda 1; mu - mu_c -lambda] (beta unused).
  TransverseHopfForm(Transverse kind, double mu, double w, double mu_c, double beta, double lambda)
      : mu_(mu), w_(w) {
    const double mu_t = mu - mu_c;
    if (kind == Transverse::moebius) {
      const double a = (mu_t - lambda) / 2;
      c_ << a, -w / 2, w / 2, a;
      b_ = (mu_t + lambda) / 2;
    } else if (kind == Transverse::focus) {
      c_ << mu_t, -beta, beta, mu_t;
    } else {
      c_ << -lambda, 1, mu_t, -lambda;
    }
  }

  std::size_t state_size() const override { return 4; }
  void initial_state(std::span<double> y) const override {
    y[0] = std::sqrt(std::max(mu_, 0.0));
    y[1] = y[2] = y[3] = 0;
  }
  void rhs(double, std::span<const double> y, std::span<double> f) const override {
    const double r2 = y[0] * y[0] + y[1] * y[1], r = std::sqrt(r2);
    const double g = mu_ - r2, c = y[0] / r, s = y[1] / r;
    f[0] = g * y[0] - w_ * y[1];
    f[1] = w_ * y[0] + g * y[1];
    f[2] = (c_(0, 0) + b_ * c) * y[2] + (c_(0, 1) + b_ * s) * y[3];
    f[3] = (c_(1, 0) + b_ * s) * y[2] + (c_(1, 1) - b_ * c) * y[3];
  }
  bool has_dense_jacobian() const override { return true; }
  void dense_jacobian(double, std::span<const double> y,
                      Eigen::Ref<Eigen::MatrixXd> jac) const override {
    const double r2 = y[0] * y[0] + y[1] * y[1], r = std::sqrt(r2), r3 = r2 * r;
    const double g = mu_ - r2, c = y[0] / r, s = y[1] / r;
    // d(cos theta, sin theta) / d(x, y)
    const double cx = y[1] * y[1] / r3, cy = -y[0] * y[1] / r3;
    const double sx = cy, sy = y[0] * y[0] / r3;
    jac.setZero();
    jac(0, 0) = g - 2 * y[0] * y[0];
    jac(0, 1) = -w_ - 2 * y[0] * y[1];
    jac(1, 0) = w_ - 2 * y[0] * y[1];
    jac(1, 1) = g - 2 * y[1] * y[1];
    jac(2, 0) = b_ * (cx * y[2] + sx * y[3]);
    jac(2, 1) = b_ * (cy * y[2] + sy * y[3]);
    jac(2, 2) = c_(0, 0) + b_ * c;
    jac(2, 3) = c_(0, 1) + b_ * s;
    jac(3, 0) = b_ * (sx * y[2] - cx * y[3]);
    jac(3, 1) = b_ * (sy * y[2] - cy * y[3]);
    jac(3, 2) = c_(1, 0) + b_ * s;
    jac(3, 3) = c_(1, 1) - b_ * c;
  }
  std::unique_ptr<Observer> observer() const override { return std::make_unique<RadiusObserver>(); }

 private:
  double mu_, w_;
  Eigen::Matrix2d c_;  ///< C
  double b_ = 0;       ///< B
};

/// `hopf_normal_form` (a = -1, b = 0) or `bautin_normal_form` (a = 1, b = -1).
inline ModelInfo polar_normal_form_info(const char* name, double a, double b) {
  ModelInfo info;
  info.name = name;
  info.summary = "planar normal form with closed-form cycles";
  info.parameters = {
      {"mu", 0.25, "1/s", -kInfinity, kInfinity, "linear growth rate", false},
      {"w", 2.0, "rad/s", 0.0, kInfinity, "frequency", false, true},
      {"r0", 0.5, "1", 0.0, kInfinity, "initial radius", false},
  };
  info.observables = {{"radius", "1", "mean |z| over the samples", 1},
                      {"turns", "1", "events y rising through 0", 1}};
  info.events = {{"turn", +1, false, "y rising through 0"}};
  info.integrator.rtol = 1e-10;
  info.integrator.atol = 1e-12;
  info.integrator.t_end = 10;
  info.integrator.sample_dt = 0.01;
  info.create = [a, b](const ParameterValues& p) {
    return std::make_unique<PolarNormalForm>(p("mu"), p("w"), a, b, p("r0"), false);
  };
  return info;
}

/// The Lorenz system x' = sigma (y - x), y' = x (rho - z) - y, z' = x y - beta z, for the
/// Lyapunov exponents (engine/orbit/lyapunov.hpp): at sigma = 10, rho = 28, beta = 8/3 its
/// largest exponent is 0.9056 1/s (Viswanath 1998, to four digits); for rho < 1 the origin
/// attracts everything and the largest exponent is the origin's leading eigenvalue
/// (-(sigma + 1) + sqrt((sigma - 1)^2 + 4 sigma rho)) / 2 (the x-y block's; -beta is below it
/// for the rho of the tests). Its series is the state; its observable the mean z.
class Lorenz final : public Model {
 public:
  Lorenz(double sigma, double rho, double beta) : sigma_(sigma), rho_(rho), beta_(beta) {}

  std::size_t state_size() const override { return 3; }
  void initial_state(std::span<double> y) const override {
    y[0] = 1;
    y[1] = 1;
    y[2] = 1;
  }
  void rhs(double, std::span<const double> y, std::span<double> f) const override {
    f[0] = sigma_ * (y[1] - y[0]);
    f[1] = y[0] * (rho_ - y[2]) - y[1];
    f[2] = y[0] * y[1] - beta_ * y[2];
  }
  bool has_dense_jacobian() const override { return true; }
  void dense_jacobian(double, std::span<const double> y,
                      Eigen::Ref<Eigen::MatrixXd> jac) const override {
    jac << -sigma_, sigma_, 0, rho_ - y[2], -1, -y[0], y[1], y[0], -beta_;
  }
  void series(double, std::span<const double> y, std::span<double> values) const override {
    std::copy(y.begin(), y.end(), values.begin());
  }
  std::unique_ptr<Observer> observer() const override {
    struct MeanZ final : Observer {
      double sum = 0;
      int count = 0;
      bool sample(double, std::span<const double> y) override {
        sum += y[2];
        ++count;
        return true;
      }
      void finish(std::span<double> values) override { values[0] = sum / count; }
    };
    return std::make_unique<MeanZ>();
  }

 private:
  double sigma_, rho_, beta_;
};

/// `lorenz`: the Lorenz system, its state as the series `state` (x, y, z).
inline ModelInfo lorenz_info() {
  ModelInfo info;
  info.name = "lorenz";
  info.summary = "the Lorenz system";
  info.parameters = {
      {"sigma", 10.0, "1", 0.0, kInfinity, "Prandtl number", false, true},
      {"rho", 28.0, "1", 0.0, kInfinity, "Rayleigh number ratio", false},
      {"beta", 8.0 / 3.0, "1", 0.0, kInfinity, "aspect factor", false, true},
  };
  info.observables = {{"mean_z", "1", "mean z over the samples", 1}};
  info.series = {{"state", "1", "the state (x, y, z)", 3, {"x", "y", "z"}}};
  info.integrator.rtol = 1e-9;
  info.integrator.atol = 1e-12;
  info.integrator.t_end = 1;
  info.integrator.sample_dt = 0.01;
  info.create = [](const ParameterValues& p) {
    return std::make_unique<Lorenz>(p("sigma"), p("rho"), p("beta"));
  };
  return info;
}

}  // namespace oddsweep::test_models
