// Signals and limits around `oddsweep run`, `merge` and `search`, end to end through the real
// executable: a file-size limit (`ulimit -f`) is a full disk (exit 3, the journal kept), not
// SIGXFSZ; a closed pipe on stdout and stderr is not SIGPIPE; SIGTERM or SIGINT in any stage
// after the lock (calibration, sweep, refinement, write, search, rename) ends the run as
// interrupted (exit 5, the journal kept, no lock, no partial file) and `--resume` then builds
// the file an uninterrupted run builds; a merge or search so ended leaves its output as it
// was; under `mpirun -n 2` the ranks stop together, rank 0 journals what they finished.
#include "dataset_values.hpp"
#include "journal.hpp"
#include "shell.hpp"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <thread>
#include <vector>

namespace oddsweep {
namespace {

namespace fs = std::filesystem;
using test_support::dataset_values;
using test_support::read_text;
using test_support::shell;

const std::string kBinary = ODDSWEEP_BINARY;
const std::string kStudies = std::string(ODDSWEEP_SOURCE_DIR) + "/tests/data/studies/";
const std::string kSmall = kStudies + "block_small.yaml";        // 48 jobs, recorded series
const std::string kRefine = kStudies + "block_refine.yaml";      // refinement and threshold
const std::string kCalibrate = kStudies + "box_calibrate.yaml";  // calibration, apply: true
constexpr int kIoError = 3;
constexpr int kInterrupted = 5;

/// How a child ends: its exit code, or 128 + the signal that killed it (as a shell says).
int exit_code(int status) {
  return WIFSIGNALED(status) ? 128 + WTERMSIG(status) : WEXITSTATUS(status);
}

/// The executable with `args`, started as a shell starts it (SIGPIPE and SIGXFSZ at their
/// default action, whatever this test process has), stdout and stderr on `out_fd`, and a
/// file-size limit of `file_size_limit` bytes when it is not 0. Returns the pid.
pid_t start(const std::vector<std::string>& args, int out_fd, rlim_t file_size_limit = 0,
            const std::map<std::string, std::string>& env = {}) {
  const pid_t pid = ::fork();
  if (pid != 0) return pid;
  std::signal(SIGPIPE, SIG_DFL);
  std::signal(SIGXFSZ, SIG_DFL);
  if (file_size_limit > 0) {
    const rlimit limit{file_size_limit, file_size_limit};
    if (::setrlimit(RLIMIT_FSIZE, &limit) != 0) std::_Exit(120);
  }
  for (const auto& [name, value] : env) ::setenv(name.c_str(), value.c_str(), 1);
  ::dup2(out_fd, STDOUT_FILENO);
  ::dup2(out_fd, STDERR_FILENO);
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  ::execv(argv[0], argv.data());
  std::_Exit(121);
}

int wait_for(pid_t pid) {
  int status = 0;
  ::waitpid(pid, &status, 0);
  return exit_code(status);
}

/// Runs the executable to its end with its output in `log`.
int run_logged(const std::vector<std::string>& args, const std::string& log,
               rlim_t file_size_limit = 0, const std::map<std::string, std::string>& env = {}) {
  const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  const pid_t pid = start(args, fd, file_size_limit, env);
  ::close(fd);
  return wait_for(pid);
}

std::uint64_t journal_rows(const std::string& journal) {
  std::uint64_t rows = 0;
  read_journal(journal, [&](JobResult&&) { ++rows; });
  return rows;
}

class Signals : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { dir_ = test_support::fresh_test_folder("signals"); }
  static void TearDownTestSuite() { fs::remove_all(dir_); }

  static std::string path(const std::string& name) { return (dir_ / name).string(); }

  /// The uninterrupted run's file of `study` (made once per study).
  static const std::string& reference(const std::string& study) {
    static std::map<std::string, std::string> made;
    auto& file = made[study];
    if (file.empty()) {
      file = path(fs::path(study).stem().string() + "_reference.h5");
      EXPECT_EQ(shell(kBinary + " run " + study + " -o " + file + " --threads 2 --quiet"), 0);
    }
    return file;
  }

  /// `file` holds the values of the uninterrupted run of `study`, dataset by dataset.
  static void expect_reference_values(const std::string& file, const std::string& study) {
    const auto values = dataset_values(file);
    ASSERT_FALSE(values.empty()) << file << " cannot be read";
    EXPECT_EQ(values, dataset_values(reference(study))) << file;
  }

  /// What a run ended by a limit or a signal must leave: its journal, no lock, no partial
  /// file, no results file.
  static void expect_only_the_journal(const std::string& out) {
    EXPECT_TRUE(fs::exists(out + ".journal")) << out;
    EXPECT_FALSE(fs::exists(out + ".lock")) << out;
    EXPECT_FALSE(fs::exists(out + ".partial")) << out;
    EXPECT_FALSE(fs::exists(out)) << out;
  }

  /// Resumes `out` without a limit or a fault and checks the file against the reference.
  static void resume_and_compare(const std::string& out, const std::string& study) {
    ASSERT_EQ(shell(kBinary + " run " + study + " -o " + out + " --threads 2 --quiet --resume"), 0);
    EXPECT_FALSE(fs::exists(out + ".journal"));
    EXPECT_FALSE(fs::exists(out + ".lock"));
    expect_reference_values(out, study);
  }

  static fs::path dir_;
};
fs::path Signals::dir_;

// `ulimit -f` killed the run with SIGXFSZ (rc 153): no message, the lock and the partial file
// left. A file-size limit is now what a full disk is, whichever file reaches it: the journal
// (at half its full size) or the results file (between the journal's size and its own).
TEST_F(Signals, AFileSizeLimitIsAFullDiskForTheJournalAndForTheResultsFile) {
  // the full journal's size: a run killed just before its rename keeps it whole
  const std::string whole = path("whole.h5");
  ASSERT_EQ(shell("ODDSWEEP_FAULT=before_rename " + kBinary + " run " + kSmall + " -o " + whole +
                  " --threads 2 --quiet"),
            128 + SIGKILL);
  const auto journal_bytes = fs::file_size(whole + ".journal");
  const auto results_bytes = fs::file_size(reference(kSmall));
  ASSERT_LT(journal_bytes, results_bytes);
  const std::map<std::string, rlim_t> limits = {{"journal", journal_bytes / 2},
                                                {"results", (journal_bytes + results_bytes) / 2}};
  for (const auto& [reached, limit] : limits) {
    const std::string out = path("limited_" + reached + ".h5");
    const std::string log = path("limited_" + reached + ".log");
    EXPECT_EQ(
        run_logged({kBinary, "run", kSmall, "-o", out, "--threads", "2", "--quiet"}, log, limit),
        kIoError)
        << reached;
    const std::string message = read_text(log);
    EXPECT_NE(message.find("File too large"), std::string::npos) << message;
    EXPECT_NE(message.find("is intact and holds every"), std::string::npos) << message;
    EXPECT_NE(message.find("--resume"), std::string::npos) << message;
    expect_only_the_journal(out);
    if (reached == "journal") {
      EXPECT_LT(journal_rows(out + ".journal"), 48u);
    } else {
      EXPECT_EQ(journal_rows(out + ".journal"), 48u);
    }
    resume_and_compare(out, kSmall);
  }
}

// `run ... 2>&1 | head -1` ended a finished run with SIGPIPE (rc 141): journal, lock and
// partial left. Every write to a closed stdout and stderr now fails quietly instead.
TEST_F(Signals, AClosedPipeOnStdoutAndStderrDoesNotEndARun) {
  int fds[2];
  ASSERT_EQ(::pipe(fds), 0);
  ::close(fds[0]);  // the reader is gone before the first line
  const std::string out = path("piped.h5");
  const pid_t pid =
      start({kBinary, "run", kSmall, "-o", out, "--threads", "2", "--progress"}, fds[1]);
  ::close(fds[1]);
  EXPECT_EQ(wait_for(pid), 0);
  EXPECT_FALSE(fs::exists(out + ".journal"));
  EXPECT_FALSE(fs::exists(out + ".lock"));
  expect_reference_values(out, kSmall);
}

// SIGTERM during the threshold search or the file's build ended the process (rc 143): the
// signal guard covered the sweep only. Every stage after the lock now ends as interrupted.
TEST_F(Signals, ASignalInEveryStageEndsTheRunAsInterruptedAndResumeFinishesIt) {
  struct Stage {
    std::string study, fault, signal;
  };
  const std::vector<Stage> stages = {
      {kCalibrate, "while_calibrating", "TERM"}, {kSmall, "after_records:10", "TERM"},
      {kRefine, "after_records:20", "INT"},  // the grid has 10 jobs: a refinement level
      {kSmall, "while_writing", "INT"},          {kRefine, "while_searching", "TERM"},
      {kRefine, "before_rename", "TERM"},
  };
  for (const Stage& stage : stages) {
    const std::string name =
        fs::path(stage.study).stem().string() + "_" + stage.fault.substr(0, stage.fault.find(':'));
    const std::string out = path(name + ".h5");
    const std::string log = path(name + ".log");
    EXPECT_EQ(
        run_logged({kBinary, "run", stage.study, "-o", out, "--threads", "2", "--quiet"}, log, 0,
                   {{"ODDSWEEP_FAULT", stage.fault}, {"ODDSWEEP_FAULT_SIGNAL", stage.signal}}),
        kInterrupted)
        << name;
    EXPECT_NE(read_text(log).find("oddsweep: interrupted; "), std::string::npos) << read_text(log);
    EXPECT_NE(read_text(log).find(" -o " + out + " --resume`"), std::string::npos) << name;
    expect_only_the_journal(out);
    resume_and_compare(out, stage.study);
  }
}

// `merge` and `search` ended by SIGTERM (rc 143) left their lock behind. They now end as
// interrupted with the command to rerun, the output as it was (absent, or the earlier file).
TEST_F(Signals, MergeAndSearchEndedByASignalLeaveTheirOutputsAsTheyWere) {
  std::string shards;
  for (int i = 0; i < 2; ++i) {
    const std::string shard = path("shard" + std::to_string(i) + ".h5");
    ASSERT_EQ(shell(kBinary + " run " + kSmall + " --quiet --threads 1 --shard " +
                    std::to_string(i) + "/2 -o " + shard),
              0);
    shards += " " + shard;
  }
  const std::string merged = path("merged.h5");
  const std::string log = path("merge.log");
  EXPECT_EQ(shell("ODDSWEEP_FAULT=while_writing ODDSWEEP_FAULT_SIGNAL=TERM " + kBinary + " merge" +
                  shards + " -o " + merged + " --quiet 2>" + log),
            kInterrupted);
  EXPECT_NE(read_text(log).find("interrupted; " + merged + " was not written"), std::string::npos)
      << read_text(log);
  EXPECT_NE(read_text(log).find(" merge" + shards + " -o " + merged + " --quiet` again"),
            std::string::npos)
      << read_text(log);
  EXPECT_FALSE(fs::exists(merged));
  EXPECT_FALSE(fs::exists(merged + ".partial"));
  EXPECT_FALSE(fs::exists(merged + ".lock"));
  ASSERT_EQ(shell(kBinary + " merge" + shards + " -o " + merged + " --quiet"), 0);
  expect_reference_values(merged, kSmall);

  // a search in place: the file it would replace stays byte for byte
  const std::string searched = path("searched.h5");
  fs::copy_file(reference(kRefine), searched);
  const std::string before = read_text(searched);
  EXPECT_EQ(shell("ODDSWEEP_FAULT=while_searching ODDSWEEP_FAULT_SIGNAL=INT " + kBinary +
                  " search " + searched + " --quiet 2>" + log),
            kInterrupted);
  EXPECT_NE(read_text(log).find("interrupted; " + searched + " was not written"), std::string::npos)
      << read_text(log);
  EXPECT_TRUE(read_text(searched) == before) << "the searched file changed";
  EXPECT_FALSE(fs::exists(searched + ".partial"));
  EXPECT_FALSE(fs::exists(searched + ".lock"));
  ASSERT_EQ(shell(kBinary + " search " + searched + " --quiet"), 0);
  expect_reference_values(searched, kRefine);
}

/// The pids of `parent`'s children, by their MPI rank (OMPI_COMM_WORLD_RANK).
std::map<int, pid_t> ranks_of(pid_t parent) {
  std::map<int, pid_t> ranks;
  for (const auto& entry : fs::directory_iterator("/proc")) {
    const std::string name = entry.path().filename().string();
    if (name.find_first_not_of("0123456789") != std::string::npos) continue;
    const std::string stat = read_text(entry.path().string() + "/stat");
    const auto close = stat.rfind(')');
    if (close == std::string::npos) continue;
    int ppid = 0;
    char state = 0;
    if (std::sscanf(stat.c_str() + close + 1, " %c %d", &state, &ppid) != 2 || ppid != parent) {
      continue;
    }
    const std::string environ = read_text(entry.path().string() + "/environ");
    const std::string key = std::string("OMPI_COMM_WORLD_RANK=");
    for (std::size_t at = 0; at < environ.size(); at = environ.find('\0', at) + 1) {
      if (environ.compare(at, key.size(), key) == 0) {
        ranks[std::atoi(environ.c_str() + at + key.size())] = std::stoi(name);
        break;
      }
      if (environ.find('\0', at) == std::string::npos) break;
    }
  }
  return ranks;
}

// `mpirun -n 2 ... run` and SIGTERM: rc 1, no message, the lock left, the jobs in flight lost;
// SIGINT to the ranks killed rank 1 by its signal. Now the ranks stop together: rank 0 hands
// out no more work, journals what the workers send, tells them to stop, and each exits 5.
// Open MPI's mpirun, itself signalled, sends SIGTERM to every rank (SIGKILL 1 s later,
// odls_base_sigkill_timeout) and exits 1 whatever the ranks return; a signal to the ranks
// alone gives their code.
TEST_F(Signals, UnderMpirunASignalStopsEveryRankAsInterrupted) {
  if (shell("command -v mpirun >/dev/null") != 0) {
    GTEST_FAIL() << "mpirun not installed (scripts/setup installs openmpi-bin)";
  }
  // a slower variant of the study (about 5 s for both ranks on a quiet 2-core machine), so that
  // the signal lands while the workers compute even on a loaded machine, where mpirun may take
  // a second or more to pass it on
  const std::string slow = path("slow.yaml");
  {
    std::string text = read_text(kSmall);
    text.replace(text.find("t_end: 20.0"), 11, "t_end: 5000.0");
    std::ofstream(slow) << text;
  }
  struct Case {
    std::string name;
    bool to_mpirun;  ///< else SIGINT to rank 1 alone
    int expected;
  };
  for (const Case& c : {Case{"mpirun_term", true, 1}, Case{"rank1_int", false, kInterrupted}}) {
    const std::string out = path(c.name + ".h5");
    const std::string log = path(c.name + ".log");
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    const pid_t mpirun =
        start({"/bin/sh", "-c",
               "exec mpirun --oversubscribe --allow-run-as-root -n 2 " + kBinary + " run " + slow +
                   " --quiet --threads 1 --grace "
                   "0.5 -o " +
                   out},
              fd);
    ::close(fd);
    // wait for the first rows, then signal
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    while ((!fs::exists(out + ".journal") || journal_rows(out + ".journal") < 2) &&
           std::chrono::steady_clock::now() < deadline) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    if (c.to_mpirun) {
      ::kill(mpirun, SIGTERM);
    } else {
      const auto ranks = ranks_of(mpirun);
      ASSERT_EQ(ranks.count(1), 1u) << c.name;
      ::kill(ranks.at(1), SIGINT);
    }
    EXPECT_EQ(wait_for(mpirun), c.expected) << c.name << ": " << read_text(log);
    const std::string message = read_text(log);
    EXPECT_NE(message.find("oddsweep: interrupted; "), std::string::npos) << message;
    expect_only_the_journal(out);
    const std::uint64_t rows = journal_rows(out + ".journal");
    EXPECT_LT(rows, 48u) << c.name;
    EXPECT_NE(message.find("interrupted; " + std::to_string(rows) + " of 48 jobs are safe"),
              std::string::npos)
        << message;
    resume_and_compare(out, slow);
  }
}

}  // namespace
}  // namespace oddsweep
