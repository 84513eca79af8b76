// The append-only journal: the source of truth while a run is in progress.
//
// OUT.h5.journal holds a header (format version, the study's SHA-256, job count, observable
// count, shard, creation time) and then one record per finished job:
//
//     u32 payload length | u32 CRC-32 of the payload | payload
//     payload = u64 index, i32 status, i64 solver steps, u32 message length, message bytes,
//               u32 n observables, f64 x n, u32 n series values, f64 x n, u32 n times, f64 x n
//
// little-endian, as the machines we run on are. A record is complete only when its CRC
// matches: a run killed mid-write leaves a truncated or torn last record, which the reader
// drops (and the appender truncates away) so a resumed run recomputes exactly the jobs that
// were in flight. Each append is written at once (a killed process loses nothing) and made
// durable (fsync) every `sync_every` records or `sync_interval`, whichever comes first, and on
// close.
//
// The HDF5 file is built from the journal at the end of a run (see store.hpp) and the journal
// is removed once the results file has been renamed into place.
#pragma once

#include "store.hpp"

#include <chrono>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace oddsweep {

/// The binary form of a result row (the journal's payload, also an MPI message's).
void encode_result(const JobResult& result, std::vector<char>& out);
/// Decodes one row from the front of `data`; returns the bytes used, 0 if it is incomplete.
std::size_t decode_result(const char* data, std::size_t size, JobResult& result);

/// What a journal belongs to; a journal of another study (or shard) is refused on resume.
struct JournalHeader {
  std::string study_sha256;
  std::uint64_t job_count = 0;
  std::uint32_t observable_count = 0;
  std::uint32_t shard_index = 0;  ///< this run's shard (0 of 1 for an unsharded run)
  std::uint32_t shard_count = 1;
  std::int64_t started = 0;       ///< Unix time the journal was created (for `status` rates)
};

/// Reads every complete record of a journal. Returns the header; calls `on_record` per
/// record in file order; `valid_bytes` receives the offset just past the last good record.
/// Throws StoreError when the file is missing or is not a journal.
JournalHeader read_journal(const std::string& path,
                           const std::function<void(JobResult&&)>& on_record,
                           std::uint64_t* valid_bytes = nullptr);

class JournalWriter {
 public:
  /// Creates a new journal (fails if one exists) or, with `resume`, opens an existing one,
  /// checks that its header matches `header` (StoreError saying what differs) and truncates a
  /// torn last record.
  JournalWriter(const std::string& path, const JournalHeader& header, bool resume,
                std::uint32_t sync_every = 4096,
                std::chrono::milliseconds sync_interval = std::chrono::seconds(2));
  ~JournalWriter();  ///< syncs what is buffered
  JournalWriter(const JournalWriter&) = delete;
  JournalWriter& operator=(const JournalWriter&) = delete;

  void append(const JobResult& result);
  /// fsyncs every record appended so far.
  void sync();
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  int fd_ = -1;
  std::vector<char> buffer_;  ///< the record being written (reused)
  std::uint32_t pending_ = 0;
  std::uint32_t sync_every_;
  std::chrono::milliseconds sync_interval_;
  std::chrono::steady_clock::time_point last_sync_;
};

/// An exclusive lock on an output path (OUT.h5.lock, flock). Refuses with a StoreError
/// naming the holder (pid and host) when another process holds it.
/// The holder of an output's lock ("pid N on HOST") while a run holds it, or empty.
std::string lock_holder(const std::string& output_path);

class OutputLock {
 public:
  explicit OutputLock(const std::string& output_path);
  ~OutputLock();
  OutputLock(const OutputLock&) = delete;
  OutputLock& operator=(const OutputLock&) = delete;

 private:
  std::string path_;
  int fd_ = -1;
};

}  // namespace oddsweep
