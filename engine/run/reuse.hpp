// Studies that grow without recomputing: a job is known by what fixes its result, not by its
// index. That is the model, the integrator settings, the stored observables and every
// parameter value the job runs at (after the derived expressions), compared bit for bit, and
// the settings each row records it ran with (a retried row's are not the study's). A
// run given an earlier results file (`oddsweep run study.yaml --reuse OLD.h5`) takes over
// every row of OLD.h5 whose job it repeats, at whatever index the job has now, and computes
// only the others; the file it writes equals that of a run that computed every job.
#pragma once

#include "job_result.hpp"
#include "model.hpp"
#include "plan.hpp"

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <unordered_map>

namespace oddsweep {

struct Study;

/// The key of each job of one study: equal keys mean the same run, so the same row.
class JobKeys {
 public:
  JobKeys(const Study& study, const ModelInfo& model);
  /// The settings every job of the study shares (model, integrator, observables), in the
  /// study's canonical form: two studies can share rows only when these agree.
  const std::string& shared() const { return shared_; }
  /// The key of job `index` of the grid: its parameter values' bits. Empty for a job whose
  /// parameters the resolver refuses (it is computed again: it costs nothing).
  std::string key(std::uint64_t index);
  /// The key of the job at `axis_values` (a refined job's).
  std::string key_at(std::span<const double> axis_values);

 private:
  const Study& study_;
  Plan plan_;
  ParameterResolver resolver_;
  std::string shared_;
};

/// Throws StudyError, naming the difference, when `earlier` (the study of the results file
/// `file`) and `study` cannot share rows: another model, other integrator settings or
/// observables, or a calibration that is applied.
void require_shareable_jobs(const std::string& file, const Study& earlier, const Study& study);

/// The rows of an earlier results file, by job key.
class ReusableRows {
 public:
  /// Reads every row of `file`, which `earlier` wrote (a study of `model`), after
  /// require_shareable_jobs: the grid's and the refined ones.
  ReusableRows(const std::string& file, const Study& earlier, const Study& study,
               const ModelInfo& model);
  /// The earlier file's row of the job that job `index` of `study` repeats, as job `index`,
  /// with its series when `study` records them (nullopt when the earlier job recorded none,
  /// or when no earlier job is the same run).
  std::optional<JobResult> take(std::uint64_t index);
  /// The same for the job `index` at `axis_values` (a refined job: its point is not the
  /// grid's).
  std::optional<JobResult> take_at(std::uint64_t index, std::span<const double> axis_values);
  /// Rows read from the earlier file that can be taken over.
  std::uint64_t size() const { return rows_.size(); }
  /// Rows of the earlier file left out because they ran with other settings than the
  /// study's (recomputed by a --retry-failed with --rtol, --atol or --max-steps).
  std::uint64_t other_settings() const { return other_settings_; }

 private:
  struct Entry {
    JobResult row;
    bool recorded = false;  ///< the earlier study recorded this job's series
  };
  const Study& study_;
  std::optional<JobResult> take_key(std::uint64_t index, const std::string& key);
  JobKeys keys_;
  std::unordered_map<std::string, Entry> rows_;
  std::uint64_t other_settings_ = 0;
};

}  // namespace oddsweep
