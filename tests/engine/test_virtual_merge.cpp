// `merge --virtual` (engine/store/virtual_merge.cpp): a results file whose per-job datasets are
// HDF5 virtual datasets over the shards' rows. Read as HDF5 reads it (dataset_values.hpp,
// through the virtual datasets), it holds the single run's values in every dataset of the
// single run, for shard counts that divide neither the jobs nor the last axis; the groups
// computed after the sweep (a threshold, a sampling study's sensitivity) are those of the
// single run; readers of rows refuse it before any work; a shard moved or replaced after the
// merge is an error on read, never fill values.
#include "dataset_values.hpp"
#include "distribute.hpp"
#include "error.hpp"
#include "register.hpp"
#include "registry.hpp"
#include "run.hpp"
#include "shell.hpp"
#include "store.hpp"

#include <gtest/gtest.h>
#include <hdf5.h>

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

namespace {

namespace fs = std::filesystem;
using oddsweep::test_support::same_dataset_values;
using oddsweep::test_support::shell_output;

const std::string kBinary = ODDSWEEP_BINARY;

/// Datasets of a virtual merge that a merged file has too: all but its job order, /virtual.
bool merged_dataset(const std::string& path) { return path.rfind("virtual/", 0) != 0; }

class VirtualMerge : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = oddsweep::test_support::fresh_test_folder("virtual_merge");
    oddsweep::studies::register_models(registry_);
    // 7 x 151 = 1057 jobs: 2 and 3 shards divide neither the jobs nor the 151 values of phi,
    // 7 divides the jobs but not phi.
    write("strip.yaml",
          "study: virtual_strip\nmodel: point_force\n"
          "parameters: {E: 1.0, nu: 1.0, nu_o: 0.2, F: 1.0}\n"
          "sweep:\n  r: {linspace: [0.02, 1.0, 7]}\n  phi: {linspace: [-1.5, 1.5, 151]}\n");
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }

  static std::string path(const std::string& name) { return (dir_ / name).string(); }
  static void write(const std::string& name, const std::string& text) {
    std::ofstream(path(name)) << text;
  }
  /// The study `name`'s single run, in this process.
  static std::string single(const std::string& name) {
    const std::string out = path(name + ".h5");
    if (!fs::exists(out)) {
      EXPECT_EQ(run(name, out, ""), 0) << name;
    }
    return out;
  }
  static int run(const std::string& name, const std::string& out, const std::string& shard) {
    static oddsweep::MpiSession mpi;
    oddsweep::RunOptions o;
    o.study_path = path(name + ".yaml");
    o.output = out;
    o.shard = shard;
    o.threads = 1;
    o.quiet = true;
    return oddsweep::run_study(o, registry_, mpi);
  }
  /// The `count` shard files of study `name`, in a folder of their own.
  static std::vector<std::string> shards(const std::string& name, std::uint32_t count) {
    const fs::path folder = dir_ / (name + "_shards" + std::to_string(count));
    fs::create_directories(folder);
    std::vector<std::string> files;
    for (std::uint32_t i = 0; i < count; ++i) {
      files.push_back((folder / ("shard" + std::to_string(i) + ".h5")).string());
      if (!fs::exists(files.back())) {
        EXPECT_EQ(run(name, files.back(), std::to_string(i) + "/" + std::to_string(count)), 0);
      }
    }
    return files;
  }
  static int merge(const std::vector<std::string>& files, const std::string& out,
                   oddsweep::MergeKind kind = oddsweep::MergeKind::virtual_datasets) {
    return oddsweep::merge_shards(files, out, false, registry_, 1, true, "merge (test)",
                                  oddsweep::kMergeMemoryBudget, kind);
  }

  static fs::path dir_;
  static oddsweep::ModelRegistry registry_;
};
fs::path VirtualMerge::dir_;
oddsweep::ModelRegistry VirtualMerge::registry_;

/// The storage layout of a dataset of a file.
H5D_layout_t layout_of(const std::string& file, const char* name) {
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  const hid_t d = H5Dopen2(f, name, H5P_DEFAULT);
  const hid_t create = H5Dget_create_plist(d);
  const H5D_layout_t layout = H5Pget_layout(create);
  H5Pclose(create);
  H5Dclose(d);
  H5Fclose(f);
  return layout;
}

TEST_F(VirtualMerge, EveryShardCountGivesTheSingleRunsValues) {
  const std::string reference = single("strip");
  for (const std::uint32_t count : {2u, 3u, 7u}) {
    const std::string merged = path("strip_virtual" + std::to_string(count) + ".h5");
    ASSERT_EQ(merge(shards("strip", count), merged), 0) << count;
    EXPECT_TRUE(same_dataset_values(merged, reference, merged_dataset)) << count << " shards";
    EXPECT_EQ(oddsweep::read_results_header(merged).virtual_shards, count);
    for (const char* name : {"u_y", "status", "message", "row_checksum", "max_steps"}) {
      EXPECT_EQ(layout_of(merged, name), H5D_VIRTUAL) << name;
      EXPECT_EQ(layout_of(merged, (std::string("virtual/") + name).c_str()), H5D_VIRTUAL);
    }
    // What `info` reads through the virtual datasets (every shard checked first).
    const std::string summary = oddsweep::summarize_results(merged);
    EXPECT_NE(summary.find("virtual:     a virtual merge of " + std::to_string(count) + " shards"),
              std::string::npos);
    EXPECT_NE(summary.find("status: ok 1057\n"), std::string::npos) << summary;
    EXPECT_EQ(oddsweep::open_hdf5_objects(), 0);  // the shards HDF5 and the checks opened too
  }
}

// A threshold located after the merge (chain_dispersion's growth rate over kappa_a, a 1-D
// grid; the odd block's Hopf threshold over kappa_a at each Gamma), a sampling study's
// /sensitivity (computed from the rows the virtual merge checks), the recorded series (which it
// writes from the rows) and a zip sweep's layout along `job` are the single run's.
TEST_F(VirtualMerge, TheGroupsComputedAfterTheSweepAreTheSingleRuns) {
  write("threshold.yaml",
        "study: virtual_threshold\nmodel: chain_dispersion\n"
        "parameters: {N: 12, a: 0.075, vertex_mass: 0.2, kappa: 20.0e-3, Gamma: 4.0e-3, "
        "t_c: 1.0}\n"
        "sweep:\n  kappa_a: {linspace: [-22.0e-3, 22.0e-3, 41]}\n"
        "threshold:\n  parameter: kappa_a\n  bracket: [1.0e-3, 22.0e-3]\n"
        "  criterion: growth_rate\n  xtol: 1.0e-10\n");
  const std::string law = "{uniform: [-3.141592653589793, 3.141592653589793]}";
  write("sampled.yaml",
        "study: virtual_sampled\nmodel: ishigami\nsample:\n  method: sobol\n"
        "  design: saltelli\n  size: 64\n  seed: 2026\n  bootstrap: 50\n"
        "  inputs:\n    x1: " +
            law + "\n    x2: " + law + "\n    x3: " + law + "\n");
  // The odd block over kappa_a x Gamma: a Hopf threshold at each Gamma, two recorded series.
  fs::copy_file(fs::path(ODDSWEEP_SOURCE_DIR) / "tests/data/results_small.yaml",
                path("recorded.yaml"), fs::copy_options::overwrite_existing);
  // A zip sweep: its per-job datasets along `job`, with the axes as coordinates along it.
  write("zipped.yaml",
        "study: virtual_zipped\nmodel: point_force\n"
        "parameters: {E: 1.0, nu: 1.0, nu_o: 0.2, F: 1.0}\ncombine: zip\n"
        "sweep:\n  r: {linspace: [0.02, 1.0, 50]}\n  phi: {linspace: [-1.5, 1.5, 50]}\n");
  for (const std::string name : {"threshold", "sampled", "recorded", "zipped"}) {
    const std::string merged = path(name + "_virtual.h5");
    ASSERT_EQ(merge(shards(name, name == "recorded" ? 4 : 3), merged), 0) << name;
    EXPECT_TRUE(same_dataset_values(merged, single(name), merged_dataset)) << name;
  }
  const auto in_group = [](const char* group) {
    return [group](const std::string& p) { return p.rfind(group, 0) == 0; };
  };
  EXPECT_TRUE(same_dataset_values(path("threshold_virtual.h5"), single("threshold"),
                                  in_group("threshold/")));
  EXPECT_TRUE(
      same_dataset_values(path("sampled_virtual.h5"), single("sampled"), in_group("sensitivity/")));
}

// search, --reuse and --retry-failed read rows: each refuses a virtual merge before any work,
// saying why; a virtual merge given to `merge` as a file of rows is refused too.
TEST_F(VirtualMerge, ReadersOfRowsRefuseIt) {
  const std::vector<std::string> files = shards("strip", 2);
  const std::string merged = path("strip_refused.h5");
  ASSERT_EQ(merge(files, merged), 0);
  const std::string study = path("strip.yaml");
  for (const std::string& command :
       {kBinary + " search " + merged,
        kBinary + " run " + study + " --reuse " + merged + " -o " + path("reused.h5"),
        kBinary + " run " + study + " --retry-failed -o " + merged}) {
    const auto ran = shell_output(command);
    EXPECT_EQ(ran.code, 2) << command << "\n" << ran.output;
    EXPECT_NE(ran.output.find(merged + " is a virtual merge of 2 shards"), std::string::npos)
        << ran.output;
  }
  EXPECT_FALSE(fs::exists(path("reused.h5")));
  EXPECT_EQ(oddsweep::read_results_header(merged).virtual_shards, 2u);  // not replaced
  EXPECT_THROW(merge({merged}, path("copied.h5"), oddsweep::MergeKind::copy), oddsweep::StoreError);
  EXPECT_FALSE(fs::exists(path("copied.h5")));
}

// A shard moved away, replaced by another shard's file or by another run of itself, is an error
// naming it on every read by oddsweep; back in place, the file reads again. Its output is checked
// as a merge's: a shard, or a file that is not this study's, is never replaced.
TEST_F(VirtualMerge, AMovedOrReplacedShardIsAnErrorOnRead) {
  const std::vector<std::string> files = shards("strip", 3);
  const std::string merged = path("strip_moved.h5");
  ASSERT_EQ(merge(files, merged), 0);
  const std::string away = path("away.h5");
  fs::rename(files[1], away);
  try {
    oddsweep::summarize_results(merged);
    ADD_FAILURE() << "a missing shard was read";
  } catch (const oddsweep::StoreError& e) {
    EXPECT_NE(std::string(e.what()).find("its shard 1 of 3, " + files[1] + ", is missing"),
              std::string::npos)
        << e.what();
  }
  fs::copy_file(files[2], files[1]);
  try {
    oddsweep::summarize_results(merged);
    ADD_FAILURE() << "a replaced shard was read";
  } catch (const oddsweep::StoreError& e) {
    EXPECT_NE(std::string(e.what()).find("it is not shard 1/3 of this study"), std::string::npos)
        << e.what();
  }
  fs::remove(files[1]);
  fs::rename(away, files[1]);
  EXPECT_NE(oddsweep::summarize_results(merged).find("status: ok 1057\n"), std::string::npos);
  // Another run of the same shard (a resubmitted task; a retry would change its rows) is not
  // the one whose rows the merge checked. Runs are told apart by their start to the second.
  std::this_thread::sleep_for(std::chrono::milliseconds(1100));
  const std::string rerun = path("rerun.h5");
  ASSERT_EQ(run("strip", rerun, "1/3"), 0);
  fs::rename(files[1], away);
  fs::rename(rerun, files[1]);
  try {
    oddsweep::summarize_results(merged);
    ADD_FAILURE() << "another run of a shard was read";
  } catch (const oddsweep::StoreError& e) {
    EXPECT_NE(std::string(e.what()).find("it is another run of shard 1/3 than the one"),
              std::string::npos)
        << e.what();
  }
  fs::remove(files[1]);
  fs::rename(away, files[1]);
  EXPECT_EQ(oddsweep::open_hdf5_objects(), 0);  // also after the refusals

  EXPECT_THROW(merge(files, files[0]), oddsweep::Error);
  EXPECT_EQ(oddsweep::read_results_header(files[0]).shard_index, 0u);
  const std::string other = path("other.txt");
  std::ofstream(other) << "not results\n";
  EXPECT_THROW(merge(files, other), oddsweep::Error);
  EXPECT_EQ(oddsweep::test_support::read_text(other), "not results\n");
}

}  // namespace
