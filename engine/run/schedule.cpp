#include "schedule.hpp"

#include "error.hpp"
#include "evaluate.hpp"

#include <omp.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <mutex>
#include <vector>

namespace oddsweep {

namespace {

/// done/total, rate and ETA on stderr: on a terminal one line that overwrites itself every
/// half second; into a file or a pipe (a log, `2>&1 | tee`) one whole line per interval
/// (kProgressFileSeconds unless the run gives another), which a log keeps readable.
class ProgressLine {
 public:
  ProgressLine(bool enabled, std::uint64_t total, double interval)
      : enabled_(enabled),
        terminal_(isatty(STDERR_FILENO) == 1),
        total_(total),
        interval_(std::chrono::duration<double>(
            interval > 0 ? interval
                         : (terminal_ ? kProgressTerminalSeconds : kProgressFileSeconds))) {}
  void update(std::uint64_t done, bool final = false) {
    if (!enabled_) return;
    const auto now = Clock::now();
    if (!final && now - last_ < interval_) return;
    last_ = now;
    const double elapsed = std::chrono::duration<double>(now - start_).count();
    const double rate = elapsed > 0 ? static_cast<double>(done) / elapsed : 0.0;
    const double eta = rate > 0 ? static_cast<double>(total_ - done) / rate : 0.0;
    if (terminal_) {
      std::fprintf(stderr, "\r%llu/%llu jobs  %.1f jobs/s  ETA %.0f s   %s",
                   static_cast<unsigned long long>(done), static_cast<unsigned long long>(total_),
                   rate, eta, final ? "\n" : "");
    } else {
      std::fprintf(stderr, "oddsweep: progress %llu/%llu jobs, %.1f jobs/s, ETA %.0f s\n",
                   static_cast<unsigned long long>(done), static_cast<unsigned long long>(total_),
                   rate, eta);
    }
    std::fflush(stderr);
  }

 private:
  using Clock = std::chrono::steady_clock;
  bool enabled_;
  bool terminal_;
  std::uint64_t total_;
  std::chrono::duration<double> interval_;
  Clock::time_point start_ = Clock::now();
  Clock::time_point last_{};
};

}  // namespace

std::uint64_t default_block_size(int threads) {
  return std::max<std::uint64_t>(1024, 256 * static_cast<std::uint64_t>(std::max(1, threads)));
}

std::vector<std::uint64_t> JobBlocks::next() {
  std::vector<std::uint64_t> jobs;
  while (cursor_ < total_ && jobs.size() < block_) {
    if (!selected_ || selected_(cursor_)) jobs.push_back(cursor_);
    ++cursor_;
  }
  return jobs;
}

struct JobRunner::Impl {
  const Study& study;
  const ModelInfo& model;
  const Plan& plan;
  std::vector<int> stored;
  std::vector<std::unique_ptr<Evaluator>> evaluators;  // one per thread
  std::vector<SolverStats> stats;
  ProgressLine progress;
  std::atomic<std::uint64_t> done{0};

  Impl(const Study& s, const ModelInfo& m, const Plan& p, int threads, bool show,
       std::uint64_t total, double interval)
      : study(s),
        model(m),
        plan(p),
        stored(stored_observable_indices(s, m)),
        stats(static_cast<std::size_t>(threads)),
        progress(show, total, interval) {
    for (int t = 0; t < threads; ++t) {
      evaluators.push_back(std::make_unique<Evaluator>(study, model));
    }
  }
};

JobRunner::JobRunner(const Study& study, const ModelInfo& model, const Plan& plan, int threads,
                     bool progress, std::uint64_t progress_total, double progress_interval)
    : impl_(std::make_unique<Impl>(study, model, plan, std::max(1, threads), progress,
                                   progress_total, progress_interval)) {}
JobRunner::~JobRunner() = default;
int JobRunner::threads() const { return static_cast<int>(impl_->evaluators.size()); }
void JobRunner::finish_progress() { impl_->progress.update(impl_->done, true); }

SolverStats JobRunner::totals() const {
  SolverStats total;
  for (const auto& s : impl_->stats) add_solver_stats(total, s);
  return total;
}

SweepSummary& SweepSummary::operator+=(const SweepSummary& next) {
  jobs += next.jobs;
  ok += next.ok;
  failed += next.failed;
  interrupted = interrupted || next.interrupted;
  seconds += next.seconds;
  sink_seconds += next.sink_seconds;
  add_solver_stats(totals, next.totals);
  return *this;
}

SweepSummary JobRunner::run(std::span<const std::uint64_t> jobs, const ResultSink& sink) {
  Impl& d = *impl_;
  SweepSummary outcome;
  std::mutex sink_mutex;  // rows reach the sink one at a time, in the order they finish
  std::string sink_error;
  std::atomic<bool> failed{false};
  const auto count = static_cast<std::int64_t>(jobs.size());
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads())
  for (std::int64_t k = 0; k < count; ++k) {
    // a stop request or a failing sink: start no new job (a resumed run does them)
    if (stop_requested() || failed) continue;
    const auto t = static_cast<std::size_t>(omp_get_thread_num());
    const std::uint64_t index = jobs[static_cast<std::size_t>(k)];
    const JobResult r =
        d.evaluators[t]->job(index, d.plan, d.stored, records_series(d.study, index), &d.stats[t]);
    if (r.status == JobStatus::interrupted) continue;  // abandoned: not a result
    {
      // Handing each row over as soon as it is finished keeps the journal exact: a kill
      // loses only the jobs in flight.
      const std::lock_guard lock(sink_mutex);
      const auto s0 = std::chrono::steady_clock::now();
      try {
        if (!failed) sink(std::span<const JobResult>(&r, 1));
      } catch (const std::exception& e) {
        sink_error = e.what();
        failed = true;
      }
      outcome.sink_seconds +=
          std::chrono::duration<double>(std::chrono::steady_clock::now() - s0).count();
      (r.status == JobStatus::ok ? outcome.ok : outcome.failed)++;
      ++outcome.jobs;
    }
    ++d.done;
    if (t == 0) d.progress.update(d.done);
  }
  if (!sink_error.empty()) throw StoreError(sink_error);
  return outcome;
}

SweepSummary run_sweep(const Study& study, const ModelInfo& model, const Plan& plan,
                       const ResultSink& sink, const SweepOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  const std::uint64_t to_run = options.selected ? options.selected_count : plan.job_count();
  JobRunner runner(study, model, plan, options.threads, options.progress, to_run,
                   options.progress_interval);
  JobBlocks blocks(plan.job_count(),
                   options.block_size ? options.block_size : default_block_size(options.threads),
                   options.selected);
  SweepSummary summary;
  for (auto jobs = blocks.next(); !jobs.empty() && !stop_requested(); jobs = blocks.next()) {
    summary += runner.run(jobs, sink);
  }
  runner.finish_progress();
  summary.interrupted = stop_requested() && summary.jobs < to_run;
  summary.totals = runner.totals();
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return summary;
}

}  // namespace oddsweep
