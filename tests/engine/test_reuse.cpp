// Studies that grow without recomputing (engine/run/reuse.hpp), end to end through the real
// executable: the odd block's hopf_xi study extended from 201 points of xi
// (configs/hopf_xi_coarse.yaml) to its 401 computes
// exactly the 200 new jobs, and its file holds the values of a run that computed all 401,
// compared value by value (h5diff exits 0 also for "not comparable"). The exact expectation
// follows from determinism: a job is a pure function of what its key holds.
#include "shell.hpp"

#include <gtest/gtest.h>
#include <hdf5.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <string>
#include <vector>

namespace oddsweep {
namespace {

namespace fs = std::filesystem;
using test_support::read_text;
using test_support::shell;

const std::string kBinary = ODDSWEEP_BINARY;
const fs::path kConfigs = fs::path(ODDSWEEP_SOURCE_DIR) / "configs";

/// Every dataset outside /provenance, by path, as comparable bytes (variable-length strings
/// read as their text).
std::map<std::string, std::string> dataset_values(const std::string& file) {
  std::map<std::string, std::string> out;
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) return out;
  H5Ovisit(f, H5_INDEX_NAME, H5_ITER_NATIVE,
           [](hid_t root, const char* name, const H5O_info_t* info, void* data) -> herr_t {
             const std::string path = name;
             if (info->type != H5O_TYPE_DATASET || path.rfind("provenance", 0) == 0) return 0;
             auto& values = *static_cast<std::map<std::string, std::string>*>(data);
             const hid_t d = H5Dopen2(root, name, H5P_DEFAULT);
             const hid_t type = H5Dget_type(d);
             const hid_t space = H5Dget_space(d);
             const auto n = static_cast<std::size_t>(H5Sget_simple_extent_npoints(space));
             std::string bytes;
             if (H5Tis_variable_str(type) > 0) {
               std::vector<char*> text(n);
               const hid_t memory = H5Tcopy(H5T_C_S1);
               H5Tset_size(memory, H5T_VARIABLE);
               H5Tset_cset(memory, H5Tget_cset(type));
               EXPECT_GE(H5Dread(d, memory, H5S_ALL, H5S_ALL, H5P_DEFAULT, text.data()), 0) << path;
               for (char* t : text) bytes += std::string(t ? t : "") + '\0';
               H5Dvlen_reclaim(memory, space, H5P_DEFAULT, text.data());
               H5Tclose(memory);
             } else {
               bytes.resize(n * H5Tget_size(type));
               EXPECT_GE(H5Dread(d, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, bytes.data()), 0) << path;
             }
             values[path] = bytes;
             H5Sclose(space);
             H5Tclose(type);
             H5Dclose(d);
             return 0;
           },
           &out);
  H5Fclose(f);
  return out;
}

class Reuse : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = fs::temp_directory_path() / ("oddsweep_reuse_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    fs::copy_file(kConfigs / "hopf_xi.yaml", path("h401.yaml"));
    fs::copy_file(kConfigs / "hopf_xi_coarse.yaml", path("h201.yaml"));
    ASSERT_EQ(run("h201.yaml", "-o " + path("old.h5")), 0);
    ASSERT_EQ(run("h401.yaml", "-o " + path("fresh.h5")), 0);
    fresh_ = dataset_values(path("fresh.h5"));
    ASSERT_GT(fresh_.size(), 20u);
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }

  static std::string path(const std::string& name) { return (dir_ / name).string(); }
  static void write(const std::string& file, const std::string& text) { std::ofstream(file) << text; }
  static int run(const std::string& study, const std::string& args, std::string* log = nullptr) {
    const int code = shell(kBinary + " run " + path(study) + " " + args + " --threads 2 2>" +
                           path("run.log"));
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
  EXPECT_NE(log.find("reused 201 of the 201 rows of"), std::string::npos) << log;
  EXPECT_NE(log.find("oddsweep: 200 jobs in"), std::string::npos) << log;
  EXPECT_NE(log.find("(201 already done)"), std::string::npos) << log;
  EXPECT_EQ(dataset_values(path("extended.h5")), fresh_);
  EXPECT_EQ(shell("h5diff --exclude-path /provenance " + path("extended.h5") + " " +
                  path("fresh.h5")),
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
    ASSERT_EQ(run("h401.yaml", "--reuse " + path("old.h5") + " --shard " + shard + " -o " + out), 0);
  }
  ASSERT_EQ(shell(kBinary + " merge " + path("part0.h5") + " " + path("part1.h5") + " -o " +
                  path("merged.h5") + " --quiet"),
            0);
  EXPECT_EQ(dataset_values(path("merged.h5")), fresh_);
}

TEST_F(Reuse, OtherIntegratorSettingsShareNoJobAndAreRefusedBeforeAnyWork) {
  const std::string config = read_text(path("h401.yaml"));
  const std::string tighter = std::regex_replace(
      config, std::regex("(description: >-)"), "integrator:\n  rtol: 1.0e-11\n$1");
  ASSERT_NE(tighter, config);
  write(path("tighter.yaml"), tighter);
  std::string log;
  EXPECT_EQ(run("tighter.yaml", "--reuse " + path("old.h5") + " -o " + path("tighter.h5"), &log), 2);
  EXPECT_NE(log.find("other integrator settings"), std::string::npos) << log;
  EXPECT_NE(log.find("integrator"), std::string::npos) << log;
  EXPECT_FALSE(fs::exists(path("tighter.h5")));
}

}  // namespace
}  // namespace oddsweep
