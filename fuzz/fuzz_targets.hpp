// What each libFuzzer harness does with one input, shared with the GoogleTest that replays
// every input that once failed (tests/engine/test_fuzz_regressions.cpp, tests/data/fuzz/).
// An input must end in a result or in an oddsweep::Error; anything else (another exception,
// a crash, a hang, a sanitizer report) is a defect.
#pragma once

#include "error.hpp"
#include "journal.hpp"
#include "plan.hpp"
#include "register.hpp"
#include "store.hpp"
#include "study.hpp"

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>

namespace oddsweep::fuzz {

inline const ModelRegistry& models() {
  static const ModelRegistry registry = [] {
    ModelRegistry r;
    studies::register_models(r);
    return r;
  }();
  return registry;
}

/// The readers take paths: each input is written to a file of this process's own in $TMPDIR
/// (a tmpfs under scripts/fuzz), removed after the input.
class ScratchFile {
 public:
  ScratchFile(std::string_view bytes, const char* suffix) {
    const char* tmp = std::getenv("TMPDIR");
    path_ =
        std::string(tmp ? tmp : "/tmp") + "/oddsweep_fuzz_" + std::to_string(::getpid()) + suffix;
    std::FILE* f = std::fopen(path_.c_str(), "wb");
    if (f == nullptr) std::abort();
    if (!bytes.empty() && std::fwrite(bytes.data(), 1, bytes.size(), f) != bytes.size()) {
      std::abort();
    }
    std::fclose(f);
  }
  ~ScratchFile() { std::remove(path_.c_str()); }
  ScratchFile(const ScratchFile&) = delete;
  ScratchFile& operator=(const ScratchFile&) = delete;
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

/// Study text -> validated Study -> Plan, as `validate` and `run` do.
inline void study_input(std::string_view bytes) {
  try {
    // The path's folder is where relative `data:` files are looked for.
    const Study study = parse_study_text(std::string(bytes), "configs/fuzz.yaml", models());
    const Plan plan(study, models().find(study.model));
    if (plan.job_count() > 0) (void)plan.axis_values(plan.job_count() - 1);
  } catch (const Error&) {
  }
}

/// Journal bytes -> what `run --resume` and `status` read.
inline void journal_input(std::string_view bytes) {
  const ScratchFile file(bytes, ".journal");
  try {
    JournalDamage damage;
    read_journal(
        file.path(), [](JobResult&&) {}, &damage);
    (void)damage.describe(file.path());
    (void)summarize_journal(file.path());
  } catch (const StoreError&) {
  }
}

/// Results-file (or shard) bytes -> what `merge` and `--retry-failed` read: the header, the
/// file's own study, every row.
inline void results_input(std::string_view bytes) {
  const ScratchFile file(bytes, ".h5");
  try {
    const ResultsHeader header = read_results_header(file.path());
    const Study study = parse_study_text(header.study_text, file.path(), models());
    read_results(file.path(), study, models().find(study.model), [](JobResult&&) {});
  } catch (const Error&) {
  }
  if (open_hdf5_objects() != 0) {
    std::fputs("fuzz_results: an HDF5 handle outlived the read\n", stderr);
    std::abort();
  }
}

}  // namespace oddsweep::fuzz
