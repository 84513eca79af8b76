// Where the time of one odd-wall impact goes (configs/steering_nu_o.yaml, job 20 by default:
// kappa_a = +22e-3 N m/rad; docs/physics/odd-wall.md#impact, paper Fig. 4).
//
// The job is resolved by the engine (SweepJobs: parse_study, Plan, ParameterResolver) and run
// by the engine's own Integrator (CVODE BDF, KLU chosen automatically for the sparse
// Jacobian), through a decorator of the registered model that times every rhs and Jacobian
// call and every sample of the observer. The linear solver's time is the engine's own
// measurement in the run (SolverStats::linear_solver_seconds: KLU's factorisations and solves
// of M = I - gamma J); CVODE's forming of M (SUNMatCopy, SUNMatScaleAddI: about 8 % under
// perf) is not in it but in "the rest", with CVODE itself (vector operations, error tests,
// interpolation to the sample times). Unit times of one rhs and one Jacobian evaluation at
// the deepest point of the impact are printed beside them.
//
//     bench_wall_impact [--study configs/steering_nu_o.yaml] [--job 20] [--repeat 200]
//
// prints one JSON object on stdout (the fields below) and a readable summary on stderr.
#include "integrate.hpp"
#include "model.hpp"
#include "sweep_jobs.hpp"

#include <CLI/CLI.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

/// The registered model with every rhs and Jacobian call timed; keeps the state at the sample
/// nearest to `snapshot_time` (the deepest point of the impact).
class TimedModel final : public oddsweep::Model {
 public:
  TimedModel(const oddsweep::Model& inner, double snapshot_time)
      : inner_(inner), snapshot_time_(snapshot_time) {}

  std::size_t state_size() const override { return inner_.state_size(); }
  void initial_state(std::span<double> y) const override { inner_.initial_state(y); }
  void rhs(double t, std::span<const double> y, std::span<double> dydt) const override {
    const auto start = Clock::now();
    inner_.rhs(t, y, dydt);
    rhs_seconds_ += seconds_since(start);
  }
  std::optional<oddsweep::SparsityPattern> sparsity() const override { return inner_.sparsity(); }
  void sparse_jacobian(double t, std::span<const double> y,
                       std::span<double> values) const override {
    const auto start = Clock::now();
    inner_.sparse_jacobian(t, y, values);
    jacobian_seconds_ += seconds_since(start);
  }
  void events(double t, std::span<const double> y, std::span<double> g) const override {
    inner_.events(t, y, g);
  }
  void series(double t, std::span<const double> y, std::span<double> values) const override {
    inner_.series(t, y, values);
  }
  std::unique_ptr<oddsweep::Observer> observer() const override {
    return std::make_unique<Snapshot>(*this, inner_.observer());
  }

  double rhs_seconds() const { return rhs_seconds_; }
  double jacobian_seconds() const { return jacobian_seconds_; }
  double observer_seconds() const { return observer_seconds_; }
  const std::vector<double>& snapshot() const { return snapshot_; }

 private:
  struct Snapshot final : oddsweep::Observer {
    Snapshot(const TimedModel& m, std::unique_ptr<oddsweep::Observer> inner)
        : model(m), wrapped(std::move(inner)) {}
    bool sample(double t, std::span<const double> y) override {
      if (std::abs(t - model.snapshot_time_) < best) {
        best = std::abs(t - model.snapshot_time_);
        model.snapshot_.assign(y.begin(), y.end());
      }
      const auto start = Clock::now();
      const bool more = wrapped->sample(t, y);
      model.observer_seconds_ += seconds_since(start);
      return more;
    }
    void event(std::size_t which, double t, std::span<const double> y) override {
      wrapped->event(which, t, y);
    }
    void finish(std::span<double> values) override { wrapped->finish(values); }
    const TimedModel& model;
    std::unique_ptr<oddsweep::Observer> wrapped;
    double best = oddsweep::kInfinity;
  };

  const oddsweep::Model& inner_;
  double snapshot_time_;
  mutable double rhs_seconds_ = 0.0, jacobian_seconds_ = 0.0, observer_seconds_ = 0.0;
  mutable std::vector<double> snapshot_;
};

/// Median time of `repeat` calls of f, s.
template <class F>
double median_seconds(int repeat, F&& f) {
  std::vector<double> times;
  for (int k = 0; k < repeat; ++k) {
    const auto start = Clock::now();
    f();
    times.push_back(seconds_since(start));
  }
  std::nth_element(times.begin(), times.begin() + repeat / 2, times.end());
  return times[static_cast<std::size_t>(repeat / 2)];
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Time shares of one odd-wall impact: rhs, Jacobian, KLU, the rest"};
  oddsweep::bench::BenchOptions options;
  options.study_path = "configs/steering_nu_o.yaml";
  std::uint64_t job = 20;
  int repeat = 200;
  app.add_option("--study", options.study_path, "a wall_impact study");
  app.add_option("--job", job, "job index of the study");
  app.add_option("--repeat", repeat, "repetitions of each unit timing (median)");
  CLI11_PARSE(app, argc, argv);
  options.jobs = {job};

  const oddsweep::bench::SweepJobs jobs(options);
  if (jobs.model().name != "wall_impact") {
    std::fprintf(stderr, "bench_wall_impact: %s is a study of %s, not wall_impact\n",
                 options.study_path.c_str(), jobs.model().name.c_str());
    return 2;
  }
  const std::unique_ptr<oddsweep::Model> model = jobs.create(0);
  const oddsweep::SparsityPattern pattern = *model->sparsity();

  // A first run finds the deepest point; the timed run keeps the state there.
  oddsweep::Integrator integrator(jobs.settings());
  const oddsweep::RunResult first = integrator.run(*model, jobs.model(), false);
  const double deepest =
      first.observables[static_cast<std::size_t>(jobs.model().observable_index("deepest_time"))];
  const TimedModel timed(*model, deepest);
  const auto start = Clock::now();
  const oddsweep::RunResult run = integrator.run(timed, jobs.model(), false);
  const double run_seconds = seconds_since(start);
  if (run.status != oddsweep::JobStatus::ok) {
    std::fprintf(stderr, "bench_wall_impact: the job failed: %s\n", run.message.c_str());
    return 1;
  }

  std::vector<double> dydt(model->state_size());
  const std::vector<double>& y = timed.snapshot();
  const double rhs_unit = median_seconds(repeat, [&] { model->rhs(0.0, y, dydt); });
  std::vector<double> values(pattern.nonzeros());
  const double jacobian_unit =
      median_seconds(repeat, [&] { model->sparse_jacobian(0.0, y, values); });

  const oddsweep::SolverStats& s = run.stats;
  const double linear = s.linear_solver_seconds;
  const double rhs_share = timed.rhs_seconds() / run_seconds;
  const double jacobian_share = timed.jacobian_seconds() / run_seconds;
  const double linear_share = linear / run_seconds;
  const double observer_share = timed.observer_seconds() / run_seconds;
  const double rest = 1.0 - rhs_share - jacobian_share - linear_share - observer_share;
  std::printf(
      "{\"method\": \"wall_impact\", \"study\": \"%s\", \"job\": %llu, \"n\": %zu, "
      "\"nnz\": %zu, \"run_s\": %.6f, \"t_final\": %.6f, \"steps\": %ld, "
      "\"rhs_evaluations\": %ld, \"jacobian_evaluations\": %ld, \"linear_setups\": %ld, "
      "\"rhs_us\": %.3f, \"jacobian_us\": %.3f, \"share_rhs\": %.4f, \"share_jacobian\": %.4f, "
      "\"share_linear_solver\": %.4f, \"share_observer\": %.4f, \"share_rest\": %.4f}\n",
      options.study_path.c_str(), static_cast<unsigned long long>(job), pattern.size,
      pattern.nonzeros(), run_seconds, run.t_final, s.steps, s.rhs_evaluations,
      s.jacobian_evaluations, s.linear_setups, 1e6 * rhs_unit, 1e6 * jacobian_unit, rhs_share,
      jacobian_share, linear_share, observer_share, rest);
  std::fprintf(stderr,
               "wall impact, job %llu: Jacobian %zu x %zu with %zu non-zeros; one run %.3f s "
               "(%ld steps, %ld rhs, %ld Jacobians, %ld linear setups)\n"
               "  unit times at the deepest point: rhs %.1f us, Jacobian %.1f us\n"
               "  shares: rhs %.1f %%, Jacobian %.1f %%, linear solver (KLU, measured in the "
               "run) %.1f %%, observer %.1f %%, CVODE and the rest %.1f %%\n",
               static_cast<unsigned long long>(job), pattern.size, pattern.size, pattern.nonzeros(),
               run_seconds, s.steps, s.rhs_evaluations, s.jacobian_evaluations, s.linear_setups,
               1e6 * rhs_unit, 1e6 * jacobian_unit, 100 * rhs_share, 100 * jacobian_share,
               100 * linear_share, 100 * observer_share, 100 * rest);
  return 0;
}
