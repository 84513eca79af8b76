// Every input that once crashed, hung or leaked under fuzzing (scripts/fuzz), or that an
// attack found by hand, replayed through exactly what its harness does
// (fuzz/fuzz_targets.hpp): tests/data/fuzz/<harness>/ holds them, one file each. Each must
// end in a result or an oddsweep::Error, within the test's time; any other exception fails
// the test, a crash or hang fails ctest.
#include "../../fuzz/fuzz_targets.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

namespace oddsweep {
namespace {

namespace fs = std::filesystem;

const fs::path kCases = fs::path(ODDSWEEP_SOURCE_DIR) / "tests/data/fuzz";

/// Runs `target` on every file of tests/data/fuzz/<harness>/; the number of files.
template <typename Target>
int replay(const std::string& harness, Target target) {
  int replayed = 0;
  for (const auto& entry : fs::directory_iterator(kCases / harness)) {
    std::ifstream in(entry.path(), std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), {});
    const auto start = std::chrono::steady_clock::now();
    EXPECT_NO_THROW(target(bytes)) << entry.path();
    // libFuzzer's hang limit in scripts/fuzz
    EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(10)) << entry.path();
    ++replayed;
  }
  return replayed;
}

TEST(FuzzRegressions, StudyParser) { EXPECT_GT(replay("study", fuzz::study_input), 0); }
TEST(FuzzRegressions, JournalReader) { EXPECT_GT(replay("journal", fuzz::journal_input), 0); }
TEST(FuzzRegressions, ResultsReader) { EXPECT_GT(replay("results", fuzz::results_input), 0); }

}  // namespace
}  // namespace oddsweep
