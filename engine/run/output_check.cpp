// What a command's output may replace (output_check.hpp).
#include "output_check.hpp"

#include "error.hpp"
#include "identity.hpp"
#include "journal.hpp"
#include "safe_file.hpp"
#include "store.hpp"
#include "study.hpp"

#include <exception>
#include <filesystem>

namespace oddsweep {

namespace {

namespace fs = std::filesystem;

/// The endings of a run's own files beside its output OUT (journal_study_path,
/// journal_history_path, the journal's repair copy, OutputLock, ResultWriter's partial file),
/// with what each is.
constexpr std::pair<const char*, const char*> kRunFileEndings[] = {
    {".journal", "a run's journal"},
    {".journal.study", "the study copy beside a run's journal"},
    {".journal.history", "the history beside a run's journal"},
    {".journal.repair", "the repair copy of a run's journal"},
    {".lock", "a run's output lock"},
    {".partial", "the results file a run is building"},
};

/// What a run's own file named like `output` would be, or "".
std::string run_file_by_name(const std::string& output) {
  const std::string name = fs::path(output).filename().string();
  const char* kind = nullptr;
  std::size_t longest = 0;
  for (const auto& [ending, what] : kRunFileEndings) {
    const std::size_t n = std::char_traits<char>::length(ending);
    if (name.size() > n && n > longest && name.compare(name.size() - n, n, ending) == 0) {
      kind = what;
      longest = n;
    }
  }
  return kind ? kind : "";
}

/// Whether the file at `path` is a study file: it holds `study`'s text, or any text this
/// build reads as a valid study (a live run's study file, say, whose run only its journal
/// names).
bool is_study_file(const std::string& path, const Study& study, const ModelRegistry& registry) {
  std::string text;
  if (!read_regular_file(path, kMaxInputFileBytes, text).empty()) return false;
  if (text == study.text) return true;
  try {
    parse_study_text(text, path, registry);
    return true;
  } catch (const std::exception&) {
    return false;  // not a study, or one this build refuses: like any other file
  }
}

/// The refusal of a live or interrupted run at the output, or nothing.
void refuse_run_in_progress(const OutputRequest& r) {
  const std::string journal = r.output + ".journal";
  const std::string holder = lock_holder(r.output);
  const bool is_run = r.command == "run";
  if (!holder.empty()) {
    throw StateError(r.output + " is being written by a live run (" + holder + " holds " +
                     r.output +
                     ".lock): it is not interrupted; wait for it to finish (`oddsweep "
                     "status " +
                     r.output + "` follows it)" +
                     (is_run ? ", and leave its journal alone" : ", or write elsewhere"));
  }
  std::error_code ec;
  if (r.writing == Writing::resumed_run || !fs::exists(fs::symlink_status(journal, ec))) return;
  if (!is_run) {
    throw StateError(r.output + " has an interrupted run (" + journal + ", no process holds " +
                     "its lock): finish it first with `oddsweep run STUDY -o " + r.output +
                     " --resume`, remove it with `oddsweep clean " + r.output +
                     "`, or write elsewhere");
  }
  throw StateError(r.output + " has an interrupted run (" + journal + ", no process holds its " +
                   "lock): continue it with --resume" +
                   (r.writing == Writing::retried_run
                        ? " before retrying failed jobs"
                        : ", or remove it to start again with `oddsweep clean " + r.output + "`"));
}

}  // namespace

bool same_file(const std::string& a, const std::string& b) {
  std::error_code ec;
  return fs::equivalent(a, b, ec) && !ec;
}

std::string change_from(const ResultsHeader& header, const Study& study,
                        const ModelRegistry& registry) {
  try {
    const std::string change = describe_study_change(
        parse_study_text(header.study_text, "(stored study)", registry), study);
    if (!change.empty()) return change;
  } catch (const Error&) {
    // a stored study this build cannot read: say only that it differs
  }
  return "its study identity is " + header.study_sha256.substr(0, 12) + "..., now " +
         study.sha256.substr(0, 12) + "...";
}

Existing check_output(const OutputRequest& r, const ModelRegistry& registry) {
  const Study& study = *r.study;
  const std::string refused = "refusing to write " + r.output + ": ";
  const std::string never = " (never replaced, not even with --overwrite: give another output)";
  if (const std::string kind = run_file_by_name(r.output); !kind.empty()) {
    throw StudyError(refused + "the name is that of " + kind + never);
  }
  refuse_run_in_progress(r);
  std::error_code ec;
  const fs::file_status status = fs::symlink_status(r.output, ec);
  if (!fs::exists(status)) return Existing::nothing;
  for (const auto& [input, what] : r.inputs) {
    if (same_file(r.output, input)) throw StudyError(refused + "it is " + what + never);
  }
  if (fs::is_symlink(status)) {
    throw StudyError(refused + "it is a symbolic link; the " + r.command +
                     " would replace the "
                     "link (remove it, or give the path it points to)");
  }
  if (!fs::is_regular_file(status)) {
    throw StudyError(refused + "it exists and is not a regular file (give another output)");
  }
  if (const std::string kind = run_file_by_content(r.output); !kind.empty()) {
    throw StudyError(refused + "by its content it is " + kind + never);
  }
  if (r.writing == Writing::retried_run) return Existing::same_run;
  ResultsHeader header;
  try {
    header = read_results_header(r.output);
  } catch (const StoreError&) {
    if (is_study_file(r.output, study, registry)) {
      throw StudyError(refused + "it is a study file" + never);
    }
    if (r.writing == Writing::resumed_run || (r.overwrite && r.named)) return Existing::replaced;
    throw StudyError(refused + "it exists and is not an oddsweep results file; nothing was run (" +
                     (r.named ? "give --overwrite to replace it, or another output"
                              : "the study's own output never replaces such a file: give "
                                "another --output, or move the file") +
                     ")");
  }
  const bool same_study = header.study_sha256 == study.sha256;
  if (same_study && header.shard_index == r.shard.index && header.shard_count == r.shard.count) {
    return Existing::same_run;
  }
  if (r.overwrite || r.writing == Writing::resumed_run) return Existing::replaced;
  const std::string what =
      !same_study
          ? "it holds the results of " + (header.study == study.name
                                              ? "another version of study '" + study.name + "' (" +
                                                    change_from(header, study, registry) + ")"
                                              : "study '" + header.study + "'")
          : "it holds shard " + std::to_string(header.shard_index) + "/" +
                std::to_string(header.shard_count) + " of this study, not " +
                std::to_string(r.shard.index) + "/" + std::to_string(r.shard.count);
  throw StudyError(refused + what +
                   "; nothing was run (give --overwrite to replace it, or "
                   "another output)");
}

}  // namespace oddsweep
