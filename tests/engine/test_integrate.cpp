// Integrator tests against exact solutions.
//
// Problem 1, harmonic oscillator: x'' = -w^2 x, x(0) = 1, x'(0) = 0, exact x = cos(w t).
//   Event g = x with direction -1 (falling): roots at t_k = (pi/2 + 2 pi k)/w.
// Problem 2, a ring of n unit masses joined by unit springs (x_i'' = x_{i-1} - 2 x_i + x_{i+1}),
//   tridiagonal-periodic sparse Jacobian; its energy is conserved exactly by the flow.
// Problem 3, blow-up: y' = y^2, y(0) = 1, exact y = 1/(1 - t) (infinite at t = 1).
#include "error.hpp"
#include "integrate.hpp"
#include "registry.hpp"
#include "sparse_newton.hpp"

#include <gtest/gtest.h>

#include <Eigen/Core>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <numbers>
#include <stdexcept>
#include <string>
#include <tuple>

namespace oddsweep {
namespace {

// ---- problem 1 -------------------------------------------------------------------------------
class OscillatorObserver : public Observer {
 public:
  explicit OscillatorObserver(double w) : w_(w) {}
  bool sample(double t, std::span<const double> y) override {
    times_.push_back(t);
    max_error_ = std::max(max_error_, std::abs(y[0] - std::cos(w_ * t)));
    return true;
  }
  void event(std::size_t, double t, std::span<const double>) override { events_.push_back(t); }
  void finish(std::span<double> values) override {
    values[0] = max_error_;
    values[1] = static_cast<double>(times_.size());
    values[2] = events_.empty() ? std::nan("") : events_.front();
    values[3] = static_cast<double>(events_.size());
    values[4] = times_.empty() ? std::nan("") : times_.back();
  }

 private:
  double w_;
  double max_error_ = 0;
  std::vector<double> times_;
  std::vector<double> events_;
};

class Oscillator : public Model {
 public:
  explicit Oscillator(double w) : w_(w) {}
  std::size_t state_size() const override { return 2; }
  void initial_state(std::span<double> y) const override { y[0] = 1, y[1] = 0; }
  void rhs(double, std::span<const double> y, std::span<double> f) const override {
    f[0] = y[1];
    f[1] = -w_ * w_ * y[0];
  }
  bool has_dense_jacobian() const override { return true; }
  void dense_jacobian(double, std::span<const double>,
                      Eigen::Ref<Eigen::MatrixXd> j) const override {
    j << 0, 1, -w_ * w_, 0;
  }
  void events(double, std::span<const double> y, std::span<double> g) const override {
    g[0] = y[0];
  }
  void series(double, std::span<const double> y, std::span<double> v) const override {
    v[0] = y[0];
    v[1] = y[1];
  }
  std::unique_ptr<Observer> observer() const override {
    return std::make_unique<OscillatorObserver>(w_);
  }

 private:
  double w_;
};

ModelInfo oscillator_info(bool terminal) {
  ModelInfo info;
  info.name = "oscillator";
  info.parameters = {{"w", 2.0, "rad/s", 0, kInfinity, "angular frequency"}};
  info.observables = {{"max_error", "1", "max |x - cos(w t)| over samples"},
                      {"samples", "1", "number of samples seen"},
                      {"first_event", "s", "time of the first event"},
                      {"events", "1", "number of events"},
                      {"last_sample", "s", "time of the last sample"}};
  info.series = {{"state", "1", "x and x'", 2}};
  info.events = {{"x_falls_through_zero", -1, terminal, ""}};
  info.create = [](const ParameterValues& p) { return std::make_unique<Oscillator>(p("w")); };
  return info;
}

IntegratorSettings settings(Method method, double t_end = 10.0) {
  IntegratorSettings s;
  s.method = method;
  s.rtol = 1e-10;
  s.atol = 1e-12;
  s.t_end = t_end;
  s.sample_dt = 0.1;
  s.record_dt = 0.25;
  return s;
}

class EveryMethod : public ::testing::TestWithParam<Method> {};

TEST_P(EveryMethod, OscillatorMatchesCosineOnTheSampleGrid) {
  const ModelInfo info = oscillator_info(false);
  Oscillator model(2.0);
  Integrator integrator(settings(GetParam()));
  const RunResult r = integrator.run(model, info, false);
  ASSERT_EQ(r.status, JobStatus::ok) << r.message;
  // The L-stable DIRK damps and lags an undamped oscillation beyond what its embedded
  // estimate sees: its global error is a few hundred times rtol (measured 3.1e-5 at 1e-10;
  // 7.8e-3 at 1e-6), the others' below 1e-7.
  EXPECT_LT(r.observables[0], GetParam() == Method::arkode_dirk ? 1e-4 : 1e-7);
  EXPECT_EQ(r.observables[1], 101);   // t = 0, 0.1, ..., 10
  EXPECT_EQ(r.observables[4], 10.0);  // the last sample is t_end exactly
  // falling zeros of cos(2 t) at t = pi/4 + k pi < 10: k = 0, 1, 2
  EXPECT_EQ(r.observables[3], 3);
  EXPECT_NEAR(r.observables[2], std::numbers::pi / 4, 1e-8);
  EXPECT_GT(r.stats.steps, 0);
  EXPECT_GT(r.stats.rhs_evaluations, r.stats.steps);
}

TEST_P(EveryMethod, TerminalEventEndsTheRunAtTheRootNotTheOutputGrid) {
  const ModelInfo info = oscillator_info(true);
  Oscillator model(2.0);
  Integrator integrator(settings(GetParam()));
  const RunResult r = integrator.run(model, info, false);
  ASSERT_EQ(r.status, JobStatus::ok) << r.message;
  EXPECT_EQ(r.observables[3], 1);
  EXPECT_NEAR(r.t_final, std::numbers::pi / 4, 1e-8);
  EXPECT_EQ(r.observables[1], 8);  // samples t = 0 .. 0.7 before the root at 0.785
}

TEST_P(EveryMethod, ReusedMemoryGivesBitIdenticalRuns) {
  const ModelInfo info = oscillator_info(false);
  Integrator integrator(settings(GetParam()));
  Oscillator a(2.0), b(3.0);
  const RunResult first = integrator.run(a, info, true);
  const RunResult other = integrator.run(b, info, true);
  const RunResult again = integrator.run(a, info, true);
  Integrator fresh(settings(GetParam()));
  const RunResult alone = fresh.run(a, info, true);
  ASSERT_EQ(first.status, JobStatus::ok);
  EXPECT_NE(first.series, other.series);
  EXPECT_EQ(first.series, again.series);
  EXPECT_EQ(first.series, alone.series);
  EXPECT_EQ(first.stats.steps, again.stats.steps);
}

// An event function exactly zero over an interval after its root, as the smallest gap of a
// disc grazing the wall is over more than the solvers' root tolerance: CVODE and ARKODE then
// refuse to step on ("Root found at and very near t"); restarted at the event they go on.
// Here x rounded to 1e-3 is zero while |cos 2t| < 5e-4, for 2.5e-4 s about each root.
class GrazingOscillator : public Oscillator {
 public:
  using Oscillator::Oscillator;
  void events(double, std::span<const double> y, std::span<double> g) const override {
    g[0] = std::round(y[0] * 1e3) / 1e3;
  }
};

TEST_P(EveryMethod, AnEventFunctionStayingZeroAfterItsRootIsSteppedOver) {
  const ModelInfo info = oscillator_info(false);
  GrazingOscillator model(2.0);
  Integrator integrator(settings(GetParam()));
  const RunResult r = integrator.run(model, info, false);
  ASSERT_EQ(r.status, JobStatus::ok) << r.message;
  EXPECT_EQ(r.t_final, 10.0);
  EXPECT_EQ(r.observables[3], 3);  // each falling zero once, as the exact function's
  EXPECT_NEAR(r.observables[2], std::numbers::pi / 4, 2.5e-4);
  EXPECT_LT(r.observables[0], GetParam() == Method::arkode_dirk ? 1e-4 : 1e-7);
  // the counters run on over the restarts: at least the unrestarted run's steps
  const RunResult exact = Integrator(settings(GetParam())).run(Oscillator(2.0), info, false);
  EXPECT_GE(r.stats.steps, exact.stats.steps / 2);
}

INSTANTIATE_TEST_SUITE_P(Methods, EveryMethod,
                         ::testing::Values(Method::cvode_bdf, Method::cvode_adams,
                                           Method::arkode_erk, Method::arkode_dirk,
                                           Method::odeint_dopri5),
                         [](const auto& p) { return std::string(method_name(p.param)); });

TEST(Integrator, RecordsSeriesOnItsOwnGrid) {
  const ModelInfo info = oscillator_info(false);
  Oscillator model(2.0);
  Integrator integrator(settings(Method::cvode_bdf, 1.0));
  const RunResult r = integrator.run(model, info, true);
  ASSERT_EQ(r.status, JobStatus::ok);
  ASSERT_EQ(r.series_times, (std::vector<double>{0, 0.25, 0.5, 0.75, 1.0}));
  ASSERT_EQ(r.series.size(), 10u);
  for (std::size_t k = 0; k < 5; ++k) {
    EXPECT_NEAR(r.series[2 * k], std::cos(2 * r.series_times[k]), 1e-8);
    EXPECT_NEAR(r.series[2 * k + 1], -2 * std::sin(2 * r.series_times[k]), 1e-8);
  }
}

TEST_P(EveryMethod, StepBudgetBecomesTooManySteps) {
  const ModelInfo info = oscillator_info(false);
  Oscillator model(2.0);
  IntegratorSettings s = settings(GetParam(), 100.0);
  s.max_steps = 50;
  Integrator integrator(s);
  const RunResult r = integrator.run(model, info, false);
  EXPECT_EQ(r.status, JobStatus::too_many_steps);
  EXPECT_NE(r.message.find("max_steps (50)"), std::string::npos) << r.message;
  EXPECT_TRUE(std::isnan(r.observables[0]));
  EXPECT_LT(r.t_final, 100.0);
  // The failed run keeps its statistics: at least the whole budget spent (the count is
  // checked at output times, so a method may pass it within one output interval).
  EXPECT_GE(r.stats.steps, 50);
  EXPECT_GE(r.stats.rhs_evaluations, r.stats.steps);
}

// ---- problem 3 -------------------------------------------------------------------------------
class BlowUp : public Model {
 public:
  std::size_t state_size() const override { return 1; }
  void initial_state(std::span<double> y) const override { y[0] = 1; }
  void rhs(double, std::span<const double> y, std::span<double> f) const override {
    f[0] = y[0] * y[0];
  }
  std::unique_ptr<Observer> observer() const override { return nullptr; }
};

TEST(Integrator, BlowUpIsAFailedJobNotACrash) {
  ModelInfo info;
  info.name = "blow_up";
  BlowUp model;
  IntegratorSettings s = settings(Method::cvode_bdf, 2.0);
  s.max_steps = 100000;
  Integrator integrator(s);
  struct Null : Observer {
    bool sample(double, std::span<const double>) override { return true; }
    void finish(std::span<double>) override {}
  };
  class WithObserver : public BlowUp {
    std::unique_ptr<Observer> observer() const override { return std::make_unique<Null>(); }
  } m;
  const RunResult r = integrator.run(m, info, false);
  EXPECT_NE(r.status, JobStatus::ok);
  EXPECT_FALSE(r.message.empty());
  // it cannot pass the singularity at t = 1
  EXPECT_LE(r.t_final, 1.0 + 1e-6);
  EXPECT_GT(r.t_final, 0.9);
}

class Throws : public Oscillator {
 public:
  Throws() : Oscillator(1.0) {}
  void rhs(double t, std::span<const double> y, std::span<double> f) const override {
    if (t > 0.5) throw std::runtime_error("contact table overflow");
    Oscillator::rhs(t, y, f);
  }
};

TEST_P(EveryMethod, ModelExceptionIsRecordedAsModelFailure) {
  const ModelInfo info = oscillator_info(false);
  Throws model;
  Integrator integrator(settings(GetParam()));
  const RunResult r = integrator.run(model, info, false);
  EXPECT_EQ(r.status, JobStatus::model_failure);
  EXPECT_EQ(r.message, "contact table overflow");
  // the same integrator still works for the next job
  Oscillator ok(2.0);
  EXPECT_EQ(integrator.run(ok, info, false).status, JobStatus::ok);
}

// ---- problem 2 -------------------------------------------------------------------------------
class SpringRing : public Model {
 public:
  explicit SpringRing(std::size_t n) : n_(n) {}
  std::size_t state_size() const override { return 2 * n_; }
  void initial_state(std::span<double> y) const override {
    for (std::size_t i = 0; i < n_; ++i) {
      y[i] = std::sin(2 * std::numbers::pi * static_cast<double>(i) / static_cast<double>(n_));
      y[n_ + i] = 0;
    }
  }
  void rhs(double, std::span<const double> y, std::span<double> f) const override {
    for (std::size_t i = 0; i < n_; ++i) {
      f[i] = y[n_ + i];
      f[n_ + i] = y[prev(i)] - 2 * y[i] + y[next(i)];
    }
  }
  std::optional<SparsityPattern> sparsity() const override {
    // column c < n (a position): rows n + prev(c), n + c, n + next(c) sorted;
    // column n + c (a velocity): row c.
    SparsityPattern p;
    p.size = 2 * n_;
    p.col_start.push_back(0);
    for (std::size_t c = 0; c < n_; ++c) {
      std::vector<std::int64_t> rows = {static_cast<std::int64_t>(n_ + prev(c)),
                                        static_cast<std::int64_t>(n_ + c),
                                        static_cast<std::int64_t>(n_ + next(c))};
      std::sort(rows.begin(), rows.end());
      p.row_index.insert(p.row_index.end(), rows.begin(), rows.end());
      p.col_start.push_back(static_cast<std::int64_t>(p.row_index.size()));
    }
    for (std::size_t c = 0; c < n_; ++c) {
      p.row_index.push_back(static_cast<std::int64_t>(c));
      p.col_start.push_back(static_cast<std::int64_t>(p.row_index.size()));
    }
    return p;
  }
  void sparse_jacobian(double, std::span<const double>, std::span<double> v) const override {
    const auto p = *sparsity();
    for (std::size_t c = 0; c < n_; ++c) {
      for (auto k = p.col_start[c]; k < p.col_start[c + 1]; ++k) {
        const auto row = static_cast<std::size_t>(p.row_index[static_cast<std::size_t>(k)]);
        v[static_cast<std::size_t>(k)] = row == n_ + c ? -2.0 : 1.0;
      }
    }
    for (std::size_t c = n_; c < 2 * n_; ++c) v[static_cast<std::size_t>(p.col_start[c])] = 1.0;
  }
  std::unique_ptr<Observer> observer() const override {
    struct Energy : Observer {
      explicit Energy(std::size_t size) : n(size) {}
      std::size_t n;
      double e0 = -1, drift = 0, last_x0 = 0;
      bool sample(double, std::span<const double> y) override {
        double e = 0;
        for (std::size_t i = 0; i < n; ++i) {
          const std::size_t j = (i + 1) % n;
          e += 0.5 * y[n + i] * y[n + i] + 0.5 * (y[j] - y[i]) * (y[j] - y[i]);
        }
        if (e0 < 0) e0 = e;
        drift = std::max(drift, std::abs(e - e0) / e0);
        last_x0 = y[1];
        return true;
      }
      void finish(std::span<double> values) override {
        values[0] = drift;
        values[1] = last_x0;
      }
    };
    return std::make_unique<Energy>(n_);
  }

 private:
  std::size_t prev(std::size_t i) const { return (i + n_ - 1) % n_; }
  std::size_t next(std::size_t i) const { return (i + 1) % n_; }
  std::size_t n_;
};

ModelInfo spring_ring_info() {
  ModelInfo info;
  info.name = "spring_ring";
  info.observables = {{"energy_drift", "1", ""}, {"x1", "1", ""}};
  return info;
}

TEST(Integrator, SparseKluAndDenseAgreeOnALargeRing) {
  const ModelInfo info = spring_ring_info();
  SpringRing model(100);
  IntegratorSettings s = settings(Method::cvode_bdf, 5.0);
  s.rtol = 1e-9;
  s.atol = 1e-12;
  s.linear_solver = LinearSolver::sparse;
  Integrator sparse(s);
  const RunResult rs = sparse.run(model, info, false);
  s.linear_solver = LinearSolver::dense;
  Integrator dense(s);
  const RunResult rd = dense.run(model, info, false);
  ASSERT_EQ(rs.status, JobStatus::ok) << rs.message;
  ASSERT_EQ(rd.status, JobStatus::ok) << rd.message;
  EXPECT_GT(rs.stats.jacobian_evaluations, 0);
  // the exact solution is a standing wave of the lowest mode: x_i = sin(2 pi i/n) cos(w1 t),
  // w1 = 2 sin(pi/n)
  const double w1 = 2 * std::sin(std::numbers::pi / 100);
  EXPECT_NEAR(rs.observables[1], std::sin(2 * std::numbers::pi / 100) * std::cos(w1 * 5), 1e-7);
  EXPECT_NEAR(rs.observables[1], rd.observables[1], 1e-8);
  EXPECT_LT(rs.observables[0], 1e-6);
}

TEST(SparseNewton, TheMatrixIsIMinusGammaJWhereThePatternLacksDiagonalEntries) {
  // J = [[0, 2, 0], [3, 0, 0], [0, 5, 7]] by columns: (1,0)=3; (0,1)=2, (2,1)=5; (2,2)=7
  SparsityPattern j;
  j.size = 3;
  j.col_start = {0, 1, 3, 4};
  j.row_index = {1, 0, 2, 2};
  const std::vector<double> values = {3, 2, 5, 7};
  const SolverPattern s = with_diagonal(j);
  EXPECT_EQ(s.pattern.col_start, (std::vector<std::int64_t>{0, 2, 5, 6}));
  EXPECT_EQ(s.pattern.row_index, (std::vector<std::int64_t>{0, 1, 0, 1, 2, 2}));
  const double gamma = 0.25;
  std::vector<double> m(s.pattern.nonzeros(), -1.0);
  s.newton_matrix(values, gamma, m.data());
  Eigen::Matrix3d dense = Eigen::Matrix3d::Zero(), expected;
  for (std::size_t c = 0; c < 3; ++c) {
    for (auto k = s.pattern.col_start[c]; k < s.pattern.col_start[c + 1]; ++k) {
      dense(s.pattern.row_index[static_cast<std::size_t>(k)], static_cast<Eigen::Index>(c)) =
          m[static_cast<std::size_t>(k)];
    }
  }
  expected << 1, -0.5, 0, -0.75, 1, 0, 0, -1.25, 1 - 1.75;
  EXPECT_EQ(dense, expected);
  // with every diagonal entry present the pattern is the model's own
  const SolverPattern full = with_diagonal(s.pattern);
  EXPECT_TRUE(full.slot.empty());
  EXPECT_EQ(full.pattern.row_index, s.pattern.row_index);
}

TEST(Integrator, LinearSolverTimeIsMeasuredPerRunInsideTheRun) {
  // SolverStats::linear_solver_seconds is the time inside the dense/KLU setup and solve calls
  // of this run only: positive, below the run's own wall time (the thread-local total is read
  // around each run, so a reused integrator does not accumulate), zero without a linear
  // solver (explicit Runge-Kutta).
  const ModelInfo info = spring_ring_info();
  SpringRing model(100);
  for (LinearSolver solver : {LinearSolver::sparse, LinearSolver::dense}) {
    IntegratorSettings s = settings(Method::cvode_bdf, 2.0);
    s.linear_solver = solver;
    Integrator integrator(s);
    std::vector<double> seconds;
    for (int repeat = 0; repeat < 5; ++repeat) {
      const auto start = std::chrono::steady_clock::now();
      const RunResult r = integrator.run(model, info, false);
      const double wall =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      ASSERT_EQ(r.status, JobStatus::ok) << r.message;
      EXPECT_GT(r.stats.linear_solver_seconds, 0.0);
      EXPECT_LT(r.stats.linear_solver_seconds, wall);
      seconds.push_back(r.stats.linear_solver_seconds);
    }
    // The same work five times: an accumulating total would make the last three runs' values
    // 3, 4 and 5 times one run's, the first two's 1 and 2 times. The fastest of the last three
    // against the slower of the first two (1.5 times it, or more, when accumulating): a load
    // that slows a run or two on a shared machine moves neither.
    const double first_two = std::max(seconds[0], seconds[1]);
    const double last_three = std::min({seconds[2], seconds[3], seconds[4]});
    EXPECT_LT(last_three, 1.4 * first_two);
  }
  Integrator explicit_rk(settings(Method::arkode_erk, 0.1));
  const RunResult r = explicit_rk.run(model, info, false);
  ASSERT_EQ(r.status, JobStatus::ok) << r.message;
  EXPECT_EQ(r.stats.linear_solver_seconds, 0.0);
}

TEST(Integrator, OdeintOnAVectorStateBeyondTheFixedSizes) {
  // 24 unknowns: beyond the std::array sizes, Boost.Odeint's dopri5 runs on a std::vector.
  // The exact solution is the standing wave of the lowest mode (see the test above).
  const ModelInfo info = spring_ring_info();
  SpringRing model(12);
  Integrator integrator(settings(Method::odeint_dopri5, 5.0));
  const RunResult r = integrator.run(model, info, false);
  ASSERT_EQ(r.status, JobStatus::ok) << r.message;
  const double w1 = 2 * std::sin(std::numbers::pi / 12);
  EXPECT_NEAR(r.observables[1], std::sin(2 * std::numbers::pi / 12) * std::cos(w1 * 5), 1e-8);
  EXPECT_LT(r.observables[0], 1e-8);
}

TEST(Integrator, AutoTakesBdfWhenStiffOdeintWhenSmallAndArkodeWhenLarge) {
  // `auto` runs bit for bit as the method it resolves to.
  auto same_run = [](const Model& model, const ModelInfo& info, Method expected) {
    Integrator automatic(settings(Method::automatic, 2.0));
    Integrator named(settings(expected, 2.0));
    const RunResult a = automatic.run(model, info, true);
    const RunResult b = named.run(model, info, true);
    ASSERT_EQ(a.status, JobStatus::ok) << a.message;
    EXPECT_EQ(a.series, b.series) << method_name(expected);
    EXPECT_EQ(a.observables, b.observables) << method_name(expected);
    EXPECT_EQ(a.stats.steps, b.stats.steps) << method_name(expected);
  };
  ModelInfo info = oscillator_info(false);
  Oscillator oscillator(2.0);
  same_run(oscillator, info, Method::odeint_dopri5);
  info.stiff = true;
  same_run(oscillator, info, Method::cvode_bdf);
  const ModelInfo ring = spring_ring_info();
  same_run(SpringRing(5), ring, Method::arkode_erk);     // 10 unknowns
  same_run(SpringRing(4), ring, Method::odeint_dopri5);  // 8 unknowns
}

TEST(Integrator, SparseRequestWithoutPatternIsASolverFailure) {
  const ModelInfo info = oscillator_info(false);
  Oscillator model(2.0);
  IntegratorSettings s = settings(Method::cvode_bdf);
  s.linear_solver = LinearSolver::sparse;
  Integrator integrator(s);
  const RunResult r = integrator.run(model, info, false);
  EXPECT_EQ(r.status, JobStatus::solver_failure);
  EXPECT_NE(r.message.find("no sparse Jacobian"), std::string::npos) << r.message;
}

// ---- one Integrator across state sizes ---------------------------------------------------------
/// Two runs equal bit for bit in everything a job stores (the measured linear solver time aside).
void expect_identical(const RunResult& reused, const RunResult& fresh, const std::string& job) {
  EXPECT_EQ(reused.status, fresh.status) << job;
  EXPECT_EQ(reused.message, fresh.message) << job;
  EXPECT_EQ(std::memcmp(&reused.t_final, &fresh.t_final, sizeof(double)), 0) << job;
  ASSERT_EQ(reused.observables.size(), fresh.observables.size()) << job;
  EXPECT_EQ(std::memcmp(reused.observables.data(), fresh.observables.data(),
                        reused.observables.size() * sizeof(double)),
            0)
      << job;
  EXPECT_EQ(reused.series, fresh.series) << job;
  EXPECT_EQ(reused.series_times, fresh.series_times) << job;
  const SolverStats& a = reused.stats;
  const SolverStats& b = fresh.stats;
  EXPECT_EQ(a.steps, b.steps) << job;
  EXPECT_EQ(a.rhs_evaluations, b.rhs_evaluations) << job;
  EXPECT_EQ(a.jacobian_evaluations, b.jacobian_evaluations) << job;
  EXPECT_EQ(a.linear_setups, b.linear_setups) << job;
  EXPECT_EQ(a.error_test_failures, b.error_test_failures) << job;
  EXPECT_EQ(a.nonlinear_failures, b.nonlinear_failures) << job;
  EXPECT_EQ(a.root_evaluations, b.root_evaluations) << job;
}

class EveryMethodAndLinearSolver
    : public ::testing::TestWithParam<std::tuple<Method, LinearSolver>> {};

TEST_P(EveryMethodAndLinearSolver, ReuseAcrossStateSizesEqualsAFreshIntegrator) {
  // One Integrator runs jobs whose state size changes (small to large, large to small, the
  // same size twice, and back), as a sweep over a lattice size does on one thread: every run
  // equals a fresh Integrator's run of the same job. Rings of 3 and 9 masses: 6 and 18
  // unknowns, so odeint goes from its fixed-size to its vector state, `auto` from odeint to
  // ERKStep, and the automatic linear solver from dense to KLU; the oscillator (2 unknowns,
  // an event, a dense Jacobian) joins where no sparse Jacobian is required.
  const auto [method, linear_solver] = GetParam();
  IntegratorSettings s = settings(method, 2.0);
  s.rtol = 1e-8;
  s.linear_solver = linear_solver;
  const ModelInfo ring_info = spring_ring_info();
  const ModelInfo oscillator = oscillator_info(false);
  const SpringRing small(3), large(9);
  const Oscillator smallest(2.0);
  struct Job {
    const Model* model;
    const ModelInfo* info;
    std::string name;
  };
  std::vector<Job> jobs = {{&small, &ring_info, "ring 3"}, {&large, &ring_info, "ring 9"},
                           {&small, &ring_info, "ring 3"}, {&small, &ring_info, "ring 3"},
                           {&large, &ring_info, "ring 9"}, {&large, &ring_info, "ring 9"},
                           {&small, &ring_info, "ring 3"}};
  if (linear_solver != LinearSolver::sparse) {
    jobs.insert(jobs.begin() + 2, {&smallest, &oscillator, "oscillator"});
    jobs.push_back({&smallest, &oscillator, "oscillator"});
    jobs.push_back({&large, &ring_info, "ring 9"});
  }
  Integrator reused(s);
  for (std::size_t k = 0; k < jobs.size(); ++k) {
    const Job& job = jobs[k];
    const RunResult r = reused.run(*job.model, *job.info, true);
    ASSERT_EQ(r.status, JobStatus::ok) << job.name << ": " << r.message;
    Integrator fresh(s);
    expect_identical(r, fresh.run(*job.model, *job.info, true),
                     "job " + std::to_string(k) + ", " + job.name);
  }
}

INSTANTIATE_TEST_SUITE_P(MethodsAndSolvers, EveryMethodAndLinearSolver,
                         ::testing::Values(std::tuple{Method::cvode_bdf, LinearSolver::dense},
                                           std::tuple{Method::cvode_bdf, LinearSolver::sparse},
                                           std::tuple{Method::cvode_bdf, LinearSolver::automatic},
                                           std::tuple{Method::arkode_dirk, LinearSolver::dense},
                                           std::tuple{Method::arkode_dirk, LinearSolver::sparse},
                                           std::tuple{Method::arkode_dirk, LinearSolver::automatic},
                                           std::tuple{Method::cvode_adams, LinearSolver::automatic},
                                           std::tuple{Method::arkode_erk, LinearSolver::automatic},
                                           std::tuple{Method::odeint_dopri5,
                                                      LinearSolver::automatic},
                                           std::tuple{Method::automatic, LinearSolver::automatic}),
                         [](const auto& p) {
                           return std::string(method_name(std::get<0>(p.param))) + "_" +
                                  std::string(linear_solver_name(std::get<1>(p.param)));
                         });

}  // namespace
}  // namespace oddsweep

namespace oddsweep {
namespace {

// A model of size 0 is a closed-form curve: evaluated once, never integrated.
class ClosedForm : public Model {
 public:
  std::size_t state_size() const override { return 0; }
  void initial_state(std::span<double>) const override {}
  void rhs(double, std::span<const double>, std::span<double>) const override {
    throw std::logic_error("a closed-form model is never integrated");
  }
  std::unique_ptr<Observer> observer() const override {
    struct Value : Observer {
      bool sample(double, std::span<const double>) override { return false; }
      void finish(std::span<double> v) override { v[0] = std::sqrt(2.0); }
    };
    return std::make_unique<Value>();
  }
};

TEST(Integrator, ClosedFormModelIsEvaluatedWithoutIntegration) {
  ModelInfo info;
  info.name = "closed_form";
  info.observables = {{"root_two", "1", ""}};
  ClosedForm model;
  Integrator integrator(settings(Method::cvode_bdf));
  const RunResult r = integrator.run(model, info, false);
  ASSERT_EQ(r.status, JobStatus::ok) << r.message;
  EXPECT_EQ(r.observables[0], std::sqrt(2.0));
  EXPECT_EQ(r.stats.steps, 0);
}

}  // namespace
}  // namespace oddsweep
