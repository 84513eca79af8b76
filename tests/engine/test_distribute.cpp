// One study, many ways of running it, one answer: threads 1 and 2, shards 1, 2 and 4 merged,
// MPI ranks 1 and 2, and a Slurm job array (its scripts executed with the array variables
// Slurm would set) all give results files with the same values in every dataset outside
// /provenance (dataset_values.hpp). Merging refuses a shard of another study, a missing
// shard and a shard given twice.
#include "dataset_values.hpp"
#include "shell.hpp"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

namespace {

namespace fs = std::filesystem;
using oddsweep::test_support::read_text;
using oddsweep::test_support::shell;

const std::string kBinary = ODDSWEEP_BINARY;
const std::string kSource = ODDSWEEP_SOURCE_DIR;
const std::string kStudy = kSource + "/tests/data/studies/block_small.yaml";

class Distribute : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = oddsweep::test_support::fresh_test_folder("distribute");
    reference_ = path("threads1.h5");
    ASSERT_EQ(run("-o " + reference_ + " --threads 1"), 0);
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }

  static std::string path(const std::string& name) { return (dir_ / name).string(); }
  static int run(const std::string& args, const std::string& study = kStudy) {
    return shell(kBinary + " run " + study + " --quiet " + args);
  }
  static ::testing::AssertionResult identical_to_reference(const std::string& file) {
    return oddsweep::test_support::same_dataset_values(file, reference_);
  }
  /// Runs `count` shards and merges them into `merged`.
  static void run_shards(int count, const std::string& merged) {
    std::string shards;
    for (int i = 0; i < count; ++i) {
      const std::string shard =
          path("shard" + std::to_string(i) + "of" + std::to_string(count) + ".h5");
      ASSERT_EQ(run("-o " + shard + " --threads 1 --shard " + std::to_string(i) + "/" +
                    std::to_string(count)),
                0);
      shards += " " + shard;
    }
    ASSERT_EQ(shell(kBinary + " merge" + shards + " -o " + merged + " --quiet"), 0);
  }

  static fs::path dir_;
  static std::string reference_;
};
fs::path Distribute::dir_;
std::string Distribute::reference_;

TEST_F(Distribute, TwoThreadsGiveTheOneThreadFile) {
  ASSERT_EQ(run("-o " + path("threads2.h5") + " --threads 2"), 0);
  EXPECT_TRUE(identical_to_reference(path("threads2.h5")));
}

TEST_F(Distribute, OneShardMergedIsTheSameFile) {
  run_shards(1, path("merged1.h5"));
  EXPECT_TRUE(identical_to_reference(path("merged1.h5")));
}

TEST_F(Distribute, TwoShardsMergedAreTheSameFile) {
  run_shards(2, path("merged2.h5"));
  EXPECT_TRUE(identical_to_reference(path("merged2.h5")));
}

TEST_F(Distribute, FourShardsMergedAreTheSameFile) {
  run_shards(4, path("merged4.h5"));
  EXPECT_TRUE(identical_to_reference(path("merged4.h5")));
}

TEST_F(Distribute, MpiOneAndTwoRanksGiveTheSameFile) {
  if (shell("command -v mpirun >/dev/null") != 0)
    GTEST_FAIL() << "mpirun not installed (scripts/setup installs openmpi-bin)";
  const std::string mpirun = "mpirun --oversubscribe --allow-run-as-root -n ";
  for (int ranks : {1, 2}) {
    const std::string out = path("mpi" + std::to_string(ranks) + ".h5");
    ASSERT_EQ(shell(mpirun + std::to_string(ranks) + " " + kBinary + " run " + kStudy +
                    " --quiet --threads 1 -o " + out),
              0);
    EXPECT_TRUE(identical_to_reference(out)) << ranks << " ranks";
  }
}

// Under mpirun every error ended with MPI_Abort's code 4 (internal), a study error included:
// the ranks now abort with the error's own code, as one process returns it.
TEST_F(Distribute, UnderMpirunAStudyErrorExitsWithTheInvalidInputCode) {
  if (shell("command -v mpirun >/dev/null") != 0)
    GTEST_FAIL() << "mpirun not installed (scripts/setup installs openmpi-bin)";
  const std::string empty = path("empty.yaml");
  std::ofstream(empty) << "";
  const std::string log = path("mpi_invalid.log");
  EXPECT_EQ(shell("mpirun --oversubscribe --allow-run-as-root -n 2 " + kBinary + " run " + empty +
                  " --quiet --threads 1 -o " + path("never_mpi.h5") + " 2>" + log),
            2)
      << read_text(log);
  EXPECT_NE(read_text(log).find("the file holds no study"), std::string::npos) << read_text(log);
  EXPECT_FALSE(fs::exists(path("never_mpi.h5")));
}

TEST_F(Distribute, MergeRefusesAShardOfAnotherStudy) {
  const std::string other_study = path("other.yaml");
  // another study: other jobs (a comment alone would be the same study, engine/study/identity.hpp)
  std::string text = read_text(kStudy);
  text.replace(text.find("t_end: 20.0"), 11, "t_end: 21.0");
  std::ofstream(other_study) << text;
  ASSERT_EQ(run("-o " + path("a0.h5") + " --shard 0/2"), 0);
  ASSERT_EQ(run("-o " + path("b1.h5") + " --shard 1/2", other_study), 0);
  const std::string log = path("merge_other.log");
  EXPECT_EQ(shell(kBinary + " merge " + path("a0.h5") + " " + path("b1.h5") + " -o " +
                  path("never.h5") + " 2>" + log),
            3);
  EXPECT_NE(read_text(log).find("merge only the shards of one run of one study"), std::string::npos)
      << read_text(log);
  EXPECT_FALSE(fs::exists(path("never.h5")));
}

TEST_F(Distribute, MergeReportsAMissingShardAndAShardGivenTwice) {
  ASSERT_EQ(run("-o " + path("c0.h5") + " --shard 0/3"), 0);
  ASSERT_EQ(run("-o " + path("c2.h5") + " --shard 2/3"), 0);
  const std::string log = path("merge_missing.log");
  EXPECT_EQ(shell(kBinary + " merge " + path("c0.h5") + " " + path("c2.h5") + " -o " +
                  path("never.h5") + " 2>" + log),
            7);
  EXPECT_NE(read_text(log).find("missing shard(s) 1 of 3"), std::string::npos) << read_text(log);
  EXPECT_EQ(shell(kBinary + " merge " + path("c0.h5") + " " + path("c0.h5") + " -o " +
                  path("never.h5") + " 2>" + log),
            3);
  EXPECT_NE(read_text(log).find("shard 0 given twice"), std::string::npos) << read_text(log);
  EXPECT_FALSE(fs::exists(path("never.h5")));
}

// The scripts `oddsweep slurm` writes, executed as Slurm would run them: each array task with
// its SLURM_ARRAY_* variables, then the merge job.
TEST_F(Distribute, SlurmArrayScriptsRunAsSlurmWouldGiveTheSameFile) {
  const std::string scripts = path("slurm");
  const std::string merged = path("slurm_merged.h5");
  ASSERT_EQ(
      shell(kBinary + " slurm " + kStudy + " --tasks 3 --cpus-per-task 1 --time 00:10:00 " +
            "--throttle 2 --partition short -o " + merged + " --dir " + scripts + " >/dev/null"),
      0);
  const std::string array = scripts + "/block_small.array.sbatch";
  const std::string text = read_text(array);
  EXPECT_NE(text.find("#SBATCH --array=0-2%2"), std::string::npos) << text;
  EXPECT_NE(text.find("#SBATCH --job-name=oddsweep-block_small"), std::string::npos);
  EXPECT_NE(text.find("#SBATCH --partition=short"), std::string::npos);
  EXPECT_NE(text.find("#SBATCH --output=" + scripts + "/logs/"), std::string::npos);
  EXPECT_NE(read_text(scripts + "/block_small.submit.sh").find("--dependency=afterany:"),
            std::string::npos);
  // Each task as resubmitted alone (`sbatch --array=i`): its array environment says one task
  // starting at i, yet it runs shard i of 3, the count fixed in the script.
  for (int task = 0; task < 3; ++task) {
    ASSERT_EQ(shell("SLURM_ARRAY_TASK_ID=" + std::to_string(task) +
                    " SLURM_ARRAY_TASK_MIN=" + std::to_string(task) +
                    " SLURM_ARRAY_TASK_COUNT=1 SLURM_CPUS_PER_TASK=1 bash " + array),
              0);
  }
  ASSERT_EQ(shell("bash " + scripts + "/block_small.merge.sbatch 2>/dev/null"), 0);
  EXPECT_TRUE(identical_to_reference(merged));
}

}  // namespace
