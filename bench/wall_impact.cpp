// Where the time of one odd-wall impact goes (configs/steering_nu_o.yaml, job 20 by default:
// kappa_a = +22e-3 N m/rad; MODELS.md section 2, paper Fig. 4).
//
// The job is resolved by the engine (SweepJobs: parse_study, Plan, ParameterResolver) and run
// by the engine's own Integrator (CVODE BDF, KLU chosen automatically for the sparse
// Jacobian), through a decorator of the registered model that times every rhs and Jacobian
// call. The linear solver's share is then estimated from SUNDIALS' counters and unit times
// measured on the same matrix: KLU refactorises M = I - gamma J once per linear setup and
// solves once per Newton iteration (one rhs evaluation each), so
//
//     t_linear ~ linear_setups x t_refactor + rhs_evaluations x t_solve,
//
// with t_refactor and t_solve timed on M at the deepest point of the impact (gamma = the
// run's mean step): a lower bound, since the unit timings run with M hot in cache and leave
// out CVODE's forming of M (SUNMatCopy, SUNMatScaleAddI; perf puts the run's KLU calls at
// about 37 % and the forming of M at about 8 %). The observer's samples are timed too; what
// is left is CVODE itself (vector operations, error tests, interpolation to the sample
// times).
//
//     bench_wall_impact [--study configs/steering_nu_o.yaml] [--job 20] [--repeat 200]
//
// prints one JSON object on stdout (the fields below) and a readable summary on stderr.
#include "integrate.hpp"
#include "model.hpp"
#include "sweep_jobs.hpp"

#include <CLI/CLI.hpp>
#include <klu.h>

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

struct KluTimes {
  double refactor = 0.0, solve = 0.0;
};

/// KLU on M = I - gamma J at state y (the pattern of J plus the diagonal, as CVODE's
/// SUNMatScaleAddI builds it): analyse and factor once, then time refactor and solve.
KluTimes time_klu(const oddsweep::Model& model, std::span<const double> y, double gamma,
                  int repeat) {
  const oddsweep::SparsityPattern pattern = *model.sparsity();
  std::vector<double> jacobian(pattern.nonzeros());
  model.sparse_jacobian(0.0, y, jacobian);
  const auto n = static_cast<std::int64_t>(pattern.size);
  std::vector<std::int64_t> start{0}, rows;
  std::vector<double> values;
  for (std::int64_t c = 0; c < n; ++c) {
    bool diagonal = false;
    for (auto k = pattern.col_start[c]; k < pattern.col_start[c + 1]; ++k) {
      const std::int64_t r = pattern.row_index[static_cast<std::size_t>(k)];
      if (!diagonal && r > c) {
        rows.push_back(c);
        values.push_back(1.0);
        diagonal = true;
      }
      rows.push_back(r);
      values.push_back((r == c ? 1.0 : 0.0) - gamma * jacobian[static_cast<std::size_t>(k)]);
      diagonal = diagonal || r == c;
    }
    if (!diagonal) {
      rows.push_back(c);
      values.push_back(1.0);
    }
    start.push_back(static_cast<std::int64_t>(rows.size()));
  }
  klu_l_common common;
  klu_l_defaults(&common);
  klu_l_symbolic* symbolic = klu_l_analyze(n, start.data(), rows.data(), &common);
  klu_l_numeric* numeric =
      klu_l_factor(start.data(), rows.data(), values.data(), symbolic, &common);
  std::vector<double> b(static_cast<std::size_t>(n), 1.0);
  KluTimes t;
  t.refactor = median_seconds(repeat, [&] {
    klu_l_refactor(start.data(), rows.data(), values.data(), symbolic, numeric, &common);
  });
  t.solve = median_seconds(repeat, [&] {
    std::fill(b.begin(), b.end(), 1.0);
    klu_l_solve(symbolic, numeric, n, 1, b.data(), &common);
  });
  klu_l_free_numeric(&numeric, &common);
  klu_l_free_symbolic(&symbolic, &common);
  return t;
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
  const double deepest = first.observables[static_cast<std::size_t>(
      jobs.model().observable_index("deepest_time"))];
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
  const double gamma = run.t_final / static_cast<double>(run.stats.steps);
  const KluTimes klu = time_klu(*model, y, gamma, repeat);

  const oddsweep::SolverStats& s = run.stats;
  const double linear = static_cast<double>(s.linear_setups) * klu.refactor +
                        static_cast<double>(s.rhs_evaluations) * klu.solve;
  const double rhs_share = timed.rhs_seconds() / run_seconds;
  const double jacobian_share = timed.jacobian_seconds() / run_seconds;
  const double linear_share = linear / run_seconds;
  const double observer_share = timed.observer_seconds() / run_seconds;
  const double rest = 1.0 - rhs_share - jacobian_share - linear_share - observer_share;
  std::printf(
      "{\"method\": \"wall_impact\", \"study\": \"%s\", \"job\": %llu, \"n\": %zu, "
      "\"nnz\": %zu, \"run_s\": %.6f, \"t_final\": %.6f, \"steps\": %ld, "
      "\"rhs_evaluations\": %ld, \"jacobian_evaluations\": %ld, \"linear_setups\": %ld, "
      "\"rhs_us\": %.3f, \"jacobian_us\": %.3f, \"klu_refactor_us\": %.3f, "
      "\"klu_solve_us\": %.3f, \"share_rhs\": %.4f, \"share_jacobian\": %.4f, "
      "\"share_linear_solver\": %.4f, \"share_observer\": %.4f, \"share_rest\": %.4f}\n",
      options.study_path.c_str(), static_cast<unsigned long long>(job), pattern.size,
      pattern.nonzeros(), run_seconds, run.t_final, s.steps, s.rhs_evaluations,
      s.jacobian_evaluations, s.linear_setups, 1e6 * rhs_unit, 1e6 * jacobian_unit,
      1e6 * klu.refactor, 1e6 * klu.solve, rhs_share, jacobian_share, linear_share,
      observer_share, rest);
  std::fprintf(stderr,
               "wall impact, job %llu: Jacobian %zu x %zu with %zu non-zeros; one run %.3f s "
               "(%ld steps, %ld rhs, %ld Jacobians, %ld linear setups)\n"
               "  unit times: rhs %.1f us, Jacobian %.1f us, KLU refactor %.1f us, solve %.1f us\n"
               "  shares: rhs %.1f %%, Jacobian %.1f %%, linear solver (KLU, estimated from "
               "hot-cache unit times: a lower bound, see the file comment) %.1f %%, "
               "observer %.1f %%, CVODE and the rest %.1f %%\n",
               static_cast<unsigned long long>(job), pattern.size, pattern.size,
               pattern.nonzeros(), run_seconds, s.steps, s.rhs_evaluations,
               s.jacobian_evaluations, s.linear_setups, 1e6 * rhs_unit, 1e6 * jacobian_unit,
               1e6 * klu.refactor, 1e6 * klu.solve, 100 * rhs_share, 100 * jacobian_share,
               100 * linear_share, 100 * observer_share, 100 * rest);
  return 0;
}
