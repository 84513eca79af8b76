// What `merge`, `--retry-failed`, `status` and `run` do with files that are damaged, crafted
// or cannot be written, end to end through the real executable: nothing the file says is
// trusted (shard numbers, series lengths, status codes, every row's checksum), a merge that
// succeeds holds exactly the values of one uninterrupted run (compared value by value, not
// by h5diff's exit code, which is 0 for "not comparable"), a full disk leaves the journal
// whole and exits with the I/O code, and no symbolic link is written through.
#include "journal.hpp"
#include "shell.hpp"
#include "store.hpp"
#include "study.hpp"

#include <gtest/gtest.h>
#include <hdf5.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

namespace oddsweep {
namespace {

namespace fs = std::filesystem;

const std::string kBinary = ODDSWEEP_BINARY;
const std::string kStudy =
    std::string(ODDSWEEP_SOURCE_DIR) + "/tests/data/studies/block_small.yaml";
constexpr int kInvalid = 2;  // cli.hpp: exit_invalid
constexpr int kIoError = 3;  // cli.hpp: exit_io
/// The commands that read damaged files end a read HDF5 loops in after 1 s of CPU time, not
/// the default 10 s (README.md): one of RandomBitFlipsAreRefusedOrHarmless's files loops too.
/// No sound read of these small files spends a second in one call.
const std::string kShortStall = "ODDSWEEP_HDF5_STALL_SECONDS=1 ";

using test_support::read_text;
using test_support::shell;

/// The raw bytes of a dataset (its values, as stored), or "" when it cannot be read.
std::string dataset_bytes(const std::string& file, const std::string& name) {
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) return "";
  std::string bytes;
  const hid_t d = H5Dopen2(f, name.c_str(), H5P_DEFAULT);
  if (d >= 0) {
    const hid_t type = H5Dget_type(d);
    const hid_t space = H5Dget_space(d);
    if (H5Tis_variable_str(type) > 0) {  // strings: their text, one per line
      std::vector<char*> texts(static_cast<std::size_t>(H5Sget_simple_extent_npoints(space)));
      H5Dread(d, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, texts.data());
      for (char* t : texts) bytes += std::string(t ? t : "") + "\n";
      H5Dvlen_reclaim(type, space, H5P_DEFAULT, texts.data());
    } else {
      bytes.resize(static_cast<std::size_t>(H5Sget_simple_extent_npoints(space)) *
                   H5Tget_size(type));
      H5Dread(d, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, bytes.data());
    }
    H5Sclose(space);
    H5Tclose(type);
    H5Dclose(d);
  }
  H5Fclose(f);
  return bytes;
}

/// Every per-job value and recorded series of block_small, as stored.
const std::vector<std::string> kCompared = {"status",
                                            "message",
                                            "solver_steps",
                                            "amplitude",
                                            "frequency",
                                            "regime",
                                            "rotation_sense",
                                            "linear_growth_rate",
                                            "row_checksum",
                                            "rtol",
                                            "atol",
                                            "max_steps",
                                            "series/job_5/time",
                                            "series/job_5/z",
                                            "series/job_5/dz_dt",
                                            "series/job_40/time",
                                            "series/job_40/z"};

/// A 1-D int64 per-job dataset's values.
std::vector<std::int64_t> int64_values(const std::string& file, const std::string& name) {
  const std::string bytes = dataset_bytes(file, name);
  std::vector<std::int64_t> values(bytes.size() / sizeof(std::int64_t));
  std::memcpy(values.data(), bytes.data(), values.size() * sizeof(std::int64_t));
  return values;
}

/// A text attribute of `object` ("." the root; "" when absent).
std::string text_attribute(const std::string& file, const char* object, const char* name) {
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) return "";
  std::string text;
  const hid_t a = H5Aopen_by_name(f, object, name, H5P_DEFAULT, H5P_DEFAULT);
  if (a >= 0) {
    const hid_t type = H5Aget_type(a);
    char* value = nullptr;
    if (H5Tis_variable_str(type) > 0 && H5Aread(a, type, &value) >= 0 && value) {
      text = value;
      H5free_memory(value);
    }
    H5Tclose(type);
    H5Aclose(a);
  }
  H5Fclose(f);
  return text;
}

/// Replaces a text root attribute (written as the writer does: variable-length UTF-8).
void set_text_attribute(const std::string& file, const char* name, const std::string& value) {
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  H5Adelete(f, name);
  const hid_t type = H5Tcopy(H5T_C_S1);
  H5Tset_size(type, H5T_VARIABLE);
  H5Tset_cset(type, H5T_CSET_UTF8);
  const hid_t space = H5Screate(H5S_SCALAR);
  const hid_t a = H5Acreate2(f, name, type, space, H5P_DEFAULT, H5P_DEFAULT);
  const char* text = value.c_str();
  EXPECT_GE(H5Awrite(a, type, &text), 0);
  H5Aclose(a);
  H5Sclose(space);
  H5Tclose(type);
  H5Fclose(f);
}

/// Replaces an int64 root attribute.
void set_attribute(const std::string& file, const char* name, std::int64_t value) {
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  H5Adelete(f, name);
  const hid_t space = H5Screate(H5S_SCALAR);
  const hid_t a = H5Acreate2(f, name, H5T_STD_I64LE, space, H5P_DEFAULT, H5P_DEFAULT);
  H5Awrite(a, H5T_NATIVE_INT64, &value);
  H5Aclose(a);
  H5Sclose(space);
  H5Fclose(f);
}

/// Overwrites element `index` of a 1-D per-job dataset.
template <typename T>
void set_element(const std::string& file, const char* dataset, hsize_t index, T value,
                 hid_t memory_type) {
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  const hid_t d = H5Dopen2(f, dataset, H5P_DEFAULT);
  const hid_t space = H5Dget_space(d);
  const hsize_t one = 1;
  H5Sselect_hyperslab(space, H5S_SELECT_SET, &index, nullptr, &one, nullptr);
  const hid_t memory = H5Screate_simple(1, &one, nullptr);
  H5Dwrite(d, memory_type, memory, space, H5P_DEFAULT, &value);
  H5Sclose(memory);
  H5Sclose(space);
  H5Dclose(d);
  H5Fclose(f);
}

/// Replaces series/job_N/time by a longer one than its series.
void lengthen_time(const std::string& file, const std::string& group) {
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  const std::string path = group + "/time";
  H5Ldelete(f, path.c_str(), H5P_DEFAULT);
  const std::vector<double> times(100000, 1.0);
  const hsize_t n = times.size();
  const hid_t space = H5Screate_simple(1, &n, nullptr);
  const hid_t d =
      H5Dcreate2(f, path.c_str(), H5T_IEEE_F64LE, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, times.data());
  H5Dclose(d);
  H5Sclose(space);
  H5Fclose(f);
}

/// Replaces `name` (a 1-D per-job dataset of doubles) by a chunked dataset of as many in one
/// chunk written raw (H5Dwrite_chunk), `bytes` long, with `filters` in its pipeline and
/// `skipped` as the chunk's filter mask: the storage HDF5 1.10.8 reads past its own buffer
/// when it trusts it.
void rewrite_as_raw_chunk(const std::string& file, const std::string& name, bool filters,
                          unsigned skipped, std::size_t bytes) {
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  const hid_t old = H5Dopen2(f, name.c_str(), H5P_DEFAULT);
  const hid_t old_space = H5Dget_space(old);
  hsize_t n = 0;
  H5Sget_simple_extent_dims(old_space, &n, nullptr);
  H5Sclose(old_space);
  H5Dclose(old);
  H5Ldelete(f, name.c_str(), H5P_DEFAULT);
  const hid_t space = H5Screate_simple(1, &n, nullptr);
  const hid_t create = H5Pcreate(H5P_DATASET_CREATE);
  H5Pset_chunk(create, 1, &n);
  if (filters) {
    H5Pset_shuffle(create);
    H5Pset_deflate(create, 4);
  }
  const hid_t d =
      H5Dcreate2(f, name.c_str(), H5T_IEEE_F64LE, space, H5P_DEFAULT, create, H5P_DEFAULT);
  const std::vector<char> chunk(bytes, 0);
  const hsize_t origin = 0;
  EXPECT_GE(H5Dwrite_chunk(d, H5P_DEFAULT, skipped, &origin, bytes, chunk.data()), 0);
  H5Dclose(d);
  H5Pclose(create);
  H5Sclose(space);
  H5Fclose(f);
}

class Damage : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = test_support::fresh_test_folder("damage");
    reference_ = path("reference.h5");
    ASSERT_EQ(run("-o " + reference_), 0);
    for (int k = 0; k < 2; ++k) {
      ASSERT_EQ(run("-o " + path("shard" + std::to_string(k) + ".h5") + " --shard " +
                    std::to_string(k) + "/2"),
                0);
    }
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }

  static std::string path(const std::string& name) { return (dir_ / name).string(); }
  static int run(const std::string& args, const std::string& study = kStudy) {
    return shell(kBinary + " run " + study + " " + args + " --threads 2 --quiet");
  }
  /// A copy of a shard to damage.
  static std::string copy_of(const std::string& name, const std::string& as) {
    fs::copy_file(path(name), path(as), fs::copy_options::overwrite_existing);
    return path(as);
  }
  /// Exit code of merging `first` and shard 1 into a fresh output; the messages in `log`.
  static int merge(const std::string& first, const std::string& second, std::string* log) {
    const std::string out = path("merged.h5");
    fs::remove(out);
    const int code = shell(kShortStall + kBinary + " merge " + first + " " + second + " -o " + out +
                           " --quiet 2>" + path("merge.log"));
    *log = read_text(path("merge.log"));
    return code;
  }
  /// block_small with a step budget too small for some of its jobs (odeint_dopri5: 1118 to
  /// 2842 steps; 27 of the 48 jobs need more than 2500).
  static std::string tight_study(long max_steps) {
    const std::string study = path("tight_" + std::to_string(max_steps) + ".yaml");
    std::string text = read_text(kStudy);
    text.replace(text.find("t_end: 20.0"), 11,
                 "t_end: 20.0\n  max_steps: " + std::to_string(max_steps));
    std::ofstream(study) << text;
    return study;
  }
  /// The exit code of `oddsweep run study args`, its messages in `log`.
  static int run_logged(const std::string& study, const std::string& args, std::string* log) {
    const int code =
        shell(kBinary + " run " + study + " " + args + " --threads 2 2>" + path("run.log"));
    *log = read_text(path("run.log"));
    return code;
  }
  static bool same_values(const std::string& a, const std::string& b) {
    for (const auto& name : kCompared) {
      const std::string x = dataset_bytes(a, name);
      if (x.empty() || x != dataset_bytes(b, name)) return false;
    }
    return true;
  }

  static fs::path dir_;
  static std::string reference_;
};
fs::path Damage::dir_;
std::string Damage::reference_;

TEST_F(Damage, IntactShardsMergeToTheValuesOfOneRun) {
  std::string log;
  ASSERT_EQ(merge(path("shard0.h5"), path("shard1.h5"), &log), 0) << log;
  EXPECT_TRUE(same_values(path("merged.h5"), reference_));
}

// shard_index -1 crashed merge (SIGSEGV), 99 read out of bounds and was called "missing".
TEST_F(Damage, ShardNumbersOutsideTheirCountAreRefused) {
  for (const std::int64_t index : {-1, 99, 2}) {
    const std::string bad = copy_of("shard0.h5", "bad_index.h5");
    set_attribute(bad, "shard_index", index);
    std::string log;
    EXPECT_EQ(merge(bad, path("shard1.h5"), &log), kIoError) << log;
    EXPECT_NE(log.find("shard_index " + std::to_string(index) +
                       " of shard_count 2 is not a shard (0 <= index < count)"),
              std::string::npos)
        << log;
  }
  const std::string bad = copy_of("shard0.h5", "bad_count.h5");
  set_attribute(bad, "shard_count", -3);
  std::string log;
  EXPECT_EQ(merge(bad, path("shard1.h5"), &log), kIoError) << log;
}

// A series/job_N/time longer than its series read past the end of a buffer (a crash) in
// merge and in --retry-failed.
TEST_F(Damage, SeriesNotShapedAsTheirSeriesAreRefused) {
  const std::string bad = copy_of("shard1.h5", "long_time.h5");  // job 5 is in shard 1 of 2
  lengthen_time(bad, "series/job_5");
  std::string log;
  EXPECT_EQ(merge(path("shard0.h5"), bad, &log), kIoError) << log;
  EXPECT_NE(log.find("series/job_5/z does not have the shape of its series"), std::string::npos)
      << log;
  const std::string whole = copy_of("reference.h5", "long_time_full.h5");
  lengthen_time(whole, "series/job_40");
  EXPECT_EQ(run("-o " + whole + " --retry-failed 2>" + path("retry.log")), kIoError);
  EXPECT_NE(read_text(path("retry.log")).find("series/job_40/z does not have the shape"),
            std::string::npos);
}

// A status of -7 was copied into the merged file. (Row 2 of shard 0/2 is job 4.)
TEST_F(Damage, UnknownStatusCodesAreRefused) {
  const std::string bad = copy_of("shard0.h5", "status.h5");
  set_element<std::int32_t>(bad, "status", 2, -7, H5T_NATIVE_INT32);
  std::string log;
  EXPECT_EQ(merge(bad, path("shard1.h5"), &log), kIoError) << log;
  EXPECT_NE(log.find("job 4 has the status code -7, which no oddsweep writes"), std::string::npos)
      << log;
}

// A chunk stored shorter than its elements with no filter to expand it made HDF5's H5Dread
// read past its own buffer (AddressSanitizer, found by the results fuzzer); such storage, and
// a chunk stored uncompressed (deflate skipped) in fewer bytes than its elements, is refused
// before anything is read.
TEST_F(Damage, ChunksStoredOtherwiseThanWrittenAreRefusedBeforeReading) {
  const std::string unfiltered = copy_of("shard0.h5", "unfiltered.h5");  // 24 rows
  rewrite_as_raw_chunk(unfiltered, "amplitude", false, 0, 20 * sizeof(double));
  std::string log;
  EXPECT_EQ(merge(unfiltered, path("shard1.h5"), &log), kIoError) << log;
  EXPECT_NE(log.find("dataset 'amplitude' is chunked without the shuffle and deflate filters"),
            std::string::npos)
      << log;
  const std::string skipped = copy_of("shard0.h5", "skipped.h5");
  rewrite_as_raw_chunk(skipped, "amplitude", true, 0x3, 20 * sizeof(double));
  EXPECT_EQ(merge(skipped, path("shard1.h5"), &log), kIoError) << log;
  EXPECT_NE(log.find("dataset 'amplitude' has chunk 0 stored in 160 bytes, which its filters "
                     "cannot expand to its 192"),
            std::string::npos)
      << log;
}

// A shard whose global heap makes HDF5 1.10.8 loop for ever inside H5Aread (found by the
// results fuzzer): `info` and `merge` end with the I/O code and say why once HDF5 has spent
// ReadWatch's limit of CPU time in one call, instead of hanging. The limit is 10 s unless
// ODDSWEEP_HDF5_STALL_SECONDS (README.md) says otherwise: 1 s here (kShortStall), so that the
// test does not spend 10 s of CPU twice.
TEST_F(Damage, AFileOnWhichHdf5LoopsEndsTheReadWithTheIoCode) {
  EXPECT_EQ(kDefaultHdf5StallCpuSeconds, 10.0);  // README.md's default
  const std::string looping =
      std::string(ODDSWEEP_SOURCE_DIR) + "/tests/data/damaged/global_heap_loop.h5";
  for (const std::string& command :
       {"info " + looping, "merge " + looping + " -o " + path("loop_merged.h5")}) {
    const auto start = std::chrono::steady_clock::now();
    EXPECT_EQ(shell(kShortStall + kBinary + " " + command + " 2>" + path("loop.log")), kIoError)
        << command;
    EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(60)) << command;
    EXPECT_NE(read_text(path("loop.log")).find("HDF5 spent 1 s of CPU time in one call"),
              std::string::npos)
        << read_text(path("loop.log"));
  }
  EXPECT_FALSE(fs::exists(path("loop_merged.h5")));
}

// A limit that is no positive number of seconds is refused before any work (exit 2, naming
// the variable and the value), whatever the command.
TEST_F(Damage, AStallLimitThatIsNoPositiveNumberIsRefused) {
  for (const std::string value : {"0", "-1", "ten", "1s", " 1", "inf", "nan", ""}) {
    const test_support::ShellOutput merged = test_support::shell_output(
        "ODDSWEEP_HDF5_STALL_SECONDS='" + value + "' " + kBinary + " merge " + path("shard0.h5") +
        " " + path("shard1.h5") + " -o " + path("refused.h5"));
    EXPECT_EQ(merged.code, kInvalid) << value;
    EXPECT_NE(merged.output.find("ODDSWEEP_HDF5_STALL_SECONDS is '" + value +
                                 "': it is the CPU time in seconds HDF5 may spend in one call "
                                 "of a read"),
              std::string::npos)
        << merged.output;
    EXPECT_FALSE(fs::exists(path("refused.h5"))) << value;
  }
}

// A shard whose global heap makes HDF5 1.10.8 copy hundreds of MB past the heap object inside
// H5Aread (found by the results fuzzer; AddressSanitizer reports memcpy-param-overlap): the
// fault ends `merge` with the I/O code and a message instead of a crash (exit 139 before).
TEST_F(Damage, AFaultInsideHdf5EndsTheReadWithTheIoCode) {
  const std::string overrun =
      std::string(ODDSWEEP_SOURCE_DIR) + "/tests/data/damaged/global_heap_overrun.h5";
  EXPECT_EQ(shell(kBinary + " merge " + overrun + " -o " + path("overrun_merged.h5") + " 2>" +
                  path("overrun.log")),
            kIoError);
  EXPECT_NE(read_text(path("overrun.log")).find("the read faulted inside HDF5"), std::string::npos)
      << read_text(path("overrun.log"));
  EXPECT_FALSE(fs::exists(path("overrun_merged.h5")));
}

// One changed value in a shard (a flipped bit in a chunk that still decompresses) is caught
// by the row's checksum (row 4 of shard 0/2 is job 8); so is a row whose `job` names another
// job than the shard's layout puts there.
TEST_F(Damage, AChangedValueFailsItsRowChecksum) {
  const std::string bad = copy_of("shard0.h5", "value.h5");
  set_element<double>(bad, "amplitude", 4, 0.125, H5T_NATIVE_DOUBLE);
  std::string log;
  EXPECT_EQ(merge(bad, path("shard1.h5"), &log), kIoError) << log;
  EXPECT_NE(log.find("job 8's row does not match its checksum"), std::string::npos) << log;
  const std::string moved = copy_of("shard0.h5", "job.h5");
  set_element<std::int64_t>(moved, "job", 4, 9, H5T_NATIVE_INT64);
  EXPECT_EQ(merge(moved, path("shard1.h5"), &log), kIoError) << log;
  EXPECT_NE(log.find("row 4 of shard 0/2 says job 9, not job 8"), std::string::npos) << log;
}

// 32 flipped bits anywhere in a shard: merge either refuses (exit 3) or gives exactly the
// values of the uninterrupted run; never a crash, an internal error or silently missing data.
// A bit of /provenance or of unused space changes nothing and merges fine.
TEST_F(Damage, RandomBitFlipsAreRefusedOrHarmless) {
  const auto size = fs::file_size(path("shard1.h5"));
  std::mt19937_64 random(20261216);  // fixed: the same 40 damaged files every run
  int refused = 0;
  for (int trial = 0; trial < 40; ++trial) {
    const std::string bad = copy_of("shard1.h5", "flipped.h5");
    {
      std::fstream f(bad, std::ios::in | std::ios::out | std::ios::binary);
      for (int bit = 0; bit < 32; ++bit) {
        const auto at = static_cast<std::streamoff>(random() % size);
        f.seekg(at);
        const char c = static_cast<char>(f.get());
        f.seekp(at);
        f.put(static_cast<char>(c ^ (1 << (random() % 8))));
      }
    }
    std::string log;
    const int code = merge(path("shard0.h5"), bad, &log);
    if (code == 0) {
      EXPECT_TRUE(same_values(path("merged.h5"), reference_)) << "trial " << trial;
    } else {
      EXPECT_EQ(code, kIoError) << "trial " << trial << ": " << log;
      ++refused;
    }
  }
  EXPECT_GT(refused, 0);
}

// Each --retry-failed adds its line to /provenance/history; the first retry's line survived
// no second retry.
TEST_F(Damage, RetryHistoryIsAppendedNeverReplaced) {
  const std::string study = tight_study(1500);
  const std::string out = path("retried.h5");
  ASSERT_EQ(run("-o " + out, study), 1);  // some failed
  ASSERT_EQ(run("-o " + out + " --retry-failed --max-steps 2500", study), 1);
  ASSERT_EQ(run("-o " + out + " --retry-failed --max-steps 1000000", study), 0);
  EXPECT_EQ(shell("h5dump -a /provenance/history " + out + " >" + path("history.txt")), 0);
  const std::string history = read_text(path("history.txt"));
  EXPECT_NE(history.find("retried the failed jobs, max_steps 2500; retried the failed jobs, "
                         "max_steps 1000000"),
            std::string::npos)
      << history;
}

// A disk that fills while the HDF5 file is built: SIGSEGV in HDF5's exit-time cleanup before.
// Now exit 3, the journal whole (every job), the way on said, and --resume finishes the file.
// The file-size limit (bash's ulimit -f, in KiB: RLIMIT_FSIZE, SIGXFSZ ignored) stands in
// for the full disk: 120 KiB
// holds the journal (84 KiB) but not the results file (141 KiB).
TEST_F(Damage, FullDiskLeavesTheJournalWholeAndExitsWithTheIoCode) {
  const std::string out = path("full_disk.h5");
  const std::string log = path("full_disk.log");
  EXPECT_EQ(shell("bash -c \"trap '' XFSZ; ulimit -f 120; " + kBinary + " run " + kStudy + " -o " +
                  out + " --threads 2 --quiet\" 2>" + log),
            kIoError);
  const std::string message = read_text(log);
  EXPECT_NE(message.find("File too large"), std::string::npos) << message;
  EXPECT_NE(message.find("the journal " + out +
                         ".journal is intact and holds every finished "
                         "job"),
            std::string::npos)
      << message;
  EXPECT_FALSE(fs::exists(out));
  EXPECT_FALSE(fs::exists(out + ".partial"));
  std::uint64_t rows = 0;
  read_journal(out + ".journal", [&](JobResult&&) { ++rows; });
  EXPECT_EQ(rows, 48u);
  ASSERT_EQ(run("-o " + out + " --resume"), 0);
  EXPECT_TRUE(same_values(out, reference_));
}

// A symbolic link at OUT.h5.partial or OUT.h5.lock made oddsweep overwrite the link's target.
// The journal's study text (.journal.study, which a resume reads to say what changed) was
// written through a link too: found by tests/attack (its outputs attack).
TEST_F(Damage, SymbolicLinksAtThePartialFileOrTheLockAreRefused) {
  const std::string precious = path("precious.txt");
  for (const std::string suffix : {".partial", ".lock", ".journal.study"}) {
    std::ofstream(precious) << "keep me";
    const std::string out = path("linked" + suffix + ".h5");
    fs::create_symlink(precious, out + suffix);
    EXPECT_EQ(run("-o " + out + " 2>" + path("link.log")), kIoError) << suffix;
    EXPECT_NE(read_text(path("link.log")).find("symbolic link"), std::string::npos)
        << read_text(path("link.log"));
    EXPECT_EQ(read_text(precious), "keep me") << suffix;
    EXPECT_TRUE(fs::is_symlink(out + suffix));
    fs::remove(out + suffix);
    fs::remove(out + ".journal");
  }
}

// status: a symbolic-link loop was an internal error (exit 4), a non-HDF5 file printed
// "X: finished" before failing, a journal claiming 2^61 jobs allocated for them.
TEST_F(Damage, StatusOfLoopsAndForeignFilesIsAnIoError) {
  const std::string loop = path("loop.h5");
  fs::create_symlink(path("loop2.h5"), loop);
  fs::create_symlink(loop, path("loop2.h5"));
  EXPECT_EQ(shell(kBinary + " status " + loop + " >/dev/null 2>&1"), kIoError);
  const std::string foreign = path("foreign.h5");
  std::ofstream(foreign) << "not hdf5\n";
  EXPECT_EQ(shell(kBinary + " status " + foreign + " >" + path("status.out") + " 2>/dev/null"),
            kIoError);
  EXPECT_EQ(read_text(path("status.out")), "");
  {
    JournalHeader h;
    h.study_sha256 = std::string(64, 'a');
    h.job_count = kMaxGridJobs + kMaxRefinedJobs;  // the most jobs a study may have
    h.observable_count = 1;
    JournalWriter w(path("huge.h5.journal"), h, false);
    JobResult r;
    r.index = h.job_count - 1;
    r.status = JobStatus::ok;
    r.observables = {1.0};
    w.append(r);
  }
  EXPECT_EQ(shell(kBinary + " status " + path("huge.h5") + " >" + path("status.out")), 0);
  EXPECT_NE(read_text(path("status.out")).find("jobs: 1 done (0 failed), 1009999999 left"),
            std::string::npos)
      << read_text(path("status.out"));
}

// A row carries the settings it was computed with: a --retry-failed with a larger step
// budget stores it in /max_steps of exactly the rows it recomputed, and a later --reuse of
// that file takes none of them for a row of the study's own budget (before, it took all
// 27, rc 0 instead of the fresh run's 1, and 27 rows differed from a fresh run).
TEST_F(Damage, RetriedRowsRecordTheirSettingsAndAreNotReusedAsTheStudys) {
  const std::string study = tight_study(2500);
  const std::string fresh = path("tight_fresh.h5");
  ASSERT_EQ(run("-o " + fresh, study), 1);  // some failed
  const std::string retried = path("tight_retried.h5");
  fs::copy_file(fresh, retried, fs::copy_options::overwrite_existing);
  ASSERT_EQ(run("-o " + retried + " --retry-failed --max-steps 1000000", study), 0);
  const std::string before = dataset_bytes(fresh, "status");
  ASSERT_EQ(before.size(), 48 * sizeof(std::int32_t));
  const std::vector<std::int64_t> budgets = int64_values(retried, "max_steps");
  ASSERT_EQ(budgets.size(), 48u);
  std::size_t recomputed = 0;
  for (std::size_t job = 0; job < 48; ++job) {
    std::int32_t status = 0;
    std::memcpy(&status, before.data() + job * sizeof status, sizeof status);
    EXPECT_EQ(budgets[job], status == 0 ? 2500 : 1000000) << "job " << job;
    recomputed += status != 0;
  }
  EXPECT_EQ(recomputed, 27u);
  EXPECT_EQ(int64_values(fresh, "max_steps"), std::vector<std::int64_t>(48, 2500));

  std::string log;
  const std::string reused = path("tight_reused.h5");
  EXPECT_EQ(run_logged(study, "--reuse " + retried + " -o " + reused, &log), 1) << log;
  EXPECT_NE(log.find("reused 21 rows of " + retried + "; computing 27 new jobs\n"),
            std::string::npos)
      << log;
  EXPECT_NE(log.find("27 rows of " + retried + " ran with a retry's settings"), std::string::npos)
      << log;
  EXPECT_TRUE(same_values(reused, fresh));
}

// A merge keeps how each shard's rows came to be: the rows' settings, and the shard's
// history in the merged file's (before, "merged from 2 shards" alone).
TEST_F(Damage, AMergeKeepsTheRetryOfAShard) {
  const std::string study = tight_study(2500);
  for (int k = 0; k < 2; ++k) {
    ASSERT_EQ(run("-o " + path("tight_s" + std::to_string(k) + ".h5") + " --shard " +
                      std::to_string(k) + "/2",
                  study),
              1);
  }
  ASSERT_EQ(
      run("-o " + path("tight_s0.h5") + " --shard 0/2 --retry-failed --max-steps 1000000", study),
      0);
  const std::string merged = path("tight_merged.h5");
  fs::remove(merged);
  ASSERT_EQ(shell(kBinary + " merge " + path("tight_s0.h5") + " " + path("tight_s1.h5") + " -o " +
                  merged + " --quiet"),
            1);  // shard 1's failed jobs are still failed
  const std::string history = text_attribute(merged, "provenance", "history");
  EXPECT_NE(history.find("merged from 2 shards; shard 0: retried the failed jobs, max_steps "
                         "1000000"),
            std::string::npos)
      << history;
  const std::vector<std::int64_t> budgets = int64_values(merged, "max_steps");
  ASSERT_EQ(budgets.size(), 48u);
  for (std::size_t job = 1; job < 48; job += 2) EXPECT_EQ(budgets[job], 2500) << job;
  EXPECT_NE(std::count(budgets.begin(), budgets.end(), 1000000), 0);
}

// An interrupted --retry-failed --max-steps N resumes with N (its journal records it): before,
// the advised --resume reran the remaining jobs at the study's own budget (rc 1, all failed
// again) and the history lost the retry.
TEST_F(Damage, AnInterruptedRetryResumesWithItsOwnSettings) {
  const std::string study = tight_study(2500);
  const std::string out = path("tight_interrupted.h5");
  ASSERT_EQ(run("-o " + out, study), 1);
  EXPECT_EQ(shell("ODDSWEEP_FAULT=after_records:3 " + kBinary + " run " + study + " -o " + out +
                  " --retry-failed --max-steps 1000000 --threads 1 --quiet"),
            128 + SIGKILL);
  ASSERT_TRUE(fs::exists(out + ".journal"));
  std::string log;
  EXPECT_EQ(run_logged(study, "-o " + out + " --resume", &log), 0) << log;
  EXPECT_EQ(dataset_bytes(out, "status"), std::string(48 * sizeof(std::int32_t), '\0'));
  const std::string history = text_attribute(out, "provenance", "history");
  EXPECT_NE(history.find("retried the failed jobs, max_steps 1000000 (resumed from the journal "
                         "of an interrupted run)"),
            std::string::npos)
      << history;
  const std::vector<std::int64_t> budgets = int64_values(out, "max_steps");
  EXPECT_EQ(std::count(budgets.begin(), budgets.end(), 1000000), 27);
}

// --reuse trusts no metadata that its checks do not cover: a study_text edited (the linspace
// moved, same length) no longer matches study_sha256; edited together with a study_sha256
// that matches it, the rows' checksums, which cover their points, no longer match; nor do
// they when two refined points are swapped. Before, each was reused at the wrong points, rc 0.
TEST_F(Damage, ReuseRefusesAFileWhoseStudyTextOrRefinedPointsWereEdited) {
  const std::string text = text_attribute(reference_, ".", "study_text");
  ASSERT_NE(text.find("linspace: [0.2, 1.6, 48]"), std::string::npos);
  std::string moved = text;
  moved.replace(moved.find("linspace: [0.2, 1.6, 48]"), 24, "linspace: [0.3, 1.6, 48]");
  const std::string edited = copy_of("reference.h5", "edited_text.h5");
  set_text_attribute(edited, "study_text", moved);
  std::string log;
  const std::string out = path("from_edited.h5");
  EXPECT_EQ(run_logged(kStudy, "--reuse " + edited + " -o " + out, &log), kIoError) << log;
  EXPECT_NE(log.find("its study_text is not the study its study_sha256 names"), std::string::npos)
      << log;
  EXPECT_FALSE(fs::exists(out));

  const std::string moved_study = path("moved.yaml");
  std::ofstream(moved_study) << moved;
  ASSERT_EQ(run("-o " + path("moved.h5"), moved_study), 0);
  set_text_attribute(edited, "study_sha256", text_attribute(path("moved.h5"), ".", "study_sha256"));
  const std::string moved_out = path("from_moved.h5");
  EXPECT_EQ(run_logged(moved_study, "--reuse " + edited + " -o " + moved_out, &log), kIoError)
      << log;
  EXPECT_NE(log.find("does not match its checksum"), std::string::npos) << log;
  EXPECT_FALSE(fs::exists(moved_out));

  const std::string refine =
      std::string(ODDSWEEP_SOURCE_DIR) + "/tests/data/studies/block_refine.yaml";
  const std::string refined = path("refined.h5");
  ASSERT_EQ(run("-o " + refined, refine), 0);
  const std::string bytes = dataset_bytes(refined, "refined/xi");
  ASSERT_GE(bytes.size(), 2 * sizeof(double));
  double xi[2];
  std::memcpy(xi, bytes.data(), sizeof xi);
  ASSERT_NE(xi[0], xi[1]);
  set_element(refined, "refined/xi", 0, xi[1], H5T_NATIVE_DOUBLE);
  set_element(refined, "refined/xi", 1, xi[0], H5T_NATIVE_DOUBLE);
  const std::string refined_out = path("from_swapped.h5");
  EXPECT_EQ(run_logged(refine, "--reuse " + refined + " -o " + refined_out, &log), kIoError) << log;
  EXPECT_NE(log.find("does not match its checksum"), std::string::npos) << log;
  EXPECT_FALSE(fs::exists(refined_out));
}

}  // namespace
}  // namespace oddsweep
