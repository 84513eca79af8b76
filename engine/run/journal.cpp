#include "journal.hpp"

#include "checksum.hpp"
#include "error.hpp"
#include "safe_file.hpp"
#include "study.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <string_view>
#include <unordered_map>

namespace oddsweep {

namespace {

constexpr char kMagic[8] = {'O', 'D', 'D', 'J', 'R', 'N', 'L', '3'};
/// The magic of the formats before (1: no frames, 2: rows without their settings).
constexpr char kOldMagicPrefix[7] = {'O', 'D', 'D', 'J', 'R', 'N', 'L'};
/// The first word of every frame: "ORow" in the file.
constexpr char kFrameMagic[4] = {'O', 'R', 'o', 'w'};
constexpr std::size_t kFrameHeader = 3 * sizeof(std::uint32_t);
constexpr std::uint32_t kMaxRecord = 1u << 30;  // a longer "length" is damage
/// A job count no study can have (the grid's and the refined jobs' limits of study.hpp): a
/// header claiming more is damage.
constexpr std::uint64_t kMaxJobCount = kMaxGridJobs + kMaxRefinedJobs;

void put_bytes(std::vector<char>& out, const void* data, std::size_t n) {
  const std::size_t at = out.size();
  out.resize(at + n);
  if (n) std::memcpy(out.data() + at, data, n);
}

template <class T>
void put(std::vector<char>& out, const T& v) {
  put_bytes(out, &v, sizeof(T));
}

void put_doubles(std::vector<char>& out, const std::vector<double>& v) {
  put(out, static_cast<std::uint32_t>(v.size()));
  put_bytes(out, v.data(), v.size() * sizeof(double));
}

/// Reads fields from a payload; `ok` turns false on overrun.
struct Cursor {
  const char* p;
  const char* end;
  bool ok = true;
  template <class T>
  T get() {
    T v{};
    if (end - p < static_cast<std::ptrdiff_t>(sizeof(T))) {
      ok = false;
      return v;
    }
    std::memcpy(&v, p, sizeof(T));
    p += sizeof(T);
    return v;
  }
  std::vector<double> doubles() {
    const auto n = get<std::uint32_t>();
    std::vector<double> v;
    if (!ok || static_cast<std::size_t>(end - p) < std::size_t{n} * sizeof(double)) {
      ok = false;
      return v;
    }
    v.resize(n);
    if (n) std::memcpy(v.data(), p, std::size_t{n} * sizeof(double));  // data() may be null
    p += std::size_t{n} * sizeof(double);
    return v;
  }
};

std::vector<char> encode_header(const JournalHeader& h) {
  if (h.study_sha256.size() != 64) throw StoreError("journal: study SHA-256 must be 64 hex digits");
  std::vector<char> out;
  put_bytes(out, kMagic, sizeof kMagic);
  put_bytes(out, h.study_sha256.data(), h.study_sha256.size());
  put(out, h.job_count);
  put(out, h.observable_count);
  put(out, h.shard_index);
  put(out, h.shard_count);
  put(out, h.started);
  const RetryOverrides& retry = h.retry;
  const std::uint8_t given =
      static_cast<std::uint8_t>((retry.retry ? 1 : 0) | (retry.rtol ? 2 : 0) |
                                (retry.atol ? 4 : 0) | (retry.max_steps ? 8 : 0));
  put(out, given);
  put(out, retry.rtol.value_or(0.0));
  put(out, retry.atol.value_or(0.0));
  put(out, static_cast<std::int64_t>(retry.max_steps.value_or(0)));
  put(out, crc32(out.data(), out.size()));
  return out;
}

constexpr std::size_t kHeaderSize = sizeof kMagic + 64 + 8 + 4 + 4 + 4 + 8 + (1 + 8 + 8 + 8) + 4;

void write_all(int fd, const char* data, std::size_t n, const std::string& path) {
  while (n > 0) {
    const ssize_t w = ::write(fd, data, n);
    if (w < 0) {
      if (errno == EINTR) continue;
      // EFBIG: the process's file-size limit (RLIMIT_FSIZE), SIGXFSZ being ignored (main.cpp)
      throw StoreError("cannot write " + path + ": " + std::strerror(errno) +
                       (errno == EFBIG ? " (the file-size limit, `ulimit -f`, is reached)"
                                       : " (check free disk space)"));
    }
    data += w;
    n -= static_cast<std::size_t>(w);
  }
}

/// Appends the frame of `r` (magic, length, CRC, payload) to `out`.
void encode_frame(const JobResult& r, std::vector<char>& out) {
  const std::size_t at = out.size();
  put_bytes(out, kFrameMagic, sizeof kFrameMagic);
  out.resize(at + kFrameHeader);
  encode_result(r, out);
  const auto size = static_cast<std::uint32_t>(out.size() - at - kFrameHeader);
  std::memcpy(out.data() + at + 4, &size, sizeof size);
  const std::uint32_t crc = crc32(out.data() + at + kFrameHeader, size, crc32(&size, sizeof size));
  std::memcpy(out.data() + at + 8, &crc, sizeof crc);
}

std::string describe_mismatch(const JournalHeader& found, const JournalHeader& want) {
  if (found.study_sha256 != want.study_sha256) {
    return "the study file changed since the interrupted run (SHA-256 " +
           found.study_sha256.substr(0, 12) + "... then, " + want.study_sha256.substr(0, 12) +
           "... now); restore the original study, or start afresh without --resume after "
           "removing the journal";
  }
  if (found.shard_index != want.shard_index || found.shard_count != want.shard_count) {
    return "the journal belongs to shard " + std::to_string(found.shard_index) + "/" +
           std::to_string(found.shard_count) + ", not " + std::to_string(want.shard_index) + "/" +
           std::to_string(want.shard_count);
  }
  if (!(found.retry == want.retry)) {
    return "the journal is of a --retry-failed run with other settings; resume it as it was "
           "begun";
  }
  return "the job or observable count differs (" + std::to_string(found.job_count) + " jobs, " +
         std::to_string(found.observable_count) + " observables in the journal)";
}

/// A journal opened for reading at any offset.
class JournalFile {
 public:
  explicit JournalFile(const std::string& path) : path_(path) {
    fd_ = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NOCTTY | O_NONBLOCK);
    if (fd_ < 0) throw StoreError("cannot open the journal " + path + ": " + std::strerror(errno));
    struct stat info {};
    if (::fstat(fd_, &info) != 0 || !S_ISREG(info.st_mode)) {
      ::close(fd_);
      throw StoreError("cannot read the journal " + path + ": it is not a regular file");
    }
    size_ = static_cast<std::uint64_t>(info.st_size);
  }
  ~JournalFile() { ::close(fd_); }
  JournalFile(const JournalFile&) = delete;
  JournalFile& operator=(const JournalFile&) = delete;

  std::uint64_t size() const { return size_; }
  /// Reads n bytes at `offset`; false when the file ends first. Served from a window of
  /// kWindow bytes read ahead: the readers go through the records in order, two small reads
  /// each (frame header, payload), which one system call each made the journal's reading
  /// most of a results file's build (10^6 rows: 2 x 10^6 calls).
  bool read(std::uint64_t offset, void* out, std::size_t n) const {
    // a frame of no payload (a damaged size): `out` may be an empty vector's null data
    if (n == 0) return offset <= size_;
    if (n > kWindow) return read_through(offset, out, n);
    if (offset < window_start_ || offset + n > window_start_ + window_.size()) {
      window_.resize(kWindow);
      window_start_ = offset;
      window_.resize(read_some(offset, window_.data(), kWindow));
    }
    if (offset + n > window_start_ + window_.size()) return false;
    std::memcpy(out, window_.data() + (offset - window_start_), n);
    return true;
  }
  /// The offset of the first frame magic at or after `from`, or size().
  std::uint64_t find_frame(std::uint64_t from) const {
    std::vector<char> block(1 << 16);
    while (from < size_) {
      const std::size_t n =
          static_cast<std::size_t>(std::min<std::uint64_t>(block.size(), size_ - from));
      if (!read(from, block.data(), n)) return size_;
      const auto end = block.begin() + static_cast<std::ptrdiff_t>(n);
      const auto hit =
          std::search(block.begin(), end, std::begin(kFrameMagic), std::end(kFrameMagic));
      if (hit != end) return from + static_cast<std::uint64_t>(hit - block.begin());
      if (n < sizeof kFrameMagic) return size_;
      from += n - (sizeof kFrameMagic - 1);  // a magic may straddle two blocks
    }
    return size_;
  }

 private:
  static constexpr std::size_t kWindow = std::size_t{1} << 20;

  /// Reads up to n bytes at `offset`, fewer only where the file ends; how many.
  std::size_t read_some(std::uint64_t offset, char* p, std::size_t n) const {
    std::size_t done = 0;
    while (done < n) {
      const ssize_t got = ::pread(fd_, p + done, n - done, static_cast<off_t>(offset + done));
      if (got < 0 && errno == EINTR) continue;
      if (got < 0) {
        throw StoreError("cannot read the journal " + path_ + ": " + std::strerror(errno));
      }
      if (got == 0) break;
      done += static_cast<std::size_t>(got);
    }
    return done;
  }
  bool read_through(std::uint64_t offset, void* out, std::size_t n) const {
    return read_some(offset, static_cast<char*>(out), n) == n;
  }

  std::string path_;
  int fd_ = -1;
  std::uint64_t size_ = 0;
  mutable std::vector<char> window_;  ///< bytes window_start_.. of the file
  mutable std::uint64_t window_start_ = 0;
};

}  // namespace

std::string JournalDamage::describe(const std::string& path) const {
  if (stretches == 0) return "";
  const std::string kept = "; kept " + std::to_string(records) + " intact record(s)";
  if (only_torn_tail()) {
    return "journal " + path + ": dropped a torn last record (" + std::to_string(dropped_bytes) +
           " bytes at byte offset " + std::to_string(first_offset) +
           ", a run killed while "
           "writing it)" +
           kept;
  }
  return "journal " + path + ": dropped " + std::to_string(dropped_bytes) + " damaged bytes in " +
         std::to_string(stretches) + " stretch(es), the first at byte offset " +
         std::to_string(first_offset) + kept + " (the jobs whose records were lost run again)";
}

void encode_result(const JobResult& r, std::vector<char>& out) {
  put(out, r.index);
  put(out, static_cast<std::int32_t>(r.status));
  put(out, static_cast<std::int64_t>(r.solver_steps));
  put(out, static_cast<std::uint32_t>(r.message.size()));
  put_bytes(out, r.message.data(), r.message.size());
  put_doubles(out, r.observables);
  put_doubles(out, r.series);
  put_doubles(out, r.series_times);
  put(out, r.settings.rtol);
  put(out, r.settings.atol);
  put(out, r.settings.max_steps);
}

std::size_t decode_result(const char* data, std::size_t size, JobResult& job) {
  Cursor r{data, data + size};
  job.index = r.get<std::uint64_t>();
  job.status = static_cast<JobStatus>(r.get<std::int32_t>());
  job.solver_steps = r.get<std::int64_t>();
  const auto message_length = r.get<std::uint32_t>();
  if (r.ok && static_cast<std::size_t>(r.end - r.p) >= message_length) {
    job.message.assign(r.p, message_length);
    r.p += message_length;
  } else {
    r.ok = false;
  }
  job.observables = r.doubles();
  job.series = r.doubles();
  job.series_times = r.doubles();
  job.settings.rtol = r.get<double>();
  job.settings.atol = r.get<double>();
  job.settings.max_steps = r.get<std::int64_t>();
  return r.ok ? static_cast<std::size_t>(r.p - data) : 0;
}

namespace {

/// The header at the start of `file` (the journal `path`), checked: its magic (an older
/// format named), its CRC and its counts.
JournalHeader read_header(const JournalFile& file, const std::string& path) {
  std::vector<char> head(kHeaderSize);
  if (!file.read(0, head.data(), head.size()) ||
      std::memcmp(head.data(), kMagic, sizeof kMagic) != 0) {
    if (std::memcmp(head.data(), kOldMagicPrefix, sizeof kOldMagicPrefix) == 0 &&
        (head[7] == '1' || head[7] == '2')) {
      throw StoreError(path + " is a journal of an older oddsweep (format " +
                       std::string(1, head[7]) +
                       "): finish the run with that version, or "
                       "remove the journal to start afresh");
    }
    throw StoreError(path + " is not an oddsweep journal");
  }
  std::uint32_t stored_crc = 0;
  std::memcpy(&stored_crc, head.data() + kHeaderSize - 4, 4);
  JournalHeader h;
  h.study_sha256.assign(head.data() + sizeof kMagic, 64);
  Cursor c{head.data() + sizeof kMagic + 64, head.data() + head.size()};
  h.job_count = c.get<std::uint64_t>();
  h.observable_count = c.get<std::uint32_t>();
  h.shard_index = c.get<std::uint32_t>();
  h.shard_count = c.get<std::uint32_t>();
  h.started = c.get<std::int64_t>();
  const auto given = c.get<std::uint8_t>();
  const auto rtol = c.get<double>();
  const auto atol = c.get<double>();
  const auto max_steps = c.get<std::int64_t>();
  h.retry.retry = (given & 1) != 0;
  if (given & 2) h.retry.rtol = rtol;
  if (given & 4) h.retry.atol = atol;
  if (given & 8) h.retry.max_steps = static_cast<long>(max_steps);
  if (crc32(head.data(), kHeaderSize - 4) != stored_crc || h.job_count > kMaxJobCount ||
      h.shard_count == 0 || h.shard_index >= h.shard_count) {
    throw StoreError("the header of the journal " + path +
                     " is damaged (its checksum or "
                     "counts are wrong), so it cannot say which study it belongs to: remove "
                     "it and run the study afresh");
  }
  return h;
}

}  // namespace

JournalHeader read_journal_header(const std::string& path) {
  return read_header(JournalFile(path), path);
}

JournalHeader read_journal(const std::string& path,
                           const std::function<void(JobResult&&)>& on_record,
                           JournalDamage* damage) {
  const JournalFile file(path);
  const JournalHeader h = read_header(file, path);
  JournalDamage found;
  found.file_size = file.size();
  std::uint64_t pos = kHeaderSize;
  found.valid_end = pos;
  std::uint64_t stretch_start = 0;
  bool in_stretch = false;
  const auto end_stretch = [&](std::uint64_t at) {
    if (!in_stretch) return;
    found.dropped_bytes += at - stretch_start;
    in_stretch = false;
  };
  std::vector<char> payload;
  while (pos < file.size()) {
    char frame[kFrameHeader];
    bool intact = false;
    std::uint32_t size = 0;
    if (file.read(pos, frame, sizeof frame) &&
        std::memcmp(frame, kFrameMagic, sizeof kFrameMagic) == 0) {
      std::uint32_t crc = 0;
      std::memcpy(&size, frame + 4, 4);
      std::memcpy(&crc, frame + 8, 4);
      if (size <= kMaxRecord && size <= file.size() - pos - kFrameHeader) {
        payload.resize(size);
        JobResult job;
        intact = file.read(pos + kFrameHeader, payload.data(), size) &&
                 crc32(payload.data(), size, crc32(&size, sizeof size)) == crc &&
                 decode_result(payload.data(), size, job) == size && job.index < h.job_count &&
                 job.observables.size() == h.observable_count;
        if (intact) {
          end_stretch(pos);
          pos += kFrameHeader + size;
          found.valid_end = pos;
          ++found.records;
          on_record(std::move(job));
          continue;
        }
      }
    }
    if (!in_stretch) {
      if (found.stretches == 0) found.first_offset = pos;
      ++found.stretches;
      stretch_start = pos;
      in_stretch = true;
    }
    pos = file.find_frame(pos + 1);
  }
  end_stretch(file.size());
  if (damage) *damage = found;
  return h;
}

JournalSummary summarize_journal(const std::string& path) {
  JournalSummary summary;
  std::unordered_map<std::uint64_t, bool> failed;  // the job's last record failed
  summary.header = read_journal(
      path, [&](JobResult&& r) { failed[r.index] = r.status != JobStatus::ok; }, &summary.damage);
  summary.jobs = failed.size();
  for (const auto& [job, bad] : failed) summary.failed += bad;
  return summary;
}

namespace {

void fsync_directory_of(const std::string& path) {
  const std::filesystem::path parent = std::filesystem::path(path).parent_path();
  const std::string directory = parent.empty() ? std::string(".") : parent.string();
  const int fd = ::open(directory.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return;
  ::fsync(fd);
  ::close(fd);
}

/// Writes a copy of the journal at `path` with only its intact records and renames it over
/// the journal: a damaged stretch in the middle is not kept (nor reported again).
void rewrite_without_damage(const std::string& path) {
  const std::string copy = path + ".repair";
  struct stat info {};
  if (::lstat(copy.c_str(), &info) == 0 && S_ISREG(info.st_mode)) {
    ::unlink(copy.c_str());  // left by a repair that was killed
  }
  const int fd = open_for_writing(copy, true);
  if (fd < 0) {
    throw StoreError("cannot create " + copy + " to repair the journal: " + open_failure(errno));
  }
  try {
    // Zeros where the header goes until every record is in: a copy killed half-way is never
    // mistaken for a journal.
    std::vector<char> frames(kHeaderSize, 0);
    const JournalHeader header = read_journal(path, [&](JobResult&& r) {
      encode_frame(r, frames);
      if (frames.size() >= (1u << 20)) {
        write_all(fd, frames.data(), frames.size(), copy);
        frames.clear();
      }
    });
    const std::vector<char> head = encode_header(header);
    write_all(fd, frames.data(), frames.size(), copy);
    if (::pwrite(fd, head.data(), head.size(), 0) != static_cast<ssize_t>(head.size())) {
      throw StoreError("cannot write " + copy + ": " + std::strerror(errno));
    }
    if (::fsync(fd) != 0 || ::rename(copy.c_str(), path.c_str()) != 0) {
      throw StoreError("cannot replace the journal " + path +
                       " by its repair: " + std::strerror(errno));
    }
  } catch (...) {
    ::close(fd);
    ::unlink(copy.c_str());
    throw;
  }
  ::close(fd);
  fsync_directory_of(path);
}

}  // namespace

JournalWriter::JournalWriter(const std::string& path, const JournalHeader& header, bool resume,
                             std::uint32_t sync_every, std::chrono::milliseconds sync_interval)
    : path_(path),
      sync_every_(sync_every ? sync_every : 1),
      sync_interval_(sync_interval),
      last_sync_(std::chrono::steady_clock::now()) {
  if (resume) {
    JournalDamage damage;
    const JournalHeader found = read_journal(
        path, [](JobResult&&) {}, &damage);
    if (found.study_sha256 != header.study_sha256 || found.job_count != header.job_count ||
        found.observable_count != header.observable_count ||
        found.shard_index != header.shard_index || found.shard_count != header.shard_count ||
        !(found.retry == header.retry)) {
      throw StoreError("cannot resume from " + path + ": " + describe_mismatch(found, header));
    }
    repair_ = damage.describe(path);
    if (damage.stretches > 0 && !damage.only_torn_tail()) rewrite_without_damage(path);
    fd_ = open_for_writing(path, false);
    if (fd_ < 0) throw StoreError("cannot reopen the journal " + path + ": " + open_failure(errno));
    if ((damage.only_torn_tail() && ::ftruncate(fd_, static_cast<off_t>(damage.valid_end)) != 0) ||
        ::lseek(fd_, 0, SEEK_END) < 0) {
      throw StoreError("cannot reopen the journal " + path + ": " + std::strerror(errno));
    }
    return;
  }
  fd_ = open_for_writing(path, true);
  if (fd_ < 0) {
    throw StoreError("cannot create the journal " + path + ": " + open_failure(errno) +
                     (errno == EEXIST
                          ? " (an interrupted run left it: continue it with --resume, or "
                            "remove it to start afresh)"
                          : ""));
  }
  const auto head = encode_header(header);
  write_all(fd_, head.data(), head.size(), path_);
  if (::fsync(fd_) != 0) throw StoreError("cannot fsync the journal " + path_);
}

JournalWriter::~JournalWriter() {
  try {
    sync();
  } catch (...) {  // NOLINT(bugprone-empty-catch): nothing to report to from a destructor
  }
  if (fd_ >= 0) ::close(fd_);
}

void JournalWriter::append(const JobResult& r) {
  buffer_.clear();  // reused: no allocation per record once it has grown
  encode_frame(r, buffer_);
  // Written at once, so a killed process loses nothing the kernel has; fsync'ed (durable
  // against a node crash) every sync_every records or sync_interval.
  try {
    write_all(fd_, buffer_.data(), buffer_.size(), path_);
  } catch (const StoreError& e) {
    // At most this row's frame is torn, which a resume cuts off: every earlier row is safe.
    throw StoreError(std::string(e.what()) +
                     "; the journal is intact and holds every job "
                     "finished before this one: make room, then continue the run with --resume");
  }
  ++pending_;
  if (pending_ >= sync_every_ || std::chrono::steady_clock::now() - last_sync_ >= sync_interval_) {
    sync();
  }
}

void JournalWriter::sync() {
  if (fd_ < 0) return;
  pending_ = 0;
  if (::fsync(fd_) != 0) throw StoreError("cannot fsync the journal " + path_);
  last_sync_ = std::chrono::steady_clock::now();
}

namespace {
std::string read_holder(int fd) {
  std::string holder(256, '\0');
  const ssize_t n = ::pread(fd, holder.data(), holder.size(), 0);
  holder.resize(n > 0 ? static_cast<std::size_t>(n) : 0);
  return holder;
}
}  // namespace

namespace {
/// Whether `text` is what OutputLock writes into its file: "pid N on HOST".
bool holds_lock_text(const std::string& text) {
  constexpr std::string_view pid = "pid ";
  if (text.compare(0, pid.size(), pid) != 0) return false;
  std::size_t at = pid.size();
  const std::size_t digits = at;
  while (at < text.size() && std::isdigit(static_cast<unsigned char>(text[at]))) ++at;
  return at > digits && text.compare(at, 4, " on ") == 0 &&
         text.find_first_of("\n\r", at) == std::string::npos;
}
}  // namespace

std::string run_file_by_content(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NOFOLLOW | O_NONBLOCK | O_NOCTTY);
  if (fd < 0) return {};
  std::string kind;
  struct stat info {};
  if (::fstat(fd, &info) == 0 && S_ISREG(info.st_mode)) {
    char head[sizeof kMagic] = {0};
    const ssize_t n = ::pread(fd, head, sizeof head, 0);
    if (n == static_cast<ssize_t>(sizeof head) &&
        std::memcmp(head, kOldMagicPrefix, sizeof kOldMagicPrefix) == 0 &&
        std::isdigit(static_cast<unsigned char>(head[sizeof kOldMagicPrefix]))) {
      kind = "a run's journal";
    } else if (::flock(fd, LOCK_SH | LOCK_NB) != 0) {
      kind = "a file a live process holds locked (as a run holds its output lock)";
    } else {
      ::flock(fd, LOCK_UN);
      if (holds_lock_text(read_holder(fd))) kind = "a run's output lock";
    }
  }
  ::close(fd);
  return kind;
}

std::string lock_holder(const std::string& output_path) {
  const std::string path = output_path + ".lock";
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NOFOLLOW | O_NONBLOCK);
  if (fd < 0) return {};
  std::string holder;
  if (::flock(fd, LOCK_SH | LOCK_NB) != 0) {
    holder = read_holder(fd);
    if (holder.empty()) holder = "holder unknown";
  } else {
    ::flock(fd, LOCK_UN);
  }
  ::close(fd);
  return holder;
}

OutputLock::OutputLock(const std::string& output_path) : path_(output_path + ".lock") {
  fd_ = open_for_writing(path_, false);
  if (fd_ < 0) throw StoreError("cannot create the lock " + path_ + ": " + open_failure(errno));
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    const std::string holder = read_holder(fd_);
    ::close(fd_);
    fd_ = -1;
    throw StateError("another oddsweep process is writing " + output_path + " (" +
                     (holder.empty() ? std::string("holder unknown") : holder) +
                     "); wait for it to finish or choose another output with -o");
  }
  char host[256] = {0};
  gethostname(host, sizeof host - 1);
  const std::string me = "pid " + std::to_string(::getpid()) + " on " + host;
  try {
    if (::ftruncate(fd_, 0) == 0) write_all(fd_, me.data(), me.size(), path_);
  } catch (const StoreError&) {
    ::unlink(path_.c_str());  // no lock left behind by a run that never started
    ::close(fd_);
    fd_ = -1;
    throw;
  }
}

OutputLock::~OutputLock() {
  if (fd_ < 0) return;
  ::unlink(path_.c_str());
  ::flock(fd_, LOCK_UN);
  ::close(fd_);
}

}  // namespace oddsweep
