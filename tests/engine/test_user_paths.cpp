// A new user's paths through the real executable, one test per defect they met:
//   - `-o` replaced whatever was there (another study's results, the study file itself);
//   - `-o DIR/` ran every job, then failed and left a journal behind;
//   - a resubmitted Slurm array task took its share from the array's environment;
//   - a threshold that finds no crossing wrote no file and trapped the jobs in the journal;
//   - a comment edited in an interrupted study made it impossible to resume, and --resume on
//     a finished run failed;
//   - validate accepted `I: 0`, which every job then rejected, and stderr only counted the
//     failures; --threads 0 printed a 300-digit number;
//   - a study's own `output:` could point anywhere, and a name too long for the file system
//     passed validate;
//   - merge, snapshot and search replaced whatever their -o named (a live run's journal, its
//     lock, the study file); --resume of a first run failed, and the refusals of an
//     interrupted run or a missing shard exited 3, the I/O failure's code;
//   - a --reuse of a damaged file left an empty journal that refused the next run.
// Each asserts the documented behaviour (README.md) and the exact exit code.
#include "dataset_values.hpp"
#include "journal.hpp"
#include "shell.hpp"

#include <gtest/gtest.h>
#include <fcntl.h>
#include <hdf5.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;

const std::string kBinary = ODDSWEEP_BINARY;
const std::string kStudy =
    std::string(ODDSWEEP_SOURCE_DIR) + "/tests/data/studies/block_small.yaml";

using Ran = oddsweep::test_support::ShellOutput;
Ran run(const std::string& command) { return oddsweep::test_support::shell_output(command); }

std::string read(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

void write(const fs::path& path, const std::string& text) { std::ofstream(path) << text; }

/// block_small's text with `from` replaced by `to`.
std::string edited(const std::string& from, const std::string& to) {
  std::string text = read(kStudy);
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return text.replace(at, from.size(), to);
}

class UserPaths : public ::testing::Test {
 protected:
  void SetUp() override {
    using oddsweep::test_support::FolderOf;
    dir_ = oddsweep::test_support::fresh_test_folder("paths", FolderOf::test);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  Ran oddsweep(const std::string& arguments) const { return run(kBinary + " " + arguments); }
  ::testing::AssertionResult identical(const std::string& a, const std::string& b) const {
    return oddsweep::test_support::same_dataset_values(a, b);
  }
  /// Every per-job dataset and recorded series equal, value by value (the root keeps the text
  /// of the study that wrote it, which may be another spelling of the same study; a search
  /// rewrites /threshold).
  static ::testing::AssertionResult same_jobs(const std::string& a, const std::string& b) {
    return oddsweep::test_support::same_dataset_values(a, b, [](const std::string& path) {
      return path.find('/') == std::string::npos || path.starts_with("series/");
    });
  }
  fs::path dir_;
};

TEST_F(UserPaths, OutputNeverReplacesTheStudyFileNorAnotherStudysResultsNorOtherFiles) {
  const std::string study = path("s.yaml");
  write(study, read(kStudy));
  Ran r = oddsweep("run " + study + " -o " + study + " --quiet");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("it is the study file itself"), std::string::npos) << r.output;
  EXPECT_EQ(read(study), read(kStudy));
  r = oddsweep("run " + study + " -o " + study + " --overwrite --quiet");  // not even then
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_EQ(read(study), read(kStudy));

  const std::string notes = path("notes.txt");
  write(notes, "my notes\n");
  r = oddsweep("run " + study + " -o " + notes + " --quiet");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("is not an oddsweep results file"), std::string::npos) << r.output;
  EXPECT_EQ(read(notes), "my notes\n");
  EXPECT_FALSE(fs::exists(notes + ".journal"));

  // another study's results: refused, then replaced with --overwrite
  const std::string other = path("other.yaml");
  write(other, edited("study: block_small", "study: other"));
  const std::string out = path("out.h5");
  ASSERT_EQ(oddsweep("run " + other + " -o " + out + " --quiet").code, 0);
  const std::string before = read(out);
  r = oddsweep("run " + study + " -o " + out + " --quiet");
  EXPECT_EQ(r.code, 0) << "the same jobs (the name is not part of the identity): " << r.output;
  write(other, edited("linspace: [0.2, 1.6, 48]", "linspace: [0.2, 1.7, 48]"));
  ASSERT_EQ(oddsweep("run " + other + " -o " + path("other.h5") + " --quiet").code, 0);
  r = oddsweep("run " + study + " -o " + path("other.h5") + " --quiet");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("sweep.xi: value 2 is 0.2297872340425532, was 0.23191489361702128"),
            std::string::npos)
      << r.output;
  EXPECT_EQ(oddsweep("run " + study + " -o " + path("other.h5") + " --overwrite --quiet").code, 0);
  EXPECT_TRUE(identical(path("other.h5"), out));
}

TEST_F(UserPaths, AFolderAsOutputGetsTheStudysNameAndAFailedWriteKeepsTheEarlierFile) {
  fs::create_directories(path("existing"));
  Ran r = oddsweep("run " + kStudy + " -o " + path("existing") + " --quiet");
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(fs::exists(path("existing/block_small.h5")));
  r = oddsweep("run " + kStudy + " -o " + path("new_dir") + "/ --quiet");
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(fs::is_regular_file(path("new_dir/block_small.h5")));
  EXPECT_TRUE(identical(path("new_dir/block_small.h5"), path("existing/block_small.h5")));
  for (const auto& entry : fs::directory_iterator(path("new_dir"))) {
    EXPECT_EQ(entry.path().filename(), "block_small.h5") << "left behind: " << entry.path();
  }
  // a run killed while it writes the final file leaves the earlier file as it was
  const std::string before = read(path("new_dir/block_small.h5"));
  r = run("ODDSWEEP_FAULT=while_writing " + kBinary + " run " + kStudy + " -o " + path("new_dir") +
          "/ --quiet");
  EXPECT_EQ(r.code, 128 + SIGKILL);
  EXPECT_EQ(read(path("new_dir/block_small.h5")), before);
}

TEST_F(UserPaths, ARefusedRunPaysForNothing) {
  // an unwritable output folder is refused before the first job: no journal, no rows
  fs::create_directories(path("ro"));
  fs::permissions(path("ro"), fs::perms::owner_read | fs::perms::owner_exec);
  if (::access(path("ro").c_str(), W_OK) == 0) GTEST_SKIP() << "root writes anywhere";
  const Ran r = oddsweep("run " + kStudy + " -o " + path("ro/out.h5") + " --quiet");
  EXPECT_EQ(r.code, 3) << r.output;
  EXPECT_EQ(r.output.find("jobs in"), std::string::npos) << r.output;
}

TEST_F(UserPaths, SlurmScriptsNameTheShardAndResumeAndMergeAfterAny) {
  const Ran r = oddsweep("slurm " + kStudy +
                         " --tasks 3 --cpus-per-task 2 --time 1-00:30 --mem 2G "
                         "--qos normal --constraint 'skylake&ib' --sbatch-line=--exclusive "
                         "--setup 'module load hdf5' --dir " +
                         path("slurm") + " -o " + path("merged.h5"));
  ASSERT_EQ(r.code, 0) << r.output;
  const std::string array = read(path("slurm/block_small.array.sbatch"));
  const std::string merge = read(path("slurm/block_small.merge.sbatch"));
  const std::string submit = read(path("slurm/block_small.submit.sh"));
  EXPECT_NE(array.find("--shard \"${shard}/3\""), std::string::npos) << array;
  for (const char* line :
       {"#SBATCH --mem=2G\n", "#SBATCH --qos=normal\n", "#SBATCH --constraint=skylake&ib\n",
        "#SBATCH --exclusive\n", "#SBATCH --time=1-00:30\n", "\nmodule load hdf5\n"}) {
    EXPECT_NE(array.find(line), std::string::npos) << line;
    EXPECT_NE(merge.find(line), std::string::npos) << line;
  }
  EXPECT_NE(merge.find("#SBATCH --cpus-per-task=2"), std::string::npos);
  EXPECT_NE(merge.find("--threads \"${SLURM_CPUS_PER_TASK:-1}\""), std::string::npos);
  EXPECT_NE(submit.find("--dependency=afterany:"), std::string::npos);

  // A task resubmitted alone (`sbatch --array=2`): Slurm gives it the array environment of
  // its own submission (COUNT 1, MIN 2), yet it computes shard 2 of 3.
  const std::string task =
      "SLURM_ARRAY_TASK_ID=2 SLURM_ARRAY_TASK_COUNT=1 SLURM_ARRAY_TASK_MIN=2 "
      "PATH=/usr/bin:/bin bash " +
      path("slurm/block_small.array.sbatch");
  Ran t = run("sed -i 's/^module load hdf5$/true/' " + path("slurm/*.sbatch") + " && " + task);
  ASSERT_EQ(t.code, 0) << t.output;
  const std::string shard = path("slurm/shards/block_small.shard-2.h5");
  ASSERT_TRUE(fs::exists(shard));
  EXPECT_NE(run("h5dump -a /shard_index " + shard).output.find("(0): 2"), std::string::npos);
  const auto written = fs::last_write_time(shard);
  t = run(task);  // run again: a finished shard is left as it is
  EXPECT_EQ(t.code, 0) << t.output;
  EXPECT_EQ(fs::last_write_time(shard), written);
  // the merge with shards 0 and 1 missing prints the line that resubmits them
  t = run("PATH=/usr/bin:/bin bash " + path("slurm/block_small.merge.sbatch"));
  EXPECT_EQ(t.code, 1) << t.output;
  EXPECT_NE(
      t.output.find("sbatch --parsable --array=0,1 '" + path("slurm/block_small.array.sbatch")),
      std::string::npos)
      << t.output;
  EXPECT_FALSE(fs::exists(path("merged.h5")));
}

TEST_F(UserPaths, SlurmValuesThatWouldInjectIntoTheScriptAreRefused) {
  for (const std::string& bad :
       {std::string("--partition $'debug\\ntouch ") + path("pwned") + "'",
        std::string("--time '1:00; id'"), std::string("--time 25:00:00:00"),
        std::string("--mem 4GB"), std::string("--account 'a b'"), std::string("--qos '$(id)'"),
        std::string("--constraint 'a;b'"), std::string("--sbatch-line $'--exclusive\\ntouch x'"),
        std::string("--setup $'a\\nb'"), std::string("--dir '") + path("with space") + "'"}) {
    const std::string time = bad.rfind("--time", 0) == 0 ? "" : " --time 10";
    const std::string dir = bad.rfind("--dir", 0) == 0 ? "" : " --dir " + path("s");
    const Ran r = run("bash -c \"" + kBinary + " slurm " + kStudy + " --tasks 2 --cpus-per-task 1" +
                      time + dir + " " + bad + "\" 2>&1 | head -c 2000");
    EXPECT_NE(r.output.find("oddsweep: --"), std::string::npos) << bad << ": " << r.output;
    EXPECT_FALSE(fs::exists(path("s/block_small.array.sbatch"))) << bad;
  }
  EXPECT_FALSE(fs::exists(path("pwned")));
}

TEST_F(UserPaths, AThresholdNotFoundStillWritesEveryJobAndSearchRedoesOnlyTheSearch) {
  const std::string narrow = path("narrow.yaml");
  write(narrow, read(kStudy) + "threshold: {parameter: xi, bracket: [0.2, 0.5]}\n");
  const std::string out = path("out.h5");
  Ran r = oddsweep("run " + narrow + " -o " + out);
  EXPECT_EQ(r.code, 6) << r.output;
  ASSERT_TRUE(fs::exists(out));
  EXPECT_FALSE(fs::exists(out + ".journal"));
  EXPECT_NE(r.output.find("oddsweep search " + out + " --study " + narrow), std::string::npos);
  EXPECT_NE(run("h5dump -d /threshold/found " + out).output.find("(0): 0"), std::string::npos);
  r = oddsweep("status " + out);
  EXPECT_EQ(r.code, 0);
  EXPECT_NE(r.output.find(out + ": finished"), std::string::npos) << r.output;

  // The bracket widened: the Hopf threshold xi = 1 (closed form) is found, no job is run.
  const std::string wide = path("wide.yaml");
  write(wide, read(kStudy) + "threshold: {parameter: xi, bracket: [0.5, 1.5], xtol: 1.0e-9}\n");
  const std::string jobs_before = path("before.h5");
  fs::copy_file(out, jobs_before);
  r = oddsweep("search " + out + " --study " + wide);
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_EQ(r.output.find("jobs in"), std::string::npos) << "no sweep: " << r.output;
  EXPECT_NE(run("h5dump -d /threshold/found " + out).output.find("(0): 1"), std::string::npos);
  const Ran value = run("h5dump -d /threshold/value -m %.12f " + out);
  EXPECT_NE(value.output.find("(0): 1.0000000"), std::string::npos) << value.output;
  EXPECT_TRUE(same_jobs(out, jobs_before));
  // a study that changes a job is refused, naming the change
  write(wide,
        edited("t_end: 20.0", "t_end: 21.0") + "threshold: {parameter: xi, bracket: [0.5, 1.5]}\n");
  r = oddsweep("search " + out + " --study " + wide);
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("(integrator.t_end: 21, was 20)"), std::string::npos) << r.output;
}

// `info` of a file with failed jobs shows the failures by kind that `run` printed when it wrote
// the file, read back from the file's /status and /message: block_small at max_steps 2500
// fails the 27 of its 48 jobs that need more steps (up to 2842), all of one kind. A retry
// that runs them all leaves no failures to show.
TEST_F(UserPaths, InfoShowsTheFailuresByKindThatRunPrinted) {
  const std::string study = path("tight.yaml");
  write(study, edited("t_end: 20.0", "t_end: 20.0\n  max_steps: 2500"));
  const std::string out = path("tight.h5");
  const Ran ran = oddsweep("run " + study + " -o " + out + " --threads 2");
  EXPECT_EQ(ran.code, 1) << ran.output;
  const std::string report =
      "27 failed job(s), 1 kind(s) of failure:\n"
      "  27 x (first: job 21): max_steps (2500) reached at t = 19.549197 "
      "s; raise integrator.max_steps\n";
  EXPECT_NE(ran.output.find("oddsweep: " + report), std::string::npos) << ran.output;
  Ran info = oddsweep("info " + out);
  EXPECT_EQ(info.code, 0) << info.output;
  EXPECT_NE(info.output.find("\nstatus: ok 21, too_many_steps 27\nfailures:    " + report),
            std::string::npos)
      << info.output;
  ASSERT_EQ(oddsweep("run " + study + " -o " + out +
                     " --retry-failed --max-steps 1000000 "
                     "--quiet")
                .code,
            0);
  info = oddsweep("info " + out);
  EXPECT_NE(info.output.find("\nstatus: ok 48\n"), std::string::npos) << info.output;
  EXPECT_EQ(info.output.find("failures:"), std::string::npos) << info.output;

  // The refined jobs' failures count too, as in the run's report: block_refine at max_steps
  // 1500 fails 7 of its 10 grid jobs and 32 of its 63 refined ones.
  const std::string refine_text =
      read(std::string(ODDSWEEP_SOURCE_DIR) + "/tests/data/studies/block_refine.yaml");
  const std::string refine = path("tight_refine.yaml");
  write(refine,
        std::string(refine_text)
            .replace(refine_text.find("t_end: 12.0"), 11, "t_end: 12.0\n  max_steps: 1500"));
  const std::string refined = path("tight_refine.h5");
  const Ran refined_run = oddsweep("run " + refine + " -o " + refined + " --threads 2");
  EXPECT_EQ(refined_run.code, 1) << refined_run.output;
  const std::string refined_report =
      "39 failed job(s), 1 kind(s) of failure:\n"
      "  39 x (first: job 2): max_steps (1500) reached at t = "
      "11.330306 s; raise integrator.max_steps\n";
  EXPECT_NE(refined_run.output.find("oddsweep: " + refined_report), std::string::npos)
      << refined_run.output;
  info = oddsweep("info " + refined);
  EXPECT_NE(info.output.find("\nstatus: ok 3, too_many_steps 7\n"), std::string::npos)
      << info.output;
  EXPECT_NE(info.output.find(" 31 ok: depth 3 reached"), std::string::npos) << info.output;
  EXPECT_NE(info.output.find("\nfailures:    " + refined_report), std::string::npos) << info.output;
}

TEST_F(UserPaths, PointsOfAThresholdCurveNotFoundAreNamedStoredAsNaNAndExit6) {
  // The odd block's Hopf point kappa_a* = Gamma sqrt(kappa / I) = 6.532 Gamma lies in the
  // bracket [0.01, 0.02] for Gamma = 0.002 (0.013064), not for 0.004 (0.026128).
  const std::string study = path("curve.yaml");
  write(study,
        "study: curve\nmodel: odd_block\nsweep:\n  Gamma: [0.002, 0.004]\n"
        "integrator: {t_end: 1.0}\n"
        "threshold: {parameter: kappa_a, bracket: [0.01, 0.02], xtol: 1.0e-9}\n");
  const std::string out = path("curve.h5");
  for (const std::string quiet : {"", " --quiet"}) {
    fs::remove(out);
    const Ran r = oddsweep("run " + study + " -o " + out + quiet);
    EXPECT_EQ(r.code, 6) << r.output;  // as a failed job exits 1: the file is written
    EXPECT_NE(r.output.find("threshold on kappa_a: not found at 1 of the 2 curve points: \n"
                            "  Gamma = 0.004: no sign change of the criterion on [0.01, 0.02]"),
              std::string::npos)
        << r.output;
    EXPECT_EQ(r.output.find("\n  Gamma = 0.002:"), std::string::npos) << r.output;  // found
    // every point's line names it, at 6 significant digits, unless --quiet (issue 26)
    const bool lines = quiet.empty();
    EXPECT_EQ(r.output.find("oddsweep: threshold Gamma = 0.002: kappa_a = 0.0130639 (") !=
                  std::string::npos,
              lines)
        << r.output;
    EXPECT_EQ(r.output.find("oddsweep: threshold Gamma = 0.004: kappa_a not found in [0.01, "
                            "0.02]: no sign change") != std::string::npos,
              lines)
        << r.output;
    ASSERT_TRUE(fs::exists(out)) << r.output;
  }
  const std::string summary = oddsweep("info " + out).output;
  EXPECT_NE(summary.find("1 of 2 points found (1 not found), kappa_a* in [0.0130639, "
                         "0.0130639] N m/rad\n"),
            std::string::npos)
      << summary;
  EXPECT_NE(summary.find("Hopf bifurcation at 1 point(s), frequency 6.53197 rad/s\n"),
            std::string::npos)
      << summary;
  // Gamma = 0.004 has no p*, bracket or mode: NaN; its evaluations a true count, 0.
  for (const char* name : {"value", "criterion", "bracket_lower", "bracket_upper", "frequency",
                           "period", "crossing_speed"}) {
    const Ran dump = run("h5dump -d /threshold/" + std::string(name) + " " + out);
    EXPECT_NE(dump.output.find(", nan\n"), std::string::npos) << name << ": " << dump.output;
  }
  EXPECT_NE(run("h5dump -d /threshold/evaluations " + out).output.find(", 0\n"), std::string::npos);
}

TEST_F(UserPaths, ResumeIsKeyedToMeaningAndIsANoOpOnAFinishedRun) {
  const std::string reference = path("reference.h5");
  ASSERT_EQ(oddsweep("run " + kStudy + " -o " + reference + " --quiet").code, 0);
  const std::string out = path("out.h5");
  ASSERT_EQ(run("ODDSWEEP_FAULT=after_records:10 " + kBinary + " run " + kStudy + " -o " + out +
                " --threads 1 --quiet")
                .code,
            128 + SIGKILL);
  // re-commented, described anew, keys reordered, output moved: the same jobs
  const std::string study = path("recommented.yaml");
  std::string text = edited("description: fault-injection and distribution tests",
                            "description: a new description  # and a comment");
  text.replace(text.find("output: results/block_small.h5"), 30, "output: elsewhere/x.h5");
  text = "# a new first line\nmodel: odd_block\n" +
         text.replace(text.find("model: odd_block\n"), 17, "");
  write(study, text);
  Ran r = oddsweep("run " + study + " -o " + out + " --resume --quiet");
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(same_jobs(out, reference));
  EXPECT_FALSE(fs::exists(out + ".journal"));
  // --resume on the finished run: nothing to do, exit 0, the file untouched
  const auto written = fs::last_write_time(out);
  r = oddsweep("run " + study + " -o " + out + " --resume");
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("nothing to resume"), std::string::npos) << r.output;
  EXPECT_EQ(fs::last_write_time(out), written);
  // the raw text's hash is kept in the provenance
  EXPECT_NE(run("h5dump -a /provenance/study_text_sha256 " + out).output.find("\""),
            std::string::npos);

  // one axis value changed: refused, naming it
  ASSERT_EQ(run("ODDSWEEP_FAULT=after_records:10 " + kBinary + " run " + kStudy + " -o " +
                path("again.h5") + " --threads 1 --quiet")
                .code,
            128 + SIGKILL);
  write(study, edited("xi: {linspace: [0.2, 1.6, 48]}", "xi: {linspace: [0.2, 1.6, 41]}"));
  r = oddsweep("run " + study + " -o " + path("again.h5") + " --resume --quiet");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("sweep.xi: 41 values, was 48"), std::string::npos) << r.output;
  std::string one = read(kStudy);
  one.replace(one.find("xi: {linspace: [0.2, 1.6, 48]}"), 30, "xi: {linspace: [0.2, 1.7, 48]}");
  write(study, one);
  r = oddsweep("run " + study + " -o " + path("again.h5") + " --resume --quiet");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("sweep.xi: value 2 is"), std::string::npos) << r.output;
}

TEST_F(UserPaths, ValidateRunsTheModelsOwnChecksAndRunListsEachFailure) {
  const auto refused = [&](const std::string& name, const std::string& text,
                           const std::string& message) {
    write(path(name), text);
    const Ran r = oddsweep("validate " + path(name));
    EXPECT_EQ(r.code, 2) << name;
    EXPECT_NE(r.output.find(name + ":" + message), std::string::npos) << r.output;
  };
  refused("zero.yaml", "study: z\nmodel: odd_block\nparameters:\n  I: 0\n",
          "4:6: parameters.I: 0 is outside the bounds (0, inf)");
  // a check only the model makes (a ring's vertex count is a multiple of 4), at an axis end
  refused("ring.yaml", "study: r\nmodel: ring_impact\nsweep:\n  N: [8, 12, 14]\n",
          "4:3: sweep.N: model 'ring_impact' rejects the job at N = 14: ring_impact: N must be a "
          "multiple of 4");
  // a derived parameter leaving its bounds at an axis end
  refused("derived.yaml",
          "study: d\nmodel: odd_block\nsweep:\n  Q: [1.0, -2.0]\nderived:\n"
          "  Gamma: \"sqrt(I * kappa) / Q\"\n",
          "6:3: derived.Gamma: model 'odd_block' rejects the job at Q = -2");
  EXPECT_NE(oddsweep("models").output.find("I              = 0.001125     [kg m^2] in (0, inf)"),
            std::string::npos);

  // failures listed by message, with count and first job
  const std::string tight = path("tight.yaml");
  write(tight, edited("t_end: 20.0", "t_end: 20.0\n  max_steps: 2500"));
  Ran r = oddsweep("run " + tight + " -o " + path("tight.h5"));
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find("failed job(s), 1 kind(s) of failure:\n"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(" x (first: job "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("): max_steps (2500) reached at t = "), std::string::npos) << r.output;

  r = oddsweep("run " + kStudy + " --threads 0");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("must be a number > 0, got '0'"), std::string::npos) << r.output;
  EXPECT_LT(r.output.size(), 400u) << r.output;
}

TEST_F(UserPaths, AStudysOwnOutputStaysUnderTheWorkingDirectoryAndNamesFit) {
  for (const std::string output : {"/dev/null", "../elsewhere/notes.txt", "a/../../b.h5"}) {
    write(path("o.yaml"), edited("output: results/block_small.h5", "output: " + output));
    const Ran r = oddsweep("validate " + path("o.yaml"));
    EXPECT_EQ(r.code, 2) << output;
    EXPECT_NE(r.output.find("o.yaml:14:9: output: "), std::string::npos) << r.output;
  }
  write(path("long.yaml"), edited("study: block_small", "study: " + std::string(300, 'x')));
  Ran r = oddsweep("validate " + path("long.yaml"));
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("long.yaml:3:8: study: the study name has 300 characters, at most 200"),
            std::string::npos)
      << r.output;
  write(path("name.yaml"), edited("output: results/block_small.h5",
                                  "output: results/" + std::string(250, 'y') + ".h5"));
  r = oddsweep("validate " + path("name.yaml"));
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("characters: with the journal's suffix"), std::string::npos) << r.output;
}

}  // namespace

namespace {

TEST_F(UserPaths, MergeCopiesTheShardsCalibrationAndRefusesShardsThatDisagree) {
  const std::string study =
      std::string(ODDSWEEP_SOURCE_DIR) + "/tests/data/studies/box_calibrate.yaml";
  ASSERT_EQ(oddsweep("run " + study + " -o " + path("single.h5") + " --quiet").code, 0);
  for (int i = 0; i < 2; ++i) {
    ASSERT_EQ(oddsweep("run " + study + " --shard " + std::to_string(i) + "/2 -o " +
                       path("shard" + std::to_string(i) + ".h5") + " --quiet")
                  .code,
              0);
  }
  const Ran merged =
      oddsweep("merge " + path("shard0.h5") + " " + path("shard1.h5") + " -o " + path("merged.h5"));
  EXPECT_EQ(merged.code, 0) << merged.output;
  EXPECT_EQ(merged.output.find("calibration"), std::string::npos) << "no fit: " << merged.output;
  EXPECT_TRUE(identical(path("merged.h5"), path("single.h5")));

  // apply: false leaves the calibration out of the identity: shards fitted from another start
  // merge as one study, but their fits differ in the last bits, and the merge says so.
  std::string text = read(study);
  text.replace(text.find("apply: true"), 11, "apply: false");
  write(path("a.yaml"), text);
  text.replace(text.find("start: 0.42"), 11, "start: 0.30");
  write(path("b.yaml"), text);
  ASSERT_EQ(
      oddsweep("run " + path("a.yaml") + " --shard 0/2 -o " + path("a0.h5") + " --quiet").code, 0);
  ASSERT_EQ(
      oddsweep("run " + path("b.yaml") + " --shard 1/2 -o " + path("b1.h5") + " --quiet").code, 0);
  const Ran refused = oddsweep("merge " + path("a0.h5") + " " + path("b1.h5") + " -o " +
                               path("ab.h5") + " --quiet");
  EXPECT_EQ(refused.code, 3) << refused.output;
  EXPECT_NE(refused.output.find("differ: they are not of one run"), std::string::npos)
      << refused.output;
  EXPECT_FALSE(fs::exists(path("ab.h5")));
}

}  // namespace

namespace {

using oddsweep::test_support::dataset_values;

/// Every writing command, aimed at `target`: each is refused with `code`, and `target`'s bytes
/// stay as they were (an absent target stays absent).
struct Writers {
  const UserPaths& test;
  std::string study, shard0, shard1, results, running;
  void refuse_all(const std::string& target, int code, const std::string& why,
                  bool with_overwrite = true) const {
    const bool existed = fs::exists(target);
    const std::string before = existed ? read(target) : std::string();
    std::vector<std::string> commands = {
        "merge " + shard0 + " " + shard1 + " -o " + target, "snapshot " + running + " -o " + target,
        "search " + results + " -o " + target, "run " + study + " -o " + target};
    for (const std::string& command : commands) {
      for (const char* overwrite : {"", " --overwrite"}) {
        if (*overwrite && !with_overwrite) continue;
        const Ran r = run(kBinary + " " + command + overwrite + " --quiet");
        EXPECT_EQ(r.code, code) << command << overwrite << ": " << r.output;
        EXPECT_NE(r.output.find(why), std::string::npos)
            << command << overwrite << ": " << r.output;
        EXPECT_EQ(fs::exists(target), existed) << command << overwrite;
        if (existed) {
          EXPECT_TRUE(read(target) == before) << "changed: " << command << overwrite;
        }
      }
    }
  }
};

TEST_F(UserPaths, NoWriterReplacesARunsOwnFilesTheStudyOrAnUnnamedFile) {
  const std::string study = path("s.yaml");  // with a threshold, for `search`
  write(study, read(kStudy) + "threshold: {parameter: xi, bracket: [0.5, 1.5]}\n");
  ASSERT_EQ(oddsweep("run " + study + " -o " + path("reference.h5") + " --quiet").code, 0);
  for (const char* i : {"0", "1"}) {
    ASSERT_EQ(oddsweep("run " + study + " --shard " + i + "/2 -o " +
                       path("s" + std::string(i) + ".h5") + " --quiet")
                  .code,
              0);
  }
  // A run killed after 10 rows, whose lock this process then holds: to every other process
  // it is a live run (as one stopped by SIGSTOP is).
  const std::string out = path("out.h5");
  ASSERT_EQ(run("ODDSWEEP_FAULT=after_records:10 " + kBinary + " run " + study + " -o " + out +
                " --threads 1 --quiet")
                .code,
            128 + SIGKILL);
  std::optional<oddsweep::OutputLock> live(std::in_place, out);
  fs::copy_file(out + ".journal", path("unrelated.bin"));  // a journal by its content only
  fs::copy_file(out + ".lock", path("held.txt"));          // "pid N on HOST"
  write(path("notes.txt"), "my notes\n");
  fs::copy_file(study, path("copy.yaml"));
  const Writers writers{*this, study, path("s0.h5"), path("s1.h5"), path("reference.h5"), out};
  for (const char* own : {".journal", ".lock", ".journal.study", ".partial"}) {
    writers.refuse_all(out + own, 2, "the name is that of ");
  }
  writers.refuse_all(path("unrelated.bin"), 2, "by its content it is a run's journal");
  writers.refuse_all(path("held.txt"), 2, "by its content it is a run's output lock");
  write(path("busy.dat"), "written by a live process\n");
  const int busy = ::open(path("busy.dat").c_str(), O_RDONLY);
  ASSERT_EQ(::flock(busy, LOCK_EX), 0);
  writers.refuse_all(path("busy.dat"), 2, "it is a file a live process holds locked");
  ::close(busy);
  writers.refuse_all(path("copy.yaml"), 2, "it is a study file");
  write(path("other.yaml"), edited("study: block_small", "study: other"));  // any study
  writers.refuse_all(path("other.yaml"), 2, "it is a study file");
  writers.refuse_all(path("notes.txt"), 2, "is not an oddsweep results file", false);
  // The live run's output itself: refused, naming the process that holds the lock.
  writers.refuse_all(out, 7, "is being written by a live run (pid " + std::to_string(::getpid()));
  // The study given, even with --overwrite (run, and search with --study).
  Ran r = oddsweep("run " + study + " -o " + study + " --overwrite --quiet");
  EXPECT_EQ(r.code, 2) << r.output;
  r = oddsweep("search " + path("reference.h5") + " --study " + study + " -o " + study +
               " --overwrite --quiet");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("it is the study file itself"), std::string::npos) << r.output;
  EXPECT_EQ(read(study), read(path("copy.yaml")));
  // Once no process holds the lock the run is interrupted: a writer is refused as such, and
  // the run resumes to the values of the uninterrupted one.
  live.reset();
  r = oddsweep("merge " + path("s0.h5") + " " + path("s1.h5") + " -o " + out + " --overwrite");
  EXPECT_EQ(r.code, 7) << r.output;
  EXPECT_NE(r.output.find("has an interrupted run"), std::string::npos) << r.output;
  r = oddsweep("run " + study + " -o " + out + " --resume --quiet");
  ASSERT_EQ(r.code, 0) << r.output;
  const auto reference = dataset_values(path("reference.h5"));
  ASSERT_FALSE(reference.empty());
  EXPECT_EQ(dataset_values(out), reference);
  // A merge's and a search's own results of the study are theirs to replace.
  EXPECT_EQ(oddsweep("merge " + path("s0.h5") + " " + path("s1.h5") + " -o " + out).code, 0);
  EXPECT_EQ(dataset_values(out), reference);
  EXPECT_EQ(oddsweep("search " + path("reference.h5") + " -o " + out + " --quiet").code, 0);
  EXPECT_EQ(dataset_values(out), reference);
}

TEST_F(UserPaths, ResumeOnAFirstRunRunsItAndTheStateRefusalsHaveTheirOwnExitCode) {
  const std::string out = path("first.h5");
  Ran r = oddsweep("run " + kStudy + " -o " + out + " --resume --quiet");
  EXPECT_EQ(r.code, 0) << r.output;
  ASSERT_TRUE(fs::exists(out));
  EXPECT_FALSE(fs::exists(out + ".journal"));
  ASSERT_EQ(oddsweep("run " + kStudy + " -o " + path("plain.h5") + " --quiet").code, 0);
  const auto plain = dataset_values(path("plain.h5"));
  ASSERT_FALSE(plain.empty());
  EXPECT_EQ(dataset_values(out), plain);
  // an interrupted run at the output: 7, not the I/O failure's 3
  ASSERT_EQ(run("ODDSWEEP_FAULT=after_records:4 " + kBinary + " run " + kStudy + " -o " + out +
                " --threads 1 --quiet")
                .code,
            128 + SIGKILL);
  r = oddsweep("run " + kStudy + " -o " + out + " --quiet");
  EXPECT_EQ(r.code, 7) << r.output;
  EXPECT_NE(r.output.find("has an interrupted run (" + out +
                          ".journal, no process holds its "
                          "lock): continue it with --resume"),
            std::string::npos)
      << r.output;
  // a merge with a shard missing: 7
  ASSERT_EQ(oddsweep("run " + kStudy + " --shard 0/3 -o " + path("c0.h5") + " --quiet").code, 0);
  r = oddsweep("merge " + path("c0.h5") + " -o " + path("never.h5"));
  EXPECT_EQ(r.code, 7) << r.output;
  EXPECT_NE(r.output.find("missing shard(s) 1, 2 of 3"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(path("never.h5")));
}

TEST_F(UserPaths, AReuseOfADamagedFileIsRefusedBeforeAnyFileIsMade) {
  const std::string earlier = path("earlier.h5");
  ASSERT_EQ(oddsweep("run " + kStudy + " -o " + earlier + " --quiet").code, 0);
  // one stored value changed: its row's checksum no longer matches, the header still reads
  {
    const hid_t file = H5Fopen(earlier.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    ASSERT_GE(file, 0);
    const hid_t set = H5Dopen2(file, "/amplitude", H5P_DEFAULT);
    ASSERT_GE(set, 0);
    std::vector<double> values(48);
    ASSERT_GE(H5Dread(set, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()), 0);
    values[30] += 1.0;
    ASSERT_GE(H5Dwrite(set, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()), 0);
    H5Dclose(set);
    H5Fclose(file);
  }
  const std::string out = path("out.h5");
  Ran r = oddsweep("run " + kStudy + " --reuse " + earlier + " -o " + out + " --quiet");
  EXPECT_EQ(r.code, 3) << r.output;
  EXPECT_NE(r.output.find("checksum"), std::string::npos) << r.output;
  for (const char* made : {"", ".journal", ".journal.study", ".lock", ".partial"}) {
    EXPECT_FALSE(fs::exists(out + made)) << made;
  }
  r = oddsweep("status " + out);
  EXPECT_NE(r.output.find("no run at " + out), std::string::npos) << r.output;
  r = oddsweep("run " + kStudy + " -o " + out + " --quiet");
  EXPECT_EQ(r.code, 0) << r.output;
}

}  // namespace
