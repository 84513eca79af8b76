// bench_odeint: the sweep with Boost.Odeint's Dormand-Prince 5(4) (runge_kutta_dopri5), the
// same method as the engine's arkode_erk path, written the way odeint's documentation does it.
//
// A controlled stepper with dense output (make_dense_output(atol, rtol, runge_kutta_dopri5))
// steps freely and interpolates to every sample time (integrate_times), as ARKODE does with
// ARK_NORMAL; its last step ends exactly on t_end. The right-hand side is the registered
// model's Model::rhs and every sample goes to the model's Observer, exactly as in
// bench_bare_sundials, so the two differ only in the integrator library.
//
// Same tolerances do not mean the same error: odeint accepts a step when, for every
// component, |err_i| <= atol + rtol (|y_i| + h |y'_i|) (a max norm), ARKODE when the RMS of
// err_i / (atol + rtol |y_i|) is <= 1, and their step-size controllers differ. scripts/bench
// therefore prints each method's error against a reference next to its speed.
//
//   bench_odeint STUDY [--threads N] [--jobs i,j] [--final i,j] [--rtol R] [--atol A]
#include "sweep_jobs.hpp"

#include <boost/numeric/odeint.hpp>

#include <algorithm>
#include <cmath>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace {

namespace odeint = boost::numeric::odeint;
using State = std::vector<double>;
using Dopri5 = odeint::runge_kutta_dopri5<State>;
using DenseDopri5 = odeint::result_of::make_dense_output<Dopri5>::type;
using oddsweep::bench::JobOutcome;

/// The model's right-hand side in odeint's calling convention, counting evaluations.
struct ModelSystem {
  const oddsweep::Model* model;
  long* evaluations;
  void operator()(const State& y, State& dydt, double t) const {
    ++*evaluations;
    model->rhs(t, y, dydt);
  }
};

class OdeintLoop final : public oddsweep::bench::JobSolver {
 public:
  explicit OdeintLoop(const oddsweep::IntegratorSettings& settings)
      : stepper_(odeint::make_dense_output(settings.atol, settings.rtol, Dopri5())),
        // odeint has no initial-step estimate: a small first trial step, which the controller
        // grows by up to 5x per step.
        first_step_(settings.sample_dt / 100) {}

  JobOutcome run(const oddsweep::Model& model, oddsweep::Observer& observer,
                 const std::vector<double>& sample_times,
                 std::vector<double>& final_state) override {
    state_.resize(model.state_size());
    model.initial_state(state_);
    JobOutcome outcome;
    // integrate_times gives an observer no way to end the run, so sample()'s verdict is
    // ignored here (the odd block's observer never ends one early).
    outcome.steps = static_cast<long>(odeint::integrate_times(
        stepper_, ModelSystem{&model, &outcome.rhs_evaluations}, state_, sample_times.begin(),
        sample_times.end(), first_step_, [&](const State& y, double t) { observer.sample(t, y); }));
    std::copy(state_.begin(), state_.end(), final_state.begin());
    outcome.ok =
        std::all_of(state_.begin(), state_.end(), [](double x) { return std::isfinite(x); });
    return outcome;
  }

 private:
  DenseDopri5 stepper_;
  double first_step_;
  State state_;
};

}  // namespace

int main(int argc, char** argv) {
  oddsweep::bench::BenchProgram program;
  program.name = "odeint";
  program.description = "The sweep with Boost.Odeint's runge_kutta_dopri5 (dense output)";
  program.make_solver = [](const oddsweep::bench::SweepJobs& jobs) {
    oddsweep::bench::require_method(jobs.settings(), oddsweep::Method::arkode_erk);
    return std::make_unique<OdeintLoop>(jobs.settings());
  };
  return oddsweep::bench::bench_main(argc, argv, program);
}
