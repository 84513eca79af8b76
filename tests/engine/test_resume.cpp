// Crash safety of `oddsweep run`, end to end through the real executable: a run killed with
// SIGKILL at five points (before the first row, early, mid-sweep, while the HDF5 file is
// being written, just before and just after its rename) and resumed gives a results file
// identical to an uninterrupted run (every dataset's values but /provenance), recomputing only
// the jobs that were not in the journal; SIGTERM ends a run within 10 s with the documented
// resumable exit code; a changed study is refused on resume; a second writer is refused;
// --retry-failed reruns exactly the failed jobs, with the settings given on the command line.
#include "dataset_values.hpp"
#include "journal.hpp"
#include "shell.hpp"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>

namespace oddsweep {
namespace {

namespace fs = std::filesystem;
using test_support::shell;

const std::string kBinary = ODDSWEEP_BINARY;
const std::string kStudy =
    std::string(ODDSWEEP_SOURCE_DIR) + "/tests/data/studies/block_small.yaml";
constexpr std::uint64_t kJobs = 48;

std::uint64_t journal_rows(const std::string& journal) {
  std::uint64_t rows = 0;
  read_journal(journal, [&](JobResult&&) { ++rows; });
  return rows;
}

class Resume : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = test_support::fresh_test_folder("resume");
    reference_ = (dir_ / "reference.h5").string();
    ASSERT_EQ(shell(kBinary + " run " + kStudy + " -o " + reference_ + " --threads 2 --quiet"), 0);
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }

  static ::testing::AssertionResult identical(const std::string& a, const std::string& b) {
    return test_support::same_dataset_values(a, b);
  }

  /// Kills a run at `fault`, checks the state left behind, resumes, compares.
  void crash_and_resume(const std::string& fault, std::uint64_t expected_rows) {
    const std::string out = (dir_ / (fault.substr(0, fault.find(':')) + ".h5")).string();
    fs::remove(out);
    const std::string run = kBinary + " run " + kStudy + " -o " + out + " --threads 1 --quiet";
    ASSERT_EQ(shell("ODDSWEEP_FAULT=" + fault + " " + run), 128 + SIGKILL);
    ASSERT_TRUE(fs::exists(out + ".journal"));
    // every row written before the kill is in the journal, and nothing else is lost
    EXPECT_EQ(journal_rows(out + ".journal"), expected_rows);
    const bool renamed = fault == "after_rename";
    EXPECT_EQ(fs::exists(out), renamed);  // never a half-written file under the final name
    ASSERT_EQ(shell(run + " --resume"), 0);
    EXPECT_FALSE(fs::exists(out + ".journal"));
    EXPECT_FALSE(fs::exists(out + ".partial"));
    EXPECT_TRUE(identical(out, reference_)) << fault;
  }

  static fs::path dir_;
  static std::string reference_;
};
fs::path Resume::dir_;
std::string Resume::reference_;

// With one thread no job is in flight when a row is journaled: a resumed run recomputes
// exactly the kJobs - n jobs that were not journaled.
TEST_F(Resume, KilledBeforeTheFirstRow) { crash_and_resume("after_records:0", 0); }
TEST_F(Resume, KilledAfterThreeRows) { crash_and_resume("after_records:3", 3); }
TEST_F(Resume, KilledMidSweep) { crash_and_resume("after_records:30", 30); }
TEST_F(Resume, KilledWhileWritingTheResultsFile) { crash_and_resume("while_writing", kJobs); }
TEST_F(Resume, KilledJustBeforeTheRename) { crash_and_resume("before_rename", kJobs); }
TEST_F(Resume, KilledJustAfterTheRename) { crash_and_resume("after_rename", kJobs); }

TEST_F(Resume, SigtermGivesTheResumableExitCodeWithinTenSeconds) {
  const std::string out = (dir_ / "sigterm.h5").string();
  // a slow variant of the study (long t_end) so that SIGTERM lands mid-sweep
  const std::string slow = (dir_ / "slow.yaml").string();
  {
    std::ifstream in(kStudy);
    std::string text((std::istreambuf_iterator<char>(in)), {});
    text.replace(text.find("t_end: 20.0"), 11, "t_end: 4000.0");
    std::ofstream(slow) << text;
  }
  const auto t0 = std::chrono::steady_clock::now();
  const int code = shell("(" + kBinary + " run " + slow + " -o " + out +
                         " --threads 2 --quiet --grace 1 & pid=$!; sleep 1.5; kill -TERM $pid; "
                         "wait $pid)");
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(code, 5);
  EXPECT_LT(seconds, 1.5 + 10.0);
  ASSERT_TRUE(fs::exists(out + ".journal"));
  EXPECT_FALSE(fs::exists(out));
  const std::uint64_t rows = journal_rows(out + ".journal");
  EXPECT_LT(rows, kJobs);
  // the status command sees the interrupted run
  EXPECT_EQ(shell(kBinary + " status " + out + " | grep -q 'interrupted'"), 0);
  // resuming with a study whose jobs changed is refused, naming the change, and loses nothing
  const std::string changed = (dir_ / "changed.yaml").string();
  {
    std::ifstream in(slow);
    std::string text((std::istreambuf_iterator<char>(in)), {});
    text.replace(text.find("t_end:"), 6, "max_steps: 123456\n  t_end:");
    std::ofstream(changed) << text;
  }
  EXPECT_EQ(shell(kBinary + " run " + changed + " -o " + out +
                  " --resume 2>&1 | grep -q 'the study changed in what its jobs compute since "
                  "the interrupted run (integrator.max_steps: 123456, was '"),
            0);
  EXPECT_EQ(journal_rows(out + ".journal"), rows);
}

TEST_F(Resume, ASecondWriterOfTheSameOutputIsRefused) {
  const std::string out = (dir_ / "locked.h5").string();
  const OutputLock held(out);
  const std::string log = (dir_ / "locked.log").string();
  EXPECT_EQ(shell(kBinary + " run " + kStudy + " -o " + out + " --quiet 2>" + log), 7);
  std::ifstream in(log);
  const std::string message((std::istreambuf_iterator<char>(in)), {});
  EXPECT_NE(
      message.find(out + " is being written by a live run (pid " + std::to_string(::getpid())),
      std::string::npos)
      << message;
  EXPECT_FALSE(fs::exists(out + ".journal"));
}

TEST_F(Resume, FreshRunOverAnInterruptedOneIsRefusedWithTheWayOut) {
  const std::string out = (dir_ / "fresh.h5").string();
  const std::string run = kBinary + " run " + kStudy + " -o " + out + " --threads 1 --quiet";
  ASSERT_EQ(shell("ODDSWEEP_FAULT=after_records:5 " + run), 128 + SIGKILL);
  const std::string log = (dir_ / "fresh.log").string();
  EXPECT_EQ(shell(run + " 2>" + log), 7);
  std::ifstream in(log);
  const std::string message((std::istreambuf_iterator<char>(in)), {});
  EXPECT_NE(message.find("continue it with --resume"), std::string::npos) << message;
  EXPECT_EQ(journal_rows(out + ".journal"), 5u);
}

TEST_F(Resume, RetryFailedRerunsOnlyTheFailedJobsWithTheNewSettings) {
  // a step budget too small for half of the jobs (odeint_dopri5, the odd block's method:
  // 1118 to 2842 steps, 27 of the 48 jobs above 2500)
  const std::string study = (dir_ / "tight.yaml").string();
  {
    std::ifstream in(kStudy);
    std::string text((std::istreambuf_iterator<char>(in)), {});
    text.replace(text.find("t_end: 20.0"), 11, "t_end: 20.0\n  max_steps: 2500");
    std::ofstream(study) << text;
  }
  const std::string out = (dir_ / "retry.h5").string();
  const std::string log = (dir_ / "retry.log").string();
  ASSERT_EQ(shell(kBinary + " run " + study + " -o " + out + " --quiet"), 1);  // some failed
  ASSERT_EQ(shell(kBinary + " run " + study + " -o " + out +
                  " --retry-failed --max-steps 1000000 2>" + log),
            0);
  std::ifstream in(log);
  const std::string message((std::istreambuf_iterator<char>(in)), {});
  // the ok jobs carried over; only the failed ones ran, and all of them are ok now
  const auto at = message.find(" jobs in ");
  ASSERT_NE(at, std::string::npos) << message;
  const auto rerun = std::stoull(message.substr(message.rfind(' ', at - 1) + 1));
  const auto done_at = message.find(" already done");
  const auto carried = std::stoull(message.substr(message.rfind('(', done_at) + 1));
  EXPECT_EQ(rerun + carried, kJobs);
  EXPECT_GT(rerun, 0u);
  EXPECT_GT(carried, 0u);
  // every observable now equals the uninterrupted run with an ample budget
  EXPECT_TRUE(test_support::same_dataset_values(out, reference_, [](const std::string& path) {
    return path == "amplitude" || path == "frequency" || path == "regime" || path == "status";
  }));
  EXPECT_EQ(shell("h5dump -a /provenance/history " + out +
                  " | grep -q 'retried the failed jobs, max_steps 1000000'"),
            0);
}

// `run g.yaml --reuse o.h5 -o o.h5` (an extension in place) interrupted: the advised --resume
// continues it from its journal, which holds the rows taken over, although o.h5 still holds
// the earlier study's results, and replaces o.h5 with the extended study's file.
TEST_F(Resume, AnInterruptedExtensionInPlaceResumesToTheExtendedStudysFile) {
  const fs::path configs = fs::path(ODDSWEEP_SOURCE_DIR) / "configs";
  const std::string coarse = (configs / "hopf_xi_coarse.yaml").string();  // 201 points
  const std::string fine = (configs / "hopf_xi.yaml").string();           // 401, those among them
  const std::string fresh = (dir_ / "hopf_fresh.h5").string();
  ASSERT_EQ(shell(kBinary + " run " + fine + " -o " + fresh + " --threads 2 --quiet"), 0);
  const auto expected = test_support::dataset_values(fresh);
  ASSERT_GT(expected.size(), 20u);
  const std::string out = (dir_ / "grown.h5").string();
  const std::string log = (dir_ / "grown.log").string();
  ASSERT_EQ(shell(kBinary + " run " + coarse + " -o " + out + " --threads 2 --quiet"), 0);
  const std::string extend =
      kBinary + " run " + fine + " --reuse " + out + " -o " + out + " --threads 1";
  ASSERT_EQ(shell("ODDSWEEP_FAULT=after_records:20 " + extend + " --quiet"), 128 + SIGKILL);
  EXPECT_EQ(journal_rows(out + ".journal"), 201u + 20u);  // the rows taken over are in it
  // the extension again: an interrupted run is there; continue it with --resume
  EXPECT_EQ(shell(extend + " 2>" + log), 7);
  EXPECT_NE(test_support::read_text(log).find("continue it with --resume"), std::string::npos)
      << test_support::read_text(log);
  EXPECT_EQ(journal_rows(out + ".journal"), 201u + 20u);
  const std::string resume = kBinary + " run " + fine + " -o " + out + " --threads 1 --resume";
  // killed again while the final file is written: o.h5 still holds the earlier results
  ASSERT_EQ(shell("ODDSWEEP_FAULT=while_writing " + resume + " --quiet"), 128 + SIGKILL);
  ASSERT_EQ(shell(resume + " 2>" + log), 0) << test_support::read_text(log);
  EXPECT_NE(test_support::read_text(log).find("(401 already done)"), std::string::npos)
      << test_support::read_text(log);
  EXPECT_FALSE(fs::exists(out + ".journal"));
  EXPECT_EQ(test_support::dataset_values(out), expected);
}

// A run stopped by SIGSTOP still holds its lock: a second run on its output names it and
// says it is live, never "interrupted ... start again", and changes nothing.
TEST_F(Resume, ASecondRunOnAStoppedLiveRunNamesItsProcess) {
  const std::string out = (dir_ / "stopped.h5").string();
  const std::string slow = (dir_ / "stopped.yaml").string();
  {
    std::string text = test_support::read_text(kStudy);
    text.replace(text.find("t_end: 20.0"), 11, "t_end: 4000.0");
    std::ofstream(slow) << text;
  }
  const std::string pid_file = (dir_ / "stopped.pid").string();
  ASSERT_EQ(shell("(" + kBinary + " run " + slow + " -o " + out +
                  " --threads 1 --quiet "
                  "--grace 0 >/dev/null 2>&1 & echo $! > " +
                  pid_file + ")"),
            0);
  const pid_t pid = std::stoi(test_support::read_text(pid_file));
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (lock_holder(out).empty() && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_EQ(::kill(pid, SIGSTOP), 0);
  const std::string journal_before = test_support::read_text(out + ".journal");
  const std::string log = (dir_ / "stopped.log").string();
  EXPECT_EQ(shell(kBinary + " run " + slow + " -o " + out + " --quiet 2>" + log), 7);
  const std::string message = test_support::read_text(log);
  EXPECT_NE(message.find("is being written by a live run (pid " + std::to_string(pid) + " on "),
            std::string::npos)
      << message;
  EXPECT_EQ(message.find("start again"), std::string::npos) << message;
  EXPECT_EQ(shell(kBinary + " run " + slow + " -o " + out + " --resume --quiet 2>" + log), 7);
  EXPECT_EQ(test_support::read_text(out + ".journal"), journal_before);
  ::kill(pid, SIGCONT);
  ::kill(pid, SIGTERM);
  const auto ended = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (!lock_holder(out).empty() && std::chrono::steady_clock::now() < ended) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  EXPECT_TRUE(lock_holder(out).empty());
}

}  // namespace
}  // namespace oddsweep
