// The one check of every command that writes a results file (run, merge, search, snapshot),
// made before it reads a row or creates a file: what its output may replace.
//
//   never, even with --overwrite: a file named as a run's own files are (OUT.journal,
//     OUT.journal.study, OUT.journal.repair, OUT.lock, OUT.partial), a file that is one by
//     its content (a journal's magic, an output lock), a file the command reads (the study
//     file, the calibration's data, a shard, the results searched), a study file (the
//     study's text, or any text that reads as a valid study: a live run's study file is known
//     only to its journal), a symbolic link, anything but a regular file;
//   never while a run is at the output: a live one (a process holds OUT.lock: named by pid
//     and host) or an interrupted one (OUT.journal is there), unless the command resumes it;
//   this study's own results of the same shard: replaced (a run again, a merge again);
//   a resumed run's output, whatever it holds: the run that made the journal was allowed to
//     replace it (its own results, --overwrite, or an extension in place with --reuse);
//   another study's results or any other file: only with --overwrite (a file that is not
//     a results file only when the command line names it).
#pragma once

#include "stages.hpp"

#include <string>
#include <utility>
#include <vector>

namespace oddsweep {

class ModelRegistry;
struct ResultsHeader;
struct Study;

/// Whether the output holds a finished results file of this study and shard.
enum class Existing { nothing, same_run, replaced };

/// How the command relates to what is at its output.
enum class Writing {
  new_file,     ///< a new results file: run, merge, search, snapshot
  resumed_run,  ///< run --resume of the output's journal, checked to be this study's
  retried_run,  ///< run --retry-failed of the output's own results (their study checked later)
};

/// What a command is about to write.
struct OutputRequest {
  std::string command;           ///< "run", "merge", "search", "snapshot": for messages
  std::string output;            ///< the file it writes
  const Study* study = nullptr;  ///< whose results it writes
  Shard shard;
  /// The files it reads, each with what it is ("the study file itself"): never replaced.
  std::vector<std::pair<std::string, std::string>> inputs;
  bool named = true;       ///< the command line names the output (not a study's own)
  bool overwrite = false;  ///< --overwrite
  Writing writing = Writing::new_file;
};

/// Refuses, before any work, an output the request must not replace (the rules above):
/// StudyError for a file that is never replaced or needs --overwrite, StateError for a live or
/// interrupted run at the output. Returns what the output holds.
Existing check_output(const OutputRequest& request, const ModelRegistry& registry);

/// Whether two paths name one existing file.
bool same_file(const std::string& a, const std::string& b);

/// What differs between the study that wrote `header` and `study`, for refusals.
std::string change_from(const ResultsHeader& header, const Study& study,
                        const ModelRegistry& registry);

}  // namespace oddsweep
