// Counts beyond what a run can hold, refused before any work with exit 2 and a message that
// names the option or variable, nothing written: thread counts from --threads,
// OMP_NUM_THREADS and SLURM_CPUS_PER_TASK (a team of 100000 crashed in libgomp), a team the
// system cannot create (libgomp exited 1 inside the run, journal and lock left), shard counts
// beyond 32 bits (kept modulo 2^32) or beyond the jobs, and --reuse of a file that is not
// a regular one. The thread checks of parallel.hpp are tested directly too.
#include "error.hpp"
#include "threads.hpp"
#include "shell.hpp"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

namespace oddsweep {
namespace {

namespace fs = std::filesystem;

const std::string kBinary = ODDSWEEP_BINARY;
const std::string kStudy =
    std::string(ODDSWEEP_SOURCE_DIR) + "/tests/data/studies/block_small.yaml";  // 48 jobs

using Ran = test_support::ShellOutput;
Ran run(const std::string& command) { return test_support::shell_output(command); }

/// What the thread checks throw, or "" when they return.
template <class Call>
std::string refusal(Call call) {
  try {
    call();
  } catch (const StudyError& e) {
    return e.what();
  }
  return "";
}

class ScopedEnv {
 public:
  ScopedEnv(const char* name, const char* value) : name_(name) {
    if (const char* old = std::getenv(name)) old_ = old;
    ::setenv(name, value, 1);
  }
  ~ScopedEnv() {
    if (old_.empty())
      ::unsetenv(name_);
    else
      ::setenv(name_, old_.c_str(), 1);
  }
  ScopedEnv(const ScopedEnv&) = delete;
  ScopedEnv& operator=(const ScopedEnv&) = delete;

 private:
  const char* name_;
  std::string old_;
};

TEST(ThreadLimit, CountsAboveTheLimitAreRefusedNamingTheirSource) {
  ASSERT_GE(max_threads(), 1024);
  EXPECT_EQ(checked_threads(max_threads(), "--threads"), max_threads());
  EXPECT_EQ(refusal([] { checked_threads(100000, "OMP_NUM_THREADS"); }),
            "OMP_NUM_THREADS asks for 100000 threads, more than the limit of " +
                std::to_string(max_threads()) +
                " (1024, or the machine's hardware threads "
                "where it has more: beyond its cores threads only share them)");
  {
    const ScopedEnv slurm("SLURM_CPUS_PER_TASK", "3");
    EXPECT_EQ(default_threads(), 3);
  }
  {
    const ScopedEnv slurm("SLURM_CPUS_PER_TASK", "100000");
    EXPECT_EQ(refusal([] { default_threads(); })
                  .rfind("SLURM_CPUS_PER_TASK asks for 100000 "
                         "threads, more than the limit of ",
                         0),
              0u);
  }
  {
    // Beyond 64 bits: refused as such, not wrapped (atoi's overflow is undefined).
    const ScopedEnv slurm("SLURM_CPUS_PER_TASK", "99999999999999999999");
    EXPECT_EQ(refusal([] { default_threads(); })
                  .rfind("SLURM_CPUS_PER_TASK asks for "
                         "99999999999999999999 threads",
                         0),
              0u);
  }
  {
    // libgomp keeps it in 64 bits and returns it as an int: 2^32 + 2 gave 2 threads.
    const ScopedEnv omp("OMP_NUM_THREADS", "4294967298,2");
    EXPECT_EQ(refusal([] { default_threads(); })
                  .rfind("OMP_NUM_THREADS asks for 4294967298 "
                         "threads",
                         0),
              0u);
  }
  EXPECT_EQ(refusal([] { start_threads(4); }), "");
}

class Limits : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = test_support::fresh_test_folder("limits", test_support::FolderOf::test);
    out_ = (dir_ / "out.h5").string();
  }
  void TearDown() override { fs::remove_all(dir_); }
  Ran oddsweep(const std::string& arguments, const std::string& environment = "") const {
    return run(environment + " " + kBinary + " " + arguments);
  }
  /// Only what the test made: no results file, journal, lock or partial file.
  void expect_nothing_written() const {
    for (const char* suffix : {"", ".journal", ".journal.study", ".lock", ".partial"}) {
      EXPECT_FALSE(fs::exists(out_ + suffix)) << out_ + suffix;
    }
  }
  fs::path dir_;
  std::string out_;
};

TEST_F(Limits, HugeThreadCountsAreRefusedWithExit2) {
  Ran r = oddsweep("run " + kStudy + " -o " + out_ + " --threads 100000");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("--threads: at most " + std::to_string(max_threads()) + " threads"),
            std::string::npos)
      << r.output;
  for (const char* variable : {"OMP_NUM_THREADS", "SLURM_CPUS_PER_TASK"}) {
    r = oddsweep("run " + kStudy + " -o " + out_, std::string(variable) + "=100000");
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_NE(r.output.find(std::string(variable) + " asks for 100000 threads"), std::string::npos)
        << r.output;
    expect_nothing_written();
  }
  r = oddsweep("merge " + out_ + " -o " + (dir_ / "m.h5").string() + " --threads 5000");
  EXPECT_EQ(r.code, 2) << r.output;
}

// Each thread's stack is mapped whole when it is created: with stacks of 2 GB and 1.5 GB of
// address space the process runs but cannot start a second thread.
TEST_F(Limits, ATeamTheSystemCannotCreateIsRefusedBeforeAnyFile) {
  const std::string limits = "ulimit -s 2000000 && ulimit -v 1500000 && ";
  Ran r = run(limits + kBinary + " run " + kStudy + " -o " + out_ + " --threads 2 --quiet");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("cannot start 2 threads: the system refused thread 2 of 2"),
            std::string::npos)
      << r.output;
  expect_nothing_written();
  r = run(limits + kBinary + " run " + kStudy + " -o " + out_ + " --threads 1 --quiet");
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(fs::exists(out_));
}

TEST_F(Limits, ShardCountsAreReadIn64BitsAndAtMostTheJobs) {
  const std::pair<std::string, std::string> cases[] = {
      // 4294967298 = 2^32 + 2 ran shard 1 of 2; 99999999999 was stored as 1215752191.
      {"1/4294967298",
       "--shard 1/4294967298: 4294967298 shards for the 48 jobs of the study's "
       "grid; a shard runs at least one job, so n is at most 48"},
      {"0/99999999999",
       "--shard 0/99999999999: 99999999999 shards for the 48 jobs of the "
       "study's grid; a shard runs at least one job, so n is at most 48"},
      {"0/49",
       "--shard 0/49: 49 shards for the 48 jobs of the study's grid; a shard runs at "
       "least one job, so n is at most 48"},
      {"0/18446744073709551616", "--shard: 18446744073709551616 is beyond the 64-bit integers"},
      {"2/2", "--shard 2/2: need 0 <= i < n"},
      {"+1/2", "--shard: '+1' is not a non-negative integer"},
  };
  for (const auto& [shard, message] : cases) {
    const Ran r = oddsweep("run " + kStudy + " -o " + out_ + " --shard " + shard + " --quiet");
    EXPECT_EQ(r.code, 2) << shard << ": " << r.output;
    EXPECT_EQ(r.output, "oddsweep: " + message + "\n(nothing was run or written)\n") << shard;
    expect_nothing_written();
  }
  const std::string task = "SLURM_ARRAY_TASK_ID=7 SLURM_ARRAY_TASK_MIN=5 SLURM_ARRAY_TASK_COUNT=";
  Ran r = oddsweep("run " + kStudy + " -o " + out_ + " --quiet", task + "4294967298");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("the Slurm array task's shard (SLURM_ARRAY_TASK_ID - MIN of COUNT) "
                          "2/4294967298: 4294967298 shards for the 48 jobs"),
            std::string::npos)
      << r.output;
  r = oddsweep("run " + kStudy + " -o " + out_ + " --quiet",
               "SLURM_ARRAY_TASK_ID=3 SLURM_ARRAY_TASK_MIN=5 SLURM_ARRAY_TASK_COUNT=2");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("SLURM_ARRAY_TASK_ID 3 is below SLURM_ARRAY_TASK_MIN 5"),
            std::string::npos)
      << r.output;
  expect_nothing_written();
  // The scripts of a Slurm array are refused likewise: a task that would run no job.
  r = oddsweep("slurm " + kStudy + " --tasks 49 --cpus-per-task 1 --time 10 --dir " +
               (dir_ / "slurm").string());
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("--tasks 49: study 'block_small' has 48 jobs"), std::string::npos)
      << r.output;
  EXPECT_FALSE(fs::exists(dir_ / "slurm"));
  // The last shard the jobs allow runs.
  r = oddsweep("run " + kStudy + " -o " + out_ + " --shard 47/48 --quiet");
  EXPECT_EQ(r.code, 0) << r.output;
}

TEST_F(Limits, ReuseOfAFileThatIsNotRegularSaysSo) {
  const std::string fifo = (dir_ / "fifo").string();
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  for (const std::string& target : {std::string("/dev/zero"), fifo}) {
    const Ran r = oddsweep("run " + kStudy + " -o " + out_ + " --reuse " + target + " --quiet");
    EXPECT_EQ(r.code, 3) << r.output;
    EXPECT_EQ(r.output, "oddsweep: results file '" + target +
                            "': not a regular file (give the "
                            ".h5 file written by `oddsweep run`)\n")
        << target;
    expect_nothing_written();
  }
  const Ran r = oddsweep("run " + kStudy + " -o " + out_ + " --reuse " + dir_.string());
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("--reuse: File is actually a directory"), std::string::npos) << r.output;
  const Ran missing =
      oddsweep("run " + kStudy + " -o " + out_ + " --reuse " + (dir_ / "no.h5").string());
  EXPECT_EQ(missing.code, 2) << missing.output;
  expect_nothing_written();
}

}  // namespace
}  // namespace oddsweep
