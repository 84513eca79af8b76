// What a user expects of the command line (issue 26, sections 1, 2 and 6), through the real
// executable: lookup (`models NAME`, `--list`, `help COMMAND`), "did you mean" before every
// list of valid names, shell completion, `--json` of info / status / models / validate, the
// dry run's total, `--all` and `--estimate`, `clean`, the notice of a rerun that replaces its
// results, the messages (threshold lines, what changed, the way on after a refused resume,
// reuse, a tab in YAML, a t_end shorter than an observation window, progress into a file) and
// the study copy the Slurm scripts run. Each asserts the exact text or value.
#include "journal.hpp"
#include "shell.hpp"
#include "suggest.hpp"

#include <gtest/gtest.h>

#include <csignal>
#include <filesystem>
#include <fstream>
#include <optional>
#include <regex>
#include <string>

namespace {

namespace fs = std::filesystem;
using oddsweep::test_support::read_text;

const std::string kBinary = ODDSWEEP_BINARY;
const std::string kStudy =
    std::string(ODDSWEEP_SOURCE_DIR) + "/tests/data/studies/block_small.yaml";

using Ran = oddsweep::test_support::ShellOutput;
Ran run(const std::string& command) { return oddsweep::test_support::shell_output(command); }

void write(const fs::path& path, const std::string& text) { std::ofstream(path) << text; }

/// block_small's text with `from` replaced by `to`.
std::string edited(const std::string& from, const std::string& to) {
  std::string text = read_text(kStudy);
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return text.replace(at, from.size(), to);
}

bool has(const Ran& r, const std::string& text) { return r.output.find(text) != std::string::npos; }

/// What a Python expression over the JSON document `json` (bound to `d`) gives, a tuple's
/// items joined by spaces, through Debian's python3 (so the JSON is checked to parse too).
std::string json_query(const std::string& json, const std::string& expression) {
  const fs::path stem =
      fs::temp_directory_path() / ("oddsweep_cli_json_" + std::to_string(::getpid()));
  write(stem.string() + ".json", json);
  write(stem.string() + ".py", expression);
  const Ran r =
      run("/usr/bin/python3 -c 'import json, sys\nd = json.load(open(sys.argv[1]))\n"
          "r = eval(open(sys.argv[2]).read())\n"
          "print(*(r if isinstance(r, tuple) else (r,)))' " +
          stem.string() + ".json " + stem.string() + ".py");
  fs::remove(stem.string() + ".json");
  fs::remove(stem.string() + ".py");
  EXPECT_EQ(r.code, 0) << r.output << "\n" << json;
  return r.output.substr(0, r.output.find_last_not_of('\n') + 1);
}

class Cli : public ::testing::Test {
 protected:
  void SetUp() override {
    using oddsweep::test_support::FolderOf;
    dir_ = oddsweep::test_support::fresh_test_folder("cli", FolderOf::test);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  Ran oddsweep(const std::string& arguments) const { return run(kBinary + " " + arguments); }
  /// stdout alone (stderr dropped), for JSON.
  Ran stdout_of(const std::string& arguments) const {
    return run(kBinary + " " + arguments + " 2>/dev/null");
  }
  /// block_small killed by SIGKILL after `rows` journaled rows: an interrupted run at `out`.
  void interrupted_run(const std::string& study, const std::string& out, int rows = 10) const {
    ASSERT_EQ(run("ODDSWEEP_FAULT=after_records:" + std::to_string(rows) + " " + kBinary + " run " +
                  study + " -o " + out + " --threads 1 --quiet")
                  .code,
              128 + SIGKILL);
    ASSERT_TRUE(fs::exists(out + ".journal"));
  }
  fs::path dir_;
};

TEST(EditDistance, CountsInsertionsDeletionsSubstitutionsAndSwaps) {
  EXPECT_EQ(oddsweep::edit_distance("kitten", "sitting"), 3u);
  EXPECT_EQ(oddsweep::edit_distance("kapa", "kappa"), 1u);
  EXPECT_EQ(oddsweep::edit_distance("tned", "tend"), 1u);  // one swap of neighbours
  EXPECT_EQ(oddsweep::edit_distance("", "abc"), 3u);
  EXPECT_EQ(oddsweep::edit_distance("xi", "xi"), 0u);
  const std::vector<std::string> names = {"kappa", "Gamma", "I", "kappa_a", "Q", "xi"};
  EXPECT_EQ(oddsweep::nearest_names("kapa", names), std::vector<std::string>{"kappa"});
  EXPECT_EQ(oddsweep::nearest_names("kappa_A", names), std::vector<std::string>{"kappa_a"});
  EXPECT_TRUE(oddsweep::nearest_names("zz", names).empty());     // 2 edits of 2 letters: none
  EXPECT_TRUE(oddsweep::nearest_names("kappa", names).empty());  // valid: nothing to suggest
  EXPECT_EQ(oddsweep::did_you_mean("Gama", names), "did you mean 'Gamma'? ");
  EXPECT_EQ(oddsweep::did_you_mean("x", {"xi", "X"}), "did you mean 'xi' or 'X'? ");
}

TEST_F(Cli, ModelsNameListAndHelpCommand) {
  Ran r = oddsweep("models odd_block");
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_EQ(r.output.rfind("odd_block: ", 0), 0u) << r.output;
  EXPECT_FALSE(has(r, "hexagon_wheel:")) << r.output;
  r = oddsweep("models --list");
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("\nodd_block\n"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find(' '), std::string::npos) << "names only: " << r.output;
  r = oddsweep("models odd_blok");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_TRUE(has(r, "unknown model 'odd_blok': did you mean 'odd_block'? (registered models: "))
      << r.output;

  r = oddsweep("help run");
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(has(r, "--dry-run") && has(r, "--estimate") && has(r, "study file (YAML)"))
      << r.output;
  r = oddsweep("help");
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(has(r, "clean") && has(r, "completion") && has(r, "snapshot")) << r.output;
  r = oddsweep("hlep");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_TRUE(has(r, "oddsweep: unknown command 'hlep': did you mean 'help'? (commands: run, "))
      << r.output;
  r = oddsweep("run " + kStudy + " --dryrun");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_TRUE(has(r, "oddsweep run: --dryrun: did you mean '--dry-run'?\n")) << r.output;
  EXPECT_EQ(oddsweep("models --list --json").code, 2);
  r = oddsweep("help rnu");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_TRUE(has(r, "unknown command 'rnu': did you mean 'run'?")) << r.output;
}

TEST_F(Cli, UnknownNamesInStudiesSuggestTheNearestBeforeTheList) {
  const std::string study = path("s.yaml");
  const auto refused = [&](const std::string& text, const std::string& expected) {
    write(study, text);
    const Ran r = oddsweep("validate " + study);
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_TRUE(has(r, expected)) << "expected: " << expected << "\ngot: " << r.output;
  };
  refused(edited("model: odd_block", "model: odd_blok"),
          "model: unknown model 'odd_blok': did you mean 'odd_block'? (registered models: ");
  refused(edited("integrator:", "integrater:"),
          "integrater: unknown key: did you mean 'integrator'? (allowed: study, model, ");
  refused(edited("t_end: 20.0", "t_ned: 20.0"),
          "integrator.t_ned: unknown key: did you mean 't_end'? (allowed: method, ");
  refused(edited("derived:", "parameters: {kapa: 0.05}\nderived:"),
          "parameters.kapa: not a parameter of model 'odd_block': did you mean 'kappa'? "
          "(parameters: ");
  refused(edited("xi * Gamma", "xi * Gama"), "did you mean 'Gamma'? (symbols: ");
  refused(edited("record:", "observables: [amplitud]\nrecord:"),
          "'amplitud' is not one of the observables of model 'odd_block': did you mean "
          "'amplitude'? (observables: ");
  // nothing near: the list alone, as before
  refused(edited("integrator:", "zzzz:"), "zzzz: unknown key (allowed: study, model, ");
}

TEST_F(Cli, CompletionScriptsAreGeneratedFromTheCommandLine) {
  const Ran bash = oddsweep("completion bash");
  ASSERT_EQ(bash.code, 0) << bash.output;
  EXPECT_TRUE(has(bash, "complete -o filenames -F _oddsweep oddsweep")) << bash.output;
  write(path("oddsweep.bash"), bash.output);
  const auto complete = [&](const std::string& words, int cword) {
    return run("bash -c 'source " + path("oddsweep.bash") + "; COMP_WORDS=(" + words +
               "); COMP_CWORD=" + std::to_string(cword) + "; _oddsweep; echo \"${COMPREPLY[*]}\"'")
        .output;
  };
  EXPECT_EQ(complete("oddsweep cl", 1), "clean\n");
  EXPECT_EQ(complete("oddsweep run --dry", 2), "--dry-run\n");
  EXPECT_EQ(complete("oddsweep info --j", 2), "--json\n");
  EXPECT_EQ(complete("oddsweep help sn", 2), "snapshot\n");
  const Ran zsh = oddsweep("completion zsh");
  EXPECT_EQ(zsh.code, 0) << zsh.output;
  EXPECT_TRUE(has(zsh, "autoload -U +X bashcompinit && bashcompinit")) << zsh.output;
  EXPECT_EQ(oddsweep("completion fish").code, 2);
}

TEST_F(Cli, JsonOfValidateModelsInfoAndStatus) {
  Ran r = stdout_of("validate --json " + kStudy);
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_EQ(json_query(r.output, "d['schema'], d['ok'], d['study'], d['jobs'], d['axes'][0]"),
            "oddsweep.validate/1 True block_small 48 {'name': 'xi', 'values': 48, 'first': 0.2, "
            "'last': 1.6}");
  write(path("bad.yaml"), edited("t_end: 20.0", "t_end: -1"));
  r = stdout_of("validate --json " + path("bad.yaml"));
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_EQ(json_query(r.output, "d['ok'], 'integrator.t_end' in d['error']"), "False True");

  r = stdout_of("models --json odd_block");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_EQ(json_query(r.output,
                       "len(d['models']), d['models'][0]['name'], "
                       "[p['name'] for p in d['models'][0]['parameters']][:3]"),
            "1 odd_block ['kappa', 'tau_max', 'I']");

  const std::string out = path("out.h5");
  ASSERT_EQ(oddsweep("run " + kStudy + " -o " + out + " --quiet").code, 0);
  r = stdout_of("info --json " + out);
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_EQ(json_query(r.output,
                       "d['schema'], d['jobs'], d['status'], d['axes'][0]['min'], "
                       "d['axes'][0]['max'], d['failed_jobs'], d['integrator']['t_end']"),
            "oddsweep.info/1 48 {'ok': 48} 0.2 1.6 [] 20");
  r = stdout_of("status --json " + out);
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_EQ(json_query(r.output, "d['state'], d['results']['jobs']"), "finished 48");

  const std::string killed = path("killed.h5");
  interrupted_run(kStudy, killed);
  r = stdout_of("status --json " + killed);
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_EQ(json_query(r.output, "d['state'], d['holder'], d['done'], d['left'], d['grid_jobs']"),
            "interrupted None 10 38 48");
}

TEST_F(Cli, DryRunShowsTheTotalEveryJobWithAllAndAnEstimateFromPilots) {
  const std::string out = path("out.h5");
  Ran r = oddsweep("run " + kStudy + " -o " + out + " --dry-run");
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(has(r, "  job 4: ")) << r.output;
  EXPECT_FALSE(has(r, "  job 5: ")) << r.output;
  EXPECT_TRUE(has(r, "  ... and 43 more jobs (48 in all; --all lists every one)\n")) << r.output;
  r = oddsweep("run " + kStudy + " -o " + out + " --dry-run --all");
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(has(r, "  job 47: ")) << r.output;
  EXPECT_FALSE(has(r, "more jobs")) << r.output;
  r = oddsweep("run " + kStudy + " -o " + out + " --dry-run --estimate 3 --threads 2");
  EXPECT_EQ(r.code, 0) << r.output;
  const std::regex estimate(
      "  estimate from 3 pilot jobs \\(0, 23, 47; [0-9.e-]+ s a job, [0-9.e-]+ to [0-9.e-]+ s\\): "
      "48 jobs take about [0-9.e-]+ s of one core, [0-9.e-]+ s on 2 threads\n");
  EXPECT_TRUE(std::regex_search(r.output, estimate)) << r.output;
  EXPECT_FALSE(fs::exists(out));
  EXPECT_FALSE(fs::exists(out + ".journal"));
  r = oddsweep("run " + kStudy + " -o " + out + " --estimate 3");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_TRUE(has(r, "--all and --estimate show the plan of a dry run")) << r.output;
}

TEST_F(Cli, CleanRemovesAStaleRunsFilesAndRefusesALiveOne) {
  const std::string out = path("out.h5");
  Ran r = oddsweep("clean " + out);
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(has(r, "nothing to clean at " + out + " (no journal, lock or partial file)"))
      << r.output;
  ASSERT_EQ(oddsweep("run " + kStudy + " -o " + out + " --quiet").code, 0);
  const std::string finished = read_text(out);
  interrupted_run(kStudy, out);  // over the finished file: a journal and a stale lock beside it
  ASSERT_TRUE(fs::exists(out + ".lock"));
  {
    const oddsweep::OutputLock live(out);  // to every other process, a live run
    r = oddsweep("clean " + out);
    EXPECT_EQ(r.code, 7) << r.output;
    EXPECT_TRUE(
        has(r, "clean " + out + ": a live run writes it (pid " + std::to_string(::getpid())))
        << r.output;
    EXPECT_TRUE(fs::exists(out + ".journal"));
  }
  write(out + ".lock", "pid 1 on nowhere");  // a stale lock, no process holds it
  r = oddsweep("clean " + out);
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(has(r, "oddsweep: removed " + out +
                         ".journal: 10 finished jobs of an interrupted "
                         "run\n"))
      << r.output;
  EXPECT_TRUE(has(r, "oddsweep: removed " + out + ".journal.study\n")) << r.output;
  EXPECT_TRUE(has(r, "oddsweep: removed " + out + ".lock (no process held it)\n")) << r.output;
  for (const char* own : {".journal", ".journal.study", ".lock", ".partial"}) {
    EXPECT_FALSE(fs::exists(out + own)) << own;
  }
  EXPECT_EQ(read_text(out), finished) << "the results file itself stays";
  r = oddsweep("clean " + out + ".journal");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_TRUE(has(r, "give the run's results file (" + out + "), not one of its own files"));
}

TEST_F(Cli, RerunOfAFinishedStudySaysItReplacesTheResults) {
  const std::string out = path("out.h5");
  Ran r = oddsweep("run " + kStudy + " -o " + out);
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_FALSE(has(r, "finished results")) << r.output;
  r = oddsweep("run " + kStudy + " -o " + out);
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(has(r, "oddsweep: " + out +
                         " holds this study's finished results: every job is "
                         "computed again and the file replaced (`--resume` leaves a finished file "
                         "as it is)\n"))
      << r.output;
  r = oddsweep("run " + kStudy + " -o " + out + " --resume");
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(has(r, "is complete: nothing to resume")) << r.output;
}

TEST_F(Cli, ThresholdLinesNameTheirCurvePointAtSixDigits) {
  const std::string study = path("curve.yaml");
  // kappa's second value, 0.04 + 0.01, is 0.05 at 6 digits
  std::string text = edited("sweep:\n  xi: {linspace: [0.2, 1.6, 48]}",
                            "sweep:\n  kappa: {linspace: [0.04, 0.06, 3]}\n  xi: [0.5, 1.5]");
  text = text.substr(0, text.find("record:")) + "threshold: {parameter: xi, bracket: [0.5, 1.5]}\n";
  write(study, text);
  Ran r = oddsweep("run " + study + " -o " + path("curve.h5"));
  EXPECT_EQ(r.code, 0) << r.output;
  // linear theory: xi_c = 1 whatever kappa (docs/physics: the odd block's Hopf point)
  for (const char* kappa : {"0.04", "0.05", "0.06"}) {
    EXPECT_TRUE(has(r, std::string("oddsweep: threshold kappa = ") + kappa + ": xi = 1 ("))
        << r.output;
  }
  write(study, read_text(study).replace(read_text(study).find("bracket: [0.5, 1.5]"), 19,
                                        "bracket: [0.5, 0.75]"));
  r = oddsweep("run " + study + " -o " + path("missed.h5") + " --overwrite");
  EXPECT_EQ(r.code, 6) << r.output;
  EXPECT_TRUE(has(r,
                  "oddsweep: threshold kappa = 0.05: xi not found in [0.5, 0.75]: no sign "
                  "change"))
      << r.output;
}

TEST_F(Cli, RefusedResumeNamesTheKeyChangedAndTheWayOn) {
  const std::string study = path("s.yaml");
  const std::string out = path("out.h5");
  write(study, read_text(kStudy));
  interrupted_run(study, out);
  write(study, edited("t_end: 20.0", "t_end: 21.0"));
  Ran r = oddsweep("run " + study + " -o " + out + " --resume");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_TRUE(has(r, "(integrator.t_end: 21, was 20)")) << r.output;
  EXPECT_TRUE(has(r, "Restore the study, or start again with `oddsweep clean " + out +
                         "` (no finished job can be reused: "))
      << r.output;

  // Another recorded job leaves every job's result as it was: snapshot, clean, --reuse.
  write(study, edited("jobs: [5, 40]", "jobs: [5]"));
  r = oddsweep("run " + study + " -o " + out + " --resume");
  EXPECT_EQ(r.code, 2) << r.output;
  const std::string snapshot = out + ".snapshot.h5";
  EXPECT_TRUE(has(r, "(record: jobs 5; series, was jobs 5 40; series)")) << r.output;
  EXPECT_TRUE(has(r, "keep the finished jobs the edit leaves as they were: `oddsweep snapshot " +
                         out + " -o " + snapshot + "`, `oddsweep clean " + out +
                         "`, then `oddsweep run " + study + " -o " + out + " --reuse " + snapshot +
                         "`"))
      << r.output;
  ASSERT_EQ(oddsweep("snapshot " + out + " -o " + snapshot + " --quiet").code, 0);
  ASSERT_EQ(oddsweep("clean " + out + " --quiet").code, 0);
  r = oddsweep("run " + study + " -o " + out + " --reuse " + snapshot);
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(has(r, "oddsweep: reused 10 rows of " + snapshot + "; computing 38 new jobs\n"))
      << r.output;
}

TEST_F(Cli, TabInYamlIsNamedAsATab) {
  const std::string study = path("tab.yaml");
  write(study, edited("  t_end: 20.0", "\tt_end: 20.0"));
  const Ran r = oddsweep("validate " + study);
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_TRUE(has(r, study + ":11:1: invalid YAML: a tab character; YAML indents with spaces "
                             "only (replace the tab with spaces)"))
      << r.output;
}

TEST_F(Cli, WarnsWhenTEndIsShorterThanAnObservationWindow) {
  const std::string study = path("wheel.yaml");
  // the wheel's observables average its last `window` seconds (default 3 s)
  write(study,
        "study: short\nmodel: hexagon_wheel\nsweep:\n  window: [1.0, 2.5, 4.0]\n"
        "integrator: {t_end: 2.0}\n");
  Ran r = oddsweep("validate " + study);
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(has(r,
                  "oddsweep: warning: integrator.t_end: 2 s is shorter than the observation "
                  "window 'window' of model 'hexagon_wheel' (4 s at most, 2 of 3 jobs "
                  "checked, first job 1): "))
      << r.output;
  r = stdout_of("validate --json " + study);
  EXPECT_EQ(json_query(r.output, "len(d['warnings'])"), "1");
  r = oddsweep("run " + study + " --dry-run");
  EXPECT_TRUE(has(r, "oddsweep: warning: integrator.t_end: 2 s is shorter")) << r.output;
  EXPECT_TRUE(has(r,
                  "the observables over it (amplitude, amplitude_variation, phase_velocity, "
                  "period, rotation_sense, breathing_mean, breathing_amplitude, motor_work, "
                  "dissipated_work, energy_change, saturated_fraction, regime) then span "
                  "the whole run"))
      << r.output;
  write(study, "study: long\nmodel: hexagon_wheel\nintegrator: {t_end: 3.0}\n");
  r = oddsweep("validate " + study);
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_FALSE(has(r, "warning")) << r.output;  // a window of t_end is the whole run, as meant
  // the growth rate fitted over the run's start (fit_span) is no window's: no warning
  write(study,
        "study: fit\nmodel: hexagon_wheel\nintegrator: {t_end: 1.5}\n"
        "observables: [fitted_growth_rate, linear_growth_rate]\n");
  r = oddsweep("validate " + study);
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_FALSE(has(r, "warning")) << r.output;
}

TEST_F(Cli, ProgressIntoAFileIsOneLinePerInterval) {
  const std::string log = path("progress.log");
  ASSERT_EQ(run(kBinary + " run " + kStudy + " -o " + path("out.h5") +
                " --threads 1 --progress --progress-interval 0.001 2>" + log)
                .code,
            0);
  const std::string text = read_text(log);
  EXPECT_EQ(text.find('\r'), std::string::npos) << text;
  std::size_t lines = 0;
  for (std::size_t at = text.find("oddsweep: progress "); at != std::string::npos;
       at = text.find("oddsweep: progress ", at + 1)) {
    ++lines;
  }
  EXPECT_GE(lines, 2u) << text;
  EXPECT_TRUE(text.find("oddsweep: progress 48/48 jobs, ") != std::string::npos) << text;
}

TEST_F(Cli, SlurmScriptsRunTheStudyCopiedBesideThemAndCheckIt) {
  const std::string study = path("s.yaml");
  write(study, read_text(kStudy));
  const std::string dir = path("slurm");
  const Ran r = oddsweep("slurm " + study + " --tasks 2 --cpus-per-task 1 --time 10 --dir " + dir +
                         " -o " + path("merged.h5"));
  ASSERT_EQ(r.code, 0) << r.output;
  const std::string copy = dir + "/block_small.study.yaml";
  EXPECT_TRUE(has(r, copy + " (the study every task runs, checked by its SHA-256)")) << r.output;
  EXPECT_EQ(read_text(copy), read_text(kStudy));
  const std::string array = read_text(dir + "/block_small.array.sbatch");
  EXPECT_NE(array.find(" run '" + copy + "' --shard"), std::string::npos) << array;
  EXPECT_EQ(array.find(study + "'"), std::string::npos) << "the live study is never run";
  const std::string task =
      "SLURM_ARRAY_TASK_ID=0 SLURM_ARRAY_TASK_COUNT=2 bash " + dir + "/block_small.array.sbatch";
  write(study, edited("t_end: 20.0", "t_end: 1.0"));  // an edit after submission: no effect
  Ran t = run(task);
  EXPECT_EQ(t.code, 0) << t.output;
  EXPECT_EQ(run(kBinary + " info " + dir + "/shards/block_small.shard-0.h5 | grep t_end").output,
            "integrator:  auto (automatic), rtol 1e-09, atol 1e-12, t_end 20 s\n");
  write(copy, edited("t_end: 20.0", "t_end: 1.0"));  // an edit of the copy: every task stops
  t = run(task);
  EXPECT_EQ(t.code, 2) << t.output;
  EXPECT_NE(t.output.find("oddsweep: " + copy + " changed since `oddsweep slurm` copied it"),
            std::string::npos)
      << t.output;
  t = run("bash " + dir + "/block_small.merge.sbatch");
  EXPECT_EQ(t.code, 2) << t.output;
}

}  // namespace
