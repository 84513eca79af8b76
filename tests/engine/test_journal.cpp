// The journal survives what a cluster does to a run: kills mid-write (torn last record),
// resumption with a changed study, and two processes writing one output.
#include "error.hpp"
#include "journal.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

namespace oddsweep {
namespace {

namespace fs = std::filesystem;

JournalHeader header() {
  JournalHeader h;
  h.study_sha256 = std::string(64, 'a');
  h.job_count = 10;
  h.observable_count = 2;
  return h;
}

JobResult job(std::uint64_t index) {
  JobResult r;
  r.index = index;
  r.status = index % 3 == 0 ? JobStatus::too_many_steps : JobStatus::ok;
  r.message = index % 3 == 0 ? "max_steps reached" : "";
  r.observables = {0.5 * static_cast<double>(index), std::nan("")};
  r.solver_steps = static_cast<long>(100 + index);
  if (index == 4) {
    r.series = {1, 2, 3, 4};
    r.series_times = {0, 0.5};
  }
  return r;
}

std::vector<JobResult> read_all(const std::string& path, std::uint64_t* good = nullptr) {
  std::vector<JobResult> out;
  read_journal(path, [&](JobResult&& r) { out.push_back(std::move(r)); }, good);
  return out;
}

class Journal : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("oddsweep_journal_" + std::string(::testing::UnitTest::GetInstance()
                                                  ->current_test_info()
                                                  ->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    path_ = (dir_ / "out.h5.journal").string();
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
  std::string path_;
};

TEST_F(Journal, RoundTripsEveryFieldBitForBit) {
  {
    JournalWriter w(path_, header(), false);
    for (std::uint64_t i : {3, 1, 4}) w.append(job(i));
  }
  const auto jobs = read_all(path_);
  ASSERT_EQ(jobs.size(), 3u);
  EXPECT_EQ(jobs[0].index, 3u);
  EXPECT_EQ(jobs[0].status, JobStatus::too_many_steps);
  EXPECT_EQ(jobs[0].message, "max_steps reached");
  EXPECT_EQ(jobs[1].observables[0], 0.5);
  EXPECT_TRUE(std::isnan(jobs[1].observables[1]));
  EXPECT_EQ(jobs[2].solver_steps, 104);
  EXPECT_EQ(jobs[2].series, (std::vector<double>{1, 2, 3, 4}));
  EXPECT_EQ(jobs[2].series_times, (std::vector<double>{0, 0.5}));
}

TEST_F(Journal, TornLastRecordIsDroppedAndTruncatedOnResume) {
  {
    JournalWriter w(path_, header(), false);
    for (std::uint64_t i = 0; i < 5; ++i) w.append(job(i));
  }
  const auto full = fs::file_size(path_);
  fs::resize_file(path_, full - 7);  // a kill in the middle of the last record
  std::uint64_t good = 0;
  EXPECT_EQ(read_all(path_, &good).size(), 4u);
  EXPECT_LT(good, full - 7);
  {
    JournalWriter w(path_, header(), true);
    EXPECT_EQ(fs::file_size(path_), good);
    w.append(job(4));
    w.append(job(5));
  }
  const auto jobs = read_all(path_);
  ASSERT_EQ(jobs.size(), 6u);
  EXPECT_EQ(jobs[4].index, 4u);
  EXPECT_EQ(jobs[5].index, 5u);
}

TEST_F(Journal, CorruptedRecordEndsTheValidPrefix) {
  {
    JournalWriter w(path_, header(), false);
    for (std::uint64_t i = 0; i < 3; ++i) w.append(job(i));
  }
  std::fstream f(path_, std::ios::in | std::ios::out | std::ios::binary);
  f.seekp(-3, std::ios::end);
  f.put('\x7f');
  f.close();
  EXPECT_EQ(read_all(path_).size(), 2u);
}

TEST_F(Journal, ResumeRefusesAChangedStudyAndSaysWhat) {
  { JournalWriter w(path_, header(), false); }
  JournalHeader changed = header();
  changed.study_sha256 = std::string(64, 'b');
  try {
    JournalWriter w(path_, changed, true);
    FAIL() << "resumed a journal of another study";
  } catch (const StoreError& e) {
    EXPECT_NE(std::string(e.what()).find("the study file changed since the interrupted run"),
              std::string::npos)
        << e.what();
  }
}

TEST_F(Journal, FreshRunRefusesToOverwriteAnInterruptedOne) {
  { JournalWriter w(path_, header(), false); }
  EXPECT_THROW(JournalWriter(path_, header(), false), StoreError);
}

TEST_F(Journal, SecondWriterOfOneOutputIsRefusedNamingTheHolder) {
  const std::string out = (dir_ / "out.h5").string();
  OutputLock first(out);
  try {
    OutputLock second(out);
    FAIL() << "two locks on one output";
  } catch (const StoreError& e) {
    EXPECT_NE(std::string(e.what()).find("pid " + std::to_string(::getpid())), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace oddsweep
