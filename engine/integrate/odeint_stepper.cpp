// Boost.Odeint's Dormand-Prince 5(4) behind the engine's run loop (odeint_stepper.hpp).
//
// The stepper is odeint's own: make_dense_output(atol, rtol, runge_kutta_dopri5) accepts a
// step when, for every component, |err_i| <= atol + rtol (|y_i| + h |y'_i|), and
// interpolates to output times with the method's 4th-order dense output. What this file adds
// is the engine's contract, the same as for CVODE and ARKODE:
//   * the last step ends exactly on t_end (as odeint's integrate_times does it: the stepper
//     is restarted with the step t_end - t when the next step would pass t_end);
//   * a step budget (max_steps), checked before every step;
//   * events: after every step each g_k is evaluated at the step's end; a sign change in the
//     event's direction is located on the step's interpolant by TOMS 748 (Boost.Math) to
//     100 ulp of the time, the tolerance CVODE and ARKODE use, and the run stops there: the
//     earliest event of the step first, later ones in the same step at the following calls;
//   * the state of the time reached written to the caller's span.
// odeint has no estimate of the first step: it tries min(sample_dt, t_end) / 100, which its
// controller grows by up to 5x per step (bench/odeint.cpp does the same).
#include "odeint_stepper.hpp"

#include "error.hpp"

#include <boost/math/tools/toms748_solve.hpp>
#include <boost/numeric/odeint.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace oddsweep::detail {
namespace {

namespace odeint = boost::numeric::odeint;

constexpr double kEpsilon = std::numeric_limits<double>::epsilon();

template <class State>
class Dopri5 final : public OdeintStepper {
  using Stepper = odeint::runge_kutta_dopri5<State>;
  using Dense = typename odeint::result_of::make_dense_output<Stepper>::type;

 public:
  Dopri5(std::size_t n, const IntegratorSettings& s)
      : n_(n),
        dense_(odeint::make_dense_output(s.atol, s.rtol, Stepper())),
        t_end_(s.t_end),
        first_step_(std::min(s.sample_dt, s.t_end) / 100),
        max_steps_(s.max_steps) {
    if constexpr (requires(State v) { v.resize(n); }) {
      start_state_.resize(n);
      scratch_.resize(n);
    }
  }

  std::size_t size() const override { return n_; }

  void start(const Model& model, std::span<const double> y0, std::size_t events,
             std::span<const int> directions) override {
    model_ = &model;
    steps_ = rhs_evaluations_ = event_evaluations_ = 0;
    at_end_ = false;
    pending_ = false;
    std::copy(y0.begin(), y0.end(), start_state_.begin());
    dense_.initialize(start_state_, 0.0, first_step_);
    directions_.assign(directions.begin(), directions.end());
    directions_.resize(events, 0);
    g_scan_.resize(events);
    g_end_.resize(events);
    g_trial_.resize(events);
    found_.assign(events, 0);
    t_scan_ = 0.0;
    if (events) evaluate_events(0.0, start_state_, g_scan_);
  }

  Reached advance(double tout, std::span<double> y, double& t) override {
    for (;;) {
      if (!pending_ && t_scan_ < dense_.current_time() && !g_scan_.empty()) scan_step();
      if (pending_ && pending_t_ <= tout) {
        pending_ = false;
        t = pending_t_;
        state_at(t, y);
        return Reached::event;
      }
      const double covered = at_end_ ? t_end_ : dense_.current_time();
      if (tout <= covered) {
        t = tout;
        state_at(t, y);
        return Reached::output;
      }
      if (steps_ >= max_steps_) {
        t = dense_.current_time();
        state_at(t, y);
        return Reached::step_budget;
      }
      step();
    }
  }

  void events_found(std::span<int> found) const override {
    std::copy(found_.begin(), found_.end(), found.begin());
  }
  long steps() const override { return steps_; }
  long rhs_evaluations() const override { return rhs_evaluations_; }
  long event_evaluations() const override { return event_evaluations_; }

 private:
  /// The right-hand side in odeint's calling convention.
  struct System {
    Dopri5* self;
    void operator()(const State& x, State& dxdt, double t) const {
      ++self->rhs_evaluations_;
      self->model_->rhs(t, {x.data(), self->n_}, {dxdt.data(), self->n_});
    }
  };

  void step() {
    const double t = dense_.current_time();
    if (t + dense_.current_time_step() > t_end_) {
      // The step would pass t_end: restart with the step that ends on it (odeint's
      // integrate_times does the same); the controller may still shorten it.
      start_state_ = dense_.current_state();
      dense_.initialize(start_state_, t, t_end_ - t);
    }
    try {
      dense_.do_step(System{this});
    } catch (const odeint::step_adjustment_error& e) {
      throw IntegrationError(std::string("Boost.Odeint dopri5 at t = ") + std::to_string(t) +
                             " s: " + e.what());
    }
    ++steps_;
    // t + (t_end - t) can miss t_end by an ulp when t < t_end / 2.
    at_end_ = t_end_ - dense_.current_time() <= 4 * kEpsilon * std::abs(t_end_);
  }

  /// The state at t in [previous_time, current_time] of the last step.
  void state_at(double t, std::span<double> y) {
    if (t >= dense_.current_time()) {
      const State& x = dense_.current_state();
      std::copy(x.begin(), x.end(), y.begin());
    } else {
      dense_.calc_state(t, scratch_);
      std::copy(scratch_.begin(), scratch_.end(), y.begin());
    }
  }

  void evaluate_events(double t, const State& x, std::vector<double>& g) {
    ++event_evaluations_;
    model_->events(t, {x.data(), n_}, g);
  }

  /// Whether g went from `before` to `after` through zero in the event's direction.
  bool crossed(std::size_t k, double before, double after) const {
    const bool rising = before < 0 && after >= 0;
    const bool falling = before > 0 && after <= 0;
    const int d = directions_[k];
    return d > 0 ? rising : d < 0 ? falling : rising || falling;
  }

  /// Looks for events in (t_scan, current_time]; the earliest becomes pending, else the
  /// whole step is scanned.
  void scan_step() {
    const double t_hi = dense_.current_time();
    evaluate_events(t_hi, dense_.current_state(), g_end_);
    double earliest = kInfinity;
    for (std::size_t k = 0; k < g_end_.size(); ++k) {
      if (!crossed(k, g_scan_[k], g_end_[k])) continue;
      earliest = std::min(earliest, locate(k, t_hi));
    }
    if (earliest == kInfinity) {
      t_scan_ = t_hi;
      g_scan_.swap(g_end_);
      return;
    }
    // Every event that has crossed by the earliest root is reported there.
    dense_.calc_state(earliest, scratch_);
    evaluate_events(earliest, scratch_, g_trial_);
    for (std::size_t k = 0; k < g_trial_.size(); ++k) {
      found_[k] = crossed(k, g_scan_[k], g_trial_[k]) ? (g_trial_[k] >= g_scan_[k] ? 1 : -1) : 0;
    }
    g_scan_.swap(g_trial_);
    t_scan_ = earliest;
    pending_ = true;
    pending_t_ = earliest;
  }

  /// The root of g_k in (t_scan, t_hi]: the right end of TOMS 748's final bracket, where g_k
  /// has already changed sign, so that the event is not found again.
  double locate(std::size_t k, double t_hi) {
    const double tolerance = 100 * kEpsilon * (std::abs(t_hi) + (t_hi - t_scan_));
    auto g = [&](double t) {
      dense_.calc_state(t, scratch_);
      evaluate_events(t, scratch_, g_trial_);
      return g_trial_[k];
    };
    std::uintmax_t iterations = 100;
    const auto bracket = boost::math::tools::toms748_solve(
        g, t_scan_, t_hi, g_scan_[k], g_end_[k],
        [tolerance](double a, double b) { return b - a <= tolerance; }, iterations);
    return bracket.second;
  }

  std::size_t n_;
  Dense dense_;
  double t_end_;
  double first_step_;
  long max_steps_;
  const Model* model_ = nullptr;
  State start_state_{};
  State scratch_{};
  long steps_ = 0;
  long rhs_evaluations_ = 0;
  long event_evaluations_ = 0;
  bool at_end_ = false;
  // Events: g at t_scan (the end of the part of the last step already searched), at the
  // step's end, and a trial point; the pending event found but not yet returned.
  std::vector<int> directions_;
  std::vector<double> g_scan_, g_end_, g_trial_;
  std::vector<int> found_;
  double t_scan_ = 0.0;
  bool pending_ = false;
  double pending_t_ = 0.0;
};

template <std::size_t N>
std::unique_ptr<OdeintStepper> fixed_size(std::size_t n, const IntegratorSettings& s) {
  if constexpr (N > kOdeintFixedSizeMax) {
    return std::make_unique<Dopri5<std::vector<double>>>(n, s);
  } else {
    if (n == N) return std::make_unique<Dopri5<std::array<double, N>>>(n, s);
    return fixed_size<N + 1>(n, s);
  }
}

}  // namespace

std::unique_ptr<OdeintStepper> make_odeint_dopri5(std::size_t n,
                                                  const IntegratorSettings& settings) {
  return fixed_size<1>(n, settings);
}

}  // namespace oddsweep::detail
