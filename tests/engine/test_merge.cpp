// `merge` by blocks (engine/run/run.cpp, merge_blocks): the merged file's jobs in blocks of
// whole chunks, each block's rows read from every shard (a shard holds its own rows only,
// engine/store/store.hpp), checked and written once. One study
// of a closed-form model (point_force, 7 x 1500 = 10,500 jobs: per-job datasets chunked
// (2, 1500), so three whole chunks of 3000 jobs and a last one of 1500) merged from 2, 3 and
// 256 shards, with blocks of one chunk, of two, and of the whole file, gives the single run's
// values in every dataset (dataset_values.hpp). The chunk boundaries the blocks follow are
// HDF5's own (the written file's chunk shape), and the row checksum's CRC-32 has its
// standard value.
#include "checksum.hpp"
#include "dataset_values.hpp"
#include "distribute.hpp"
#include "plan.hpp"
#include "register.hpp"
#include "registry.hpp"
#include "run.hpp"
#include "shell.hpp"
#include "store.hpp"
#include "study.hpp"

#include <gtest/gtest.h>
#include <hdf5.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;
using oddsweep::test_support::same_dataset_values;
using oddsweep::test_support::shell;

const std::string kBinary = ODDSWEEP_BINARY;

class Merge : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = oddsweep::test_support::fresh_test_folder("merge");
    study_ = path("strip.yaml");
    std::ofstream(study_) << "study: merge_strip\n"
                             "model: point_force\n"
                             "description: a strip of the point-force field, for merges\n"
                             "parameters: {E: 1.0, nu: 1.0, nu_o: 0.2, F: 1.0}\n"
                             "sweep:\n"
                             "  r: {linspace: [0.02, 1.0, 7]}\n"
                             "  phi: {linspace: [-1.5, 1.5, 1500]}\n"
                             "output: strip.h5\n";
    oddsweep::studies::register_models(registry_);
    ASSERT_EQ(shell(kBinary + " run " + study_ + " --quiet --threads 1 -o " + single()), 0);
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }

  static std::string path(const std::string& name) { return (dir_ / name).string(); }
  static std::string single() { return path("single.h5"); }
  /// The shard files of `count` shards, run in this process (256 processes would take longer
  /// than the merge tested).
  static std::vector<std::string> shards(std::uint32_t count) {
    static oddsweep::MpiSession mpi;
    std::vector<std::string> files;
    for (std::uint32_t i = 0; i < count; ++i) {
      oddsweep::RunOptions o;
      o.study_path = study_;
      o.output = path("shard" + std::to_string(i) + "of" + std::to_string(count) + ".h5");
      o.shard = std::to_string(i) + "/" + std::to_string(count);
      o.threads = 1;
      o.quiet = true;
      if (!fs::exists(o.output)) {
        EXPECT_EQ(oddsweep::run_study(o, registry_, mpi), 0) << o.shard;
      }
      files.push_back(o.output);
    }
    return files;
  }
  static int merge(const std::vector<std::string>& files, const std::string& out,
                   std::size_t budget = oddsweep::kMergeMemoryBudget) {
    return oddsweep::merge_shards(files, out, true, registry_, 1, true, "merge (test)", budget);
  }

  static fs::path dir_;
  static std::string study_;
  static oddsweep::ModelRegistry registry_;
};
fs::path Merge::dir_;
std::string Merge::study_;
oddsweep::ModelRegistry Merge::registry_;

TEST_F(Merge, BlocksEndWhereTheFilesChunksEnd) {
  const oddsweep::Study study = oddsweep::parse_study(study_, registry_);
  const oddsweep::Plan plan(study, registry_.find(study.model));
  const hid_t file = H5Fopen(single().c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(file, 0);
  const hid_t dataset = H5Dopen2(file, "u_y", H5P_DEFAULT);
  const hid_t create = H5Dget_create_plist(dataset);
  std::array<hsize_t, 2> chunk{};
  ASSERT_EQ(H5Pget_chunk(create, 2, chunk.data()), 2);
  H5Pclose(create);
  H5Dclose(dataset);
  H5Fclose(file);
  ASSERT_EQ(chunk, (std::array<hsize_t, 2>{2, 1500}));  // 2 values of r, every phi
  std::vector<std::uint64_t> ends;
  for (std::uint64_t job = 0; job < plan.grid_job_count(); job = oddsweep::chunk_end(plan, job)) {
    ends.push_back(oddsweep::chunk_end(plan, job));
  }
  EXPECT_EQ(ends, (std::vector<std::uint64_t>{3000, 6000, 9000, 10500}));
  EXPECT_EQ(oddsweep::chunk_end(plan, 2999), 3000u);
  EXPECT_EQ(oddsweep::chunk_end(plan, 10499), 10500u);
}

/// A dataset's values as doubles (integers converted), row-major.
std::vector<double> doubles(const std::string& file, const char* name) {
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  const hid_t d = H5Dopen2(f, name, H5P_DEFAULT);
  const hid_t space = H5Dget_space(d);
  std::vector<double> values(static_cast<std::size_t>(H5Sget_simple_extent_npoints(space)));
  EXPECT_GE(H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()), 0);
  H5Sclose(space);
  H5Dclose(d);
  H5Fclose(f);
  return values;
}

// Shard 1 of 3 holds the jobs 1, 4, 7, ... (3500 of the 10,500) as its rows, each row's job in
// `job` and its point in r and phi, with the single run's values of those jobs; the rows a
// merge's block [3000, 6000) reads are exactly its jobs in that range.
TEST_F(Merge, AShardHoldsItsOwnRowsOnly) {
  const std::string shard = shards(3)[1];
  const std::vector<double> job = doubles(shard, "job"), r = doubles(shard, "r"),
                            phi = doubles(shard, "phi"), u_y = doubles(shard, "u_y");
  const std::vector<double> grid_r = doubles(single(), "r"), grid_phi = doubles(single(), "phi"),
                            grid_u_y = doubles(single(), "u_y");
  ASSERT_EQ(job.size(), 3500u);
  ASSERT_EQ(grid_u_y.size(), 10500u);
  for (const auto* values : {&r, &phi, &u_y, &job}) ASSERT_EQ(values->size(), 3500u);
  EXPECT_EQ(doubles(shard, "status").size(), 3500u);
  for (std::size_t k = 0; k < job.size(); ++k) {
    const std::size_t j = 1 + 3 * k;
    ASSERT_EQ(job[k], static_cast<double>(j)) << k;
    ASSERT_EQ(r[k], grid_r[j / 1500]) << k;
    ASSERT_EQ(phi[k], grid_phi[j % 1500]) << k;
    ASSERT_EQ(u_y[k], grid_u_y[j]) << k;
  }
  const oddsweep::ResultsHeader header = oddsweep::read_results_header(shard);
  EXPECT_EQ(header.shard_index, 1u);
  EXPECT_EQ(header.shard_count, 3u);
  const oddsweep::Study study = oddsweep::parse_study(study_, registry_);
  std::vector<std::uint64_t> read;
  const auto u_y_index = static_cast<std::size_t>(
      std::find(study.observables.begin(), study.observables.end(), "u_y") -
      study.observables.begin());
  ASSERT_LT(u_y_index, study.observables.size());
  oddsweep::read_results(shard, study, registry_.find(study.model), 3000, 6000,
                         [&](oddsweep::JobResult&& row) {
                           EXPECT_EQ(row.observables[u_y_index], grid_u_y[row.index]);
                           read.push_back(row.index);
                         });
  std::vector<std::uint64_t> expected;
  for (std::uint64_t j = 3001; j < 6000; j += 3) expected.push_back(j);
  EXPECT_EQ(read, expected);
}

TEST_F(Merge, TwoHundredFiftySixShardsGiveTheSingleRunsValues) {
  const std::string merged = path("merged256.h5");
  ASSERT_EQ(merge(shards(256), merged), 0);
  EXPECT_TRUE(same_dataset_values(merged, single()));
}

// Blocks of one chunk (a budget below one row), of two chunks (6000 rows by columns), and of
// the whole file; shard counts that divide the 1500 values of phi (2) and that do not (3).
TEST_F(Merge, EveryBlockSizeAndShardCountGivesTheSingleRunsValues) {
  const std::size_t two_chunks =
      6000 * oddsweep::RowBlock::slot_bytes(registry_.find("point_force").observables.size(), 0);
  for (const std::uint32_t count : {2u, 3u}) {
    const std::vector<std::string> files = shards(count);
    for (const std::size_t budget : {std::size_t{1}, two_chunks, oddsweep::kMergeMemoryBudget}) {
      const std::string merged = path("merged" + std::to_string(count) + ".h5");
      ASSERT_EQ(merge(files, merged, budget), 0) << count << " shards, budget " << budget;
      EXPECT_TRUE(same_dataset_values(merged, single())) << count << " shards, budget " << budget;
    }
  }
}

// CRC-32 (IEEE 802.3) computed eight bytes a step: the standard check value, and every split
// of a buffer continued from its first part equal to one bit-by-bit computation of it.
TEST(Checksum, Crc32IsTheStandardOneForEveryLengthAndSplit) {
  EXPECT_EQ(oddsweep::crc32("123456789", 9), 0xCBF43926u);
  std::vector<unsigned char> bytes(100);
  for (std::size_t k = 0; k < bytes.size(); ++k) bytes[k] = static_cast<unsigned char>(k * 37 + 11);
  for (std::size_t n = 0; n <= bytes.size(); ++n) {
    std::uint32_t bitwise = 0xFFFFFFFFu;
    for (std::size_t k = 0; k < n; ++k) {
      bitwise ^= bytes[k];
      for (int b = 0; b < 8; ++b)
        bitwise = (bitwise & 1) ? 0xEDB88320u ^ (bitwise >> 1) : bitwise >> 1;
    }
    bitwise ^= 0xFFFFFFFFu;
    ASSERT_EQ(oddsweep::crc32(bytes.data(), n), bitwise) << n << " bytes";
    for (std::size_t split = 0; split <= n; ++split) {
      ASSERT_EQ(
          oddsweep::crc32(bytes.data() + split, n - split, oddsweep::crc32(bytes.data(), split)),
          bitwise)
          << n << " bytes split at " << split;
    }
  }
}

}  // namespace
