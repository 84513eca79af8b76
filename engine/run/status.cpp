// `oddsweep status OUT`: a run in progress or interrupted, from its journal and lock.
#include "run.hpp"

#include "error.hpp"
#include "exit_codes.hpp"
#include "journal.hpp"
#include "json.hpp"
#include "plan.hpp"
#include "safe_file.hpp"
#include "stages.hpp"
#include "store.hpp"
#include "study.hpp"

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <iostream>

namespace oddsweep {

int print_status(const std::string& output, const ModelRegistry& registry, bool json) {
  const std::string journal_path = output + ".journal";
  std::error_code ec;  // a symbolic-link loop or an unreadable folder is "not there"
  if (!std::filesystem::exists(journal_path, ec)) {
    if (std::filesystem::exists(output, ec)) {
      if (json) {
        // the summary's object, its state in front (throws before a word is out)
        const std::string summary = summarize_results_json(output);
        std::cout << "{\"schema\":\"oddsweep.status/1\",\"output\":" << json_quoted(output)
                  << ",\"state\":\"finished\",\"results\":" << summary.substr(0, summary.size() - 1)
                  << "}\n";
        return exit_ok;
      }
      const std::string summary = summarize_results(output);  // throws before a word is out
      std::cout << output << ": finished\n" << summary;
      return exit_ok;
    }
    throw StoreError("no run at " + output + " (neither " + journal_path +
                     " nor the results file)");
  }
  const JournalSummary journaled = summarize_journal(journal_path);
  const JournalHeader& h = journaled.header;
  const std::uint64_t records = journaled.jobs;
  const std::uint64_t failed = journaled.failed;
  const Shard shard{h.shard_index, h.shard_count};
  // A refining run's journal spans the grid's jobs and the indices its refinement may use:
  // the study beside it says how many are the grid's (a study it cannot read: all of them).
  std::uint64_t grid = h.job_count;
  std::string study_text;
  if (read_regular_file(journal_study_path(journal_path), kMaxInputFileBytes, study_text).empty()) {
    try {
      const Study study = parse_study_text(study_text, journal_study_path(journal_path), registry);
      if (study.refine) grid = Plan(study, registry.find(study.model)).grid_job_count();
    } catch (const Error&) {
      // another version's study: count as the journal does
    }
  }
  const bool refines = grid != h.job_count;
  const std::uint64_t total = shard.size(grid);
  const std::uint64_t left = total - std::min(total, records);
  const std::string holder = lock_holder(output);
  const auto modified = std::filesystem::last_write_time(journal_path, ec);
  const auto modified_unix = std::chrono::duration_cast<std::chrono::seconds>(
                                 (modified - std::filesystem::file_time_type::clock::now()) +
                                 std::chrono::system_clock::now().time_since_epoch())
                                 .count();
  const double elapsed = static_cast<double>(modified_unix - h.started);
  const double rate = elapsed > 0 ? static_cast<double>(records) / elapsed : 0.0;
  const bool eta_known = rate > 0 && !holder.empty() && !refines;
  if (json) {
    JsonWriter out;
    out.begin_object();
    out.key("schema").value("oddsweep.status/1");
    out.key("output").value(output);
    out.key("state").value(holder.empty() ? "interrupted" : "running");
    out.key("holder");
    if (holder.empty()) {
      out.null();
    } else {
      out.value(holder);
    }
    out.key("done").value(records).key("failed").value(failed);
    out.key("grid_jobs").value(total);
    out.key("refined_capacity").value(refines ? h.job_count - grid : std::uint64_t{0});
    out.key("left");
    if (refines) {
      out.null();
    } else {
      out.value(left);
    }
    out.key("shard").begin_object().key("index").value(std::uint64_t{h.shard_index});
    out.key("count").value(std::uint64_t{h.shard_count}).end_object();
    out.key("damaged_bytes")
        .value(journaled.damage.stretches > 0 ? journaled.damage.dropped_bytes : std::uint64_t{0});
    out.key("rate").value(rate > 0 ? rate : std::nan(""));
    out.key("eta_seconds").value(eta_known ? static_cast<double>(left) / rate : std::nan(""));
    out.end_object();
    std::cout << out.text();
    return exit_ok;
  }
  std::cout << output << ": "
            << (holder.empty() ? "interrupted (resume with --resume)" : "running, " + holder)
            << "\n  jobs: " << records << " done (" << failed << " failed), ";
  if (refines) {
    std::cout << "of the grid's " << total << " and up to " << h.job_count - grid
              << " refined ones";
  } else {
    std::cout << left << " left of " << total;
  }
  if (h.shard_count > 1) std::cout << " in shard " << h.shard_index << "/" << h.shard_count;
  std::cout << "\n";
  if (journaled.damage.stretches > 0)
    std::cout << "  " << journaled.damage.describe(journal_path) << "\n";
  if (rate > 0) {
    std::cout << "  rate: " << format_value(rate) << " jobs/s";
    if (eta_known) std::cout << ", ETA " << format_value(static_cast<double>(left) / rate) << " s";
    std::cout << "\n";
  }
  return exit_ok;
}

}  // namespace oddsweep
