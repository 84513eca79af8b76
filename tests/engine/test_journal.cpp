// The journal survives what a cluster does to a run: kills mid-write (torn last record),
// resumption with a changed study, and two processes writing one output.
#include "error.hpp"
#include "journal.hpp"
#include "shell.hpp"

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

std::vector<JobResult> read_all(const std::string& path, JournalDamage* damage = nullptr) {
  std::vector<JobResult> out;
  read_journal(
      path, [&](JobResult&& r) { out.push_back(std::move(r)); }, damage);
  return out;
}

std::vector<std::uint64_t> indices(const std::vector<JobResult>& jobs) {
  std::vector<std::uint64_t> out;
  for (const auto& j : jobs) out.push_back(j.index);
  return out;
}

/// Overwrites one byte of a file.
void poke(const std::string& path, std::uint64_t offset, char value) {
  std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
  f.seekp(static_cast<std::streamoff>(offset));
  f.put(value);
}

/// Flips every bit of one byte of a file.
void flip(const std::string& path, std::uint64_t offset) {
  std::ifstream in(path, std::ios::binary);
  in.seekg(static_cast<std::streamoff>(offset));
  const char c = static_cast<char>(in.get());
  in.close();
  poke(path, offset, static_cast<char>(~c));
}

void append_bytes(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary | std::ios::app) << bytes;
}

class Journal : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = test_support::fresh_test_folder("journal", test_support::FolderOf::test);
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
  JournalDamage damage;
  EXPECT_EQ(read_all(path_, &damage).size(), 4u);
  EXPECT_TRUE(damage.only_torn_tail());
  EXPECT_EQ(damage.valid_end + damage.dropped_bytes, full - 7);
  {
    JournalWriter w(path_, header(), true);
    EXPECT_EQ(fs::file_size(path_), damage.valid_end);
    EXPECT_EQ(w.repair(), "journal " + path_ + ": dropped a torn last record (" +
                              std::to_string(damage.dropped_bytes) + " bytes at byte offset " +
                              std::to_string(damage.valid_end) +
                              ", a run killed while writing it); kept 4 intact record(s)");
    w.append(job(4));
    w.append(job(5));
  }
  const auto jobs = read_all(path_, &damage);
  EXPECT_EQ(indices(jobs), (std::vector<std::uint64_t>{0, 1, 2, 3, 4, 5}));
  EXPECT_EQ(damage.stretches, 0u);
}

// One flipped byte in the middle of a journal loses that record only: the reader finds the
// next frame by its magic and keeps every record after it, and says what it dropped.
TEST_F(Journal, DamagedRecordIsSkippedAndEveryLaterRecordKept) {
  constexpr std::uint64_t kRecords = 1500;
  JournalHeader many = header();
  many.job_count = kRecords;
  std::vector<std::uint64_t> ends;  // the file size after each record
  {
    JournalWriter w(path_, many, false, 1u << 20);
    for (std::uint64_t i = 0; i < kRecords; ++i) {
      w.append(job(i));
      ends.push_back(fs::file_size(path_));
    }
  }
  flip(path_, ends[99] + 20);  // inside the payload of record 100
  JournalDamage damage;
  const auto jobs = read_all(path_, &damage);
  ASSERT_EQ(jobs.size(), kRecords - 1);
  EXPECT_EQ(jobs[99].index, 99u);
  EXPECT_EQ(jobs[100].index, 101u);
  EXPECT_EQ(jobs.back().index, kRecords - 1);
  EXPECT_EQ(damage.stretches, 1u);
  EXPECT_EQ(damage.first_offset, ends[99]);
  EXPECT_EQ(damage.dropped_bytes, ends[100] - ends[99]);
  EXPECT_FALSE(damage.only_torn_tail());
  {
    JournalWriter w(path_, many, true);
    EXPECT_EQ(w.repair(), "journal " + path_ + ": dropped " + std::to_string(ends[100] - ends[99]) +
                              " damaged bytes in 1 stretch(es), the first at byte offset " +
                              std::to_string(ends[99]) +
                              "; kept 1499 intact record(s) (the jobs "
                              "whose records were lost run again)");
    w.append(job(100));
  }
  // the resumed journal was rewritten without the damage: every job once, nothing dropped
  const auto repaired = read_all(path_, &damage);
  EXPECT_EQ(repaired.size(), kRecords);
  EXPECT_EQ(damage.stretches, 0u);
  EXPECT_FALSE(fs::exists(path_ + ".repair"));
  for (std::size_t k = 0; k < repaired.size(); ++k) {
    const JobResult want = job(repaired[k].index);
    EXPECT_EQ(repaired[k].message, want.message);
    EXPECT_EQ(repaired[k].solver_steps, want.solver_steps);
  }
}

// An all-zero frame (length 0, CRC of nothing 0) was read as a record of job 0 with no
// observables, and every later resume failed. Zeros are damage: frames carry a magic.
TEST_F(Journal, ZeroBytesAreDamageNotARecordOfJobZero) {
  {
    JournalWriter w(path_, header(), false);
    w.append(job(1));
  }
  append_bytes(path_, std::string(8, '\0'));
  JournalDamage damage;
  EXPECT_EQ(indices(read_all(path_, &damage)), (std::vector<std::uint64_t>{1}));
  EXPECT_TRUE(damage.only_torn_tail());
  { JournalWriter w(path_, header(), true); }  // truncated away
  // a zeroed 4 KiB page between records, as a crash leaves on some file systems
  {
    JournalWriter w(path_, header(), true);
    w.append(job(2));
  }
  append_bytes(path_, std::string(4096, '\0'));
  {
    JournalWriter w(path_, header(), true);
    w.append(job(3));
  }
  append_bytes(path_, std::string(4096, '\0'));
  {
    JournalWriter w(path_, header(), true);  // the torn tail of zeros goes
    w.append(job(4));
  }
  EXPECT_EQ(indices(read_all(path_, &damage)), (std::vector<std::uint64_t>{1, 2, 3, 4}));
  EXPECT_EQ(damage.stretches, 0u);
}

// A record whose CRC is right but whose contents cannot be this journal's (a job index of
// 2^61, a wrong observable count) is damage, not a row.
TEST_F(Journal, RecordsOutsideTheHeadersCountsAreDamage) {
  {
    JournalWriter w(path_, header(), false);
    w.append(job(1));
    JobResult far = job(2);
    far.index = std::uint64_t{1} << 61;
    w.append(far);
    JobResult short_row = job(3);
    short_row.observables.pop_back();
    w.append(short_row);
    w.append(job(5));
  }
  JournalDamage damage;
  EXPECT_EQ(indices(read_all(path_, &damage)), (std::vector<std::uint64_t>{1, 5}));
  EXPECT_EQ(damage.stretches, 1u);
  const JournalSummary summary = summarize_journal(path_);
  EXPECT_EQ(summary.jobs, 2u);
  EXPECT_EQ(summary.failed, 0u);  // job 5 is ok; job 1 is ok (index % 3 != 0)
}

// A flipped byte in the header is damage of the header (it holds the CRC of its fields),
// never "the study file changed".
TEST_F(Journal, DamagedHeaderIsReportedAsDamage) {
  { JournalWriter w(path_, header(), false); }
  flip(path_, 10);  // in the study's SHA-256
  for (const bool resume : {true}) {
    try {
      JournalWriter w(path_, header(), resume);
      FAIL() << "resumed a journal with a damaged header";
    } catch (const StoreError& e) {
      EXPECT_EQ(std::string(e.what()),
                "the header of the journal " + path_ +
                    " is damaged (its checksum or counts are "
                    "wrong), so it cannot say which study it belongs to: remove it and run the "
                    "study afresh");
    }
  }
  // A header with a valid CRC that claims more jobs than a study can have (2^61) is damage
  // too: `status` allocated for it.
  fs::remove(path_);
  JournalHeader huge = header();
  huge.job_count = std::uint64_t{1} << 61;
  { JournalWriter w(path_, huge, false); }
  EXPECT_THROW(summarize_journal(path_), StoreError);
}

// Symbolic links at the journal or the lock are never written through (a link to a file of
// the user's would have been overwritten).
TEST_F(Journal, SymbolicLinksAreRefusedNotFollowed) {
  const std::string target = (dir_ / "precious.txt").string();
  std::ofstream(target) << "keep me";
  fs::create_symlink(target, path_);
  EXPECT_THROW(JournalWriter(path_, header(), false), StoreError);
  const std::string out = (dir_ / "out.h5").string();
  fs::create_symlink(target, out + ".lock");
  try {
    OutputLock lock(out);
    FAIL() << "locked through a symbolic link";
  } catch (const StoreError& e) {
    EXPECT_NE(std::string(e.what()).find("symbolic link"), std::string::npos) << e.what();
  }
  std::ifstream in(target);
  EXPECT_EQ(std::string((std::istreambuf_iterator<char>(in)), {}), "keep me");
  EXPECT_TRUE(fs::is_symlink(out + ".lock"));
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
  } catch (const StateError& e) {
    EXPECT_NE(std::string(e.what()).find("pid " + std::to_string(::getpid())), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace oddsweep
