// HDF5 through its C API, as every part of the store uses it: errors (every failure a
// StoreError naming the file), RAII handles, attributes written and read, and the storage
// constants of per-job datasets. HDF5 is not thread-safe in this build: one thread makes
// every call on a file.
#pragma once

#include "error.hpp"

#include <hdf5.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <numeric>
#include <span>
#include <sstream>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

namespace oddsweep::h5io {

/// Consecutive jobs per chunk of a per-job dataset (32 KiB of doubles, deflate's window).
/// Small and fixed, so that the chunk caches of the writer (two chunks per dataset) and the
/// readers' blocks take the same memory at 10^4 jobs as at 10^6: a chunk as large as a big
/// sweep allows would make the cache grow with the job count. The chunk index grows instead,
/// by one B-tree entry per chunk (10^6 jobs: 245 entries a dataset).
constexpr hsize_t kChunkElements = 4096;
/// The study's jobs whose rows in a shard of n share a chunk: kShardChunkJobs / n rows a
/// chunk (kChunkElements at most, kMinShardChunk at least). A merge reads each shard once per
/// block of the merged file (merge_blocks in engine/run/run.cpp: about 700,000 jobs of a
/// study of 5 observables at the default budget), and a shard's chunk that a block's end
/// cuts is decompressed once per block it reaches into: chunks of 2^17 of the study's jobs
/// keep that to about one in five, whatever the shard count, and are few enough that a merge
/// of 256 shards does not pay for many small reads (chunks of 2^15 jobs, 128 rows, made its
/// CPU time 1.2 times longer, measured).
constexpr hsize_t kShardChunkJobs = hsize_t{1} << 17;
constexpr hsize_t kMinShardChunk = 64;
inline hsize_t shard_chunk_elements(std::uint32_t shard_count) {
  return std::clamp<hsize_t>(kShardChunkJobs / shard_count, kMinShardChunk, kChunkElements);
}
/// Deflate level (zlib's 1..9): a middle setting, as writing must keep up with the sweep.
constexpr unsigned kDeflateLevel = 4;

// ---- errors ------------------------------------------------------------------------------

/// Silences HDF5's automatic error printing while alive: every failure is reported once, as
/// a StoreError, instead of a stack dump on stderr. Restores the previous handler.
class QuietHdf5 {
 public:
  QuietHdf5() {
    H5Eget_auto2(H5E_DEFAULT, &function_, &data_);
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  }
  ~QuietHdf5() { H5Eset_auto2(H5E_DEFAULT, function_, data_); }
  QuietHdf5(const QuietHdf5&) = delete;
  QuietHdf5& operator=(const QuietHdf5&) = delete;

 private:
  H5E_auto2_t function_ = nullptr;
  void* data_ = nullptr;
};

/// The innermost message of HDF5's error stack (the one that says what really failed, e.g.
/// "unable to open file: ... errno = 2, error message = 'No such file or directory'"), and
/// clears the stack.
std::string hdf5_error_detail();

/// A read of a file that may be damaged. HDF5 1.10.8 is not safe on every damaged file; the
/// results fuzzer found it
/// - looping for ever inside one library call (a global heap:
///   tests/data/damaged/global_heap_loop.h5). While a ReadWatch lives, a watchdog thread
///   ends the process with the I/O exit code and a message naming the file when the process
///   spent hdf5_stall_cpu_seconds() (store.hpp: 10 s unless the environment says otherwise)
///   of CPU time without an HDF5 call returning through Hdf5Calls. CPU time, not wall time,
///   so that a loaded, stopped or suspended machine never trips it; no sound read spends
///   seconds in one call;
/// - copying hundreds of MB past a global heap object (H5HG_read trusts a damaged size:
///   tests/data/damaged/global_heap_overrun.h5), which faults. While a ReadWatch lives, a
///   SIGSEGV or SIGBUS ends the process the same way (handled on a stack of its own) instead
///   of a crash. Not under AddressSanitizer, whose report (scripts/fuzz) says more.
/// Neither can be caught and turned into an exception: HDF5's state is then unknown.
class ReadWatch {
 public:
  explicit ReadWatch(const std::string& file);
  ~ReadWatch();
  ReadWatch(const ReadWatch&) = delete;
  ReadWatch& operator=(const ReadWatch&) = delete;
};

/// An HDF5 call returned: the watched read goes on.
void note_hdf5_progress();

/// Turns failed HDF5 calls on one file into StoreErrors that name the file, what was being
/// done, HDF5's own reason and what the user can do about it.
class Hdf5Calls {
 public:
  Hdf5Calls(std::string file, std::string remedy)
      : file_(std::move(file)), remedy_(std::move(remedy)) {}

  hid_t id(hid_t handle, const std::string& what) const {
    note_hdf5_progress();
    if (handle < 0) fail(what);
    return handle;
  }
  void ok(herr_t status, const std::string& what) const {
    note_hdf5_progress();
    if (status < 0) fail(what);
  }
  [[noreturn]] void fail(const std::string& what) const {
    const std::string detail = hdf5_error_detail();
    throw StoreError(prefix() + "cannot " + what + (detail.empty() ? "" : ": " + detail) + " (" +
                     remedy_ + ")");
  }
  /// A failed POSIX call (errno set).
  [[noreturn]] void fail_errno(const std::string& what) const {
    const std::string reason = std::strerror(errno);
    throw StoreError(prefix() + "cannot " + what + ": " + reason + " (" + remedy_ + ")");
  }
  /// Input that cannot be stored: nothing failed inside HDF5.
  [[noreturn]] void reject(const std::string& what, const std::string& remedy) const {
    throw StoreError(prefix() + what + " (" + remedy + ")");
  }

 private:
  std::string prefix() const { return "results file '" + file_ + "': "; }
  std::string file_;
  std::string remedy_;
};

// ---- RAII handles ------------------------------------------------------------------------

/// Owns one HDF5 identifier and closes it with `Close`.
template <herr_t (*Close)(hid_t)>
class Handle {
 public:
  Handle() = default;
  explicit Handle(hid_t id) : id_(id) {}
  Handle(Handle&& other) noexcept : id_(std::exchange(other.id_, H5I_INVALID_HID)) {}
  Handle& operator=(Handle&& other) noexcept {
    if (this != &other) {
      close();
      id_ = std::exchange(other.id_, H5I_INVALID_HID);
    }
    return *this;
  }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  ~Handle() { close(); }

  hid_t get() const { return id_; }
  /// Closes now; the result of the close (negative on failure) for callers that must know.
  herr_t close() {
    const herr_t status = id_ >= 0 ? Close(id_) : 0;
    id_ = H5I_INVALID_HID;
    return status;
  }

 private:
  hid_t id_ = H5I_INVALID_HID;
};

using File = Handle<H5Fclose>;
using Group = Handle<H5Gclose>;
using Dataset = Handle<H5Dclose>;
using Dataspace = Handle<H5Sclose>;
using Datatype = Handle<H5Tclose>;
using Attribute = Handle<H5Aclose>;
using PropertyList = Handle<H5Pclose>;

/// Variable-length UTF-8 strings: read back as `str` by h5py and as strings by netCDF.
inline Datatype utf8_string_type(const Hdf5Calls& h5) {
  Datatype type{h5.id(H5Tcopy(H5T_C_S1), "copy the string type")};
  h5.ok(H5Tset_size(type.get(), H5T_VARIABLE), "make a variable-length string type");
  h5.ok(H5Tset_cset(type.get(), H5T_CSET_UTF8), "set the UTF-8 character set");
  return type;
}

inline Dataspace simple_space(const Hdf5Calls& h5, std::span<const hsize_t> dims) {
  return Dataspace{h5.id(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr),
                         "create a dataspace")};
}

inline hsize_t element_count(std::span<const hsize_t> dims) {
  return std::accumulate(dims.begin(), dims.end(), hsize_t{1}, std::multiplies<>());
}

// ---- attributes --------------------------------------------------------------------------

inline void write_attribute(const Hdf5Calls& h5, hid_t object, const std::string& name,
                            hid_t file_type, hid_t memory_type, hid_t space, const void* data) {
  const std::string what = "write attribute '" + name + "'";
  Attribute attribute{
      h5.id(H5Acreate2(object, name.c_str(), file_type, space, H5P_DEFAULT, H5P_DEFAULT), what)};
  h5.ok(H5Awrite(attribute.get(), memory_type, data), what);
}

inline void attribute_text(const Hdf5Calls& h5, hid_t object, const std::string& name,
                           const std::string& value) {
  const Datatype type = utf8_string_type(h5);
  const Dataspace scalar{h5.id(H5Screate(H5S_SCALAR), "create a scalar dataspace")};
  const char* text = value.c_str();
  write_attribute(h5, object, name, type.get(), type.get(), scalar.get(), &text);
}

/// The file type (little-endian, so files compare equal across machines) and the memory
/// type of T.
template <typename T>
std::pair<hid_t, hid_t> hdf5_types() {
  if constexpr (std::is_same_v<T, double>) {
    return {H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE};
  } else if constexpr (std::is_same_v<T, std::int64_t>) {
    return {H5T_STD_I64LE, H5T_NATIVE_INT64};
  } else if constexpr (std::is_same_v<T, std::int32_t>) {
    return {H5T_STD_I32LE, H5T_NATIVE_INT32};
  } else {
    static_assert(std::is_same_v<T, std::int8_t>);
    return {H5T_STD_I8LE, H5T_NATIVE_INT8};
  }
}

template <typename T>
void attribute_number(const Hdf5Calls& h5, hid_t object, const std::string& name, T value) {
  const Dataspace scalar{h5.id(H5Screate(H5S_SCALAR), "create a scalar dataspace")};
  const auto [file_type, memory_type] = hdf5_types<T>();
  write_attribute(h5, object, name, file_type, memory_type, scalar.get(), &value);
}

template <typename T>
void attribute_array(const Hdf5Calls& h5, hid_t object, const std::string& name,
                     std::span<const T> values) {
  const std::array<hsize_t, 1> dims{values.size()};
  const Dataspace space = simple_space(h5, dims);
  const auto [file_type, memory_type] = hdf5_types<T>();
  write_attribute(h5, object, name, file_type, memory_type, space.get(), values.data());
}

/// `units` and `long_name`, the CF attributes xarray and plotting tools show.
inline void describe(const Hdf5Calls& h5, hid_t object, const std::string& units,
                     const std::string& long_name) {
  attribute_text(h5, object, "units", units);
  attribute_text(h5, object, "long_name", long_name);
}

/// The words one after another, `separator` between them (attributes that list names).
inline std::string join(const std::vector<std::string>& words, const std::string& separator = " ") {
  std::string out;
  for (const auto& w : words) out += (out.empty() ? "" : separator) + w;
  return out;
}

// ---- reading attributes ------------------------------------------------------------------

inline bool has_attribute(hid_t object, const std::string& name) {
  return H5Aexists(object, name.c_str()) > 0;
}

inline std::string read_text_attribute(const Hdf5Calls& h5, hid_t object, const std::string& name) {
  const std::string what = "read attribute '" + name + "'";
  const Attribute attribute{h5.id(H5Aopen(object, name.c_str(), H5P_DEFAULT), what)};
  const Datatype type{h5.id(H5Aget_type(attribute.get()), what)};
  if (H5Tget_class(type.get()) != H5T_STRING) {
    h5.reject("attribute '" + name + "' is not text", "is this an oddsweep results file?");
  }
  if (H5Tis_variable_str(type.get()) > 0) {
    char* text = nullptr;
    h5.ok(H5Aread(attribute.get(), type.get(), &text), what);
    std::string out = text ? text : "";
    H5free_memory(text);
    return out;
  }
  std::string out(H5Tget_size(type.get()), '\0');
  h5.ok(H5Aread(attribute.get(), type.get(), out.data()), what);
  return out.substr(0, out.find('\0'));
}

template <typename T>
T read_number_attribute(const Hdf5Calls& h5, hid_t object, const std::string& name) {
  const std::string what = "read attribute '" + name + "'";
  const Attribute attribute{h5.id(H5Aopen(object, name.c_str(), H5P_DEFAULT), what)};
  T value = 0;
  h5.ok(H5Aread(attribute.get(), hdf5_types<T>().second, &value), what);
  return value;
}

inline std::vector<std::string> split_words(const std::string& text) {
  std::vector<std::string> words;
  std::istringstream in(text);
  for (std::string w; in >> w;) words.push_back(w);
  return words;
}

}  // namespace oddsweep::h5io
