// Files oddsweep reads or creates on the user's behalf, opened so that no path a study or a
// command line names can hang it (a FIFO, /dev/zero), exhaust its memory (an endless or huge
// file), make it write through a symbolic link an attacker left at OUT.h5.lock, or echo
// whole lines of a file it should not have read into an error message.
#pragma once

#include <sys/types.h>

#include <cstddef>
#include <string>
#include <string_view>
#include <string_view>

namespace oddsweep {

/// Largest study file and calibration data file read (a study of 10^7 listed values is
/// about 100 MB of YAML; nothing in configs/ comes near 1 MiB).
constexpr std::size_t kMaxInputFileBytes = std::size_t{64} << 20;

/// Reads all of `path` into `contents` when it is a regular file of at most `max_bytes`.
/// Returns "" on success, else why not, in words that fit "cannot open X (<why>)": "it is a
/// directory", "it is not a regular file", "it is larger than the limit of 64 MiB", the
/// system's reason. Never blocks on a FIFO and never reads a device. Kernel pseudo-files
/// (/proc, /sys: size 0 yet content) are refused as not regular files.
std::string read_regular_file(const std::string& path, std::size_t max_bytes,
                              std::string& contents);

/// Opens `path` for writing without following a symbolic link at it: with `exclusive`, it
/// must not exist (O_CREAT | O_EXCL); otherwise it is created if missing. Returns the file
/// descriptor, or -1 with errno set (ELOOP for a symbolic link, also a dangling one).
int open_for_writing(const std::string& path, bool exclusive, mode_t mode = 0644);

/// Replaces the contents of `path` by `contents` through open_for_writing (never through a
/// symbolic link, never into a file that is not regular). Returns "" on success, else why
/// not, in the words of open_failure.
std::string replace_file_contents(const std::string& path, std::string_view contents);

/// The reason for a failed open_for_writing (errno), in words.
std::string open_failure(int error);

/// At most `max` characters of `text` for an error message: control characters and other
/// bytes a terminal would act on become '?', a cut is marked with "...". Values from files
/// and study keys are echoed through this only.
std::string excerpt(std::string_view text, std::size_t max = 64);

}  // namespace oddsweep
