// The HDF5 results file (layout in store.hpp), written with the HDF5 C API.
//
// A sweep of N jobs fills per-job datasets whose shape is Plan::shape(): the axis lengths
// (n_1, ..., n_k) of a product sweep, or {N} along a dimension `job` for zip sweeps and
// studies without axes. Job j sits at the row-major position of its axis indices,
//
//     j = ((i_1 n_2 + i_2) n_3 + i_3) ... n_k + i_k,
//
// so a run of consecutive job indices [a, b) is a contiguous range of that row-major order.
// Such a range is not one rectangle in k dimensions, but it is a union of at most 2k - 1
// rectangles (a partial leading row, whole rows, a partial trailing row, recursively), and
// HDF5 visits the elements of a union of hyperslabs in row-major order. A batch therefore
// costs one H5Dwrite per dataset per run of consecutive indices, with a memory buffer the
// size of the run: memory never grows with the number of jobs.
//
// Storage: every per-job dataset is chunked along the job order (a chunk holds up to
// kChunkElements consecutive jobs: the trailing axes whole, the leading ones cut), shuffled
// and deflated, with a fill value (NaN, status not_run = -1), so a 10^6-job file of untouched
// or smooth data takes little space and an interrupted sweep reads as "not run".
//
// xarray (engine="h5netcdf") names a dimension after the basename of the dimension-scale
// dataset attached to it (attribute DIMENSION_LIST), so each axis of a product sweep is a
// dataset named exactly as the axis, made a scale with H5DSset_scale and attached to every
// per-job dataset; for zip sweeps the scale is `job` (0..N-1) and the axes are 1-D datasets
// along it, listed in each per-job dataset's CF attribute `coordinates` so that xarray makes
// them coordinates. A dataset with an axis but no scale would come out as phony_dim_*.
//
// Atomicity: everything goes to PATH.partial; commit() closes every object, closes the file,
// fsyncs it, renames it to PATH and fsyncs the directory, so PATH is either absent, the
// previous file, or complete. ResultWriter::write() takes whole JobResults and nothing else
// touches the per-job datasets: a journal of JobResults replayed through write() is all that
// crash-safe resume needs.
//
// Determinism: object modification times are not recorded (H5Pset_obj_track_times), every
// value comes from the study or the results, and what changes between runs lives in
// /provenance, so `h5diff --exclude-path /provenance a.h5 b.h5` finds two runs of a study
// identical.
#include "store.hpp"

#include "calibrate.hpp"
#include "checksum.hpp"
#include "error.hpp"
#include "integrate.hpp"
#include "plan.hpp"
#include "search.hpp"
#include "study.hpp"
#include "git_commit.hpp"  // generated at build time (cmake/git_commit.cmake)

#include <fcntl.h>
#include <hdf5.h>
#include <sys/stat.h>
#include <hdf5_hl.h>
#include <sundials/sundials_config.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <map>
#include <set>
#include <iterator>
#include <numeric>
#include <ranges>
#include <sstream>
#include <tuple>
#include <type_traits>
#include <utility>

namespace oddsweep {

namespace {

/// Consecutive jobs per chunk of a per-job dataset (32 KiB of doubles, deflate's window).
/// Small and fixed, so that the chunk caches of the writer (two chunks per dataset) and the
/// readers' blocks take the same memory at 10^4 jobs as at 10^6: a chunk as large as a big
/// sweep allows would make the cache grow with the job count. The chunk index grows instead,
/// by one B-tree entry per chunk (10^6 jobs: 245 entries a dataset).
constexpr hsize_t kChunkElements = 4096;
/// Deflate level (zlib's 1..9): a middle setting, as writing must keep up with the sweep.
constexpr unsigned kDeflateLevel = 4;

// ---- errors ------------------------------------------------------------------------------

/// HDF5 closes every file still open when the process exits (H5_term_library, atexit). A
/// file whose flush failed (a full disk) stays open after H5Fclose fails, and that exit-time
/// close crashed (SIGSEGV) after oddsweep had reported the error. Every file oddsweep opens
/// is closed by its own handle, so the exit-time cleanup is switched off before HDF5 starts
/// (H5dont_atexit only works before the library's first call: hence a static initializer).
const bool kNoHdf5ExitCleanup = [] {
  H5dont_atexit();
  return true;
}();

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
std::string hdf5_error_detail() {
  std::string detail;
  H5Ewalk2(
      H5E_DEFAULT, H5E_WALK_DOWNWARD,
      [](unsigned, const H5E_error2_t* error, void* out) -> herr_t {
        if (error->desc && *error->desc) *static_cast<std::string*>(out) = error->desc;
        return 0;
      },
      &detail);
  H5Eclear2(H5E_DEFAULT);
  return detail;
}

/// Turns failed HDF5 calls on one file into StoreErrors that name the file, what was being
/// done, HDF5's own reason and what the user can do about it.
class Hdf5Calls {
 public:
  Hdf5Calls(std::string file, std::string remedy)
      : file_(std::move(file)), remedy_(std::move(remedy)) {}

  hid_t id(hid_t handle, const std::string& what) const {
    if (handle < 0) fail(what);
    return handle;
  }
  void ok(herr_t status, const std::string& what) const {
    if (status < 0) fail(what);
  }
  [[noreturn]] void fail(const std::string& what) const {
    const std::string detail = hdf5_error_detail();
    throw StoreError(prefix() + "cannot " + what + (detail.empty() ? "" : ": " + detail) +
                     " (" + remedy_ + ")");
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
Datatype utf8_string_type(const Hdf5Calls& h5) {
  Datatype type{h5.id(H5Tcopy(H5T_C_S1), "copy the string type")};
  h5.ok(H5Tset_size(type.get(), H5T_VARIABLE), "make a variable-length string type");
  h5.ok(H5Tset_cset(type.get(), H5T_CSET_UTF8), "set the UTF-8 character set");
  return type;
}

Dataspace simple_space(const Hdf5Calls& h5, std::span<const hsize_t> dims) {
  return Dataspace{h5.id(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr),
                         "create a dataspace")};
}

hsize_t element_count(std::span<const hsize_t> dims) {
  return std::accumulate(dims.begin(), dims.end(), hsize_t{1}, std::multiplies<>());
}

// ---- attributes --------------------------------------------------------------------------

void write_attribute(const Hdf5Calls& h5, hid_t object, const std::string& name,
                     hid_t file_type, hid_t memory_type, hid_t space, const void* data) {
  const std::string what = "write attribute '" + name + "'";
  Attribute attribute{
      h5.id(H5Acreate2(object, name.c_str(), file_type, space, H5P_DEFAULT, H5P_DEFAULT), what)};
  h5.ok(H5Awrite(attribute.get(), memory_type, data), what);
}

void attribute_text(const Hdf5Calls& h5, hid_t object, const std::string& name,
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
void describe(const Hdf5Calls& h5, hid_t object, const std::string& units,
              const std::string& long_name) {
  attribute_text(h5, object, "units", units);
  attribute_text(h5, object, "long_name", long_name);
}

std::string join(const std::vector<std::string>& words) {
  std::string out;
  for (const auto& w : words) out += (out.empty() ? "" : " ") + w;
  return out;
}

// ---- row-major ranges as hyperslabs -------------------------------------------------------

struct Box {
  std::vector<hsize_t> start, count;
};

/// Appends to `boxes` rectangles that tile the row-major range [lo, hi) of the sub-array
/// dims[d..], d = prefix.size(), at fixed leading indices `prefix`: a partial first row, the
/// whole rows, a partial last row, the partial rows tiled recursively one dimension down.
void tile_range(std::span<const hsize_t> dims, std::vector<hsize_t>& prefix, hsize_t lo,
                hsize_t hi, std::vector<Box>& boxes) {
  const std::size_t d = prefix.size();
  const hsize_t row_size = element_count(dims.subspan(d + 1));
  hsize_t row_lo = lo / row_size;
  const hsize_t row_hi = hi / row_size;
  const auto partial_row = [&](hsize_t row, hsize_t a, hsize_t b) {
    prefix.push_back(row);
    tile_range(dims, prefix, a, b, boxes);
    prefix.pop_back();
  };
  if (row_lo == row_hi) {  // inside one row (so row_size > 1 and d is not the last dimension)
    partial_row(row_lo, lo % row_size, hi % row_size);
    return;
  }
  if (lo % row_size != 0) partial_row(row_lo++, lo % row_size, row_size);
  if (row_hi > row_lo) {
    Box box{prefix, std::vector<hsize_t>(d, 1)};
    box.start.push_back(row_lo);
    box.count.push_back(row_hi - row_lo);
    for (std::size_t k = d + 1; k < dims.size(); ++k) {
      box.start.push_back(0);
      box.count.push_back(dims[k]);
    }
    boxes.push_back(std::move(box));
  }
  if (hi % row_size != 0) partial_row(row_hi, 0, hi % row_size);
}

/// A dataspace of shape `dims` with the row-major elements [first, first + count) selected.
Dataspace select_row_major_range(const Hdf5Calls& h5, std::span<const hsize_t> dims,
                                 hsize_t first, hsize_t count) {
  Dataspace space = simple_space(h5, dims);
  std::vector<Box> boxes;
  std::vector<hsize_t> prefix;
  tile_range(dims, prefix, first, first + count, boxes);
  for (std::size_t b = 0; b < boxes.size(); ++b) {
    h5.ok(H5Sselect_hyperslab(space.get(), b == 0 ? H5S_SELECT_SET : H5S_SELECT_OR,
                              boxes[b].start.data(), nullptr, boxes[b].count.data(), nullptr),
          "select jobs " + std::to_string(first) + ".." + std::to_string(first + count - 1));
  }
  return space;
}

// ---- datasets ----------------------------------------------------------------------------

/// Chunk shape holding up to kChunkElements consecutive elements in row-major order: the
/// trailing dimensions whole while they fit, then a cut of the next one, then 1.
std::vector<hsize_t> job_order_chunk(std::span<const hsize_t> dims) {
  std::vector<hsize_t> chunk(dims.size(), 1);
  hsize_t inner = 1;
  for (std::size_t d = dims.size(); d-- > 0;) {
    if (inner * dims[d] <= kChunkElements) {
      chunk[d] = dims[d];
      inner *= dims[d];
    } else {
      chunk[d] = std::max<hsize_t>(1, kChunkElements / inner);
      break;
    }
  }
  return chunk;
}

/// Bytes of one chunk of `chunk` elements of `file_type` in HDF5's chunk cache: a
/// variable-length element takes 16 bytes there (length and global-heap address).
std::size_t chunk_bytes(hid_t file_type, std::span<const hsize_t> chunk) {
  const std::size_t element_bytes =
      H5Tis_variable_str(file_type) > 0 ? 16 : H5Tget_size(file_type);
  return element_count(chunk) * element_bytes;
}

struct Fill {
  hid_t type;         ///< memory type of `value`
  const void* value;  ///< nullptr: HDF5's default (0, or a null string)
};

/// A dataset, chunked along the job order, shuffled and deflated when `compress` (and not
/// empty: a chunk cannot be larger than a fixed dimension), contiguous otherwise.
Dataset create_dataset(const Hdf5Calls& h5, hid_t parent, const std::string& name,
                       hid_t file_type, std::span<const hsize_t> dims, bool compress,
                       Fill fill = {H5I_INVALID_HID, nullptr}) {
  const std::string what = "create dataset '" + name + "'";
  const Dataspace space = simple_space(h5, dims);
  PropertyList create{h5.id(H5Pcreate(H5P_DATASET_CREATE), what)};
  h5.ok(H5Pset_obj_track_times(create.get(), false), what);
  PropertyList access{h5.id(H5Pcreate(H5P_DATASET_ACCESS), what)};
  if (compress && element_count(dims) > 0) {
    const std::vector<hsize_t> chunk = job_order_chunk(dims);
    h5.ok(H5Pset_chunk(create.get(), static_cast<int>(chunk.size()), chunk.data()), what);
    h5.ok(H5Pset_shuffle(create.get()), what);
    h5.ok(H5Pset_deflate(create.get(), kDeflateLevel), what);
    // Room for two chunks (a batch may straddle a chunk boundary), so that filling a chunk
    // over many batches does not decompress and recompress it each time, and no more: HDF5
    // keeps chunks until its cache is full, so a larger cache fills with finished chunks
    // (the default 1 MiB per dataset would hold 32 of them).
    h5.ok(H5Pset_chunk_cache(access.get(), 521, 2 * chunk_bytes(file_type, chunk), 1.0), what);
  }
  if (fill.value) h5.ok(H5Pset_fill_value(create.get(), fill.type, fill.value), what);
  return Dataset{h5.id(H5Dcreate2(parent, name.c_str(), file_type, space.get(), H5P_DEFAULT,
                                  create.get(), access.get()),
                       what)};
}

/// Writes a whole dataset from memory.
void write_all(const Hdf5Calls& h5, const Dataset& dataset, hid_t memory_type,
               const void* data, const std::string& name) {
  h5.ok(H5Dwrite(dataset.get(), memory_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data),
        "write dataset '" + name + "'");
}

Group create_group(const Hdf5Calls& h5, hid_t parent, const std::string& name) {
  const std::string what = "create group '" + name + "'";
  PropertyList create{h5.id(H5Pcreate(H5P_GROUP_CREATE), what)};
  h5.ok(H5Pset_obj_track_times(create.get(), false), what);
  return Group{h5.id(H5Gcreate2(parent, name.c_str(), H5P_DEFAULT, create.get(), H5P_DEFAULT),
                     what)};
}

/// A 1-D float64 coordinate, made a dimension scale named `name`.
Dataset create_scale(const Hdf5Calls& h5, hid_t parent, const std::string& name,
                     std::span<const double> values, bool compress) {
  const std::array<hsize_t, 1> dims{values.size()};
  Dataset scale = create_dataset(h5, parent, name, H5T_IEEE_F64LE, dims, compress);
  write_all(h5, scale, H5T_NATIVE_DOUBLE, values.data(), name);
  h5.ok(H5DSset_scale(scale.get(), name.c_str()), "make '" + name + "' a dimension scale");
  return scale;
}

void attach(const Hdf5Calls& h5, const Dataset& dataset, const Dataset& scale, unsigned axis,
            const std::string& dataset_name) {
  h5.ok(H5DSattach_scale(dataset.get(), scale.get(), axis),
        "attach dimension " + std::to_string(axis) + " of '" + dataset_name + "' to its scale");
}

/// A dimension scale of indices 0..count-1 (the `job` dimension, series columns), written in
/// chunk-sized blocks so that a 10^6-job sweep needs no 10^6-element buffer.
Dataset create_index_scale(const Hdf5Calls& h5, hid_t parent, const std::string& name,
                           hsize_t count) {
  const std::array<hsize_t, 1> dims{count};
  Dataset scale = create_dataset(h5, parent, name, H5T_STD_I64LE, dims, true);
  std::vector<std::int64_t> block;
  for (hsize_t first = 0; first < count; first += kChunkElements) {
    const hsize_t n = std::min(kChunkElements, count - first);
    block.resize(n);
    std::iota(block.begin(), block.end(), static_cast<std::int64_t>(first));
    const Dataspace file_space = select_row_major_range(h5, dims, first, n);
    const std::array<hsize_t, 1> memory_dims{n};
    const Dataspace memory_space = simple_space(h5, memory_dims);
    h5.ok(H5Dwrite(scale.get(), H5T_NATIVE_INT64, memory_space.get(), file_space.get(),
                   H5P_DEFAULT, block.data()),
          "write dataset '" + name + "'");
  }
  h5.ok(H5DSset_scale(scale.get(), name.c_str()), "make '" + name + "' a dimension scale");
  return scale;
}

/// A dataset of `values` (row-major over `dims`), with units and long_name, its dimension d
/// attached to scales[d]: float64, int8 for flags, int32/int64 for counts, strings for text.
template <typename T>
void write_described(const Hdf5Calls& h5, hid_t parent, const std::string& name,
                     hid_t string_type, std::span<const hsize_t> dims,
                     std::span<const Dataset> scales, const std::string& units,
                     const std::string& long_name, const std::vector<T>& values, bool compress) {
  hid_t file_type = string_type, memory_type = string_type;
  std::vector<const char*> texts;
  const void* data = values.data();
  if constexpr (std::is_same_v<T, std::string>) {
    for (const auto& v : values) texts.push_back(v.c_str());
    data = texts.data();
  } else {
    std::tie(file_type, memory_type) = hdf5_types<T>();
  }
  Dataset dataset = create_dataset(h5, parent, name, file_type, dims, compress);
  describe(h5, dataset.get(), units, long_name);
  for (std::size_t d = 0; d < scales.size(); ++d) {
    attach(h5, dataset, scales[d], static_cast<unsigned>(d), name);
  }
  write_all(h5, dataset, memory_type, data, name);
}

/// value_of(item) of each of `items`, in order: the values of one dataset.
template <typename Items, typename ValueOf>
auto values_of(const Items& items, ValueOf value_of) {
  std::vector<std::decay_t<decltype(value_of(*std::begin(items)))>> values;
  for (const auto& item : items) values.push_back(value_of(item));
  return values;
}

/// A flag as the int8 datasets and attributes store it: 1 true, 0 false.
std::int8_t flag(bool b) { return static_cast<std::int8_t>(b ? 1 : 0); }

// ---- the study's description -------------------------------------------------------------

/// Units and meaning (CF units, long_name) of the model's parameters and observables.
using Descriptions = std::map<std::string, std::pair<std::string, std::string>>;

Descriptions model_descriptions(const ModelInfo& model) {
  Descriptions descriptions;
  for (const auto& p : model.parameters) descriptions[p.name] = {p.unit, p.doc};
  for (const auto& q : model.observables) descriptions[q.name] = {q.unit, q.doc};
  return descriptions;
}

/// Units and meaning of a study symbol: a model parameter's, or a pseudo-parameter's (axes
/// and constants not passed to the model are dimensionless ratios such as xi).
std::pair<std::string, std::string> symbol_description(const Descriptions& descriptions,
                                                       const std::string& name) {
  const auto found = descriptions.find(name);
  if (found != descriptions.end()) return found->second;
  return {"1", "pseudo-parameter " + name + " (used in derived expressions, not by the model)"};
}

std::string axis_names(const std::vector<Axis>& axes) {
  std::vector<std::string> names;
  for (const auto& axis : axes) names.push_back(axis.name);
  return join(names);
}

void write_study_attributes(const Hdf5Calls& h5, hid_t root, const Study& study,
                            const ModelInfo& model, const Plan& plan) {
  attribute_text(h5, root, "study", study.name);
  attribute_text(h5, root, "model", study.model);
  attribute_text(h5, root, "description", study.description);
  attribute_text(h5, root, "study_sha256", study.sha256);
  attribute_text(h5, root, "study_text", study.text);
  attribute_text(h5, root, "engine_version", ODDSWEEP_VERSION);
  attribute_text(h5, root, "git_commit", ODDSWEEP_GIT_COMMIT);
  attribute_text(h5, root, "hdf5_version", hdf5_version());
  attribute_text(h5, root, "sundials_version", SUNDIALS_VERSION);
  attribute_text(h5, root, "combine", plan.combine() == Combine::zip ? "zip" : "product");
  attribute_text(h5, root, "axes", axis_names(plan.axes()));
  attribute_text(h5, root, "observables", join(study.observables));
  attribute_number(h5, root, "job_count", static_cast<std::int64_t>(plan.job_count()));

  const IntegratorSettings& s = study.integrator;
  attribute_text(h5, root, "method", method_name(s.method));
  attribute_text(h5, root, "linear_solver", linear_solver_name(s.linear_solver));
  attribute_number(h5, root, "rtol", s.rtol);
  attribute_number(h5, root, "atol", s.atol);
  attribute_number(h5, root, "t_end", s.t_end);
  attribute_number<std::int64_t>(h5, root, "max_steps", s.max_steps);
  attribute_number(h5, root, "sample_dt", s.sample_dt);
  attribute_number(h5, root, "record_dt", s.record_dt);

  // Every model parameter that takes one value for the whole study: the study's fixed value
  // or the model's default. Swept and derived ones vary by job and are described by the
  // axes and the `derived:` expressions.
  const auto is_named = [](const auto& list, const std::string& name) {
    return std::any_of(list.begin(), list.end(), [&](const auto& e) { return e.name == name; });
  };
  for (const auto& spec : model.parameters) {
    if (is_named(plan.axes(), spec.name) || is_named(study.derived, spec.name)) continue;
    double value = spec.default_value;
    for (const auto& [name, fixed] : study.parameters) {
      if (name == spec.name) value = fixed;
    }
    attribute_number(h5, root, spec.name, value);
    attribute_text(h5, root, spec.name + "_units", spec.unit);
  }
  for (const auto& [name, value] : study.constants) {
    attribute_number(h5, root, "constant:" + name, value);
  }
  for (const auto& derived : study.derived) {
    attribute_text(h5, root, "derived:" + derived.name, derived.expression);
  }
}

/// A recorded series of the model: where its columns sit in RunResult::series.
struct SeriesColumns {
  QuantitySpec spec;
  std::size_t offset = 0;  ///< first column in a row of the concatenated series
};

/// The series a study records, in model order, and the width of the model's concatenated
/// row: what the writer stores and the reader and the row checksum take back.
struct RecordedSeries {
  std::vector<SeriesColumns> columns;
  std::size_t row_width = 0;
  std::size_t selected = 0;  ///< how many series the study names (all: the model's count)
};

RecordedSeries recorded_series_of(const Study& study, const ModelInfo& model) {
  RecordedSeries out;
  if (!study.record || study.record->jobs.empty()) return out;
  const auto& names = study.record->series;
  for (const auto& spec : model.series) {
    if (names.empty() || std::find(names.begin(), names.end(), spec.name) != names.end()) {
      out.columns.push_back({spec, out.row_width});
    }
    out.row_width += spec.width;
  }
  out.selected = names.empty() ? model.series.size() : names.size();
  return out;
}

/// CRC-32 of a job's row as the file stores it: index, status, solver steps, message (to
/// its first NUL, as HDF5 keeps it), observables, sample times and the recorded columns of
/// the series. Written by every file (/row_checksum) and checked by every reader of rows, so
/// a damaged shard or results file is refused instead of merged.
std::uint32_t row_checksum(const JobResult& r, const RecordedSeries& recorded) {
  std::uint32_t crc = 0;
  const auto add = [&](const void* data, std::size_t n) { crc = crc32(data, n, crc); };
  const auto status = static_cast<std::int32_t>(r.status);
  const auto steps = static_cast<std::int64_t>(r.solver_steps);
  add(&r.index, sizeof r.index);
  add(&status, sizeof status);
  add(&steps, sizeof steps);
  const std::uint64_t message_length = std::strlen(r.message.c_str());
  add(&message_length, sizeof message_length);
  add(r.message.data(), message_length);
  const std::uint64_t counts[2] = {r.observables.size(), r.series_times.size()};
  add(counts, sizeof counts);
  add(r.observables.data(), r.observables.size() * sizeof(double));
  add(r.series_times.data(), r.series_times.size() * sizeof(double));
  if (recorded.row_width == 0 || r.series.size() != r.series_times.size() * recorded.row_width) {
    return crc;
  }
  for (const auto& columns : recorded.columns) {
    for (std::size_t k = 0; k < r.series_times.size(); ++k) {
      add(r.series.data() + k * recorded.row_width + columns.offset,
          columns.spec.width * sizeof(double));
    }
  }
  return crc;
}

/// The path a writer writes to until commit(). Removes the file when the writer goes away
/// uncommitted, also when its constructor fails half-way: declared before the HDF5 handles,
/// it is destroyed after they have closed the file.
class PartialFile {
 public:
  explicit PartialFile(std::string path) : path_(std::move(path)) {}
  ~PartialFile() {
    if (created_ && !renamed_) std::remove(path_.c_str());
  }
  /// Makes room for the file: refuses a symbolic link (or anything but a regular file) at
  /// the path, removes a regular file a killed run left. HDF5 then creates it exclusively
  /// (O_EXCL), which never follows a link put there in between.
  void prepare(const Hdf5Calls& h5) {
    struct stat info {};
    if (::lstat(path_.c_str(), &info) == 0) {
      if (!S_ISREG(info.st_mode)) {
        h5.reject(S_ISLNK(info.st_mode) ? "is a symbolic link, which oddsweep never writes through"
                                        : "is not a regular file",
                  "remove it, or choose another output with -o");
      }
      if (::unlink(path_.c_str()) != 0) h5.fail_errno("remove the partial file of a killed run");
    }
    created_ = true;
  }
  PartialFile(const PartialFile&) = delete;
  PartialFile& operator=(const PartialFile&) = delete;

  const std::string& path() const { return path_; }
  /// The file is now at its final path: nothing is left to remove.
  void renamed() { renamed_ = true; }

 private:
  std::string path_;
  bool created_ = false;
  bool renamed_ = false;
};

}  // namespace

// ---- the writer --------------------------------------------------------------------------

struct ResultWriter::Impl {
  Impl(const std::string& path, const Study& study, const ModelInfo& model, const Plan& plan);

  void write(std::span<const JobResult> results);
  /// Throws StoreError when a result does not fit the plan or the record spec.
  void check(const JobResult& result) const;
  bool recorded(std::uint64_t job) const;
  /// Writes results[run[0..n)], whose indices are consecutive, as one hyperslab per dataset.
  void write_run(std::span<const JobResult> results, std::span<const std::size_t> run);
  void write_series(const JobResult& result);
  void write_threshold(const ThresholdResult& threshold);
  void write_calibration(const CalibrationResult& calibration);
  void write_provenance(const RunProvenance& provenance);
  void commit();
  /// Closes every object and the file; the close status of the file.
  herr_t close_all();
  void check_open(const char* what) const;
  /// check_open, and rejects a second write of the top-level group `name` (a bug in the
  /// caller: /threshold and /calibration are written once).
  void check_first_write(const std::string& name) const;

  std::string path;
  PartialFile partial;
  Hdf5Calls h5;
  Descriptions descriptions;
  std::vector<hsize_t> shape;  ///< of every per-job dataset
  std::uint64_t job_count = 0;
  std::size_t observable_count = 0;
  std::vector<SeriesColumns> recorded_series;
  std::size_t series_row_width = 0;           ///< all series of the model, concatenated
  std::vector<std::uint64_t> recorded_jobs;   ///< sorted
  RecordedSeries series_layout;

  // Declared after `partial` and the file: destroyed (closed) before them.
  File file;
  Datatype string_type;
  std::vector<Dataset> observables;  ///< study order
  Dataset status, message, solver_steps, row_checksums;
  Group series_group;
  bool committed = false;
};

ResultWriter::Impl::Impl(const std::string& out, const Study& study, const ModelInfo& model,
                         const Plan& plan)
    : path(out),
      partial(out + ".partial"),
      h5(partial.path(),
         "check that the directory exists and is writable and that the disk has room"),
      descriptions(model_descriptions(model)),
      job_count(plan.job_count()),
      observable_count(study.observables.size()) {
  for (std::size_t n : plan.shape()) shape.push_back(n);
  if (element_count(shape) != job_count) {
    h5.reject("the plan's shape does not hold its " + std::to_string(job_count) + " jobs",
              "this is a bug in the plan");
  }
  PropertyList access{h5.id(H5Pcreate(H5P_FILE_ACCESS), "create a file access list")};
  // Closing the file fails while an object is still open instead of silently keeping it
  // open: commit() must never rename a file HDF5 has not finished.
  h5.ok(H5Pset_fclose_degree(access.get(), H5F_CLOSE_SEMI), "set the file close degree");
  partial.prepare(h5);
  file = File{h5.id(H5Fcreate(partial.path().c_str(), H5F_ACC_EXCL, H5P_DEFAULT, access.get()),
                    "create the file")};
  string_type = utf8_string_type(h5);
  const hid_t root = file.get();
  write_study_attributes(h5, root, study, model, plan);

  // Coordinates: the dimension scales every per-job dataset is attached to.
  std::vector<Dataset> scales;
  std::string coordinates;  // zip sweeps: the axes along `job`
  if (plan.combine() == Combine::product && !plan.axes().empty()) {
    for (const auto& axis : plan.axes()) {
      scales.push_back(create_scale(h5, root, axis.name, axis.values, false));
      const auto [units, long_name] = symbol_description(descriptions, axis.name);
      describe(h5, scales.back().get(), units, long_name);
    }
  } else {
    scales.push_back(create_index_scale(h5, root, "job", job_count));
    describe(h5, scales.back().get(), "1", "job index");
    for (const auto& axis : plan.axes()) {
      const std::array<hsize_t, 1> dims{axis.values.size()};
      Dataset values = create_dataset(h5, root, axis.name, H5T_IEEE_F64LE, dims, true);
      write_all(h5, values, H5T_NATIVE_DOUBLE, axis.values.data(), axis.name);
      const auto [units, long_name] = symbol_description(descriptions, axis.name);
      describe(h5, values.get(), units, long_name);
      attach(h5, values, scales.front(), 0, axis.name);
    }
    coordinates = axis_names(plan.axes());
  }
  const auto create_per_job = [&](const std::string& name, hid_t type, Fill fill,
                                  const std::string& units, const std::string& long_name) {
    Dataset dataset = create_dataset(h5, root, name, type, shape, true, fill);
    describe(h5, dataset.get(), units, long_name);
    if (!coordinates.empty()) attribute_text(h5, dataset.get(), "coordinates", coordinates);
    for (std::size_t d = 0; d < scales.size(); ++d) {
      attach(h5, dataset, scales[d], static_cast<unsigned>(d), name);
    }
    return dataset;
  };

  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (const auto& name : study.observables) {
    const int index = model.observable_index(name);
    if (index < 0) {
      h5.reject("model '" + model.name + "' has no observable '" + name + "'",
                "see `oddsweep models`");
    }
    const QuantitySpec& spec = model.observables[static_cast<std::size_t>(index)];
    observables.push_back(
        create_per_job(name, H5T_IEEE_F64LE, {H5T_NATIVE_DOUBLE, &nan}, spec.unit, spec.doc));
    // netCDF readers learn the fill value from this attribute (xarray masks it).
    attribute_number(h5, observables.back().get(), "_FillValue", nan);
  }

  // Status codes are flags, not measurements: no _FillValue attribute, so that xarray keeps
  // them as integers (not_run is a flag value of its own).
  const std::int32_t not_run = static_cast<std::int32_t>(JobStatus::not_run);
  status = create_per_job("status", H5T_STD_I32LE, {H5T_NATIVE_INT32, &not_run}, "1",
                          "job status");
  std::vector<std::int32_t> flag_values;
  std::vector<std::string> flag_meanings;
  for (const auto& [code, name] : status_table()) {
    flag_values.push_back(code);
    flag_meanings.push_back(name);
  }
  attribute_array<std::int32_t>(h5, status.get(), "flag_values", flag_values);
  attribute_text(h5, status.get(), "flag_meanings", join(flag_meanings));
  message = create_per_job("message", string_type.get(), {}, "1",
                           "why the job failed (empty when ok)");
  const std::int64_t no_steps = 0;
  solver_steps = create_per_job("solver_steps", H5T_STD_I64LE, {H5T_NATIVE_INT64, &no_steps},
                                "1", "internal integrator steps of the job");

  const std::uint32_t no_checksum = 0;
  row_checksums = create_per_job("row_checksum", H5T_STD_U32LE, {H5T_NATIVE_UINT32, &no_checksum},
                                 "1", "CRC-32 of the job's row (checked by merge and retry)");

  series_layout = recorded_series_of(study, model);
  recorded_series = series_layout.columns;
  series_row_width = series_layout.row_width;
  if (study.record && !study.record->jobs.empty()) {
    if (recorded_series.size() != series_layout.selected) {
      h5.reject("record.series names a series model '" + model.name + "' does not have",
                "see `oddsweep models`");
    }
    recorded_jobs = study.record->jobs;
    std::sort(recorded_jobs.begin(), recorded_jobs.end());
    if (recorded_jobs.back() >= job_count) {
      h5.reject("record.jobs names job " + std::to_string(recorded_jobs.back()) +
                    " of a sweep of " + std::to_string(job_count) + " jobs",
                "record jobs 0.." + std::to_string(job_count - 1));
    }
    series_group = create_group(h5, root, "series");
    std::vector<std::int64_t> jobs(recorded_jobs.begin(), recorded_jobs.end());
    attribute_array<std::int64_t>(h5, series_group.get(), "jobs", jobs);
    std::vector<std::string> names;
    for (const auto& s : recorded_series) names.push_back(s.spec.name);
    attribute_text(h5, series_group.get(), "series", join(names));
  }
}

herr_t ResultWriter::Impl::close_all() {
  series_group.close();
  observables.clear();
  status.close();
  message.close();
  solver_steps.close();
  row_checksums.close();
  string_type.close();
  return file.close();
}

void ResultWriter::Impl::check_open(const char* what) const {
  if (committed) {
    h5.reject(std::string("cannot ") + what + " after commit()", "this is a bug in the caller");
  }
}

void ResultWriter::Impl::check_first_write(const std::string& name) const {
  check_open(("write the " + name).c_str());
  if (H5Lexists(file.get(), name.c_str(), H5P_DEFAULT) > 0) {
    h5.reject("the " + name + " is written twice", "this is a bug in the caller");
  }
}

bool ResultWriter::Impl::recorded(std::uint64_t job) const {
  return std::binary_search(recorded_jobs.begin(), recorded_jobs.end(), job);
}

void ResultWriter::Impl::check(const JobResult& r) const {
  const std::string job = "job " + std::to_string(r.index);
  if (r.index >= job_count) {
    h5.reject(job + " is outside the sweep of " + std::to_string(job_count) + " jobs",
              "this is a bug in the scheduler");
  }
  if (r.observables.size() != observable_count) {
    h5.reject(job + " has " + std::to_string(r.observables.size()) +
                  " observables, the study stores " + std::to_string(observable_count),
              "this is a bug in the scheduler");
  }
  const bool has_series = !r.series.empty() || !r.series_times.empty();
  if (has_series && !recorded(r.index)) {
    h5.reject(job + " carries a series but is not in record.jobs",
              "this is a bug in the scheduler");
  }
  if (recorded(r.index) && r.series.size() != r.series_times.size() * series_row_width) {
    h5.reject(job + " has " + std::to_string(r.series.size()) + " series values for " +
                  std::to_string(r.series_times.size()) + " samples of " +
                  std::to_string(series_row_width) + " columns",
              "this is a bug in the integrator");
  }
}

void ResultWriter::Impl::write(std::span<const JobResult> results) {
  check_open("write results");
  for (const auto& r : results) check(r);  // before writing anything: a bad batch writes none
  std::vector<std::size_t> order(results.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::sort(order.begin(), order.end(),
            [&](std::size_t a, std::size_t b) { return results[a].index < results[b].index; });
  for (std::size_t k = 1; k < order.size(); ++k) {
    if (results[order[k]].index == results[order[k - 1]].index) {
      h5.reject("job " + std::to_string(results[order[k]].index) + " appears twice in a batch",
                "this is a bug in the scheduler");
    }
  }
  for (std::size_t b = 0; b < order.size();) {
    std::size_t e = b + 1;
    while (e < order.size() && results[order[e]].index == results[order[e - 1]].index + 1) ++e;
    write_run(results, std::span<const std::size_t>(order).subspan(b, e - b));
    b = e;
  }
  for (const auto& r : results) {
    if (recorded(r.index)) write_series(r);
  }
}

void ResultWriter::Impl::write_run(std::span<const JobResult> results,
                                   std::span<const std::size_t> run) {
  const hsize_t first = results[run.front()].index;
  const hsize_t count = run.size();
  const std::string jobs = "jobs " + std::to_string(first) + ".." +
                           std::to_string(first + count - 1);
  const Dataspace file_space = select_row_major_range(h5, shape, first, count);
  const std::array<hsize_t, 1> memory_dims{count};
  const Dataspace memory_space = simple_space(h5, memory_dims);
  const auto put = [&](const Dataset& dataset, hid_t type, const void* data, const char* name) {
    h5.ok(H5Dwrite(dataset.get(), type, memory_space.get(), file_space.get(), H5P_DEFAULT, data),
          std::string("write ") + name + " of " + jobs);
  };

  std::vector<double> values(count);
  for (std::size_t k = 0; k < observable_count; ++k) {
    for (std::size_t i = 0; i < count; ++i) values[i] = results[run[i]].observables[k];
    put(observables[k], H5T_NATIVE_DOUBLE, values.data(), "an observable");
  }
  std::vector<std::int32_t> codes(count);
  std::vector<std::int64_t> steps(count);
  std::vector<std::uint32_t> checksums(count);
  // Empty messages are written as null strings: HDF5 1.10 stores "" as a global-heap object
  // (18 bytes a job, measured), a null string as nothing.
  std::vector<const char*> texts(count);
  for (std::size_t i = 0; i < count; ++i) {
    const JobResult& r = results[run[i]];
    codes[i] = static_cast<std::int32_t>(r.status);
    steps[i] = r.solver_steps;
    checksums[i] = row_checksum(r, series_layout);
    texts[i] = r.message.empty() ? nullptr : r.message.c_str();
  }
  put(status, H5T_NATIVE_INT32, codes.data(), "status");
  put(solver_steps, H5T_NATIVE_INT64, steps.data(), "solver_steps");
  put(row_checksums, H5T_NATIVE_UINT32, checksums.data(), "row_checksum");
  put(message, string_type.get(), texts.data(), "message");
}

void ResultWriter::Impl::write_series(const JobResult& r) {
  const std::string name = "job_" + std::to_string(r.index);
  const hsize_t samples = r.series_times.size();
  if (H5Lexists(series_group.get(), name.c_str(), H5P_DEFAULT) > 0) {  // a job written again
    h5.ok(H5Ldelete(series_group.get(), name.c_str(), H5P_DEFAULT), "replace series/" + name);
  }
  const Group group = create_group(h5, series_group.get(), name);
  const Dataset time =
      create_scale(h5, group.get(), "time", r.series_times, /*compress=*/true);
  describe(h5, time.get(), "s", "time");

  // The concatenated series as a samples x row_width array; each dataset takes its columns.
  const std::array<hsize_t, 2> row_dims{samples, series_row_width};
  for (const auto& columns : recorded_series) {
    const QuantitySpec& spec = columns.spec;
    std::vector<hsize_t> dims{samples};
    if (spec.width > 1) dims.push_back(spec.width);
    const Dataset dataset = create_dataset(h5, group.get(), spec.name, H5T_IEEE_F64LE, dims, true);
    describe(h5, dataset.get(), spec.unit, spec.doc);
    attach(h5, dataset, time, 0, spec.name);
    if (spec.width > 1) {
      const std::string column_name = spec.name + "_column";
      const Dataset column = create_index_scale(h5, group.get(), column_name, spec.width);
      describe(h5, column.get(), "1", "column of " + spec.name);
      attach(h5, dataset, column, 1, spec.name);
    }
    if (samples == 0) continue;
    const Dataspace memory_space = simple_space(h5, row_dims);
    const std::array<hsize_t, 2> start{0, columns.offset};
    const std::array<hsize_t, 2> count{samples, spec.width};
    h5.ok(H5Sselect_hyperslab(memory_space.get(), H5S_SELECT_SET, start.data(), nullptr,
                              count.data(), nullptr),
          "select the columns of series '" + spec.name + "'");
    h5.ok(H5Dwrite(dataset.get(), H5T_NATIVE_DOUBLE, memory_space.get(), H5S_ALL, H5P_DEFAULT,
                   r.series.data()),
          "write series/" + name + "/" + spec.name);
  }
}

void ResultWriter::Impl::write_threshold(const ThresholdResult& threshold) {
  check_first_write("threshold");
  const ThresholdSpec& spec = threshold.spec;
  std::vector<hsize_t> dims;
  for (const auto& axis : threshold.curve_axes) dims.push_back(axis.values.size());
  if (dims.empty()) dims.push_back(1);
  const hsize_t points = element_count(dims);
  if (threshold.points.size() != points) {
    h5.reject("the threshold has " + std::to_string(threshold.points.size()) +
                  " points for curve axes of " + std::to_string(points),
              "this is a bug in the threshold search");
  }
  const Group group = create_group(h5, file.get(), "threshold");
  const hid_t g = group.get();
  const bool growth_rate = spec.criterion == ThresholdCriterion::growth_rate;
  attribute_text(h5, g, "parameter", spec.parameter);
  attribute_text(h5, g, "criterion", growth_rate ? "growth_rate" : "observable");
  if (!growth_rate) {
    attribute_text(h5, g, "observable", spec.observable);
    attribute_number(h5, g, "level", spec.level);
  }
  attribute_text(h5, g, "algorithm", threshold.algorithm);
  attribute_text(h5, g, "note", threshold.note);
  const std::array<double, 2> bracket{spec.lower, spec.upper};
  attribute_array<double>(h5, g, "bracket", bracket);
  attribute_number(h5, g, "xtol", spec.xtol);
  attribute_number<std::int64_t>(h5, g, "scan_points", spec.scan_points);
  attribute_number<std::int64_t>(h5, g, "max_evaluations", spec.max_evaluations);

  std::vector<Dataset> scales;
  if (threshold.curve_axes.empty()) {
    scales.push_back(create_index_scale(h5, g, "point", 1));
    describe(h5, scales.back().get(), "1", "the single threshold point");
  } else {
    for (const auto& axis : threshold.curve_axes) {
      scales.push_back(create_scale(h5, g, axis.name, axis.values, false));
      const auto [units, long_name] = symbol_description(descriptions, axis.name);
      describe(h5, scales.back().get(), units, long_name);
    }
  }

  const std::string parameter_unit = symbol_description(descriptions, spec.parameter).first;
  const std::string criterion_unit =
      growth_rate ? "1/s" : symbol_description(descriptions, spec.observable).first;
  // One dataset over the curve of value_of(point): float64, int8 for flags, int32 for
  // counts, strings for text.
  const auto column = [&](const std::string& name, const std::string& units,
                          const std::string& long_name, auto value_of) {
    write_described(h5, g, name, string_type.get(), dims, scales, units, long_name,
                    values_of(threshold.points, value_of), true);
  };
  // Undefined values are NaN, as in the per-job datasets: p* and g(p*) of a point whose
  // crossing was not found, and the mode's frequency when the criterion is not the growth
  // rate.
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const auto mode_value = [&](double v) { return growth_rate ? v : nan; };
  using Point = ThresholdPoint;
  column("value", parameter_unit, "threshold " + spec.parameter + "*",
         [&](const Point& p) { return p.found ? p.value : nan; });
  column("criterion", criterion_unit, "criterion at the threshold (0 at an exact crossing)",
         [&](const Point& p) { return p.found ? p.criterion : nan; });
  column("found", "1", "a crossing was located", [&](const Point& p) { return flag(p.found); });
  column("bracket_lower", parameter_unit, "lower end of the final bracket",
         [](const Point& p) { return p.bracket_lower; });
  column("bracket_upper", parameter_unit, "upper end of the final bracket",
         [](const Point& p) { return p.bracket_upper; });
  column("evaluations", "1", "criterion evaluations",
         [](const Point& p) { return static_cast<std::int32_t>(p.evaluations); });
  column("hopf", "1", "the crossing mode is a complex pair (Hopf bifurcation)",
         [&](const Point& p) { return flag(p.hopf); });
  column("frequency", "rad/s", "angular frequency of the crossing mode",
         [&](const Point& p) { return mode_value(p.frequency); });
  column("period", "s", "period of the crossing mode",
         [&](const Point& p) { return mode_value(p.period); });
  column("crossing_speed", parameter_unit == "1" ? "1/s" : "(1/s)/(" + parameter_unit + ")",
         "d Re(lambda)/d" + spec.parameter + " at the threshold",
         [&](const Point& p) { return mode_value(p.crossing_speed); });
  // Hopf criticality (hopf.hpp): l1 in the model's state units, the predicted cycle radius.
  const std::string per_parameter = parameter_unit == "1" ? "1" : "1/(" + parameter_unit + ")";
  column("criticality", "1",
         "supercritical (l1 < 0), subcritical (l1 > 0), degenerate (l1 = 0 within its error); "
         "empty where not a Hopf point or not computed",
         [](const Point& p) { return criticality_name(p.criticality); });
  column("lyapunov_coefficient", "1/[state]^2",
         "first Lyapunov coefficient l1 = Re(c1)/omega of z' = (mu + i omega) z + c1 z|z|^2, "
         "x = x* + z q + conj(z q), |q| = 1",
         [&](const Point& p) { return mode_value(p.lyapunov_coefficient); });
  column("lyapunov_error", "1/[state]^2", "estimated error of lyapunov_coefficient",
         [&](const Point& p) { return mode_value(p.lyapunov_error); });
  column("radius_squared_slope", "[state]^2 " + per_parameter,
         "predicted cycle x = x* + 2 r Re(q e^{i omega t}) near p*: d r^2/d" + spec.parameter +
             " = -crossing_speed/Re(c1), so the amplitude grows as sqrt(mu/-l1)",
         [&](const Point& p) { return mode_value(p.radius_squared_slope); });
  column("nlopt_result", "1", "NLopt result code", [](const Point& p) { return p.nlopt_result; });
  column("message", "1", "why not found, or notes", [](const Point& p) { return p.message; });
  column("roundoff_limited", "1", "refinement stopped at the round-off level of the criterion",
         [&](const Point& p) { return flag(p.roundoff_limited); });
}

void ResultWriter::Impl::write_calibration(const CalibrationResult& c) {
  check_first_write("calibration");
  const CalibrationSpec& spec = c.spec;
  const Group group = create_group(h5, file.get(), "calibration");
  const hid_t g = group.get();
  attribute_text(h5, g, "algorithm", c.algorithm);
  attribute_text(h5, g, "loss",
                 spec.loss == CalibrationLoss::least_squares ? "least_squares" : "absolute");
  attribute_number(h5, g, "loss_at_fit", c.loss);
  attribute_number<std::int64_t>(h5, g, "evaluations", c.evaluations);
  attribute_text(h5, g, "nlopt_result", c.nlopt_result);
  attribute_number(h5, g, "converged", flag(c.converged));
  attribute_number(h5, g, "bound_active", flag(c.bound_active));
  attribute_number(h5, g, "roundoff_limited", flag(c.roundoff_limited));
  attribute_number(h5, g, "applied", flag(c.applied));
  attribute_text(h5, g, "message", c.message);
  attribute_number(h5, g, "xtol_rel", spec.xtol_rel);
  attribute_number(h5, g, "ftol_abs", spec.ftol_abs);
  attribute_number<std::int64_t>(h5, g, "max_evaluations", spec.max_evaluations);
  attribute_text(h5, g, "data", spec.data);
  attribute_text(h5, g, "data_sha256", spec.data_sha256);

  // Values of several symbols or observables share a dataset: its units are theirs when they
  // agree.
  const auto common_units = [](const std::vector<std::string>& units, const std::string& where) {
    const bool same = std::all_of(units.begin(), units.end(),
                                  [&](const std::string& u) { return u == units.front(); });
    return same ? units.front() : "see " + where;
  };
  // One 1-D subgroup: an index scale and the datasets along it.
  const auto indexed = [&](const std::string& name, const std::string& dimension,
                           std::size_t count, const std::string& meaning) {
    Group subgroup = create_group(h5, g, name);
    std::vector<Dataset> scale;
    scale.push_back(create_index_scale(h5, subgroup.get(), dimension, count));
    describe(h5, scale.back().get(), "1", meaning);
    return std::pair(std::move(subgroup), std::move(scale));
  };
  // Named members, not structured bindings: clang 14 (the fuzzing build) cannot capture those.
  const auto parameter_group =
      indexed("parameters", "parameter", c.parameters.size(), "index of the fitted symbol");
  const Group& parameters = parameter_group.first;
  const std::vector<Dataset>& parameter_scale = parameter_group.second;
  const std::array<hsize_t, 1> parameter_dims{c.parameters.size()};
  std::vector<std::string> parameter_units;
  for (const auto& p : c.parameters) parameter_units.push_back(p.units);
  const std::string value_units = common_units(parameter_units, "units");
  const auto along_parameter = [&](const std::string& name, const std::string& units,
                                   const std::string& long_name, auto value_of) {
    write_described(h5, parameters.get(), name, string_type.get(), parameter_dims,
                    parameter_scale, units, long_name, values_of(c.parameters, value_of), false);
  };
  using Fitted = CalibratedValue;
  along_parameter("name", "1", "fitted symbol", [](const Fitted& p) { return p.name; });
  along_parameter("units", "1", "units of the symbol", [](const Fitted& p) { return p.units; });
  along_parameter("value", value_units, "fitted value", [](const Fitted& p) { return p.value; });
  along_parameter("start", value_units, "start of the fit", [](const Fitted& p) { return p.start; });
  along_parameter("lower", value_units, "lower bound of the fit",
                  [](const Fitted& p) { return p.lower; });
  along_parameter("upper", value_units, "upper bound of the fit",
                  [](const Fitted& p) { return p.upper; });
  along_parameter("at_bound", "1", "-1 on the lower bound, +1 on the upper, 0 inside",
                  [&](const Fitted& p) { return static_cast<std::int8_t>(p.at_bound); });

  const auto target_group = indexed("targets", "target", c.targets.size(), "index of the target");
  const Group& targets = target_group.first;
  const std::vector<Dataset>& target_scale = target_group.second;
  const std::array<hsize_t, 1> target_dims{c.targets.size()};
  std::vector<std::string> observable_units;
  for (const auto& t : c.targets) {
    observable_units.push_back(symbol_description(descriptions, t.target.observable).first);
  }
  const std::string target_units = common_units(observable_units, "each observable's units");
  const auto along_target = [&](hid_t parent, const std::string& name, const std::string& units,
                                const std::string& long_name, auto value_of) {
    std::vector<std::size_t> target_indices(c.targets.size());  // not views::iota: clang 14
    std::iota(target_indices.begin(), target_indices.end(), std::size_t{0});
    write_described(h5, parent, name, string_type.get(), target_dims, target_scale, units,
                    long_name, values_of(target_indices, value_of), false);
  };
  const auto& t = c.targets;
  const hid_t tg = targets.get();
  along_target(tg, "observable", "1", "observable matched",
               [&](std::size_t k) { return t[k].target.observable; });
  along_target(tg, "source", "1", "where the target is given (file:line[:column])",
               [&](std::size_t k) { return t[k].target.source; });
  along_target(tg, "value", target_units, "value wanted",
               [&](std::size_t k) { return t[k].target.value; });
  along_target(tg, "sigma", target_units, "scale of the residual",
               [&](std::size_t k) { return t[k].target.sigma; });
  along_target(tg, "fitted", target_units, "observable at the fit",
               [&](std::size_t k) { return t[k].value; });
  along_target(tg, "residual", "1", "(fitted - target) / sigma",
               [&](std::size_t k) { return t[k].residual; });
  const Group conditions = create_group(h5, tg, "conditions");
  for (std::size_t s = 0; s < c.condition_names.size(); ++s) {
    const std::string& symbol = c.condition_names[s];
    const auto [units, long_name] = symbol_description(descriptions, symbol);
    along_target(conditions.get(), symbol, units, "value in each target's run: " + long_name,
                 [&](std::size_t k) { return c.conditions[k][s]; });
  }

  auto [history, history_scales] = indexed("history", "evaluation", c.history_loss.size(),
                                           "index of the loss evaluation, in order");
  const std::array<hsize_t, 1> evaluations{c.history_loss.size()};
  write_described(h5, history.get(), "loss", string_type.get(), evaluations, history_scales,
                  "1", "loss", c.history_loss, false);
  history_scales.push_back(Dataset{h5.id(H5Dopen2(g, "parameters/parameter", H5P_DEFAULT),
                                         "open calibration/parameters/parameter")});
  const std::array<hsize_t, 2> trials{c.history_loss.size(), c.parameters.size()};
  std::vector<double> values;
  for (const auto& row : c.history_values) values.insert(values.end(), row.begin(), row.end());
  write_described(h5, history.get(), "values", string_type.get(), trials, history_scales,
                  value_units, "trial values of the fitted symbols", values, false);
}

void ResultWriter::Impl::write_provenance(const RunProvenance& provenance) {
  check_open("write the provenance");
  Group group;
  if (H5Lexists(file.get(), "provenance", H5P_DEFAULT) > 0) {
    group = Group{h5.id(H5Gopen2(file.get(), "provenance", H5P_DEFAULT), "open /provenance")};
  } else {
    group = create_group(h5, file.get(), "provenance");
  }
  const hid_t g = group.get();
  for (const char* name :
       {"host", "user", "started", "finished", "threads", "ranks", "command_line", "history",
        "study_text_sha256"}) {
    if (H5Aexists(g, name) > 0) h5.ok(H5Adelete(g, name), std::string("replace ") + name);
  }
  attribute_text(h5, g, "host", provenance.host);
  attribute_text(h5, g, "user", provenance.user);
  attribute_text(h5, g, "started", provenance.started);
  attribute_text(h5, g, "finished", provenance.finished);
  attribute_number<std::int64_t>(h5, g, "threads", provenance.threads);
  attribute_number<std::int64_t>(h5, g, "ranks", provenance.ranks);
  attribute_text(h5, g, "command_line", provenance.command_line);
  attribute_text(h5, g, "history", provenance.history);
  attribute_text(h5, g, "study_text_sha256", provenance.study_text_sha256);
}

namespace {

/// Flushes a file or directory to the disk.
void fsync_path(const Hdf5Calls& h5, const std::string& path, int flags,
                const std::string& what) {
  const int fd = ::open(path.c_str(), flags);
  if (fd < 0) h5.fail_errno("open " + what + " to sync it");
  const int synced = ::fsync(fd);
  ::close(fd);
  if (synced != 0) h5.fail_errno("sync " + what);
}

}  // namespace

void ResultWriter::Impl::commit() {
  check_open("commit");
  h5.ok(H5Fflush(file.get(), H5F_SCOPE_GLOBAL), "flush the file");
  h5.ok(close_all(), "close the file");
  fsync_path(h5, partial.path(), O_RDONLY, "the file");
  if (std::rename(partial.path().c_str(), path.c_str()) != 0) {
    h5.fail_errno("rename it to " + path);
  }
  partial.renamed();
  committed = true;
  std::string directory = std::filesystem::path(path).parent_path().string();
  if (directory.empty()) directory = ".";
  fsync_path(h5, directory, O_RDONLY | O_DIRECTORY, "the directory " + directory);
}

ResultWriter::ResultWriter(const std::string& path, const Study& study, const ModelInfo& model,
                           const Plan& plan) {
  QuietHdf5 quiet;
  impl_ = std::make_unique<Impl>(path, study, model, plan);
}

ResultWriter::~ResultWriter() {
  QuietHdf5 quiet;  // an uncommitted writer closes its objects and removes its partial file
  impl_.reset();
}

void ResultWriter::write(std::span<const JobResult> results) {
  QuietHdf5 quiet;
  impl_->write(results);
}

void ResultWriter::write_threshold(const ThresholdResult& threshold) {
  QuietHdf5 quiet;
  impl_->write_threshold(threshold);
}

void ResultWriter::write_calibration(const CalibrationResult& calibration) {
  QuietHdf5 quiet;
  impl_->write_calibration(calibration);
}

void ResultWriter::write_provenance(const RunProvenance& provenance) {
  QuietHdf5 quiet;
  impl_->write_provenance(provenance);
}

void ResultWriter::commit() {
  QuietHdf5 quiet;
  impl_->commit();
}

void ResultWriter::write_shard(std::uint32_t index, std::uint32_t count) {
  QuietHdf5 quiet;
  impl_->check_open("mark a shard");
  attribute_number<std::int64_t>(impl_->h5, impl_->file.get(), "shard_index", index);
  attribute_number<std::int64_t>(impl_->h5, impl_->file.get(), "shard_count", count);
}

// ---- reading -----------------------------------------------------------------------------

namespace {

bool has_attribute(hid_t object, const std::string& name) {
  return H5Aexists(object, name.c_str()) > 0;
}

std::string read_text_attribute(const Hdf5Calls& h5, hid_t object, const std::string& name) {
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

std::vector<std::string> split_words(const std::string& text) {
  std::vector<std::string> words;
  std::istringstream in(text);
  for (std::string w; in >> w;) words.push_back(w);
  return words;
}

/// A dataset of a results file opened for reading in blocks of kChunkElements jobs, with a
/// chunk cache of two of its own chunks (a block may straddle a chunk boundary): each chunk
/// is decompressed once, whatever chunk size the file was written with, and no more than two
/// stay in memory (HDF5's default cache, 1 MiB a dataset, would fill with finished chunks).
struct BlockReader {
  BlockReader(const Hdf5Calls& calls, hid_t parent, const std::string& name)
      : h5(calls), what("read dataset '" + name + "'") {
    PropertyList access{h5.id(H5Pcreate(H5P_DATASET_ACCESS), what)};
    {
      const Dataset probe{h5.id(H5Dopen2(parent, name.c_str(), H5P_DEFAULT), what)};
      const PropertyList create{h5.id(H5Dget_create_plist(probe.get()), what)};
      if (H5Pget_layout(create.get()) == H5D_CHUNKED) {
        const int chunk_rank = H5Pget_chunk(create.get(), 0, nullptr);
        if (chunk_rank < 0) h5.fail(what);
        std::vector<hsize_t> chunk(static_cast<std::size_t>(chunk_rank));
        h5.ok(H5Pget_chunk(create.get(), chunk_rank, chunk.data()), what);
        const Datatype file_type{h5.id(H5Dget_type(probe.get()), what)};
        h5.ok(H5Pset_chunk_cache(access.get(), 521, 2 * chunk_bytes(file_type.get(), chunk), 1.0),
              what);
      }
    }
    dataset = Dataset{h5.id(H5Dopen2(parent, name.c_str(), access.get()), what)};
    const Dataspace space{h5.id(H5Dget_space(dataset.get()), what)};
    const int rank = H5Sget_simple_extent_ndims(space.get());
    if (rank < 0) h5.fail(what);
    dims.resize(static_cast<std::size_t>(rank));
    h5.ok(H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr), what);
  }

  hsize_t size() const { return element_count(dims); }
  /// Reads the row-major elements [first, first + n) into `out`, converted to `type`.
  void read(hid_t type, hsize_t first, hsize_t n, void* out) const {
    const Dataspace file_space = select_row_major_range(h5, dims, first, n);
    const std::array<hsize_t, 1> memory_dims{n};
    const Dataspace memory_space = simple_space(h5, memory_dims);
    h5.ok(H5Dread(dataset.get(), type, memory_space.get(), file_space.get(), H5P_DEFAULT, out),
          what);
  }

  const Hdf5Calls& h5;
  std::string what;
  Dataset dataset;
  std::vector<hsize_t> dims;
};

/// Calls visit(block) for consecutive row-major blocks of a dataset of any shape, converted
/// to T, so that summaries of 10^6-job files read at most one chunk's worth at a time.
template <typename T, typename Visit>
void for_each_block(const Hdf5Calls& h5, hid_t parent, const std::string& name, hid_t type,
                    Visit visit) {
  const BlockReader reader(h5, parent, name);
  const hsize_t total = reader.size();
  std::vector<T> block;
  for (hsize_t first = 0; first < total; first += kChunkElements) {
    const hsize_t n = std::min(kChunkElements, total - first);
    block.resize(n);
    reader.read(type, first, n, block.data());
    visit(std::span<const T>(block));
  }
}

struct Range {
  std::uint64_t count = 0;
  std::uint64_t finite = 0;
  double min = std::numeric_limits<double>::infinity();
  double max = -std::numeric_limits<double>::infinity();
};

Range value_range(const Hdf5Calls& h5, hid_t parent, const std::string& name) {
  Range range;
  for_each_block<double>(h5, parent, name, H5T_NATIVE_DOUBLE, [&](std::span<const double> b) {
    range.count += b.size();
    for (double v : b) {
      if (!std::isfinite(v)) continue;
      ++range.finite;
      range.min = std::min(range.min, v);
      range.max = std::max(range.max, v);
    }
  });
  return range;
}

/// Six significant digits, for the summaries of `oddsweep info`.
std::string summary_number(double v) {
  if (v == 0) v = 0;  // -0 (a sign flip of zero) reads as a different number
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.6g", v);
  return buffer;
}

std::string dataset_units(const Hdf5Calls& h5, hid_t parent, const std::string& name) {
  const Dataset dataset{
      h5.id(H5Dopen2(parent, name.c_str(), H5P_DEFAULT), "open dataset '" + name + "'")};
  return has_attribute(dataset.get(), "units") ? read_text_attribute(h5, dataset.get(), "units")
                                               : "";
}

/// "calibration: Sigma = 0.3369 (NLOPT_XTOL_REACHED, 18 evaluations; applied)".
void summarize_calibration(const Hdf5Calls& h5, hid_t file, std::ostream& out) {
  const Group group{h5.id(H5Gopen2(file, "calibration", H5P_DEFAULT), "open /calibration")};
  const Group parameters{h5.id(H5Gopen2(group.get(), "parameters", H5P_DEFAULT),
                               "open /calibration/parameters")};
  std::vector<std::string> names;
  for_each_block<char*>(h5, parameters.get(), "name", utf8_string_type(h5).get(),
                        [&](std::span<char* const> b) {
                          for (char* s : b) {
                            names.emplace_back(s ? s : "");
                            H5free_memory(s);
                          }
                        });
  std::vector<double> values;
  for_each_block<double>(h5, parameters.get(), "value", H5T_NATIVE_DOUBLE,
                         [&](std::span<const double> b) {
                           values.insert(values.end(), b.begin(), b.end());
                         });
  out << "calibration:";
  for (std::size_t k = 0; k < names.size() && k < values.size(); ++k) {
    out << (k ? ", " : " ") << names[k] << " = " << summary_number(values[k]);
  }
  const hid_t g = group.get();
  const std::string message = read_text_attribute(h5, g, "message");
  out << " (" << read_text_attribute(h5, g, "nlopt_result") << ", "
      << read_number_attribute<std::int64_t>(h5, g, "evaluations") << " evaluations; "
      << (read_number_attribute<std::int8_t>(h5, g, "applied") ? "applied" : "not applied")
      << ")" << (message.empty() ? "" : "\n             " + message) << "\n";
}

void summarize_threshold(const Hdf5Calls& h5, hid_t file, std::ostream& out) {
  const Group group{h5.id(H5Gopen2(file, "threshold", H5P_DEFAULT), "open /threshold")};
  const hid_t g = group.get();
  const std::string parameter = read_text_attribute(h5, g, "parameter");
  const std::string units = dataset_units(h5, g, "value");
  const Range value = value_range(h5, g, "value");
  out << "threshold:   " << parameter << " by " << read_text_attribute(h5, g, "criterion")
      << " (" << read_text_attribute(h5, g, "algorithm") << "): ";
  if (value.count == 1) {
    if (value.finite == 1) {
      out << parameter << "* = " << summary_number(value.min) << " " << units << "\n";
    } else {
      std::string message;
      for_each_block<char*>(h5, g, "message", utf8_string_type(h5).get(),
                            [&](std::span<char* const> b) {
                              message = b[0] ? b[0] : "";
                              for (char* s : b) H5free_memory(s);
                            });
      out << "not found: " << message << "\n";
    }
  } else {
    out << value.finite << " of " << value.count << " points found";
    if (value.finite > 0) {
      out << ", " << parameter << "* in [" << summary_number(value.min) << ", "
          << summary_number(value.max) << "] " << units;
    }
    out << "\n";
  }
  std::uint64_t hopf_points = 0;
  for_each_block<std::int8_t>(h5, g, "hopf", H5T_NATIVE_INT8, [&](std::span<const std::int8_t> b) {
    hopf_points += static_cast<std::uint64_t>(std::count(b.begin(), b.end(), 1));
  });
  const Range frequency = value_range(h5, g, "frequency");
  if (hopf_points > 0 && frequency.finite > 0) {
    const std::string low = summary_number(frequency.min), high = summary_number(frequency.max);
    out << "             Hopf bifurcation at " << hopf_points << " point(s), frequency " << low
        << (high == low ? "" : ".." + high) << " rad/s\n";
  }
  const std::string note = read_text_attribute(h5, g, "note");
  if (!note.empty()) out << "             note: " << note << "\n";
}

}  // namespace

std::string summarize_results(const std::string& path) {
  QuietHdf5 quiet;
  const Hdf5Calls h5(path, "is the file complete, and written by `oddsweep run`?");
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) {
    h5.reject("no such file", "check the path; `oddsweep run STUDY -o FILE` writes one");
  }
  if (!std::filesystem::is_regular_file(path, ec)) {
    h5.reject("not a regular file", "give the .h5 file written by `oddsweep run`");
  }
  if (H5Fis_hdf5(path.c_str()) <= 0) {
    H5Eclear2(H5E_DEFAULT);
    h5.reject("not an HDF5 file", "give the .h5 file written by `oddsweep run`");
  }
  const File file{h5.id(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), "open the file")};
  const hid_t root = file.get();
  for (const char* required : {"study_sha256", "engine_version", "observables", "axes"}) {
    if (!has_attribute(root, required)) {
      h5.reject(std::string("an HDF5 file but not an oddsweep results file (no root attribute '") +
                    required + "')",
                "give the .h5 file written by `oddsweep run`");
    }
  }
  const auto text = [&](const std::string& name) { return read_text_attribute(h5, root, name); };

  std::ostringstream out;
  out << "results:     " << path << "\n"
      << "study:       " << text("study") << " (sha256 " << text("study_sha256") << ")\n"
      << "model:       " << text("model") << "\n";
  if (const std::string d = text("description"); !d.empty()) out << "description: " << d << "\n";
  out << "engine:      oddsweep " << text("engine_version") << " (" << text("git_commit")
      << "), HDF5 " << text("hdf5_version") << ", SUNDIALS " << text("sundials_version") << "\n"
      << "integrator:  " << text("method") << " (" << text("linear_solver") << "), rtol "
      << summary_number(read_number_attribute<double>(h5, root, "rtol")) << ", atol "
      << summary_number(read_number_attribute<double>(h5, root, "atol")) << ", t_end "
      << summary_number(read_number_attribute<double>(h5, root, "t_end")) << " s\n";

  const std::vector<std::string> axes = split_words(text("axes"));
  std::uint64_t jobs = 0;
  std::map<std::int32_t, std::uint64_t> status_counts;
  for_each_block<std::int32_t>(h5, root, "status", H5T_NATIVE_INT32,
                               [&](std::span<const std::int32_t> b) {
                                 jobs += b.size();
                                 for (std::int32_t code : b) ++status_counts[code];
                               });
  out << "jobs:        " << jobs << " (" << text("combine") << " of " << axes.size()
      << " axes)\n";
  if (!axes.empty()) out << "axes:\n";
  for (const auto& axis : axes) {
    const Range range = value_range(h5, root, axis);
    out << "  " << axis << ": " << range.count << " values in [" << summary_number(range.min)
        << ", " << summary_number(range.max) << "] " << dataset_units(h5, root, axis) << "\n";
  }
  out << "observables:\n";
  for (const auto& name : split_words(text("observables"))) {
    const Range range = value_range(h5, root, name);
    out << "  " << name << " [" << dataset_units(h5, root, name) << "]: " << range.finite
        << " finite";
    if (range.finite > 0) {
      out << ", in [" << summary_number(range.min) << ", " << summary_number(range.max) << "]";
    }
    out << "\n";
  }
  std::vector<std::string> counts;  // in code order; codes the table does not know last
  for (const auto& [code, name] : status_table()) {
    const auto found = status_counts.find(code);
    if (found == status_counts.end()) continue;
    counts.push_back(name + " " + std::to_string(found->second));
    status_counts.erase(found);
  }
  for (const auto& [code, n] : status_counts) {
    counts.push_back("code " + std::to_string(code) + " " + std::to_string(n));
  }
  out << "status:";
  for (std::size_t k = 0; k < counts.size(); ++k) out << (k ? ", " : " ") << counts[k];
  out << "\n";

  if (H5Lexists(root, "threshold", H5P_DEFAULT) > 0) summarize_threshold(h5, root, out);
  if (H5Lexists(root, "calibration", H5P_DEFAULT) > 0) summarize_calibration(h5, root, out);
  if (H5Lexists(root, "series", H5P_DEFAULT) > 0) {
    const Group series{h5.id(H5Gopen2(root, "series", H5P_DEFAULT), "open /series")};
    const Attribute jobs_attribute{
        h5.id(H5Aopen(series.get(), "jobs", H5P_DEFAULT), "read attribute 'jobs'")};
    const Dataspace jobs_space{
        h5.id(H5Aget_space(jobs_attribute.get()), "read attribute 'jobs'")};
    out << "series:      " << read_text_attribute(h5, series.get(), "series") << " of "
        << H5Sget_simple_extent_npoints(jobs_space.get()) << " recorded job(s)\n";
  }
  if (H5Lexists(root, "provenance", H5P_DEFAULT) > 0) {
    const Group group{h5.id(H5Gopen2(root, "provenance", H5P_DEFAULT), "open /provenance")};
    const hid_t g = group.get();
    const auto p = [&](const char* name) {
      return has_attribute(g, name) ? read_text_attribute(h5, g, name) : std::string("?");
    };
    const std::int64_t threads =
        has_attribute(g, "threads") ? read_number_attribute<std::int64_t>(h5, g, "threads") : 0;
    const std::string user = p("user");
    out << "provenance:  " << (user.empty() ? "" : user + "@") << p("host") << ", "
        << p("started") << " to "
        << p("finished") << ", " << threads << " threads\n"
        << "command:     " << p("command_line") << "\n";
  }
  return out.str();
}

std::string hdf5_version() {
  unsigned major = 0, minor = 0, release = 0;
  H5get_libversion(&major, &minor, &release);
  return std::to_string(major) + "." + std::to_string(minor) + "." + std::to_string(release);
}

// ---- reading rows back (merge, retry) -----------------------------------------------------

namespace {

/// An open results file whose root is checked to be oddsweep's.
struct OpenedResults {
  Hdf5Calls h5;
  File file;
  OpenedResults(const std::string& path)
      : h5(path, "is the file complete, and written by `oddsweep run`?") {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path, ec)) {
      h5.reject("no such file", "check the path; `oddsweep run STUDY -o FILE` writes one");
    }
    if (H5Fis_hdf5(path.c_str()) <= 0) {
      H5Eclear2(H5E_DEFAULT);
      h5.reject("not an HDF5 file", "give the .h5 file written by `oddsweep run`");
    }
    file = File{h5.id(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), "open the file")};
    for (const char* required : {"study_sha256", "study_text", "job_count"}) {
      if (!has_attribute(file.get(), required)) {
        h5.reject(std::string("not an oddsweep results file (no root attribute '") + required +
                      "')",
                  "give the .h5 file written by `oddsweep run`");
      }
    }
  }
};

/// A recorded job's series, in the model's concatenated row layout; every dataset's shape
/// is checked against the series it holds before a value is read (a `time` longer than its
/// series read past the end of a buffer).
void read_series(const Hdf5Calls& h5, hid_t root, const ModelInfo& model, JobResult& row) {
  const std::string group_name = "series/job_" + std::to_string(row.index);
  if (H5Lexists(root, "series", H5P_DEFAULT) <= 0 ||
      H5Lexists(root, group_name.c_str(), H5P_DEFAULT) <= 0) {
    return;
  }
  const Group group{h5.id(H5Gopen2(root, group_name.c_str(), H5P_DEFAULT), "open " + group_name)};
  // Reads a dataset of exactly `want` dimensions (0: any length, the sample count).
  const auto read_all = [&](const std::string& name, std::vector<hsize_t> want,
                            std::vector<double>& values) {
    const Dataset dataset{h5.id(H5Dopen2(group.get(), name.c_str(), H5P_DEFAULT), "open " + name)};
    const Dataspace space{h5.id(H5Dget_space(dataset.get()), "read " + name)};
    const int rank = H5Sget_simple_extent_ndims(space.get());
    std::vector<hsize_t> dims(rank > 0 ? static_cast<std::size_t>(rank) : 0);
    if (rank < 0 || H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr) < 0 ||
        dims.size() != want.size() ||
        !std::equal(dims.begin(), dims.end(), want.begin(),
                    [](hsize_t got, hsize_t w) { return w == 0 || got == w; })) {
      h5.reject(group_name + "/" + name + " does not have the shape of its series",
                "the file is damaged: run the study (or the shard) again");
    }
    values.resize(static_cast<std::size_t>(element_count(dims)));
    if (values.empty()) return;
    h5.ok(H5Dread(dataset.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()),
          "read " + group_name + "/" + name);
  };
  read_all("time", {0}, row.series_times);
  std::size_t width = 0;
  for (const auto& spec : model.series) width += spec.width;
  const std::size_t samples = row.series_times.size();
  row.series.assign(samples * width, std::numeric_limits<double>::quiet_NaN());
  std::vector<double> values;
  std::size_t offset = 0;
  for (const auto& spec : model.series) {
    if (H5Lexists(group.get(), spec.name.c_str(), H5P_DEFAULT) > 0) {
      std::vector<hsize_t> shape{samples};
      if (spec.width > 1) shape.push_back(spec.width);
      read_all(spec.name, shape, values);  // samples x width, row-major
      for (std::size_t k = 0; k < samples; ++k) {
        for (std::size_t c = 0; c < spec.width; ++c) {
          row.series[k * width + offset + c] = values[k * spec.width + c];
        }
      }
    }
    offset += spec.width;
  }
}

[[noreturn]] void damaged(const Hdf5Calls& h5, const std::string& what) {
  h5.reject(what, "the file is damaged: run the study (or the shard) again");
}

}  // namespace

ResultsHeader read_results_header(const std::string& path) {
  QuietHdf5 quiet;
  const OpenedResults results(path);
  const hid_t root = results.file.get();
  ResultsHeader header;
  header.study = read_text_attribute(results.h5, root, "study");
  header.study_sha256 = read_text_attribute(results.h5, root, "study_sha256");
  header.study_text = read_text_attribute(results.h5, root, "study_text");
  const auto job_count = read_number_attribute<std::int64_t>(results.h5, root, "job_count");
  if (job_count < 0) damaged(results.h5, "job_count is " + std::to_string(job_count));
  header.job_count = static_cast<std::uint64_t>(job_count);
  if (has_attribute(root, "shard_index") || has_attribute(root, "shard_count")) {
    const auto index = read_number_attribute<std::int64_t>(results.h5, root, "shard_index");
    const auto count = read_number_attribute<std::int64_t>(results.h5, root, "shard_count");
    // A shard i of n has 0 <= i < n (`run --shard` refuses anything else).
    if (count < 1 || count > std::numeric_limits<std::int32_t>::max() || index < 0 ||
        index >= count) {
      damaged(results.h5, "shard_index " + std::to_string(index) + " of shard_count " +
                              std::to_string(count) + " is not a shard (0 <= index < count)");
    }
    header.shard_index = static_cast<std::uint32_t>(index);
    header.shard_count = static_cast<std::uint32_t>(count);
  }
  if (H5Lexists(root, "provenance", H5P_DEFAULT) > 0) {
    const Group provenance{
        results.h5.id(H5Gopen2(root, "provenance", H5P_DEFAULT), "open /provenance")};
    if (has_attribute(provenance.get(), "history")) {
      header.history = read_text_attribute(results.h5, provenance.get(), "history");
    }
  }
  return header;
}

void read_results(const std::string& path, const Study& study, const ModelInfo& model,
                  const std::function<void(JobResult&&)>& on_row) {
  QuietHdf5 quiet;
  const OpenedResults results(path);
  const Hdf5Calls& h5 = results.h5;
  const hid_t root = results.file.get();
  // Nothing the file says is trusted: its job count is the study's, every per-job dataset
  // holds that many values, every status is a known code and every row its checksum.
  const auto job_count = static_cast<hsize_t>(Plan(study, model).job_count());
  if (read_number_attribute<std::int64_t>(h5, root, "job_count") !=
      static_cast<std::int64_t>(job_count)) {
    damaged(h5, "job_count differs from the " + std::to_string(job_count) + " jobs of its study");
  }
  const Datatype string_type = utf8_string_type(h5);
  std::vector<std::string> per_job = {"status", "solver_steps", "message", "row_checksum"};
  for (const auto& name : study.observables) per_job.push_back(name);
  for (const auto& name : per_job) {
    if (H5Lexists(root, name.c_str(), H5P_DEFAULT) <= 0) {
      damaged(h5, "it has no dataset '" + name + "' (or was written by an older oddsweep)");
    }
  }
  const BlockReader status_reader(h5, root, "status");
  const BlockReader steps_reader(h5, root, "solver_steps");
  const BlockReader message_reader(h5, root, "message");
  const BlockReader checksum_reader(h5, root, "row_checksum");
  std::vector<BlockReader> observable_readers;
  observable_readers.reserve(study.observables.size());
  for (const auto& name : study.observables) observable_readers.emplace_back(h5, root, name);
  const auto check_size = [&](const BlockReader& reader, const std::string& name) {
    if (reader.size() != job_count) {
      damaged(h5, "dataset '" + name + "' holds " + std::to_string(reader.size()) +
                      " values for " + std::to_string(job_count) + " jobs");
    }
  };
  check_size(status_reader, "status");
  check_size(steps_reader, "solver_steps");
  check_size(message_reader, "message");
  check_size(checksum_reader, "row_checksum");
  for (std::size_t k = 0; k < observable_readers.size(); ++k) {
    check_size(observable_readers[k], study.observables[k]);
  }
  std::set<std::int32_t> known_codes;
  for (const auto& [code, name] : status_table()) known_codes.insert(code);
  const RecordedSeries recorded = recorded_series_of(study, model);
  std::vector<std::uint32_t> checksums;
  std::vector<std::int32_t> status;
  std::vector<std::int64_t> steps;
  std::vector<char*> messages;
  std::vector<std::vector<double>> observables(study.observables.size());
  for (hsize_t first = 0; first < job_count; first += kChunkElements) {
    const hsize_t n = std::min(kChunkElements, job_count - first);
    status.resize(n);
    steps.resize(n);
    checksums.resize(n);
    messages.assign(n, nullptr);
    checksum_reader.read(H5T_NATIVE_UINT32, first, n, checksums.data());
    status_reader.read(H5T_NATIVE_INT32, first, n, status.data());
    steps_reader.read(H5T_NATIVE_INT64, first, n, steps.data());
    message_reader.read(string_type.get(), first, n, messages.data());
    for (std::size_t k = 0; k < observables.size(); ++k) {
      observables[k].resize(n);
      observable_readers[k].read(H5T_NATIVE_DOUBLE, first, n, observables[k].data());
    }
    // The block's strings are HDF5's to free, also when a row is refused.
    struct FreeStrings {
      std::vector<char*>& texts;
      ~FreeStrings() {
        for (char* m : texts) H5free_memory(m);
      }
    } free_strings{messages};
    for (hsize_t i = 0; i < n; ++i) {
      if (status[i] == static_cast<std::int32_t>(JobStatus::not_run)) continue;
      const std::string job = "job " + std::to_string(first + i);
      if (known_codes.count(status[i]) == 0) {
        damaged(h5, job + " has the status code " + std::to_string(status[i]) +
                        ", which no oddsweep writes");
      }
      JobResult row;
      row.index = first + i;
      row.status = static_cast<JobStatus>(status[i]);
      row.solver_steps = steps[i];
      if (messages[i]) row.message = messages[i];
      for (const auto& values : observables) row.observables.push_back(values[i]);
      read_series(h5, root, model, row);
      if (row_checksum(row, recorded) != checksums[i]) {
        damaged(h5, job + "'s row does not match its checksum (row_checksum)");
      }
      on_row(std::move(row));
    }
  }
}

}  // namespace oddsweep

namespace oddsweep {

void ResultWriter::copy_calibration(const std::string& source) {
  impl_->check_first_write("calibration");
  QuietHdf5 quiet;
  const OpenedResults from(source);
  if (H5Lexists(from.file.get(), "calibration", H5P_DEFAULT) <= 0) {
    from.h5.reject("has no /calibration group", "give the file of a run of a calibrated study");
  }
  // The group's dimension scales are referenced from inside it: expanding the references
  // copies them once and points the copies at the copies.
  const PropertyList options{impl_->h5.id(H5Pcreate(H5P_OBJECT_COPY), "copy options")};
  impl_->h5.ok(H5Pset_copy_object(options.get(), H5O_COPY_EXPAND_REFERENCE_FLAG), "copy options");
  impl_->h5.ok(H5Ocopy(from.file.get(), "calibration", impl_->file.get(), "calibration",
                       options.get(), H5P_DEFAULT),
               "copy /calibration from " + source);
  // HDF5 copies the references inside the dimension-scale attributes as they are (it does
  // not rewrite references held in variable-length attributes), so they point nowhere in
  // this file: drop them and attach the copied scales as the source attaches its own.
  const Hdf5Calls& h5 = impl_->h5;
  const Group source_group{h5.id(H5Gopen2(from.file.get(), "calibration", H5P_DEFAULT),
                                 "open the source's /calibration")};
  const Group copy_group{h5.id(H5Gopen2(impl_->file.get(), "calibration", H5P_DEFAULT),
                               "open /calibration")};
  std::vector<std::string> links;
  const auto collect = [](hid_t, const char* name, const H5L_info_t*, void* out) -> herr_t {
    static_cast<std::vector<std::string>*>(out)->emplace_back(name);
    return 0;
  };
  h5.ok(H5Lvisit(source_group.get(), H5_INDEX_NAME, H5_ITER_INC, collect, &links),
        "list /calibration");
  std::vector<std::string> datasets;
  for (const auto& link : links) {
    if (H5Oexists_by_name(source_group.get(), link.c_str(), H5P_DEFAULT) <= 0) continue;
    const hid_t object = H5Oopen(source_group.get(), link.c_str(), H5P_DEFAULT);
    const bool dataset = object >= 0 && H5Iget_type(object) == H5I_DATASET;
    if (object >= 0) H5Oclose(object);
    if (dataset) datasets.push_back(link);
  }
  for (const auto& name : datasets) {
    const Dataset copy{h5.id(H5Dopen2(copy_group.get(), name.c_str(), H5P_DEFAULT), "open " + name)};
    for (const char* attribute : {"DIMENSION_LIST", "REFERENCE_LIST"}) {
      if (H5Aexists(copy.get(), attribute) > 0) {
        h5.ok(H5Adelete(copy.get(), attribute), "drop the copied " + std::string(attribute));
      }
    }
  }
  // Each source scale's REFERENCE_LIST names its datasets in the order they were attached:
  // the copies are attached in that order, so the two files agree attribute for attribute.
  struct Reference {
    hobj_ref_t dataset;
    int dim;
  };
  const Datatype reference_type{h5.id(H5Tcreate(H5T_COMPOUND, sizeof(Reference)), "a type")};
  h5.ok(H5Tinsert(reference_type.get(), "dataset", HOFFSET(Reference, dataset), H5T_STD_REF_OBJ),
        "a type");
  h5.ok(H5Tinsert(reference_type.get(), "dimension", HOFFSET(Reference, dim), H5T_NATIVE_INT),
        "a type");
  for (const auto& name : datasets) {
    const Dataset scale{h5.id(H5Dopen2(source_group.get(), name.c_str(), H5P_DEFAULT),
                              "open the source's " + name)};
    if (H5DSis_scale(scale.get()) <= 0 || H5Aexists(scale.get(), "REFERENCE_LIST") <= 0) continue;
    const Attribute list{h5.id(H5Aopen(scale.get(), "REFERENCE_LIST", H5P_DEFAULT),
                               "open the references of " + name)};
    const Dataspace space{h5.id(H5Aget_space(list.get()), "read the references of " + name)};
    std::vector<Reference> references(
        static_cast<std::size_t>(H5Sget_simple_extent_npoints(space.get())));
    h5.ok(H5Aread(list.get(), reference_type.get(), references.data()),
          "read the references of " + name);
    const Dataset copied_scale{h5.id(H5Dopen2(copy_group.get(), name.c_str(), H5P_DEFAULT),
                                     "open " + name)};
    for (Reference& r : references) {
      const Dataset original{h5.id(H5Rdereference2(scale.get(), H5P_DEFAULT, H5R_OBJECT,
                                                   &r.dataset),
                                   "follow a reference of " + name)};
      char path[1024];
      if (H5Iget_name(original.get(), path, sizeof path) <= 0) h5.fail("name a dataset of " + name);
      const Dataset copy{h5.id(H5Dopen2(impl_->file.get(), path, H5P_DEFAULT),
                               std::string("open ") + path)};
      h5.ok(H5DSattach_scale(copy.get(), copied_scale.get(), static_cast<unsigned>(r.dim)),
            "attach " + name + " to " + path);
    }
  }
}

std::optional<StoredCalibration> read_stored_calibration(const std::string& path) {
  QuietHdf5 quiet;
  const OpenedResults results(path);
  const Hdf5Calls& h5 = results.h5;
  if (H5Lexists(results.file.get(), "calibration", H5P_DEFAULT) <= 0) return std::nullopt;
  const Group group{h5.id(H5Gopen2(results.file.get(), "calibration", H5P_DEFAULT),
                          "open /calibration")};
  const Group parameters{h5.id(H5Gopen2(group.get(), "parameters", H5P_DEFAULT),
                               "open /calibration/parameters")};
  StoredCalibration stored;
  for_each_block<char*>(h5, parameters.get(), "name", utf8_string_type(h5).get(),
                        [&](std::span<char* const> b) {
                          for (char* text : b) {
                            stored.names.emplace_back(text ? text : "");
                            H5free_memory(text);
                          }
                        });
  for_each_block<double>(h5, parameters.get(), "value", H5T_NATIVE_DOUBLE,
                         [&](std::span<const double> b) {
                           stored.values.insert(stored.values.end(), b.begin(), b.end());
                         });
  if (stored.names.size() != stored.values.size()) {
    h5.reject("/calibration/parameters holds " + std::to_string(stored.names.size()) +
                  " names and " + std::to_string(stored.values.size()) + " values",
              "the file is damaged");
  }
  stored.loss = read_number_attribute<double>(h5, group.get(), "loss_at_fit");
  stored.usable = read_number_attribute<std::int8_t>(h5, group.get(), "converged") != 0 &&
                  read_number_attribute<std::int8_t>(h5, group.get(), "bound_active") == 0;
  return stored;
}

}  // namespace oddsweep
