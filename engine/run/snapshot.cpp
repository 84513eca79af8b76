// Results while a sweep runs (snapshot.hpp).
#include "snapshot.hpp"

#include "error.hpp"
#include "journal.hpp"
#include "output_check.hpp"
#include "plan.hpp"
#include "safe_file.hpp"
#include "stages.hpp"
#include "store.hpp"
#include "study.hpp"

#include <algorithm>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <map>
#include <vector>

namespace oddsweep {

namespace {

/// ISO 8601 UTC of a Unix time, as the provenance writes times.
std::string iso_utc(std::time_t time) {
  std::tm tm{};
  gmtime_r(&time, &tm);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return text;
}

}  // namespace

int snapshot_results(const std::string& output, const std::string& snapshot, bool overwrite,
                     const ModelRegistry& registry, bool quiet, const std::string& command_line) {
  const std::string journal_path = output + ".journal";
  const std::string study_path = journal_path + ".study";
  std::error_code ec;
  if (!std::filesystem::exists(journal_path, ec)) {
    if (std::filesystem::exists(output, ec)) {
      throw StoreError(output + " is finished (no journal " + journal_path +
                       "): read the results file itself");
    }
    throw StoreError("no run at " + output + " (neither " + journal_path +
                     " nor the results file)");
  }
  std::string text;
  const std::string unreadable = read_regular_file(study_path, kMaxInputFileBytes, text);
  if (!unreadable.empty()) {
    throw StoreError("cannot open " + study_path + " (" + unreadable +
                     "), the study text of the run's journal: a run writes it as it starts");
  }
  const Study study = parse_study_text(text, study_path, registry);
  if (study.calibration && study.calibration->apply) {
    throw StudyError(study_path +
                     ": the study's calibration is applied, and the fitted values "
                     "its jobs ran at are not in the journal: wait for the results file");
  }
  const ModelInfo& model = registry.find(study.model);
  const Plan plan(study, model);
  const JournalHeader begun = read_journal_header(journal_path);
  OutputRequest request;
  request.command = "snapshot";
  request.output = snapshot;
  request.study = &study;
  request.shard = {begun.shard_index, begun.shard_count};
  request.inputs = {{journal_path, "the run's journal"}, {study_path, "the run's study copy"}};
  request.overwrite = overwrite;
  // Unlike a run's own results, an earlier snapshot is replaced only with --overwrite.
  if (check_output(request, registry) != Existing::nothing && !overwrite) {
    throw StudyError(snapshot + " exists: choose another snapshot file, or pass --overwrite");
  }

  // The latest record of each job, as the final file takes them.
  std::map<std::uint64_t, JobResult> latest;
  JournalDamage damage;
  const JournalHeader header = read_journal(
      journal_path, [&](JobResult&& r) { latest.insert_or_assign(r.index, std::move(r)); },
      &damage);
  if (header.study_sha256 != study.sha256 ||
      header.job_count != journal_job_count(plan, {header.shard_index, header.shard_count}) ||
      header.observable_count != study.observables.size()) {
    throw StudyError("the journal " + journal_path + " does not belong to the study text " +
                     study_path +
                     " beside it (another study's identity, job count or "
                     "observables)");
  }

  const Shard shard{header.shard_index, header.shard_count};
  ResultWriter writer(snapshot, study, model, plan, shard);
  constexpr std::size_t kBatchRows = 1024;
  std::vector<JobResult> batch;
  batch.reserve(std::min(kBatchRows, latest.size()));
  std::uint64_t refined = 0;
  for (auto& [index, row] : latest) {
    // A refinement's jobs are not in a snapshot: which points they are follows from the
    // whole run, which the finished file holds.
    if (index >= plan.grid_job_count()) {
      ++refined;
      continue;
    }
    batch.push_back(std::move(row));
    if (batch.size() == kBatchRows) {
      writer.write(batch);
      batch.clear();
    }
  }
  writer.write(batch);

  const std::uint64_t share = shard.size(plan.job_count());  // this journal's share of the jobs
  // The host and user are the snapshot's (who made this file, where); started is the run's.
  RunProvenance provenance = start_provenance(1, 1, command_line);
  provenance.started = iso_utc(static_cast<std::time_t>(header.started));
  provenance.finished = iso_utc(std::time(nullptr));
  provenance.study_text_sha256 = study.text_sha256;
  provenance.history = "snapshot of the journal " + journal_path + ": " +
                       std::to_string(latest.size() - refined) + " of " + std::to_string(share) +
                       " jobs";
  if (damage.stretches > 0 && !damage.only_torn_tail()) {
    provenance.history += "; " + damage.describe(journal_path);
  }
  if (refined > 0) {
    provenance.history += "; " + std::to_string(refined) + " refined jobs left out";
  }
  writer.write_provenance(provenance);
  writer.commit();
  if (!quiet) {
    std::fprintf(stderr, "oddsweep: wrote %s (%zu of %llu jobs)\n", snapshot.c_str(),
                 latest.size() - refined, static_cast<unsigned long long>(share));
  }
  return 0;
}

}  // namespace oddsweep
