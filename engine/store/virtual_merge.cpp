// A virtual merge (`oddsweep merge --virtual`): a results file whose per-job datasets are HDF5
// virtual datasets (VDS, HDF5 1.10) over the rows of the shards, which stay where they are.
//
// Shard i of n holds the jobs i, i + n, i + 2n, ... as its rows 0, 1, 2, ... (Shard), so in
// the job order j = 0..N-1 (the row-major order of the merged layout, writer.cpp) job j is
// row j div n of shard j mod n: shard i's rows are the elements
//
//     j = i + r n,   r = 0 .. rows_i - 1,   rows_i = N div n + (i < N mod n),
//
// one regular hyperslab of the job order (start i, stride n, count rows_i), whose source is the
// shard's whole 1-D dataset. A per-job dataset along one dimension (`job`, or `sample` alone)
// is the job order itself: one mapping per shard.
//
// A dataset over axes (n_1, ..., n_k), k > 1, is not. There, j = i (mod n) is a hyperslab with
// per-dimension strides only where n divides n_k (then i_k = i mod n); otherwise the residue of
// a row's first job, p n_k mod n, cycles with the row index p, and for k = 2 each shard is a
// union of n / gcd(n_k, n) hyperslabs (8192 mappings a dataset for 256 shards of a 1000 x 1000
// grid), for k > 2 not even that. Such a dataset is instead one mapping of its whole extent
// onto the whole extent of a 1-D virtual dataset in the same file, /virtual/<name>, which maps
// the shards as above: HDF5 maps a virtual selection to its source selection element by
// element in the row-major order of each, so equal counts suffice, and the k-D dataset is the
// job order reshaped. Every shape and shard count then takes n + 1 mappings a dataset.
//
// Fill values are the merged file's (NaN, status -1 = not_run, 0), so an element whose shard
// HDF5 cannot open reads as a job that did not run: HDF5 does not fail there. oddsweep's own
// readers therefore check every mapping before a value is read (require_virtual_sources): its
// shard present, of this study, the shard it was, of the shape it was, and its dataset stored
// as a writer writes it. A shard's name is stored relative to the virtual file's folder, which
// HDF5 searches first for a relative name (after HDF5_VDS_PREFIX): the file and its shards
// move together, from any working directory.
#include "writer_impl.hpp"

#include <hdf5.h>

#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace oddsweep {

namespace h5io {

namespace {

const std::string kJobOrderGroup = "virtual";

/// The property list of a virtual dataset of `jobs` elements, the job order, that maps shard i
/// of `shards` (file names as stored) to the elements i, i + n, ...
void map_job_order(const Hdf5Calls& h5, hid_t create, const std::string& name,
                   const std::vector<std::string>& shards, std::uint64_t jobs) {
  const std::array<hsize_t, 1> order{jobs};
  const Dataspace job_order = simple_space(h5, order);
  const auto count = static_cast<std::uint32_t>(shards.size());
  for (std::uint32_t i = 0; i < count; ++i) {
    const std::array<hsize_t, 1> rows{Shard{i, count}.size(jobs)};
    if (rows[0] == 0) continue;  // more shards than jobs: this one holds none
    const std::array<hsize_t, 1> start{i}, stride{count}, block{1};
    h5.ok(H5Sselect_hyperslab(job_order.get(), H5S_SELECT_SET, start.data(), stride.data(),
                              rows.data(), block.data()),
          "select shard " + std::to_string(i) + "'s jobs of '" + name + "'");
    const Dataspace source = simple_space(h5, rows);
    h5.ok(H5Pset_virtual(create, job_order.get(), shards[i].c_str(), ("/" + name).c_str(),
                         source.get()),
          "map '" + name + "' to shard " + shards[i]);
  }
}

/// A virtual dataset's creation properties: the merged file's fill value, no times.
PropertyList virtual_properties(const Hdf5Calls& h5, const std::string& name, Fill fill) {
  PropertyList create{h5.id(H5Pcreate(H5P_DATASET_CREATE), "create dataset '" + name + "'")};
  h5.ok(H5Pset_obj_track_times(create.get(), false), "create dataset '" + name + "'");
  if (fill.value) {
    h5.ok(H5Pset_fill_value(create.get(), fill.type, fill.value), "create dataset '" + name + "'");
  }
  return create;
}

}  // namespace

Dataset create_virtual_dataset(const Hdf5Calls& h5, hid_t root, const std::string& name,
                               hid_t file_type, std::span<const hsize_t> shape, Fill fill,
                               const std::vector<std::string>& shards) {
  const std::string what = "create virtual dataset '" + name + "'";
  const hsize_t jobs = element_count(shape);
  const Dataspace space = simple_space(h5, shape);
  const PropertyList create = virtual_properties(h5, name, fill);
  if (shape.size() == 1) {
    map_job_order(h5, create.get(), name, shards, jobs);
  } else {
    if (H5Lexists(root, kJobOrderGroup.c_str(), H5P_DEFAULT) <= 0) {
      const Group group = create_group(h5, root, kJobOrderGroup);
      describe(h5, group.get(), "1", "the per-job datasets in job order");
      attribute_text(h5, group.get(), "description",
                     "each per-job dataset of the root as one dimension, the jobs in order, "
                     "mapped to the shards' rows; the root's datasets are these reshaped");
    }
    const std::string order_name = kJobOrderGroup + "/" + name;
    const PropertyList order_create = virtual_properties(h5, order_name, fill);
    map_job_order(h5, order_create.get(), name, shards, jobs);
    const std::array<hsize_t, 1> order{jobs};
    const Dataspace order_space = simple_space(h5, order);
    const Dataset job_order{h5.id(H5Dcreate2(root, order_name.c_str(), file_type, order_space.get(),
                                             H5P_DEFAULT, order_create.get(), H5P_DEFAULT),
                                  "create virtual dataset '" + order_name + "'")};
    h5.ok(H5Sselect_all(space.get()), what);
    h5.ok(H5Sselect_all(order_space.get()), what);
    h5.ok(H5Pset_virtual(create.get(), space.get(), ".", ("/" + order_name).c_str(),
                         order_space.get()),
          "map '" + name + "' to /" + order_name);
  }
  return Dataset{h5.id(H5Dcreate2(root, name.c_str(), file_type, space.get(), H5P_DEFAULT,
                                  create.get(), H5P_DEFAULT),
                       what)};
}

namespace {

std::string virtual_text(const Hdf5Calls& h5, hid_t create, std::size_t mapping,
                         ssize_t (*get)(hid_t, std::size_t, char*, std::size_t)) {
  const ssize_t length = get(create, mapping, nullptr, 0);
  if (length < 0) h5.fail("read a mapping of a virtual dataset");
  std::string text(static_cast<std::size_t>(length) + 1, '\0');
  if (get(create, mapping, text.data(), text.size()) < 0) {
    h5.fail("read a mapping of a virtual dataset");
  }
  text.resize(static_cast<std::size_t>(length));
  return text;
}

/// The dimensions of a dataspace.
std::vector<hsize_t> extent(const Hdf5Calls& h5, hid_t space) {
  const int rank = H5Sget_simple_extent_ndims(space);
  if (rank < 0) h5.fail("read a dataspace");
  std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
  h5.ok(H5Sget_simple_extent_dims(space, dims.data(), nullptr), "read a dataspace");
  return dims;
}

void check_mappings(const Hdf5Calls& h5, hid_t dataset, const std::string& name, bool nested) {
  const std::string what = "read the mappings of virtual dataset '" + name + "'";
  const std::string job_order = "/" + kJobOrderGroup + "/" + name;
  const auto damaged = [&](const std::string& why) {
    h5.reject("virtual dataset '" + name + "' " + why,
              "the file is damaged or not written by oddsweep: merge the shards again");
  };
  const PropertyList create{h5.id(H5Dget_create_plist(dataset), what)};
  const File file{h5.id(H5Iget_file_id(dataset), what)};
  const Group root{h5.id(H5Gopen2(file.get(), "/", H5P_DEFAULT), what)};
  if (!has_attribute(root.get(), "virtual_shards")) {
    damaged("is in a file that `oddsweep merge --virtual` did not make (no virtual_shards)");
  }
  const auto shard_count = read_number_attribute<std::int64_t>(h5, root.get(), "virtual_shards");
  const std::string study_sha256 = read_text_attribute(h5, root.get(), "study_sha256");
  std::size_t mappings = 0;
  h5.ok(H5Pget_virtual_count(create.get(), &mappings), what);
  const ssize_t name_length = H5Fget_name(file.get(), nullptr, 0);
  if (name_length < 0) h5.fail(what);
  std::string file_name(static_cast<std::size_t>(name_length) + 1, '\0');
  if (H5Fget_name(file.get(), file_name.data(), file_name.size()) < 0) h5.fail(what);
  file_name.resize(static_cast<std::size_t>(name_length));
  const std::filesystem::path folder = std::filesystem::path(file_name).parent_path();
  for (std::size_t m = 0; m < mappings; ++m) {
    const std::string source = virtual_text(h5, create.get(), m, H5Pget_virtual_filename);
    const std::string source_dataset = virtual_text(h5, create.get(), m, H5Pget_virtual_dsetname);
    const Dataspace virtual_space{h5.id(H5Pget_virtual_vspace(create.get(), m), what)};
    if (source == ".") {  // the job order of a dataset over several axes, in this file
      if (nested || source_dataset != job_order) {
        damaged("maps " + source_dataset + " of its own file, which oddsweep does not write");
      }
      const Dataset order{h5.id(H5Dopen2(file.get(), source_dataset.c_str(), H5P_DEFAULT), what)};
      const PropertyList order_create{h5.id(H5Dget_create_plist(order.get()), what)};
      if (H5Pget_layout(order_create.get()) != H5D_VIRTUAL) damaged("maps a stored dataset");
      check_mappings(h5, order.get(), source_dataset, true);
      continue;
    }
    // A shard's rows: the hyperslab i, i + n, ... of the job order, from its whole dataset.
    std::array<hsize_t, 1> start{}, stride{}, count{}, block{};
    if (H5Sget_simple_extent_ndims(virtual_space.get()) != 1 ||
        H5Sis_regular_hyperslab(virtual_space.get()) <= 0 ||
        H5Sget_regular_hyperslab(virtual_space.get(), start.data(), stride.data(), count.data(),
                                 block.data()) < 0 ||
        start[0] >= static_cast<hsize_t>(shard_count) ||
        stride[0] != static_cast<hsize_t>(shard_count) || block[0] != 1 ||
        count[0] !=
            Shard{static_cast<std::uint32_t>(start[0]), static_cast<std::uint32_t>(shard_count)}
                .size(extent(h5, virtual_space.get()).front())) {
      damaged("maps " + source + " to elements that are not one shard's jobs");
    }
    const std::filesystem::path path = std::filesystem::path(source).is_absolute()
                                           ? std::filesystem::path(source)
                                           : folder / source;
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path, ec)) {
      h5.reject("its shard " + std::to_string(start[0]) + " of " + std::to_string(shard_count) +
                    ", " + path.string() + ", is missing",
                "a virtual merge (`merge --virtual`) reads its rows from its shards where it "
                "found them, by paths relative to its own folder: put the shard back, or merge "
                "the shards again");
    }
    const OpenedResults shard(path.string());
    const hid_t shard_root = shard.file.get();
    const Shard stored = stored_shard(shard.h5, shard_root);
    if (read_text_attribute(shard.h5, shard_root, "study_sha256") != study_sha256 ||
        stored.index != start[0] || stored.count != static_cast<std::uint32_t>(shard_count)) {
      shard.h5.reject("it is not shard " + std::to_string(start[0]) + "/" +
                          std::to_string(shard_count) + " of this study, which the virtual merge " +
                          file_name + " reads its rows from (replaced since the merge?)",
                      "put the shard back, or merge the shards again");
    }
    const Dataset rows{shard.h5.id(H5Dopen2(shard_root, source_dataset.c_str(), H5P_DEFAULT),
                                   "open dataset '" + source_dataset + "'")};
    require_written_storage(shard.h5, rows.get(), source_dataset);
    const Dataspace rows_space{shard.h5.id(H5Dget_space(rows.get()), what)};
    if (extent(h5, rows_space.get()) != std::vector<hsize_t>{count[0]}) {
      shard.h5.reject("dataset '" + source_dataset + "' is not of the shape the virtual merge " +
                          file_name + " maps (replaced since the merge?)",
                      "put the shard back, or merge the shards again");
    }
  }
}

}  // namespace

void require_virtual_sources(const Hdf5Calls& h5, hid_t dataset, const std::string& name) {
  check_mappings(h5, dataset, name, false);
}

}  // namespace h5io

ResultWriter::ResultWriter(const std::string& path, const Study& study, const ModelInfo& model,
                           const Plan& plan, const VirtualShards& shards) {
  QuietHdf5 quiet;
  // Names relative to the file's folder, which HDF5 searches first for a relative name.
  const std::filesystem::path folder =
      std::filesystem::absolute(path).lexically_normal().parent_path();
  std::vector<std::string> sources;
  for (const auto& shard : shards.files) {
    sources.push_back(
        std::filesystem::absolute(shard).lexically_normal().lexically_relative(folder).string());
  }
  impl_ = std::make_unique<Impl>(path, study, model, plan, Shard{}, sources);
}

}  // namespace oddsweep
