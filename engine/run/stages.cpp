// The stages a results file goes through (run.hpp: calibrate -> sweep -> write -> search ->
// commit), and what they share with the orchestration: provenance, fault injection.
#include "stages.hpp"

#include "calibrate.hpp"
#include "error.hpp"
#include "evaluate.hpp"
#include "job_lyapunov.hpp"
#include "job_orbits.hpp"
#include "journal.hpp"
#include "plan.hpp"
#include "reuse.hpp"
#include "sample.hpp"
#include "sample_statistics.hpp"
#include "schedule.hpp"
#include "search.hpp"
#include "stop.hpp"
#include "study.hpp"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <iomanip>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <mutex>
#include <optional>
#include <sstream>
#include <unordered_map>
#include <unordered_set>

namespace oddsweep {

namespace {

std::string utc_now() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

std::string host_name() {
  char buf[256] = {0};
  if (gethostname(buf, sizeof buf - 1) != 0) return "unknown";
  return buf;
}

}  // namespace

void keep_sampled(std::vector<double>& sampled, const JobResult& r, std::uint64_t jobs) {
  const std::size_t width = r.observables.size();
  if (sampled.empty()) sampled.assign(jobs * width, std::numeric_limits<double>::quiet_NaN());
  const bool ok = r.status == JobStatus::ok;
  for (std::size_t o = 0; o < width; ++o) {
    sampled[r.index * width + o] = ok ? r.observables[o] : std::numeric_limits<double>::quiet_NaN();
  }
}

void fault_point(const char* point, std::uint64_t count) {
  static const char* fault = std::getenv("ODDSWEEP_FAULT");
  if (!fault) return;
  const std::string want(fault);
  const auto colon = want.find(':');
  if (want.substr(0, colon) != point) return;
  if (colon != std::string::npos && std::stoull(want.substr(colon + 1)) != count) return;
  const char* signal = std::getenv("ODDSWEEP_FAULT_SIGNAL");
  const std::string name = signal ? signal : "KILL";
  std::raise(name == "TERM" ? SIGTERM : name == "INT" ? SIGINT : SIGKILL);
}

std::string journal_study_path(const std::string& journal_path) { return journal_path + ".study"; }

std::string journal_history_path(const std::string& journal_path) {
  return journal_path + ".history";
}

std::uint64_t journal_job_count(const Plan& plan, const Shard& shard) {
  return shard.count > 1 ? plan.grid_job_count() : plan.job_capacity();
}

RunProvenance start_provenance(int threads, int ranks, const std::string& command) {
  RunProvenance provenance;
  provenance.host = host_name();
  if (const char* user = std::getenv("USER")) provenance.user = user;
  provenance.started = utc_now();
  provenance.threads = threads;
  provenance.ranks = ranks;
  provenance.command_line = command;
  return provenance;
}

/// Stage "write": the rows into the results file being built (a later row of a job replaces an
/// earlier one, as a retried job's does); the file stays partial until commit_results.
RowsWritten write_rows(ResultWriter& writer, const Plan& plan, const RowSource& rows, bool quiet) {
  RowsWritten written;
  // Whether each job's latest row failed: one bit a job is all the run keeps per job, and
  // the message of each failed one.
  std::vector<bool> failed(plan.job_count(), false);
  std::unordered_map<std::uint64_t, std::string> failure_messages;
  // A batch holds each job at most once: a job's second row starts a new batch. Once it
  // holds kBatchRows rows it ends where the chunk of its latest row ends (chunk_end), so that
  // a journal in job order (one thread) is written a whole chunk a batch: one rectangle,
  // which HDF5 maps to its chunk as a whole, where a batch across rows of the grid is a union
  // of rectangles mapped element by element (a fifth of the build, measured). At most
  // kMaxBatchRows, whatever the order.
  constexpr std::size_t kBatchRows = 1024;
  constexpr std::size_t kMaxBatchRows = 4 * 4096;
  std::unordered_set<std::uint64_t> in_batch;
  in_batch.reserve(kMaxBatchRows);
  std::vector<JobResult> batch;
  std::uint64_t batch_end = 0;  ///< where the batch ends, once it holds kBatchRows rows
  const auto flush = [&] {
    writer.write(batch);
    batch.clear();
    in_batch.clear();
  };
  const auto full = [&](std::uint64_t next) {
    if (batch.size() < kBatchRows) return false;
    if (batch.size() == kBatchRows) batch_end = chunk_end(plan, batch.back().index);
    return batch.size() >= kMaxBatchRows || next >= batch_end || next < batch.front().index;
  };
  rows([&](JobResult&& r) {
    if (stop_requested()) throw Interrupted("stopped while the results file was written");
    if (plan.sample()) keep_sampled(written.sampled, r, plan.job_count());
    failed[r.index] = r.status != JobStatus::ok && r.status != JobStatus::not_run;
    if (failed[r.index]) {
      failure_messages[r.index] = r.message;
    } else {
      failure_messages.erase(r.index);
    }
    if (r.index >= plan.grid_job_count()) {
      written.refined.insert_or_assign(r.index, std::move(r));
      ++written.rows;
      return;
    }
    if (in_batch.contains(r.index) || full(r.index)) flush();
    in_batch.insert(r.index);
    batch.push_back(std::move(r));
    if (++written.rows == plan.job_count() / 2) {
      flush();
      fault_point("while_writing");
    }
  });
  flush();
  written.failed = static_cast<std::uint64_t>(std::count(failed.begin(), failed.end(), true));
  if (!quiet && !failure_messages.empty()) {
    std::fprintf(stderr, "oddsweep: %s", failure_report(failure_messages).c_str());
  }
  return written;
}

SweepSummary refine_stage(Refinement& refinement, Plan& plan, const Study& study,
                          const ModelInfo& model, const std::function<double(std::uint64_t)>& value,
                          const std::vector<bool>& done,
                          const std::function<void(std::uint64_t, std::uint64_t)>& take_over,
                          const ResultSink& sink, const SweepOptions& options,
                          const MpiSession& mpi, bool quiet) {
  SweepSummary total;
  const auto t0 = std::chrono::steady_clock::now();
  for (;;) {
    const std::uint64_t first = plan.job_count();
    const auto points = share_points(refinement.next_level(value), plan.axes().size(), mpi);
    if (points.empty()) break;
    plan.append_points(points);
    if (take_over) take_over(first, plan.job_count());
    SweepOptions level = options;
    level.selected = [&](std::uint64_t i) { return i >= first && !done[i]; };
    level.selected_count = 0;
    for (std::uint64_t i = first; i < plan.job_count(); ++i) level.selected_count += !done[i];
    const SweepSummary s = run_distributed_sweep(study, model, plan, sink, level, mpi);
    total += s;
    if (!quiet) {
      std::fprintf(stderr, "oddsweep: refinement level %d: %zu points, %llu run (%llu ok)\n",
                   refinement.levels(), points.size(), static_cast<unsigned long long>(s.jobs),
                   static_cast<unsigned long long>(s.ok));
    }
    if (s.interrupted) {
      share_points({}, plan.axes().size(), mpi);  // the workers wait for the next level
      break;
    }
  }
  // the levels' wall time, with the sharing of their points
  total.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!quiet && !total.interrupted) {
    std::fprintf(stderr,
                 "oddsweep: refinement: %d level(s), %llu refined jobs beside the grid's %llu "
                 "(%s) in %.3f s\n",
                 refinement.levels(), static_cast<unsigned long long>(refinement.refined_jobs()),
                 static_cast<unsigned long long>(refinement.grid_jobs()),
                 refinement.stop_reason().c_str(), total.seconds);
  }
  return total;
}

void refine_worker(Plan& plan, const Study& study, const ModelInfo& model,
                   const SweepOptions& options, const MpiSession& mpi) {
  for (;;) {
    const auto points = share_points({}, plan.axes().size(), mpi);
    if (points.empty()) return;
    plan.append_points(points);
    run_distributed_sweep(study, model, plan, {}, options, mpi);
  }
}

JournaledJobs::JournaledJobs(const Study& study, std::uint64_t job_count)
    : done_(job_count, false),
      refined_observable_(study.refine ? static_cast<int>(std::find(study.observables.begin(),
                                                                    study.observables.end(),
                                                                    study.refine->observable) -
                                                          study.observables.begin())
                                       : -1),
      values_(refined_observable_ >= 0 ? job_count : 0, std::numeric_limits<double>::quiet_NaN()) {}

void JournaledJobs::mark_done(const JobResult& r) {
  if (!done_[r.index]) ++already_;
  done_[r.index] = true;
  note_value(r);
}

void JournaledJobs::note_value(const JobResult& r) {
  if (refined_observable_ < 0) return;
  values_[r.index] = r.status == JobStatus::ok
                         ? r.observables[static_cast<std::size_t>(refined_observable_)]
                         : std::numeric_limits<double>::quiet_NaN();
}

std::uint64_t take_over_stage(ReusableRows& reusable, const std::string& file, const Plan& plan,
                              const Shard& shard, JournalWriter& journal, JournaledJobs& jobs,
                              bool quiet) {
  std::uint64_t reused = 0;
  for (std::uint64_t i = 0; i < plan.job_count(); ++i) {
    if (!shard.selects(i) || jobs.done()[i]) continue;
    if (auto row = reusable.take(i)) {
      journal.append(*row);
      jobs.mark_done(*row);
      ++reused;
    }
  }
  if (!quiet) {
    std::uint64_t computed = 0;
    for (std::uint64_t i = 0; i < plan.job_count(); ++i) {
      computed += shard.selects(i) && !jobs.done()[i];
    }
    std::fprintf(stderr, "oddsweep: reused %llu rows of %s; computing %llu new jobs%s\n",
                 static_cast<unsigned long long>(reused), file.c_str(),
                 static_cast<unsigned long long>(computed),
                 plan.job_count() < plan.job_capacity() ? " (then the refinement's)" : "");
    if (reusable.other_settings() > 0) {
      std::fprintf(stderr,
                   "oddsweep: %llu rows of %s ran with a retry's settings, not the "
                   "study's: they are computed again\n",
                   static_cast<unsigned long long>(reusable.other_settings()), file.c_str());
    }
  }
  return reused;
}

SweptJobs sweep_stage(const Study& study, const ModelInfo& model, Plan& plan, const Shard& shard,
                      Refinement* refinement, JournalWriter& journal, JournaledJobs& jobs,
                      ReusableRows* reusable, SweepOptions options, const MpiSession& mpi,
                      bool quiet) {
  SweptJobs swept;
  for (std::uint64_t i = 0; i < plan.job_count(); ++i) {
    swept.to_run += shard.selects(i) && !jobs.done()[i];
  }
  std::uint64_t journaled = 0;
  fault_point("after_records", journaled);
  options.selected = [&](std::uint64_t i) { return shard.selects(i) && !jobs.done()[i]; };
  options.selected_count = swept.to_run;
  const ResultSink sink = [&](std::span<const JobResult> results) {
    for (const auto& r : results) {
      journal.append(r);
      jobs.note_value(r);
      fault_point("after_records", ++journaled);
    }
  };
  swept.summary = run_distributed_sweep(study, model, plan, sink, options, mpi);
  if (!refinement) return swept;
  if (swept.summary.interrupted) {
    share_points({}, plan.axes().size(), mpi);  // the workers wait for a level
    return swept;
  }
  // The sink marks nothing done: a level's jobs are new, or done in the journal already.
  // A level's jobs that the --reuse file holds (a shallower refinement's) are taken over.
  std::uint64_t reused_refined = 0;
  const auto take_over = [&](std::uint64_t first, std::uint64_t end) {
    for (std::uint64_t i = first; reusable && i < end; ++i) {
      if (jobs.done()[i]) continue;
      if (auto row = reusable->take_at(i, plan.axis_values(i))) {
        journal.append(*row);
        jobs.mark_done(*row);
        ++reused_refined;
      }
    }
  };
  swept.summary += refine_stage(
      *refinement, plan, study, model, [&](std::uint64_t job) { return jobs.value(job); },
      jobs.done(), take_over, sink, options, mpi, quiet);
  if (reusable) swept.reused_refined = reused_refined;
  for (std::uint64_t i = plan.grid_job_count(); i < plan.job_count(); ++i) {
    swept.to_run += !jobs.done()[i];
  }
  return swept;
}

void write_refined_table(ResultWriter& writer, const Study& study, const Plan& plan,
                         const Refinement* refinement,
                         const std::map<std::uint64_t, JobResult>& rows, const std::string& why) {
  if (!study.refine) return;
  RefinedTable table;
  for (const auto& axis : plan.axes()) table.axes.push_back(axis.name);
  table.ran = refinement != nullptr;
  if (!refinement) {
    table.stop_reason = why;
    writer.write_refined(table, study);
    return;
  }
  table.level_count = refinement->levels();
  table.budget_reached = refinement->budget_reached();
  table.stop_reason = refinement->stop_reason();
  for (std::uint64_t job = plan.grid_job_count(); job < plan.job_count(); ++job) {
    table.points.push_back(plan.axis_values(job));
    table.levels.push_back(refinement->level_of(job));
    const auto found = rows.find(job);
    if (found == rows.end()) {
      throw Error("refined job " + std::to_string(job) +
                  " has no row (a bug: every level is "
                  "run before the file is written)");
    }
    table.rows.push_back(found->second);
  }
  writer.write_refined(table, study);
}

/// Stage "search": the study's threshold, located over the same models as the jobs (it reads
/// no row), as the /threshold group of the file being built. A threshold not found is stored
/// too (found = 0 and why): the jobs are never lost to it. A shard has no threshold: the
/// merge of the shards searches, once. Returns where and why it was not found ("" when every
/// point found it, or when there is nothing to search): the caller exits with
/// exit_search_failed then, as a failed job exits with exit_jobs_failed.
std::string search_stage(ResultWriter& writer, const Study& study, const ModelInfo& model,
                         const Plan& plan, const Shard& shard, int threads, bool quiet,
                         ThresholdResult* searched) {
  if (!study.threshold || shard.count > 1) return {};
  const auto t0 = std::chrono::steady_clock::now();
  fault_point("while_searching");
  const ThresholdResult threshold = search_threshold(study, model, plan, threads);
  // points a stop request left unsearched are not "not found": the search runs again on resume
  if (stop_requested()) throw Interrupted("stopped during the threshold search");
  writer.write_threshold(threshold);
  if (searched != nullptr) *searched = threshold;
  if (!quiet) {
    const double secs =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (plan.sample()) {  // a search per draw: how many found, not every draw
      const auto found = std::count_if(threshold.points.begin(), threshold.points.end(),
                                       [](const ThresholdPoint& p) { return p.found; });
      std::fprintf(stderr, "oddsweep: threshold %s found at %ld of %zu draws\n",
                   threshold.spec.parameter.c_str(), static_cast<long>(found),
                   threshold.points.size());
    }
    for (const auto& p : threshold.points) {
      if (plan.sample()) break;
      // "threshold Q = 2.6: kappa_a = 0.021843": the curve point, then the threshold
      const std::string at = p.axis_values.empty() ? "" : point_name(threshold, p) + ": ";
      if (p.found) {
        std::fprintf(stderr, "oddsweep: threshold %s%s = %.6g (%s, %d evaluations%s)\n", at.c_str(),
                     threshold.spec.parameter.c_str(), p.value, threshold.algorithm.c_str(),
                     p.evaluations, p.hopf ? ", Hopf" : "");
      } else {
        std::fprintf(stderr, "oddsweep: threshold %s%s not found in [%.6g, %.6g]: %s\n", at.c_str(),
                     threshold.spec.parameter.c_str(), threshold.spec.lower, threshold.spec.upper,
                     p.message.c_str());
      }
    }
    std::fprintf(stderr, "oddsweep: threshold search %.3f s\n", secs);
  }
  return threshold_failure(threshold);
}

namespace {

/// The statistics of one output whose values are `values[g * S + s]` over G points of `axes`
/// and the S sample points: the moments over the draws (a saltelli design's A and B points),
/// the indices of a saltelli design.
SensitivityOutput output_statistics(const Study& study, const Plan& plan, std::string name,
                                    std::string units, std::string long_name,
                                    std::vector<Axis> axes, const std::vector<double>& values,
                                    std::uint64_t tag) {
  const SampleSpec& spec = *study.sample;
  const SampleDesign& design = *plan.sample();
  const std::uint64_t draws = design.size();
  const std::uint64_t points = values.size() / draws;
  const bool saltelli = spec.design == SampleDesignKind::saltelli;
  SensitivityOutput out{
      std::move(name), std::move(units), std::move(long_name), std::move(axes), {}, {}};
  constexpr std::uint64_t kSummaryTag = 0x73756d6d61727900, kIndicesTag = 0x696e646963657300;
  for (std::uint64_t g = 0; g < points; ++g) {
    const std::span<const double> y(values.data() + g * draws, draws);
    std::vector<double> moments;
    for (std::uint64_t s = 0; s < draws; ++s) {
      if (!saltelli || design.block(s) <= 1) moments.push_back(y[s]);
    }
    const std::uint64_t stream = splitmix64(spec.seed, tag * points + g);
    out.summary.push_back(summarize(moments, spec.quantiles, spec.bootstrap, stream ^ kSummaryTag));
    if (saltelli) {
      out.indices.push_back(sobol_indices(y, spec.inputs.size(), spec.bootstrap, spec.confidence,
                                          stream ^ kIndicesTag));
    }
  }
  return out;
}

}  // namespace

void sensitivity_stage(ResultWriter& writer, const Study& study, const ModelInfo& model,
                       const Plan& plan, const Shard& shard, const RowsWritten& written,
                       const ThresholdResult* threshold, bool quiet) {
  if (!study.sample || shard.count > 1) return;
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<SensitivityOutput> outputs;
  std::vector<Axis> grid_axes = plan.axes();
  if (plan.combine() == Combine::zip && !grid_axes.empty()) {
    Axis job{"job", {}};
    for (std::uint64_t g = 0; g < plan.grid_point_count(); ++g) {
      job.values.push_back(static_cast<double>(g));
    }
    grid_axes = {std::move(job)};
  }
  const std::size_t width = study.observables.size();
  for (std::size_t o = 0; o < width; ++o) {
    std::vector<double> values(plan.job_count(), std::numeric_limits<double>::quiet_NaN());
    if (!written.sampled.empty()) {
      for (std::uint64_t j = 0; j < plan.job_count(); ++j)
        values[j] = written.sampled[j * width + o];
    }
    const QuantitySpec& spec =
        model.observables[static_cast<std::size_t>(model.observable_index(study.observables[o]))];
    outputs.push_back(output_statistics(study, plan, study.observables[o], spec.unit, spec.doc,
                                        grid_axes, values, o));
  }
  if (threshold != nullptr) {
    std::vector<double> values;
    for (const ThresholdPoint& p : threshold->points) {
      values.push_back(p.found ? p.value : std::numeric_limits<double>::quiet_NaN());
    }
    std::vector<Axis> axes = threshold->curve_axes;
    axes.pop_back();  // the sample, over which the statistics run
    const std::string& parameter = threshold->spec.parameter;
    const int index = model.parameter_index(parameter);
    const std::string units =
        index >= 0 ? model.parameters[static_cast<std::size_t>(index)].unit : std::string("1");
    outputs.push_back(output_statistics(study, plan, "threshold", units,
                                        "threshold " + parameter + "* of each draw",
                                        std::move(axes), values, width));
  }
  writer.write_sensitivity(outputs, study);
  if (!quiet) {
    const double secs =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::fprintf(stderr, "oddsweep: sensitivity of %zu output(s) over %llu sample points %.3f s\n",
                 outputs.size(), static_cast<unsigned long long>(plan.sample()->size()), secs);
  }
}

/// Stage "orbit": every grid job's periodic orbit (engine/orbit/job_orbits.hpp) as the /orbit
/// group. An orbit that does not converge is a row with its reason: nothing is thrown for it.
/// A shard has none: the merge of the shards computes them, once, as it searches.
void orbit_stage(ResultWriter& writer, const Study& study, const ModelInfo& model, const Plan& plan,
                 const Shard& shard, int threads, bool quiet) {
  if (!study.orbit || shard.count > 1) return;
  const auto t0 = std::chrono::steady_clock::now();
  // A long branch (a climbing wheel's: minutes) tells its progress every kProgressFileSeconds.
  std::mutex told;
  auto last_told = t0;
  const BranchProgress progress = [&](std::size_t branch, std::size_t points, double p) {
    const std::lock_guard lock(told);
    const auto now = std::chrono::steady_clock::now();
    if (now - last_told < std::chrono::duration<double>(kProgressFileSeconds)) return;
    last_told = now;
    std::fprintf(stderr, "oddsweep: branch %zu: %zu points, %s = %.6g\n", branch + 1, points,
                 study.orbit->continuation->parameter.c_str(), p);
  };
  const OrbitTable table =
      job_orbits(study, model, plan, threads,
                 quiet || !study.orbit->continuation ? BranchProgress{} : progress);
  if (stop_requested()) throw Interrupted("stopped during the orbits");
  writer.write_orbits(table);
  if (!quiet) {
    const double secs =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::fprintf(stderr, "oddsweep: %s, %.3f s\n", orbit_summary(table).c_str(), secs);
    for (const std::string& line : branch_summaries(table)) {
      std::fprintf(stderr, "oddsweep:   %s\n", line.c_str());
    }
  }
}

/// Stage "lyapunov": every grid job's largest Lyapunov exponent, drift rate and return map
/// (engine/orbit/job_lyapunov.hpp) as the /lyapunov group; a failed integration is a row with
/// its reason. A shard has none: the merge of the shards computes them, once.
void lyapunov_stage(ResultWriter& writer, const Study& study, const ModelInfo& model,
                    const Plan& plan, const Shard& shard, int threads, bool quiet) {
  if (!study.lyapunov || shard.count > 1) return;
  const auto t0 = std::chrono::steady_clock::now();
  const LyapunovTable table = job_lyapunovs(study, model, plan, threads);
  if (stop_requested()) throw Interrupted("stopped during the Lyapunov exponents");
  writer.write_lyapunov(table);
  if (!quiet) {
    const double secs =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::fprintf(stderr, "oddsweep: %s, %.3f s\n", lyapunov_summary(table).c_str(), secs);
  }
}

/// The last step of a results file: its provenance, then the fsync and the rename into place.
void commit_results(ResultWriter& writer, const std::string& output, const Study& study,
                    RunProvenance provenance, bool quiet) {
  provenance.study_text_sha256 = study.text_sha256;
  provenance.finished = utc_now();
  writer.write_provenance(provenance);
  fault_point("before_rename");
  // The last moment a stop request is honoured: once renamed, the file is the run's result.
  if (stop_requested()) throw Interrupted("stopped before the results file was renamed into place");
  writer.commit();
  fault_point("after_rename");
  if (!quiet) std::fprintf(stderr, "oddsweep: wrote %s\n", output.c_str());
}

/// Stage "calibrate": the study's calibration, where it is needed: always with apply: true
/// (the sweep needs the fit; every rank and shard fits for itself, and since the fit is
/// deterministic they agree), else only where a file gets its /calibration group (`record`:
/// shards too, so that `merge` copies it instead of fitting again). With apply the fit becomes
/// the study's values before any job runs (SearchError when it did not converge or ends on a
/// bound); without, such a fit is a warning and the file says so.
std::optional<CalibrationResult> calibration_stage(Study& study, const ModelInfo& model,
                                                   int threads, bool record, bool quiet) {
  if (!study.calibration || !(study.calibration->apply || record)) return std::nullopt;
  const auto t0 = std::chrono::steady_clock::now();
  fault_point("while_calibrating");
  CalibrationResult result = fit_calibration(study, model, threads);
  if (!quiet) {
    std::string fitted;
    for (const auto& p : result.parameters) {
      char value[32];
      std::snprintf(value, sizeof value, "%.12g", p.value);
      fitted += (fitted.empty() ? "" : ", ") + p.name + " = " + value;
    }
    std::fprintf(stderr, "oddsweep: calibration %s (%s, %s, %d evaluations, loss %.3g) in %.3f s\n",
                 fitted.c_str(), result.algorithm.c_str(), result.nlopt_result.c_str(),
                 result.evaluations, result.loss,
                 std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  if (study.calibration->apply) {
    study = apply_calibration(study, result);
  } else if (!result.usable() && !quiet) {
    std::fprintf(stderr, "oddsweep: warning: calibration: %s\n", result.message.c_str());
  }
  return result;
}

}  // namespace oddsweep
