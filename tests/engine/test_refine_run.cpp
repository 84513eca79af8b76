// Refinement end to end through the executable (tests/data/studies/block_refine.yaml): the
// refined levels are jobs like the grid's, so one and two threads and two MPI ranks give the
// same file; a run killed in the middle of a level resumes from its journal, recomputing
// only the jobs that were not journaled, into the file of an uninterrupted run; shards run the
// grid only (the merged file says the refinement has not run) and `--reuse` of the merge
// runs exactly the refined jobs into that same file, as the Slurm merge job does; a deeper
// refinement run with --reuse of a shallower one's file computes only the new levels;
// `oddsweep search` keeps the table.
#include "journal.hpp"
#include "dataset_values.hpp"
#include "shell.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>
#include <string>

namespace oddsweep {
namespace {

namespace fs = std::filesystem;
using test_support::dataset_values;
using test_support::read_text;
using test_support::shell;

const std::string kBinary = ODDSWEEP_BINARY;
const std::string kStudy =
    std::string(ODDSWEEP_SOURCE_DIR) + "/tests/data/studies/block_refine.yaml";
constexpr std::uint64_t kGridJobs = 10;

class RefineRun : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = test_support::fresh_test_folder("refine");
    ASSERT_EQ(run("reference.h5", "--threads 2"), 0);
    refined_ = refined_jobs(path("reference.h5"));
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }

  static std::string path(const std::string& name) { return (dir_ / name).string(); }
  /// `oddsweep run` of the study into `out` with `options`; stderr to out.log.
  static int run(const std::string& out, const std::string& options,
                 const std::string& environment = "") {
    return shell(environment + " " + kBinary + " run " + kStudy + " -o " + path(out) + " " +
                 options + " 2>" + path(out) + ".log");
  }
  static bool identical(const std::string& a, const std::string& b) {
    const auto values = dataset_values(a);
    return !values.empty() && values == dataset_values(b);
  }
  /// The refined job count `oddsweep info` reports.
  static std::uint64_t refined_jobs(const std::string& file) {
    const std::string info = path("info.txt");
    if (shell(kBinary + " info " + file + " >" + info) != 0) return 0;
    std::smatch m;
    const std::string text = read_text(info);
    if (!std::regex_search(text, m, std::regex("refined: +([0-9]+) jobs"))) return 0;
    return std::stoull(m[1]);
  }

  static fs::path dir_;
  static std::uint64_t refined_;
};
fs::path RefineRun::dir_;
std::uint64_t RefineRun::refined_ = 0;

TEST_F(RefineRun, OneThreadGivesTheFileOfTwo) {
  EXPECT_GT(refined_, 10u);
  ASSERT_EQ(run("one.h5", "--threads 1 --quiet"), 0);
  EXPECT_TRUE(identical(path("one.h5"), path("reference.h5")));
}

TEST_F(RefineRun, KilledInALevelResumesRecomputingOnlyWhatWasNotJournaled) {
  // Killed at the 13th row: after the grid's 10, in the middle of the first level's 5.
  const std::uint64_t journaled = kGridJobs + 3;
  ASSERT_EQ(run("killed.h5", "--threads 1 --quiet",
                "ODDSWEEP_FAULT=after_records:" + std::to_string(journaled)),
            128 + SIGKILL);
  std::uint64_t rows = 0;
  read_journal(path("killed.h5") + ".journal", [&](JobResult&&) { ++rows; });
  EXPECT_EQ(rows, journaled);
  ASSERT_EQ(shell(kBinary + " status " + path("killed.h5") + " >" + path("status.txt")), 0);
  EXPECT_NE(read_text(path("status.txt"))
                .find("jobs: 13 done (0 failed), of the grid's 10 and up "
                      "to 10000 refined ones"),
            std::string::npos)
      << read_text(path("status.txt"));
  ASSERT_EQ(run("killed.h5", "--threads 1 --resume"), 0);
  const std::string log = read_text(path("killed.h5") + ".log");
  // One "jobs in" line: what this run computed, and what it found in the journal.
  const std::string expected = std::to_string(kGridJobs + refined_ - journaled) + " jobs in ";
  EXPECT_NE(log.find(expected), std::string::npos) << log;
  std::string already = "(";
  already += std::to_string(journaled) + " already done)";
  EXPECT_NE(log.find(already), std::string::npos) << log;
  EXPECT_TRUE(identical(path("killed.h5"), path("reference.h5")));
}

TEST_F(RefineRun, ShardsRunTheGridAndReuseOfTheMergeRunsTheRefinement) {
  for (const char* shard : {"0/2", "1/2"}) {
    const std::string name = std::string("shard") + shard[0] + ".h5";
    ASSERT_EQ(run(name, std::string("--threads 1 --shard ") + shard), 0);
    EXPECT_NE(read_text(path(name) + ".log").find("a shard runs the grid only"), std::string::npos);
  }
  ASSERT_EQ(shell(kBinary + " merge " + path("shard0.h5") + " " + path("shard1.h5") + " -o " +
                  path("merged.h5") + " 2>" + path("merged.log")),
            0);
  EXPECT_NE(read_text(path("merged.log")).find("--reuse"), std::string::npos);
  const std::string info = path("merged.txt");
  ASSERT_EQ(shell(kBinary + " info " + path("merged.h5") + " >" + info), 0);
  EXPECT_NE(read_text(info).find("refined:     0 jobs in 0 level(s) on fitted_growth_rate (sign), "
                                 "0 ok: not run: merged from shards"),
            std::string::npos)
      << read_text(info);
  ASSERT_EQ(run("extended.h5", "--threads 1 --reuse " + path("merged.h5")), 0);
  const std::string log = read_text(path("extended.h5") + ".log");
  EXPECT_NE(log.find("reused 10 rows of " + path("merged.h5") +
                     "; computing 0 new jobs (then the refinement's)\n"),
            std::string::npos)
      << log;
  std::string computed = " ";
  computed += std::to_string(refined_) + " jobs in ";
  EXPECT_NE(log.find(computed), std::string::npos) << log;
  EXPECT_TRUE(identical(path("extended.h5"), path("reference.h5")));
}

TEST_F(RefineRun, TheSlurmMergeJobRunsTheRefinementOverTheMergedGrid) {
  const std::string scripts = path("slurm");
  ASSERT_EQ(
      shell(kBinary + " slurm " + kStudy + " --tasks 2 --cpus-per-task 1 --time 00:10:00 -o " +
            path("slurm.h5") + " --dir " + scripts + " >/dev/null"),
      0);
  for (int task = 0; task < 2; ++task) {
    ASSERT_EQ(shell("SLURM_ARRAY_TASK_ID=" + std::to_string(task) +
                    " SLURM_ARRAY_TASK_COUNT=2 SLURM_CPUS_PER_TASK=1 bash " + scripts +
                    "/block_refine.array.sbatch 2>/dev/null"),
              0);
  }
  ASSERT_EQ(
      shell("SLURM_CPUS_PER_TASK=2 bash " + scripts + "/block_refine.merge.sbatch 2>/dev/null"), 0);
  EXPECT_TRUE(identical(path("slurm.h5"), path("reference.h5")));
}

TEST_F(RefineRun, ADeeperRefinementReusesTheShallowerOnesRows) {
  // The study two levels deep, then three with --reuse: only the third level's jobs run.
  std::string text = read_text(kStudy);
  text.replace(text.find("depth: 3"), 8, "depth: 2");
  const std::string shallow = path("shallow.yaml");
  std::ofstream(shallow) << text;
  ASSERT_EQ(shell(kBinary + " run " + shallow + " -o " + path("shallow.h5") + " --quiet"), 0);
  const std::uint64_t two_levels = refined_jobs(path("shallow.h5"));
  ASSERT_GT(two_levels, 0u);
  ASSERT_EQ(run("deeper.h5", "--threads 1 --reuse " + path("shallow.h5")), 0);
  const std::string log = read_text(path("deeper.h5") + ".log");
  std::string reused = "reused ";
  reused += std::to_string(two_levels) + " refined jobs' rows";
  EXPECT_NE(log.find(reused), std::string::npos) << log;
  std::string computed = " ";
  computed += std::to_string(refined_ - two_levels) + " jobs in ";
  EXPECT_NE(log.find(computed), std::string::npos) << log;
  EXPECT_TRUE(identical(path("deeper.h5"), path("reference.h5")));
}

TEST_F(RefineRun, ASearchAgainKeepsTheRefinedTable) {
  ASSERT_EQ(shell(kBinary + " search " + path("reference.h5") + " -o " + path("searched.h5") +
                  " --quiet"),
            0);
  EXPECT_TRUE(test_support::same_dataset_values(
      path("reference.h5"), path("searched.h5"),
      [](const std::string& dataset) { return dataset.starts_with("refined/"); }));
  EXPECT_EQ(refined_jobs(path("searched.h5")), refined_);
}

TEST_F(RefineRun, TwoMpiRanksGiveTheSameFile) {
  if (shell("command -v mpirun >/dev/null") != 0)
    GTEST_FAIL() << "mpirun not installed (scripts/setup installs openmpi-bin)";
  ASSERT_EQ(shell("mpirun --oversubscribe --allow-run-as-root -n 2 " + kBinary + " run " + kStudy +
                  " --quiet --threads 1 -o " + path("mpi.h5")),
            0);
  EXPECT_TRUE(identical(path("mpi.h5"), path("reference.h5")));
}

}  // namespace
}  // namespace oddsweep
