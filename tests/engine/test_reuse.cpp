// Studies that grow without recomputing (engine/run/reuse.hpp), end to end through the real
// executable: the odd block's hopf_xi study extended from 201 points of xi
// (configs/hopf_xi_coarse.yaml) to its 401 computes
// exactly the 200 new jobs, and its file holds the values of a run that computed all 401,
// compared value by value (h5diff exits 0 also for "not comparable"). The exact expectation
// follows from determinism: a job is a pure function of what its key holds.
#include "dataset_values.hpp"
#include "shell.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <csignal>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <string>

namespace oddsweep {
namespace {

namespace fs = std::filesystem;
using test_support::dataset_values;
using test_support::read_text;
using test_support::shell;

const std::string kBinary = ODDSWEEP_BINARY;
const fs::path kConfigs = fs::path(ODDSWEEP_SOURCE_DIR) / "configs";

class Reuse : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = test_support::fresh_test_folder("reuse");
    fs::copy_file(kConfigs / "hopf_xi.yaml", path("h401.yaml"));
    fs::copy_file(kConfigs / "hopf_xi_coarse.yaml", path("h201.yaml"));
    ASSERT_EQ(run("h201.yaml", "-o " + path("old.h5")), 0);
    ASSERT_EQ(run("h401.yaml", "-o " + path("fresh.h5")), 0);
    fresh_ = dataset_values(path("fresh.h5"));
    ASSERT_GT(fresh_.size(), 20u);
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }

  static std::string path(const std::string& name) { return (dir_ / name).string(); }
  static void write(const std::string& file, const std::string& text) {
    std::ofstream(file) << text;
  }
  static int run(const std::string& study, const std::string& args, std::string* log = nullptr) {
    const int code =
        shell(kBinary + " run " + path(study) + " " + args + " --threads 2 2>" + path("run.log"));
    if (log) *log = read_text(path("run.log"));
    return code;
  }

  static fs::path dir_;
  static std::map<std::string, std::string> fresh_;
};
fs::path Reuse::dir_;
std::map<std::string, std::string> Reuse::fresh_;

TEST_F(Reuse, ExtendingFrom201To401PointsComputesThe200NewJobsAndEqualsAFreshRun) {
  std::string log;
  ASSERT_EQ(run("h401.yaml", "--reuse " + path("old.h5") + " -o " + path("extended.h5"), &log), 0)
      << log;
  EXPECT_NE(log.find("reused 201 rows of " + path("old.h5") + "; computing 200 new jobs\n"),
            std::string::npos)
      << log;
  EXPECT_NE(log.find("oddsweep: 200 jobs in"), std::string::npos) << log;
  EXPECT_NE(log.find("(201 already done)"), std::string::npos) << log;
  EXPECT_EQ(dataset_values(path("extended.h5")), fresh_);
  EXPECT_EQ(
      shell("h5diff --exclude-path /provenance " + path("extended.h5") + " " + path("fresh.h5")),
      0);
}

// `run --reuse OLD -o NEW` killed mid-sweep, then `--resume` (which takes no --reuse): NEW's
// history still says which rows were taken over, from the .history beside the journal, and
// NEW holds the values of a run that computed every job.
TEST_F(Reuse, AResumedExtensionStillSaysWhichRowsItReused) {
  const std::string out = path("resumed.h5");
  const std::string extend =
      kBinary + " run " + path("h401.yaml") + " -o " + out + " --threads 1 --quiet";
  ASSERT_EQ(shell("ODDSWEEP_FAULT=after_records:20 " + extend + " --reuse " + path("old.h5")),
            128 + SIGKILL);
  EXPECT_EQ(read_text(out + ".journal.history"), "reused 201 rows of " + path("old.h5"));
  ASSERT_EQ(shell(extend + " --resume"), 0);
  EXPECT_FALSE(fs::exists(out + ".journal.history"));
  EXPECT_EQ(dataset_values(out), fresh_);
  EXPECT_EQ(shell("h5dump -a /provenance/history " + out + " | grep -qF 'reused 201 rows of " +
                  path("old.h5") + "; resumed from the journal of an interrupted run'"),
            0);
}

TEST_F(Reuse, TheEarlierFileItselfIsExtendedInPlace) {
  fs::copy_file(path("old.h5"), path("grown.h5"), fs::copy_options::overwrite_existing);
  std::string log;
  ASSERT_EQ(run("h401.yaml", "--reuse " + path("grown.h5") + " -o " + path("grown.h5"), &log), 0)
      << log;
  EXPECT_EQ(dataset_values(path("grown.h5")), fresh_);
}

TEST_F(Reuse, ShardsOfAnExtensionMergeToTheFreshRun) {
  for (const char* shard : {"0/2", "1/2"}) {
    const std::string out = path(std::string("part") + shard[0] + ".h5");
    ASSERT_EQ(run("h401.yaml", "--reuse " + path("old.h5") + " --shard " + shard + " -o " + out),
              0);
  }
  ASSERT_EQ(shell(kBinary + " merge " + path("part0.h5") + " " + path("part1.h5") + " -o " +
                  path("merged.h5") + " --quiet"),
            0);
  EXPECT_EQ(dataset_values(path("merged.h5")), fresh_);
}

TEST_F(Reuse, OtherIntegratorSettingsShareNoJobAndAreRefusedBeforeAnyWork) {
  const std::string config = read_text(path("h401.yaml"));
  const std::string tighter = std::regex_replace(config, std::regex("(description: >-)"),
                                                 "integrator:\n  rtol: 1.0e-11\n$1");
  ASSERT_NE(tighter, config);
  write(path("tighter.yaml"), tighter);
  std::string log;
  EXPECT_EQ(run("tighter.yaml", "--reuse " + path("old.h5") + " -o " + path("tighter.h5"), &log),
            2);
  EXPECT_NE(log.find("other integrator settings"), std::string::npos) << log;
  EXPECT_NE(log.find("integrator"), std::string::npos) << log;
  EXPECT_FALSE(fs::exists(path("tighter.h5")));
}

}  // namespace
}  // namespace oddsweep
