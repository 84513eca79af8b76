#include "reuse.hpp"

#include "error.hpp"
#include "evaluate.hpp"
#include "identity.hpp"
#include "store.hpp"
#include "study.hpp"

#include <algorithm>
#include <cstring>

namespace oddsweep {

namespace {

/// The canonical sections that every job of a study shares and that fix its result besides
/// its parameter values (identity.hpp lists the sections).
std::string shared_sections(const Study& study) {
  std::string out;
  for (const auto& [name, text] : canonical_sections(study)) {
    if (name == "model" || name == "integrator" || name == "observables") {
      out += name + "\n" + text + "\n";
    }
  }
  return out;
}

/// A calibration with apply: true gives the jobs values fitted at run time, which the earlier
/// file's jobs need not share.
void require_no_applied_calibration(const Study& study, const std::string& which) {
  if (study.calibration && study.calibration->apply) {
    throw StudyError("--reuse: " + which +
                     " applies a calibration (calibrate.apply: true), "
                     "whose fit is redone by every run: run it without --reuse");
  }
}

}  // namespace

JobKeys::JobKeys(const Study& study, const ModelInfo& model)
    : study_(study),
      plan_(study, model),
      resolver_(study, model),
      shared_(shared_sections(study)) {}

std::string JobKeys::key(std::uint64_t index) { return key_at(plan_.axis_values(index)); }

std::string JobKeys::key_at(std::span<const double> axis_values) {
  std::vector<double> values;
  try {
    values = resolver_.resolve(axis_values);
  } catch (const ModelError&) {
    return {};
  }
  std::string bits(values.size() * sizeof(double), '\0');
  std::memcpy(bits.data(), values.data(), bits.size());
  return bits;
}

void require_shareable_jobs(const std::string& file, const Study& earlier, const Study& study) {
  if (earlier.model != study.model) {
    throw StudyError("--reuse " + file + ": its jobs ran the model '" + earlier.model +
                     "', this study's is '" + study.model + "'");
  }
  require_no_applied_calibration(study, "the study");
  require_no_applied_calibration(earlier, "the study of " + file);
  if (shared_sections(earlier) != shared_sections(study)) {
    throw StudyError("--reuse " + file +
                     ": its jobs ran with other integrator settings or "
                     "other observables (" +
                     describe_study_change(earlier, study) +
                     "), so none of them is a job of this study");
  }
}

ReusableRows::ReusableRows(const std::string& file, const Study& earlier, const Study& study,
                           const ModelInfo& model)
    : study_(study), keys_(study, model) {
  require_shareable_jobs(file, earlier, study);
  JobKeys earlier_keys(earlier, model);
  const bool same_series = earlier.record.has_value() == study.record.has_value() &&
                           (!study.record || earlier.record->series == study.record->series);
  // A row that a --retry-failed recomputed with other tolerances or another step budget is
  // not a job of the study's settings: it is computed again.
  const RowSettings own = row_settings(study.integrator);
  read_results(file, earlier, model, [&](JobResult&& row) {
    if (row.status == JobStatus::not_run) return;
    if (row.settings != own) {
      ++other_settings_;
      return;
    }
    std::string key = earlier_keys.key(row.index);
    if (key.empty()) return;
    const bool recorded = same_series && records_series(earlier, row.index);
    rows_.insert_or_assign(std::move(key), Entry{std::move(row), recorded});
  });
  // A refined job records no series; its key comes from its point (a grid row of the same
  // run, with its series, is kept).
  read_refined_results(file, earlier, model, [&](JobResult&& row, std::vector<double>&& point) {
    if (row.status == JobStatus::not_run) return;
    if (row.settings != own) {
      ++other_settings_;
      return;
    }
    std::string key = earlier_keys.key_at(point);
    if (key.empty()) return;
    rows_.try_emplace(std::move(key), Entry{std::move(row), false});
  });
}

std::optional<JobResult> ReusableRows::take(std::uint64_t index) {
  return take_key(index, keys_.key(index));
}

std::optional<JobResult> ReusableRows::take_at(std::uint64_t index,
                                               std::span<const double> axis_values) {
  return take_key(index, keys_.key_at(axis_values));
}

std::optional<JobResult> ReusableRows::take_key(std::uint64_t index, const std::string& key) {
  if (key.empty()) return std::nullopt;
  const auto found = rows_.find(key);
  if (found == rows_.end()) return std::nullopt;
  const bool wanted = records_series(study_, index);
  if (wanted && !found->second.recorded) return std::nullopt;
  JobResult row = found->second.row;
  row.index = index;
  if (!wanted) {
    row.series.clear();
    row.series_times.clear();
  }
  return row;
}

}  // namespace oddsweep
