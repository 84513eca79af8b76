#include "safe_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

namespace oddsweep {

namespace {

/// Closes a file descriptor on every way out.
struct Descriptor {
  int fd;
  ~Descriptor() {
    if (fd >= 0) ::close(fd);
  }
};

std::string size_text(std::size_t bytes) {
  if (bytes % (std::size_t{1} << 20) == 0) return std::to_string(bytes >> 20) + " MiB";
  return std::to_string(bytes) + " bytes";
}

}  // namespace

std::string read_regular_file(const std::string& path, std::size_t max_bytes,
                              std::string& contents) {
  contents.clear();
  // O_NONBLOCK: opening a FIFO with no writer would otherwise wait for ever; it is refused
  // below by fstat before anything is read.
  const Descriptor file{::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NOCTTY | O_NONBLOCK)};
  if (file.fd < 0) return std::strerror(errno);
  struct stat info {};
  if (::fstat(file.fd, &info) != 0) return std::strerror(errno);
  if (S_ISDIR(info.st_mode)) return "it is a directory";
  if (!S_ISREG(info.st_mode)) return "it is not a regular file";
  const std::string too_large = "it is larger than the limit of " + size_text(max_bytes);
  if (static_cast<std::size_t>(info.st_size) > max_bytes) return too_large;
  // One byte more than the limit is asked for, so that a file growing while it is read is
  // still caught.
  contents.resize(static_cast<std::size_t>(info.st_size) + 1);
  std::size_t got = 0;
  for (;;) {
    if (got == contents.size()) {
      if (contents.size() > max_bytes) {
        contents.clear();
        return too_large;
      }
      contents.resize(std::min(max_bytes + 1, 2 * contents.size() + 4096));
    }
    const ssize_t n = ::read(file.fd, contents.data() + got, contents.size() - got);
    if (n < 0) {
      if (errno == EINTR) continue;
      const std::string reason = std::strerror(errno);
      contents.clear();
      return reason;
    }
    if (n == 0) break;
    got += static_cast<std::size_t>(n);
  }
  contents.resize(got);
  if (got > max_bytes) {
    contents.clear();
    return too_large;
  }
  if (info.st_size == 0 && got > 0) {  // /proc/self/environ and its kind
    contents.clear();
    return "it is not a regular file (a kernel pseudo-file)";
  }
  return "";
}

int open_for_writing(const std::string& path, bool exclusive, mode_t mode) {
  int flags = O_RDWR | O_CREAT | O_CLOEXEC | O_NOFOLLOW | O_NOCTTY;
  if (exclusive) flags |= O_EXCL;
  const int fd = ::open(path.c_str(), flags, mode);
  if (fd < 0) return -1;
  struct stat info {};
  const int error = ::fstat(fd, &info) != 0 ? errno : S_ISREG(info.st_mode) ? 0 : EINVAL;
  if (error != 0) {
    ::close(fd);
    errno = error;
    return -1;
  }
  return fd;
}

std::string replace_file_contents(const std::string& path, std::string_view contents) {
  const int fd = open_for_writing(path, false);
  if (fd < 0) return open_failure(errno);
  int error = ::ftruncate(fd, 0) == 0 ? 0 : errno;
  for (std::size_t done = 0; error == 0 && done < contents.size();) {
    const ssize_t n = ::write(fd, contents.data() + done, contents.size() - done);
    if (n < 0 && errno != EINTR) error = errno;
    if (n > 0) done += static_cast<std::size_t>(n);
  }
  if (::close(fd) != 0 && error == 0) error = errno;
  return error == 0 ? "" : open_failure(error);
}

std::string open_failure(int error) {
  if (error == ELOOP) {
    return "it is a symbolic link, which oddsweep never writes through (remove it)";
  }
  if (error == EINVAL) return "it is not a regular file";
  return std::strerror(error);
}

std::string excerpt(std::string_view text, std::size_t max) {
  std::string out;
  std::size_t k = 0;
  for (; k < text.size() && out.size() < max; ++k) {
    const auto c = static_cast<unsigned char>(text[k]);
    out += (c < 0x20 || c == 0x7f) ? '?' : static_cast<char>(c);
  }
  if (k < text.size()) {
    // Not in the middle of a UTF-8 sequence: drop continuation bytes and their lead byte.
    while (!out.empty() && (static_cast<unsigned char>(out.back()) & 0xC0) == 0x80) out.pop_back();
    if (!out.empty() && static_cast<unsigned char>(out.back()) >= 0xC0) out.pop_back();
    out += "...";
  }
  return out;
}

}  // namespace oddsweep
