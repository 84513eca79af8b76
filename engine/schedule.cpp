#include "schedule.hpp"

#include "error.hpp"

#include <omp.h>
#include <time.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <vector>

namespace oddsweep {

namespace {

// Stop state, written by request_stop (possibly in a signal handler): lock-free atomics only.
std::atomic<bool> g_stop{false};
std::atomic<std::int64_t> g_abandon_at_ns{std::numeric_limits<std::int64_t>::max()};
static_assert(std::atomic<bool>::is_always_lock_free);
static_assert(std::atomic<std::int64_t>::is_always_lock_free);

std::int64_t monotonic_ns() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);  // async-signal-safe, unlike std::chrono in theory
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

bool abandon_running() {
  return g_stop.load(std::memory_order_relaxed) &&
         monotonic_ns() >= g_abandon_at_ns.load(std::memory_order_relaxed);
}

bool is_recorded(const Study& study, std::uint64_t index) {
  if (!study.record) return false;
  const auto& jobs = study.record->jobs;
  return std::find(jobs.begin(), jobs.end(), index) != jobs.end();
}

void add(SolverStats& total, const SolverStats& s) {
  total.steps += s.steps;
  total.rhs_evaluations += s.rhs_evaluations;
  total.jacobian_evaluations += s.jacobian_evaluations;
  total.linear_setups += s.linear_setups;
  total.error_test_failures += s.error_test_failures;
  total.nonlinear_failures += s.nonlinear_failures;
  total.root_evaluations += s.root_evaluations;
}

/// done/total, rate and ETA on one self-overwriting stderr line.
class ProgressLine {
 public:
  ProgressLine(bool enabled, std::uint64_t total) : enabled_(enabled), total_(total) {}
  void update(std::uint64_t done, bool final = false) {
    if (!enabled_) return;
    const auto now = Clock::now();
    if (!final && now - last_ < std::chrono::milliseconds(500)) return;
    last_ = now;
    const double elapsed = std::chrono::duration<double>(now - start_).count();
    const double rate = elapsed > 0 ? static_cast<double>(done) / elapsed : 0.0;
    const double eta = rate > 0 ? static_cast<double>(total_ - done) / rate : 0.0;
    std::fprintf(stderr, "\r%llu/%llu jobs  %.1f jobs/s  ETA %.0f s   ",
                 static_cast<unsigned long long>(done), static_cast<unsigned long long>(total_),
                 rate, eta);
    if (final) std::fprintf(stderr, "\n");
    std::fflush(stderr);
  }

 private:
  using Clock = std::chrono::steady_clock;
  bool enabled_;
  std::uint64_t total_;
  Clock::time_point start_ = Clock::now();
  Clock::time_point last_{};
};

}  // namespace

void request_stop(std::chrono::milliseconds grace) noexcept {
  if (!g_stop.load()) {
    g_abandon_at_ns.store(monotonic_ns() + static_cast<std::int64_t>(grace.count()) * 1'000'000);
    g_stop.store(true);
  } else {
    g_abandon_at_ns.store(monotonic_ns());  // a second request: abandon now
  }
}

bool stop_requested() noexcept { return g_stop.load(); }

void clear_stop_request() noexcept {
  g_stop.store(false);
  g_abandon_at_ns.store(std::numeric_limits<std::int64_t>::max());
}

std::vector<int> stored_observable_indices(const Study& study, const ModelInfo& model) {
  std::vector<int> idx;
  for (const auto& name : study.observables) idx.push_back(model.observable_index(name));
  return idx;
}

JobResult run_job(std::uint64_t index, const Study& study, const ModelInfo& model,
                  const Plan& plan, std::span<const int> stored, ParameterResolver& resolver,
                  Integrator& integrator, bool record_series, SolverStats* stats) {
  JobResult job;
  job.index = index;
  job.observables.assign(study.observables.size(), std::numeric_limits<double>::quiet_NaN());
  std::vector<double> values;
  try {
    values = resolver.resolve(plan.axis_values(index));
  } catch (const std::exception& e) {
    job.status = JobStatus::invalid_parameters;
    job.message = e.what();
    return job;
  }
  std::unique_ptr<Model> instance;
  try {
    instance = model.create(ParameterValues(model.parameters, std::move(values)));
  } catch (const std::exception& e) {
    job.status = JobStatus::model_failure;
    job.message = e.what();
    return job;
  }
  RunResult run = integrator.run(*instance, model, record_series);
  job.status = run.status;
  job.message = std::move(run.message);
  job.solver_steps = run.stats.steps;
  if (stats) add(*stats, run.stats);
  if (job.status == JobStatus::ok) {
    for (std::size_t k = 0; k < stored.size(); ++k) {
      job.observables[k] = run.observables[static_cast<std::size_t>(stored[k])];
    }
  }
  job.series = std::move(run.series);
  job.series_times = std::move(run.series_times);
  return job;
}

SweepSummary run_sweep(const Study& study, const ModelInfo& model, const Plan& plan,
                       const ResultSink& sink, const SweepOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  const int threads = std::max(1, options.threads);
  const std::uint64_t total = plan.job_count();
  const std::uint64_t block =
      options.block_size ? options.block_size
                         : std::max<std::uint64_t>(1024, 256 * static_cast<std::uint64_t>(threads));
  const std::uint64_t to_run = options.selected ? options.selected_count : total;
  SweepSummary summary;
  ProgressLine progress(options.progress, to_run);
  const std::vector<int> stored = stored_observable_indices(study, model);
  std::vector<JobResult> results;
  std::vector<std::uint64_t> block_jobs;
  std::vector<SolverStats> thread_stats(static_cast<std::size_t>(threads));
  std::atomic<std::uint64_t> done{0};
  std::string error;  // set once, read after a barrier: ends the sweep on every thread
  bool sink_failed = false;
  bool keep_going = true;

#pragma omp parallel num_threads(threads)
  {
    std::unique_ptr<Integrator> integrator;
    std::unique_ptr<ParameterResolver> resolver;
    try {
      integrator = std::make_unique<Integrator>(study.integrator);
      integrator->set_abandon_check(abandon_running);
      resolver = std::make_unique<ParameterResolver>(study, model);
    } catch (const std::exception& e) {
#pragma omp critical(oddsweep_sweep_error)
      error = std::string("cannot set up the integrator: ") + e.what();
    }
#pragma omp barrier
#pragma omp single
    keep_going = error.empty();
    SolverStats& mine = thread_stats[static_cast<std::size_t>(omp_get_thread_num())];
    // The loop decision is taken by one thread and published through a barrier: each
    // thread testing stop_requested() itself could leave the others waiting forever.
    for (std::uint64_t first = 0; first < total && keep_going; first += block) {
#pragma omp single
      {
        block_jobs.clear();
        for (std::uint64_t i = first; i < std::min(total, first + block); ++i) {
          if (!options.selected || options.selected(i)) block_jobs.push_back(i);
        }
        results.assign(block_jobs.size(), JobResult{});
      }  // implicit barrier
      const auto count = static_cast<std::int64_t>(block_jobs.size());
#pragma omp for schedule(dynamic, 1)
      for (std::int64_t k = 0; k < count; ++k) {
        JobResult& r = results[static_cast<std::size_t>(k)];
        r.index = block_jobs[static_cast<std::size_t>(k)];
        if (stop_requested()) {
          r.status = JobStatus::interrupted;
          continue;
        }
        r = run_job(r.index, study, model, plan, stored, *resolver, *integrator,
                    is_recorded(study, r.index), &mine);
        ++done;
        if (omp_get_thread_num() == 0) progress.update(done);
      }  // implicit barrier
#pragma omp master
      {
        // interrupted jobs are not results: a resumed run recomputes them
        std::erase_if(results, [](const JobResult& r) { return r.status == JobStatus::interrupted; });
        const auto s0 = std::chrono::steady_clock::now();
        try {
          if (!results.empty()) sink(results);
        } catch (const std::exception& e) {
          error = e.what();
          sink_failed = true;
        }
        summary.sink_seconds +=
            std::chrono::duration<double>(std::chrono::steady_clock::now() - s0).count();
        for (const auto& r : results) (r.status == JobStatus::ok ? summary.ok : summary.failed)++;
        summary.jobs += results.size();
        keep_going = error.empty() && !stop_requested();
      }
#pragma omp barrier
    }
  }
  progress.update(done, true);
  if (!error.empty()) {
    if (sink_failed) throw StoreError(error);
    throw IntegrationError(error);
  }
  summary.interrupted = stop_requested() && summary.jobs < to_run;
  for (const auto& s : thread_stats) add(summary.totals, s);
  summary.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return summary;
}

}  // namespace oddsweep
