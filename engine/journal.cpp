#include "journal.hpp"

#include "error.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstring>
#include <fstream>

namespace oddsweep {

namespace {

constexpr char kMagic[8] = {'O', 'D', 'D', 'J', 'R', 'N', 'L', '1'};
constexpr std::uint32_t kMaxRecord = 1u << 30;  // a longer "length" is a torn record

// CRC-32 (IEEE 802.3, reflected, polynomial 0xEDB88320), table-driven.
std::uint32_t crc32(const char* data, std::size_t n) {
  static const auto table = [] {
    std::array<std::uint32_t, 256> t{};
    for (std::uint32_t i = 0; i < 256; ++i) {
      std::uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
      t[i] = c;
    }
    return t;
  }();
  std::uint32_t c = 0xFFFFFFFFu;
  for (std::size_t i = 0; i < n; ++i) {
    c = table[(c ^ static_cast<unsigned char>(data[i])) & 0xFFu] ^ (c >> 8);
  }
  return c ^ 0xFFFFFFFFu;
}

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
    std::memcpy(v.data(), p, std::size_t{n} * sizeof(double));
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
  return out;
}

constexpr std::size_t kHeaderSize = sizeof kMagic + 64 + 8 + 4 + 4 + 4 + 8;

void write_all(int fd, const char* data, std::size_t n, const std::string& path) {
  while (n > 0) {
    const ssize_t w = ::write(fd, data, n);
    if (w < 0) {
      if (errno == EINTR) continue;
      throw StoreError("cannot write the journal " + path + ": " + std::strerror(errno) +
                       " (check free disk space)");
    }
    data += w;
    n -= static_cast<std::size_t>(w);
  }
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
           std::to_string(found.shard_count) + ", not " + std::to_string(want.shard_index) +
           "/" + std::to_string(want.shard_count);
  }
  return "the job or observable count differs (" + std::to_string(found.job_count) + " jobs, " +
         std::to_string(found.observable_count) + " observables in the journal)";
}

}  // namespace

void encode_result(const JobResult& r, std::vector<char>& out) {
  put(out, r.index);
  put(out, static_cast<std::int32_t>(r.status));
  put(out, static_cast<std::int64_t>(r.solver_steps));
  put(out, static_cast<std::uint32_t>(r.message.size()));
  put_bytes(out, r.message.data(), r.message.size());
  put_doubles(out, r.observables);
  put_doubles(out, r.series);
  put_doubles(out, r.series_times);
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
  return r.ok ? static_cast<std::size_t>(r.p - data) : 0;
}

JournalHeader read_journal(const std::string& path,
                           const std::function<void(JobResult&&)>& on_record,
                           std::uint64_t* valid_bytes) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw StoreError("cannot open the journal " + path);
  std::vector<char> head(kHeaderSize);
  in.read(head.data(), static_cast<std::streamsize>(head.size()));
  if (in.gcount() != static_cast<std::streamsize>(kHeaderSize) ||
      std::memcmp(head.data(), kMagic, sizeof kMagic) != 0) {
    throw StoreError(path + " is not an oddsweep journal");
  }
  JournalHeader h;
  h.study_sha256.assign(head.data() + sizeof kMagic, 64);
  Cursor c{head.data() + sizeof kMagic + 64, head.data() + head.size()};
  h.job_count = c.get<std::uint64_t>();
  h.observable_count = c.get<std::uint32_t>();
  h.shard_index = c.get<std::uint32_t>();
  h.shard_count = c.get<std::uint32_t>();
  h.started = c.get<std::int64_t>();

  std::uint64_t good = kHeaderSize;
  std::vector<char> payload;
  for (;;) {
    std::uint32_t frame[2];
    in.read(reinterpret_cast<char*>(frame), sizeof frame);
    if (in.gcount() != static_cast<std::streamsize>(sizeof frame)) break;
    if (frame[0] > kMaxRecord) break;
    payload.resize(frame[0]);
    in.read(payload.data(), static_cast<std::streamsize>(frame[0]));
    if (in.gcount() != static_cast<std::streamsize>(frame[0])) break;
    if (crc32(payload.data(), payload.size()) != frame[1]) break;
    JobResult job;
    if (decode_result(payload.data(), payload.size(), job) != payload.size() ||
        job.index >= h.job_count) {
      break;
    }
    good += sizeof frame + frame[0];
    on_record(std::move(job));
  }
  if (valid_bytes) *valid_bytes = good;
  return h;
}

JournalWriter::JournalWriter(const std::string& path, const JournalHeader& header, bool resume,
                             std::uint32_t sync_every, std::chrono::milliseconds sync_interval)
    : path_(path), sync_every_(sync_every ? sync_every : 1), sync_interval_(sync_interval),
      last_sync_(std::chrono::steady_clock::now()) {
  if (resume) {
    std::uint64_t good = 0;
    const JournalHeader found = read_journal(path, [](JobResult&&) {}, &good);
    if (found.study_sha256 != header.study_sha256 || found.job_count != header.job_count ||
        found.observable_count != header.observable_count ||
        found.shard_index != header.shard_index || found.shard_count != header.shard_count) {
      throw StoreError("cannot resume from " + path + ": " + describe_mismatch(found, header));
    }
    fd_ = ::open(path.c_str(), O_WRONLY | O_CLOEXEC);
    if (fd_ < 0 || ::ftruncate(fd_, static_cast<off_t>(good)) != 0 ||
        ::lseek(fd_, 0, SEEK_END) < 0) {
      throw StoreError("cannot reopen the journal " + path + ": " + std::strerror(errno));
    }
    return;
  }
  fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd_ < 0) {
    throw StoreError(
        "cannot create the journal " + path + ": " + std::strerror(errno) +
        (errno == EEXIST ? " (an interrupted run left it: continue it with --resume, or "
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
  // The frame (size, CRC, payload) is built in place in the reused buffer: the payload is
  // encoded after room for the two header words, which are filled in once it is known.
  constexpr std::size_t header = 2 * sizeof(std::uint32_t);
  buffer_.assign(header, 0);
  encode_result(r, buffer_);
  const std::size_t size = buffer_.size() - header;
  const auto size32 = static_cast<std::uint32_t>(size);
  const std::uint32_t crc = crc32(buffer_.data() + header, size);
  std::memcpy(buffer_.data(), &size32, sizeof size32);
  std::memcpy(buffer_.data() + sizeof size32, &crc, sizeof crc);
  // Written at once, so a killed process loses nothing the kernel has; fsync'ed (durable
  // against a node crash) every sync_every records or sync_interval.
  write_all(fd_, buffer_.data(), buffer_.size(), path_);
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

std::string lock_holder(const std::string& output_path) {
  const std::string path = output_path + ".lock";
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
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
  fd_ = ::open(path_.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) throw StoreError("cannot create the lock " + path_ + ": " + std::strerror(errno));
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    const std::string holder = read_holder(fd_);
    ::close(fd_);
    fd_ = -1;
    throw StoreError("another oddsweep process is writing " + output_path + " (" +
                     (holder.empty() ? std::string("holder unknown") : holder) +
                     "); wait for it to finish or choose another output with -o");
  }
  char host[256] = {0};
  gethostname(host, sizeof host - 1);
  const std::string me = "pid " + std::to_string(::getpid()) + " on " + host;
  if (::ftruncate(fd_, 0) == 0) write_all(fd_, me.data(), me.size(), path_);
}

OutputLock::~OutputLock() {
  if (fd_ < 0) return;
  ::unlink(path_.c_str());
  ::flock(fd_, LOCK_UN);
  ::close(fd_);
}

}  // namespace oddsweep
