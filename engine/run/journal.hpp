// The append-only journal: the source of truth while a run is in progress.
//
// OUT.h5.journal holds a header (format version, the study's SHA-256, job count, observable
// count, shard, creation time, the settings of a --retry-failed run, and a CRC-32 of all of
// these) and then one frame per finished job:
//
//     u32 frame magic "ORow" | u32 payload length | u32 CRC-32 of length and payload | payload
//     payload = u64 index, i32 status, i64 solver steps, u32 message length, message bytes,
//               u32 n observables, f64 x n, u32 n series values, f64 x n, u32 n times, f64 x n,
//               f64 rtol, f64 atol, i64 max_steps (the settings the job ran with)
//
// little-endian, as the machines we run on are. A frame is a record only when its magic, its
// CRC, its decoding, its job index (below the job count) and its observable count all agree:
// so an all-zero page, as a crash leaves on some file systems, is damage, never a record of
// job 0. A reader skips a damaged stretch by looking for the next frame magic and keeps every
// record it can frame after it (resynchronisation); what it skipped is counted (JournalDamage)
// and a resumed run says so. A run killed mid-write leaves a torn last frame: the appender
// truncates it away, and rewrites a journal damaged elsewhere without its damaged stretches,
// so a resumed run recomputes exactly the jobs whose records were lost.
// Each append is written at once (a killed process loses nothing) and made durable (fsync)
// every `sync_every` records or `sync_interval`, whichever comes first, and on close. The
// journal, its repair copy and the lock are never opened through a symbolic link.
//
// The HDF5 file is built from the journal at the end of a run (see store.hpp) and the journal
// is removed once the results file has been renamed into place.
#pragma once

#include "job_result.hpp"

#include <chrono>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace oddsweep {

/// The binary form of a result row (the journal's payload, also an MPI message's).
void encode_result(const JobResult& result, std::vector<char>& out);
/// Decodes one row from the front of `data`; returns the bytes used, 0 if it is incomplete.
std::size_t decode_result(const char* data, std::size_t size, JobResult& result);

/// What a `run --retry-failed` gave on its command line: a journal records it, so that its
/// --resume recomputes the remaining jobs with the same settings.
struct RetryOverrides {
  bool retry = false;  ///< the run retries the failed jobs of its output
  std::optional<double> rtol;
  std::optional<double> atol;
  std::optional<long> max_steps;
  bool operator==(const RetryOverrides&) const = default;
};

/// What a journal belongs to; a journal of another study (or shard) is refused on resume.
struct JournalHeader {
  std::string study_sha256;
  std::uint64_t job_count = 0;
  std::uint32_t observable_count = 0;
  std::uint32_t shard_index = 0;  ///< this run's shard (0 of 1 for an unsharded run)
  std::uint32_t shard_count = 1;
  std::int64_t started = 0;  ///< Unix time the journal was created (for `status` rates)
  RetryOverrides retry;      ///< a --retry-failed run's settings (retry false: none)
};

/// What a reader skipped of a journal: stretches of bytes that frame no record.
struct JournalDamage {
  std::uint64_t records = 0;        ///< records read (every one that was intact)
  std::uint64_t stretches = 0;      ///< damaged stretches skipped
  std::uint64_t dropped_bytes = 0;  ///< bytes in them
  std::uint64_t first_offset = 0;   ///< byte offset of the first one
  std::uint64_t valid_end = 0;      ///< offset just past the last record (or the header)
  std::uint64_t file_size = 0;
  /// The only damage is a torn last frame (a kill mid-write): truncating it loses nothing.
  bool only_torn_tail() const {
    return stretches == 1 && first_offset == valid_end && valid_end + dropped_bytes == file_size;
  }
  /// "journal J: dropped N bytes in K damaged stretch(es) from byte offset O; kept R records".
  std::string describe(const std::string& path) const;
};

/// Reads every intact record of a journal, in file order, skipping damaged stretches.
/// Returns the header; `damage` receives what was skipped. Throws StoreError when the file is
/// missing, is not a journal, or its header is damaged (its CRC does not match).
JournalHeader read_journal(const std::string& path,
                           const std::function<void(JobResult&&)>& on_record,
                           JournalDamage* damage = nullptr);

/// The header of a journal alone (what read_journal returns), without its records; throws
/// StoreError as read_journal.
JournalHeader read_journal_header(const std::string& path);

/// What the file at `path` is by its content when it is one of a run's own files, whatever
/// its name: "a run's journal" (a journal's magic, of any format version), a lock some process
/// holds, or "a run's output lock" (one that holds "pid N on HOST"); else "". A command
/// that writes a results file never replaces such a file (engine/run/output_check.hpp).
std::string run_file_by_content(const std::string& path);

/// What `oddsweep status` tells of a journal.
struct JournalSummary {
  JournalHeader header;
  std::uint64_t jobs = 0;    ///< distinct jobs with a record
  std::uint64_t failed = 0;  ///< of them, those whose last record is not ok
  JournalDamage damage;
};
/// Reads a journal for `oddsweep status`; memory grows with the records, never with the
/// job count the header claims. Throws StoreError as read_journal.
JournalSummary summarize_journal(const std::string& path);

class JournalWriter {
 public:
  /// Creates a new journal (fails if one exists) or, with `resume`, opens an existing one,
  /// checks that its header matches `header` (StoreError saying what differs), truncates a
  /// torn last record and rewrites a journal damaged elsewhere without its damaged stretches
  /// (repair() says what was dropped).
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
  /// On resume, what was dropped from the journal ("" when it was intact).
  const std::string& repair() const { return repair_; }

 private:
  std::string path_;
  std::string repair_;
  int fd_ = -1;
  std::vector<char> buffer_;  ///< the record being written (reused)
  std::uint32_t pending_ = 0;
  std::uint32_t sync_every_;
  std::chrono::milliseconds sync_interval_;
  std::chrono::steady_clock::time_point last_sync_;
};

/// The holder of an output's lock ("pid N on HOST") while a process holds it (a process
/// stopped by SIGSTOP holds it too), or empty.
std::string lock_holder(const std::string& output_path);

/// An exclusive lock on an output path (OUT.h5.lock, flock). Refuses with a StateError
/// naming the holder (pid and host) when another process holds it.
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
