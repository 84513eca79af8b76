// Per-job datasets in HDF5: row-major job ranges as unions of hyperslabs, chunked and
// deflated datasets with fill values, dimension scales, and the block reader that reads
// them back a chunk of jobs at a time (the layout and why: writer.cpp).
#pragma once

#include "hdf5_file.hpp"

#include <hdf5.h>
#include <hdf5_hl.h>

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <iterator>
#include <numeric>
#include <optional>
#include <span>
#include <string>
#include <tuple>
#include <type_traits>
#include <utility>
#include <vector>

namespace oddsweep::h5io {

// ---- row-major ranges as hyperslabs -------------------------------------------------------

struct Box {
  std::vector<hsize_t> start, count;
};

/// Appends to `boxes` rectangles that tile the row-major range [lo, hi) of the sub-array
/// dims[d..], d = prefix.size(), at fixed leading indices `prefix`: a partial first row, the
/// whole rows, a partial last row, the partial rows tiled recursively one dimension down.
inline void tile_range(std::span<const hsize_t> dims, std::vector<hsize_t>& prefix, hsize_t lo,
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

/// The two dataspaces of one read or write of row-major elements of a dataset of shape
/// `dims`: the file's with the elements selected, and the memory's, `count` elements in a row.
struct Selection {
  Dataspace file, memory;
};

/// The elements [first, first + count). The memory space has the selection's own shape where
/// it is one rectangle (a chunk, whole rows), 1-D otherwise: HDF5 1.10 maps a file selection to
/// its chunks as a whole only when the memory space has the same shape, element by element
/// otherwise (most of a merge's time, measured).
inline Selection select_row_major_range(const Hdf5Calls& h5, std::span<const hsize_t> dims,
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
  const std::array<hsize_t, 1> row{count};
  Dataspace memory = boxes.size() == 1 ? simple_space(h5, boxes.front().count)
                                       : simple_space(h5, std::span<const hsize_t>(row));
  return {std::move(space), std::move(memory)};
}

/// The row-major elements `sorted` (increasing), in that order: one range when they are
/// consecutive, their coordinates otherwise (a shard's jobs, every n-th: one write or read of
/// a whole batch, not one a job).
inline Selection select_row_major_elements(const Hdf5Calls& h5, std::span<const hsize_t> dims,
                                           std::span<const hsize_t> sorted) {
  if (sorted.back() - sorted.front() + 1 == sorted.size()) {
    return select_row_major_range(h5, dims, sorted.front(), sorted.size());
  }
  Dataspace space = simple_space(h5, dims);
  std::vector<hsize_t> coordinates(sorted.size() * dims.size());
  for (std::size_t k = 0; k < sorted.size(); ++k) {
    hsize_t rest = sorted[k];
    for (std::size_t d = dims.size(); d-- > 0;) {
      coordinates[k * dims.size() + d] = rest % dims[d];
      rest /= dims[d];
    }
  }
  h5.ok(H5Sselect_elements(space.get(), H5S_SELECT_SET, sorted.size(), coordinates.data()),
        "select " + std::to_string(sorted.size()) + " jobs from job " +
            std::to_string(sorted.front()));
  const std::array<hsize_t, 1> row{sorted.size()};
  return {std::move(space), simple_space(h5, std::span<const hsize_t>(row))};
}

// ---- datasets ----------------------------------------------------------------------------

/// Chunk shape holding up to `limit` consecutive elements in row-major order: the trailing
/// dimensions whole while they fit, then a cut of the next one, then 1.
inline std::vector<hsize_t> job_order_chunk(std::span<const hsize_t> dims,
                                            hsize_t limit = kChunkElements) {
  std::vector<hsize_t> chunk(dims.size(), 1);
  hsize_t inner = 1;
  for (std::size_t d = dims.size(); d-- > 0;) {
    if (inner * dims[d] <= limit) {
      chunk[d] = dims[d];
      inner *= dims[d];
    } else {
      chunk[d] = std::max<hsize_t>(1, limit / inner);
      break;
    }
  }
  return chunk;
}

/// One past the last row-major element of the chunk that holds element `first` of a dataset
/// of shape `dims` chunked as job_order_chunk writes it (1 along the leading dimensions, a
/// cut of dimension d, the trailing ones whole): the slabs of one leading index are cut every
/// chunk[d] x (trailing) elements, the last cut of each slab possibly shorter. A range from
/// one chunk's start to another's end is whole chunks, and one rectangle when it is one chunk.
/// For a chunk of any other shape, first + the chunk's element count (a range, not aligned).
inline hsize_t chunk_end(std::span<const hsize_t> dims, std::span<const hsize_t> chunk,
                         hsize_t first) {
  const hsize_t total = element_count(dims);
  std::size_t d = dims.size();
  while (d > 0 && chunk[d - 1] == dims[d - 1]) --d;
  if (d == 0) return total;  // one chunk holds them all
  --d;
  const bool job_order =
      chunk[d] >= 1 && chunk[d] < dims[d] &&
      std::all_of(chunk.begin(), chunk.begin() + d, [](hsize_t c) { return c == 1; });
  if (!job_order) return std::min(total, first + element_count(chunk));
  const hsize_t inner = element_count(dims.subspan(d + 1));
  const hsize_t slab = dims[d] * inner;
  const hsize_t cut = chunk[d] * inner;
  const hsize_t in_slab = first % slab;
  return std::min(total, first - in_slab + std::min(slab, (in_slab / cut + 1) * cut));
}

/// Bytes of one chunk of `chunk` elements of `file_type` in HDF5's chunk cache: a
/// variable-length element takes 16 bytes there (length and global-heap address).
inline std::size_t chunk_bytes(hid_t file_type, std::span<const hsize_t> chunk) {
  const std::size_t element_bytes = H5Tis_variable_str(file_type) > 0 ? 16 : H5Tget_size(file_type);
  return element_count(chunk) * element_bytes;
}

struct Fill {
  hid_t type;         ///< memory type of `value`
  const void* value;  ///< nullptr: HDF5's default (0, or a null string)
};

/// A dataset, chunked along the job order (up to `chunk_elements` a chunk), shuffled and
/// deflated when `compress` (and not empty: a chunk cannot be larger than a fixed
/// dimension), contiguous otherwise.
inline Dataset create_dataset(const Hdf5Calls& h5, hid_t parent, const std::string& name,
                              hid_t file_type, std::span<const hsize_t> dims, bool compress,
                              Fill fill = {H5I_INVALID_HID, nullptr},
                              hsize_t chunk_elements = kChunkElements) {
  const std::string what = "create dataset '" + name + "'";
  const Dataspace space = simple_space(h5, dims);
  PropertyList create{h5.id(H5Pcreate(H5P_DATASET_CREATE), what)};
  h5.ok(H5Pset_obj_track_times(create.get(), false), what);
  PropertyList access{h5.id(H5Pcreate(H5P_DATASET_ACCESS), what)};
  if (compress && element_count(dims) > 0) {
    const std::vector<hsize_t> chunk = job_order_chunk(dims, chunk_elements);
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
inline void write_all(const Hdf5Calls& h5, const Dataset& dataset, hid_t memory_type,
                      const void* data, const std::string& name) {
  h5.ok(H5Dwrite(dataset.get(), memory_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data),
        "write dataset '" + name + "'");
}

inline Group create_group(const Hdf5Calls& h5, hid_t parent, const std::string& name) {
  const std::string what = "create group '" + name + "'";
  PropertyList create{h5.id(H5Pcreate(H5P_GROUP_CREATE), what)};
  h5.ok(H5Pset_obj_track_times(create.get(), false), what);
  return Group{
      h5.id(H5Gcreate2(parent, name.c_str(), H5P_DEFAULT, create.get(), H5P_DEFAULT), what)};
}

/// A 1-D float64 coordinate, made a dimension scale named `name`.
inline Dataset create_scale(const Hdf5Calls& h5, hid_t parent, const std::string& name,
                            std::span<const double> values, bool compress) {
  const std::array<hsize_t, 1> dims{values.size()};
  Dataset scale = create_dataset(h5, parent, name, H5T_IEEE_F64LE, dims, compress);
  write_all(h5, scale, H5T_NATIVE_DOUBLE, values.data(), name);
  h5.ok(H5DSset_scale(scale.get(), name.c_str()), "make '" + name + "' a dimension scale");
  return scale;
}

/// A dimension scale of names (a series' columns: S1, S2), UTF-8 strings.
inline Dataset create_name_scale(const Hdf5Calls& h5, hid_t parent, const std::string& name,
                                 const std::vector<std::string>& names) {
  const Datatype type = utf8_string_type(h5);
  const std::array<hsize_t, 1> dims{names.size()};
  Dataset scale = create_dataset(h5, parent, name, type.get(), dims, false);
  std::vector<const char*> texts;
  for (const auto& n : names) texts.push_back(n.c_str());
  write_all(h5, scale, type.get(), texts.data(), name);
  h5.ok(H5DSset_scale(scale.get(), name.c_str()), "make '" + name + "' a dimension scale");
  return scale;
}

inline void attach(const Hdf5Calls& h5, const Dataset& dataset, const Dataset& scale, unsigned axis,
                   const std::string& dataset_name) {
  h5.ok(H5DSattach_scale(dataset.get(), scale.get(), axis),
        "attach dimension " + std::to_string(axis) + " of '" + dataset_name + "' to its scale");
}

/// A dimension scale of `count` indices start, start + stride, ... (0..count-1: the `job`
/// dimension, series columns; a shard's jobs), chunked by `chunk_elements`, written in
/// chunk-sized blocks so that a 10^6-job sweep needs no 10^6-element buffer.
inline Dataset create_index_scale(const Hdf5Calls& h5, hid_t parent, const std::string& name,
                                  hsize_t count, hsize_t start = 0, hsize_t stride = 1,
                                  hsize_t chunk_elements = kChunkElements) {
  const std::array<hsize_t, 1> dims{count};
  Dataset scale = create_dataset(h5, parent, name, H5T_STD_I64LE, dims, true, {}, chunk_elements);
  std::vector<std::int64_t> block;
  for (hsize_t first = 0; first < count; first += kChunkElements) {
    const hsize_t n = std::min(kChunkElements, count - first);
    block.resize(n);
    for (hsize_t k = 0; k < n; ++k)
      block[k] = static_cast<std::int64_t>(start + (first + k) * stride);
    const Selection selection = select_row_major_range(h5, dims, first, n);
    h5.ok(H5Dwrite(scale.get(), H5T_NATIVE_INT64, selection.memory.get(), selection.file.get(),
                   H5P_DEFAULT, block.data()),
          "write dataset '" + name + "'");
  }
  h5.ok(H5DSset_scale(scale.get(), name.c_str()), "make '" + name + "' a dimension scale");
  return scale;
}

/// A dataset of `values` (row-major over `dims`), with units, long_name (a short label) and,
/// when not empty, the sentence `description`, its dimension d attached to scales[d]: float64,
/// int8 for flags, int32/int64 for counts, strings for text.
template <typename T>
void write_described(const Hdf5Calls& h5, hid_t parent, const std::string& name, hid_t string_type,
                     std::span<const hsize_t> dims, std::span<const Dataset> scales,
                     const std::string& units, const std::string& long_name,
                     const std::vector<T>& values, bool compress,
                     const std::string& description = {}) {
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
  if (!description.empty()) attribute_text(h5, dataset.get(), "description", description);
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
inline std::int8_t flag(bool b) { return static_cast<std::int8_t>(b ? 1 : 0); }

/// Refuses a virtual dataset (a virtual merge's, virtual_merge.cpp) before anything reads
/// it unless every source it maps is there and is what the merge mapped: the shard file (by
/// its name relative to the file's folder) present, of the file's study, the same run of the
/// same shard, its dataset of the mapped shape and stored as require_written_storage accepts,
/// each mapped through the dataset's job order in the same file. HDF5 itself reads a missing
/// source as fill values.
void require_virtual_sources(const Hdf5Calls& h5, hid_t dataset, const std::string& name);

/// Refuses a dataset whose storage is not what create_dataset writes, before anything reads
/// it: HDF5 1.10.8 trusts a chunk's stored size, so a chunk stored shorter than its elements
/// with no filter to expand it (a damaged file the results fuzzer found) is read past the end
/// of HDF5's own buffer. Written datasets are contiguous (unfiltered, every byte of every
/// fixed-size element stored, or nothing yet) or chunked with shuffle and deflate applied to
/// every chunk. The layout and filters are checked when constructed; the chunks of a 1-D
/// dataset as the reads reach them (before_read), those of any other at once: a merge that
/// opens a shard once per block then checks each of its chunks about once, not once a block
/// (a tenth of a merge of 256 shards, measured).
class StoredChunks {
 public:
  StoredChunks(const Hdf5Calls& calls, hid_t dataset, const std::string& name)
      : h5(calls), dataset_(dataset), name_(name) {
    const std::string what = this->what();
    const PropertyList create{h5.id(H5Dget_create_plist(dataset), what)};
    const int filters = H5Pget_nfilters(create.get());
    if (filters < 0) h5.fail(what);
    switch (H5Pget_layout(create.get())) {
      case H5D_CONTIGUOUS: {
        if (filters != 0) damaged("is contiguous but filtered");
        const Datatype type{h5.id(H5Dget_type(dataset), what)};
        if (H5Tis_variable_str(type.get()) > 0) return;  // its elements are heap references
        const Dataspace space{h5.id(H5Dget_space(dataset), what)};
        const hssize_t elements = H5Sget_simple_extent_npoints(space.get());
        if (elements < 0) h5.fail(what);
        const hsize_t stored = H5Dget_storage_size(dataset);
        const hsize_t expected = static_cast<hsize_t>(elements) * H5Tget_size(type.get());
        if (stored != 0 && stored != expected) {
          damaged("stores " + std::to_string(stored) + " bytes for " + std::to_string(expected));
        }
        return;
      }
      case H5D_CHUNKED: {
        const auto filter = [&](unsigned index) {
          unsigned flags = 0;
          std::size_t values = 0;
          unsigned config = 0;
          return H5Pget_filter2(create.get(), index, &flags, &values, nullptr, 0, nullptr, &config);
        };
        if (filters != 2 || filter(0) != H5Z_FILTER_SHUFFLE || filter(1) != H5Z_FILTER_DEFLATE) {
          damaged("is chunked without the shuffle and deflate filters it is written with");
        }
        chunk_.resize(static_cast<std::size_t>(H5Pget_chunk(create.get(), 0, nullptr)));
        if (chunk_.empty() ||
            H5Pget_chunk(create.get(), static_cast<int>(chunk_.size()), chunk_.data()) < 0) {
          h5.fail(what);
        }
        const Datatype type{h5.id(H5Dget_type(dataset), what)};
        raw_bytes_ = chunk_bytes(type.get(), chunk_);
        const Dataspace space{h5.id(H5Dget_space(dataset), what)};
        std::vector<hsize_t> dims(chunk_.size());
        if (H5Sget_simple_extent_ndims(space.get()) != static_cast<int>(chunk_.size()) ||
            H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr) < 0) {
          damaged("has chunks of another rank than its own");
        }
        grid_.resize(chunk_.size());
        chunks_ = 1;
        for (std::size_t d = 0; d < chunk_.size(); ++d) {
          if (chunk_[d] == 0) damaged("has an empty chunk");
          grid_[d] = (dims[d] + chunk_[d] - 1) / chunk_[d];
          chunks_ *= grid_[d];
        }
        if (chunk_.size() > 1) check_chunks(chunks_);
        return;
      }
      case H5D_VIRTUAL:
        require_virtual_sources(h5, dataset, name);
        return;
      default:
        damaged("has a storage layout oddsweep does not write");
    }
  }

  /// Checks the chunks the row-major elements [first, first + count) lie in, where not yet.
  void before_read(hsize_t first, hsize_t count) {
    if (chunk_.size() == 1 && count > 0) check_chunks((first + count - 1) / chunk_[0] + 1);
  }
  void check_all() { check_chunks(chunks_); }
  /// The chunk's shape; empty when not chunked.
  const std::vector<hsize_t>& chunk() const { return chunk_; }

 private:
  std::string what() const { return "check the storage of dataset '" + name_ + "'"; }
  [[noreturn]] void damaged(const std::string& why) const {
    h5.reject("dataset '" + name_ + "' " + why,
              "the file is damaged or not written by oddsweep: run the study (or the shard) "
              "again");
  }
  /// Checks the chunks checked_ .. end - 1 of the grid, in row-major order, by their
  /// coordinates: H5Dget_chunk_info by index walks the chunk index from its start at every
  /// call (quadratic: a tenth of a merge of 256 shards, measured). A chunk never written has
  /// no address.
  void check_chunks(hsize_t end) {
    const std::string what = this->what();
    std::vector<hsize_t> offset(chunk_.size());
    for (hsize_t i = checked_; i < std::min(end, chunks_); ++i) {
      hsize_t rest = i;
      for (std::size_t d = chunk_.size(); d-- > 0; rest /= grid_[d]) {
        offset[d] = rest % grid_[d] * chunk_[d];
      }
      unsigned skipped_filters = 0;
      haddr_t address = 0;
      hsize_t bytes = 0;
      h5.ok(H5Dget_chunk_info_by_coord(dataset_, offset.data(), &skipped_filters, &address, &bytes),
            what);
      if (address == HADDR_UNDEF) continue;
      const bool deflated = (skipped_filters & 0x2u) == 0;
      if (skipped_filters > 0x3u || bytes == 0 || (!deflated && bytes != raw_bytes_)) {
        damaged("has chunk " + std::to_string(i) + " stored in " + std::to_string(bytes) +
                " bytes, which its filters cannot expand to its " + std::to_string(raw_bytes_));
      }
    }
    checked_ = std::max(checked_, std::min(end, chunks_));
  }

  const Hdf5Calls& h5;
  hid_t dataset_;
  std::string name_;
  std::vector<hsize_t> chunk_, grid_;  ///< empty when not chunked
  hsize_t chunks_ = 0;
  hsize_t raw_bytes_ = 0;
  hsize_t checked_ = 0;  ///< the chunks before it are checked
};

/// The whole check of StoredChunks at once: for a dataset read whole.
inline void require_written_storage(const Hdf5Calls& h5, hid_t dataset, const std::string& name) {
  StoredChunks(h5, dataset, name).check_all();
}

/// A dataset of a results file opened for reading in blocks of kChunkElements jobs, with a
/// chunk cache of two of the largest chunks a writer makes (kChunkElements strings; a block
/// may straddle a chunk boundary): each chunk is decompressed once, and no more than that
/// stays in memory (HDF5's default cache, 1 MiB a dataset, would fill with finished chunks).
/// A fixed size, not the dataset's own chunk's, so that the dataset is opened once (opening
/// it twice, to learn its chunk first, was a sixth of a merge of 256 shards).
struct BlockReader {
  BlockReader(const Hdf5Calls& calls, hid_t parent, const std::string& name)
      : h5(calls), what("read dataset '" + name + "'") {
    PropertyList access{h5.id(H5Pcreate(H5P_DATASET_ACCESS), what)};
    h5.ok(H5Pset_chunk_cache(access.get(), 521, 2 * kChunkElements * 16, 1.0), what);
    dataset = Dataset{h5.id(H5Dopen2(parent, name.c_str(), access.get()), what)};
    {
      const PropertyList create{h5.id(H5Dget_create_plist(dataset.get()), what)};
      virtual_layout = H5Pget_layout(create.get()) == H5D_VIRTUAL;
    }
    storage.emplace(h5, dataset.get(), name);
    chunk = storage->chunk();
    const Dataspace space{h5.id(H5Dget_space(dataset.get()), what)};
    const int rank = H5Sget_simple_extent_ndims(space.get());
    if (rank < 0) h5.fail(what);
    dims.resize(static_cast<std::size_t>(rank));
    h5.ok(H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr), what);
  }

  hsize_t size() const { return element_count(dims); }
  /// The end of a block of at most kChunkElements elements from `first`, at most `end`: the
  /// end of first's chunk where the dataset is chunked in job order (a block that is one
  /// rectangle, which HDF5 maps to its chunk as a whole; a range across rows of a chunk, a
  /// union of rectangles, is mapped element by element).
  /// A 1-D dataset's range is one rectangle whatever chunks it crosses: a shard's small
  /// chunks are read kChunkElements rows a call, not one chunk a call (a merge of 256 shards
  /// made 128k calls of 128 rows).
  hsize_t block_end(hsize_t first, hsize_t end) const {
    hsize_t stop = first + kChunkElements;
    if (dims.size() > 1 && chunk.size() == dims.size()) {
      stop = std::min(stop, chunk_end(dims, chunk, first));
    }
    return std::min(end, stop);
  }
  /// Reads the row-major elements [first, first + n) into `out`, converted to `type`.
  void read(hid_t type, hsize_t first, hsize_t n, void* out) const {
    storage->before_read(first, n);
    const Selection selection = select_row_major_range(h5, dims, first, n);
    h5.ok(H5Dread(dataset.get(), type, selection.memory.get(), selection.file.get(), H5P_DEFAULT,
                  out),
          what);
  }

  const Hdf5Calls& h5;
  std::string what;
  Dataset dataset;
  mutable std::optional<StoredChunks> storage;  ///< checks each chunk before its first read
  std::vector<hsize_t> dims;
  std::vector<hsize_t> chunk;   ///< empty when not chunked
  bool virtual_layout = false;  ///< a virtual merge's (virtual_merge.cpp)
};

/// Elements a block of for_each_block reads of a virtual dataset: HDF5 intersects each read
/// with every mapping of the job order (one a shard), a cost per read and shard that blocks
/// of kChunkElements made most of `info`'s time on 256 shards (measured); 2^16 elements, a
/// few MiB at most.
inline constexpr hsize_t kVirtualBlockElements = hsize_t{1} << 16;

/// Calls visit(block) for consecutive row-major blocks of a dataset of any shape, converted
/// to T, so that summaries of 10^6-job files read at most one chunk's worth at a time.
template <typename T, typename Visit>
void for_each_block(const Hdf5Calls& h5, hid_t parent, const std::string& name, hid_t type,
                    Visit visit) {
  const BlockReader reader(h5, parent, name);
  const hsize_t total = reader.size();
  const hsize_t step = reader.virtual_layout ? kVirtualBlockElements : kChunkElements;
  std::vector<T> block;
  for (hsize_t first = 0; first < total; first += step) {
    const hsize_t n = std::min(step, total - first);
    block.resize(n);
    reader.read(type, first, n, block.data());
    visit(std::span<const T>(block));
  }
}

}  // namespace oddsweep::h5io
