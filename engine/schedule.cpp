#include "schedule.hpp"

#include "error.hpp"

#include <omp.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <vector>

namespace oddsweep {

namespace {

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
                       ResultWriter& writer, const SweepOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  const int threads = std::max(1, options.threads);
  const std::uint64_t total = plan.job_count();
  const std::uint64_t block =
      options.block_size ? options.block_size
                         : std::max<std::uint64_t>(1024, 256 * static_cast<std::uint64_t>(threads));
  SweepSummary summary;
  summary.jobs = total;
  ProgressLine progress(options.progress, total);
  std::vector<JobResult> results;
  std::vector<SolverStats> thread_stats(static_cast<std::size_t>(threads));
  const std::vector<int> stored = stored_observable_indices(study, model);
  std::atomic<std::uint64_t> done{0};
  std::string error;  // set once, read after a barrier: ends the sweep on every thread

#pragma omp parallel num_threads(threads)
  {
    std::unique_ptr<Integrator> integrator;
    std::unique_ptr<ParameterResolver> resolver;
    try {
      integrator = std::make_unique<Integrator>(study.integrator);
      resolver = std::make_unique<ParameterResolver>(study, model);
    } catch (const std::exception& e) {
#pragma omp critical(oddsweep_sweep_error)
      error = std::string("cannot set up the integrator: ") + e.what();
    }
#pragma omp barrier
    SolverStats& mine = thread_stats[static_cast<std::size_t>(omp_get_thread_num())];
    for (std::uint64_t first = 0; first < total && error.empty(); first += block) {
      const std::uint64_t count = std::min(block, total - first);
#pragma omp single
      results.assign(count, JobResult{});
      // implicit barrier after single
#pragma omp for schedule(dynamic, 1)
      for (std::uint64_t k = 0; k < count; ++k) {
        const std::uint64_t index = first + k;
        results[k] = run_job(index, study, model, plan, stored, *resolver, *integrator,
                             is_recorded(study, index), &mine);
        ++done;
        if (omp_get_thread_num() == 0) progress.update(done);
      }
      // implicit barrier after for
#pragma omp master
      {
        const auto w0 = std::chrono::steady_clock::now();
        try {
          writer.write(results);
        } catch (const std::exception& e) {
          error = e.what();
        }
        summary.write_seconds +=
            std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
        for (const auto& r : results) (r.status == JobStatus::ok ? summary.ok : summary.failed)++;
        progress.update(first + count, first + count == total);
      }
#pragma omp barrier
    }
  }
  if (!error.empty()) throw StoreError(error);
  for (const auto& s : thread_stats) add(summary.totals, s);
  summary.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return summary;
}

}  // namespace oddsweep
