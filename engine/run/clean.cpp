// `oddsweep clean OUT`: the files a run leaves beside its output when it does not finish
// (killed, or interrupted and abandoned) are removed, so that the next run starts afresh:
// its journal OUT.journal (and the study copy and repair copy beside it), its partial file
// OUT.partial and its output lock OUT.lock. Refused while a run is live (a process holds the
// lock); the lock is taken for the time of the removal, so no run starts meanwhile. OUT itself
// is never touched, nor anything but a regular file of those names (a journal only when its
// content is one).
#include "run.hpp"

#include "error.hpp"
#include "exit_codes.hpp"
#include "journal.hpp"
#include "stages.hpp"

#include <cstdio>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace oddsweep {

namespace {

namespace fs = std::filesystem;

bool is_regular(const std::string& path) {
  std::error_code ec;
  return fs::is_regular_file(fs::symlink_status(path, ec));
}

bool exists(const std::string& path) {
  std::error_code ec;
  return fs::exists(fs::symlink_status(path, ec));
}

}  // namespace

int clean_run(const std::string& output, bool quiet) {
  for (const char* ending :
       {".journal", ".lock", ".partial", ".journal.study", ".journal.history"}) {
    const std::string end(ending);
    if (output.size() > end.size() &&
        output.compare(output.size() - end.size(), end.size(), end) == 0) {
      throw StudyError("clean " + output + ": give the run's results file (" +
                       output.substr(0, output.size() - end.size()) +
                       "), not one of its own files");
    }
  }
  const std::string journal = output + ".journal";
  const std::string lock_path = output + ".lock";
  const std::vector<std::string> beside = {journal_study_path(journal),
                                           journal_history_path(journal), journal + ".repair",
                                           output + ".partial"};
  const bool stale_lock = exists(lock_path);
  bool anything = stale_lock || exists(journal);
  for (const auto& path : beside) anything = anything || exists(path);
  if (!anything) {
    if (!quiet) {
      std::fprintf(stderr, "oddsweep: nothing to clean at %s (no journal, lock or partial file)\n",
                   output.c_str());
    }
    return exit_ok;
  }
  if (const std::string holder = lock_holder(output); !holder.empty()) {
    throw StateError("clean " + output + ": a live run writes it (" + holder + " holds " +
                     lock_path + "); stop it first (SIGTERM keeps its finished jobs) or let it " +
                     "finish (`oddsweep status " + output + "` follows it)");
  }
  const OutputLock lock(output);  // no run starts while the files go; removed with it
  std::vector<std::string> removed, left;
  if (exists(journal)) {
    if (!is_regular(journal) || run_file_by_content(journal) != "a run's journal") {
      left.push_back(journal + " (not a run's journal by its content)");
    } else {
      std::string jobs;
      try {
        jobs = ": " + std::to_string(summarize_journal(journal).jobs) +
               " finished jobs of an interrupted run";
      } catch (const Error&) {
        jobs = ": a damaged journal";
      }
      fs::remove(journal);
      removed.push_back(journal + jobs);
    }
  }
  for (const auto& path : beside) {
    if (!exists(path)) continue;
    if (!is_regular(path)) {
      left.push_back(path + " (not a regular file)");
      continue;
    }
    fs::remove(path);
    removed.push_back(path);
  }
  if (stale_lock) removed.push_back(lock_path + " (no process held it)");
  if (!quiet) {
    for (const auto& path : removed) std::fprintf(stderr, "oddsweep: removed %s\n", path.c_str());
    for (const auto& path : left) std::fprintf(stderr, "oddsweep: left %s\n", path.c_str());
    std::fprintf(stderr, "oddsweep: %s itself is as it was\n", output.c_str());
  }
  return exit_ok;
}

}  // namespace oddsweep
