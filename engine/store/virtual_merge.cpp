// A virtual merge (`oddsweep merge --virtual`): a results file whose per-job datasets are HDF5
// virtual datasets (VDS, HDF5 1.10) over the rows of the shards, which stay where they are.
//
// Shard i of n holds the jobs i, i + n, i + 2n, ... as its rows 0, 1, 2, ... (Shard), so in
// the job order j = 0..N-1 (the row-major order of the merged layout, writer.cpp) job j is
// row j div n of shard j mod n: shard i's rows are the elements
//
//     j = i + r n,   r = 0 .. rows_i - 1,   rows_i = N div n + (i < N mod n),
//
// one regular hyperslab of the job order (start i, stride n), whose source is the shard's whole
// 1-D dataset: /virtual/<name>, a 1-D virtual dataset of N elements, maps the shards so.
//
// A per-job dataset over axes (n_1, ..., n_k) is not the job order. There, j = i (mod n) is a
// hyperslab with per-dimension strides only where n divides n_k (then i_k = i mod n); otherwise
// the residue of a row's first job, p n_k mod n, cycles with the row index p, and for k = 2
// each shard is a union of n / gcd(n_k, n) hyperslabs (8192 mappings a dataset for 256 shards
// of a 1000 x 1000 grid), for k > 2 not even that. So every per-job dataset, of any shape, is
// one mapping of its whole extent onto the whole of /virtual/<name>: HDF5 maps a virtual
// selection to its source selection element by element in the row-major order of each, so
// equal counts suffice, and the dataset is the job order reshaped. n + 1 mappings a dataset,
// whatever the shape and the shard count.
//
// HDF5 1.10 stores a bounded hyperslab block by block (each block's start and end, 4 bytes
// each: a stride-n selection costs 8 bytes a job and dataset, 0.96 MB for the 12 per-job
// datasets of 10^4 jobs, measured, so 96 MB at 10^6), an unlimited one as its start, stride,
// count and block. Each shard's
// mapping is therefore unlimited (count H5S_UNLIMITED, the job order's maximum extent
// unlimited), and the job order's extent is the one its shards give: N when all are there.
//
// Fill values are the merged file's (NaN, status -1 = not_run, 0), so an element whose shard
// HDF5 cannot open reads as a job that did not run: HDF5 does not fail there. oddsweep's own
// readers therefore check every mapping before a value is read (require_virtual_sources): its
// shard present, of this study, the shard it was, of the shape it was, and its dataset stored
// as a writer writes it. A shard's name is stored relative to the virtual file's folder, which
// HDF5 searches first for a relative name (after HDF5_VDS_PREFIX): the file and its shards
// move together, from any working directory.
//
// What it costs: nothing is copied, but every read through the file scatters each shard's rows
// to every n-th element, which HDF5 does element by element (and intersects each read with
// every shard's mapping): reading is several times slower than from a copying merge's chunks
// (bench/merge_scaling.py --virtual times `info` and an h5py read of both).
#include "writer_impl.hpp"

#include <hdf5.h>

#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

namespace oddsweep {

namespace h5io {

namespace {

const std::string kJobOrderGroup = "virtual";

/// The property list of /virtual/`name`, the job order of `jobs` elements, mapping shard i of
/// `shards` (file names as stored) to the elements i, i + n, ... as unlimited hyperslabs.
void map_job_order(const Hdf5Calls& h5, hid_t create, const std::string& name,
                   const std::vector<std::string>& shards, std::uint64_t jobs) {
  const std::array<hsize_t, 1> order{jobs}, unlimited{H5S_UNLIMITED};
  const Dataspace job_order{
      h5.id(H5Screate_simple(1, order.data(), unlimited.data()), "create a dataspace")};
  const auto count = static_cast<std::uint32_t>(shards.size());
  for (std::uint32_t i = 0; i < count; ++i) {
    const std::array<hsize_t, 1> rows{Shard{i, count}.size(jobs)};
    if (rows[0] == 0) continue;  // more shards than jobs: this one holds none
    const std::array<hsize_t, 1> start{i}, stride{count}, first{0}, one{1};
    h5.ok(H5Sselect_hyperslab(job_order.get(), H5S_SELECT_SET, start.data(), stride.data(),
                              unlimited.data(), one.data()),
          "select shard " + std::to_string(i) + "'s jobs of '" + name + "'");
    const Dataspace source{
        h5.id(H5Screate_simple(1, rows.data(), unlimited.data()), "create a dataspace")};
    h5.ok(H5Sselect_hyperslab(source.get(), H5S_SELECT_SET, first.data(), one.data(),
                              unlimited.data(), one.data()),
          "select shard " + std::to_string(i) + "'s rows of '" + name + "'");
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
  const std::array<hsize_t, 1> order{jobs}, unlimited{H5S_UNLIMITED};
  const Dataspace order_space{
      h5.id(H5Screate_simple(1, order.data(), unlimited.data()), "create a dataspace")};
  const Dataset job_order{h5.id(H5Dcreate2(root, order_name.c_str(), file_type, order_space.get(),
                                           H5P_DEFAULT, order_create.get(), H5P_DEFAULT),
                                "create virtual dataset '" + order_name + "'")};
  const Dataspace space = simple_space(h5, shape);
  const Dataspace whole_order = simple_space(h5, order);
  const PropertyList create = virtual_properties(h5, name, fill);
  h5.ok(
      H5Pset_virtual(create.get(), space.get(), ".", ("/" + order_name).c_str(), whole_order.get()),
      "map '" + name + "' to /" + order_name);
  return Dataset{h5.id(H5Dcreate2(root, name.c_str(), file_type, space.get(), H5P_DEFAULT,
                                  create.get(), H5P_DEFAULT),
                       what)};
}

namespace {

/// A text of mapping `mapping` of a virtual dataset's creation properties (`get`: its source
/// file's or source dataset's name).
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

/// What a shard's run was: its /provenance's started, finished and history (how its rows came
/// to be: a --retry-failed with other settings says so). Another run of the same shard (a
/// resubmitted array task, a retry) differs from the one a virtual merge checked.
std::string shard_run(const Hdf5Calls& h5, hid_t shard_root) {
  if (H5Lexists(shard_root, "provenance", H5P_DEFAULT) <= 0) return "no provenance";
  const Group provenance{
      h5.id(H5Gopen2(shard_root, "provenance", H5P_DEFAULT), "open /provenance")};
  std::string run;
  for (const char* name : {"started", "finished", "history"}) {
    run += std::string(run.empty() ? "" : ", ") + name + " " +
           (has_attribute(provenance.get(), name) ? read_text_attribute(h5, provenance.get(), name)
                                                  : std::string("?"));
  }
  return run;
}

/// The file holding `object` and its folder; its root's virtual_shards (0: not a virtual
/// merge) and study identity.
struct VirtualFile {
  VirtualFile(const Hdf5Calls& h5, hid_t object) : file(h5.id(H5Iget_file_id(object), what)) {
    const Group root{h5.id(H5Gopen2(file.get(), "/", H5P_DEFAULT), what)};
    shards = stored_virtual_shards(h5, root.get());
    study_sha256 = read_text_attribute(h5, root.get(), "study_sha256");
    const ssize_t length = H5Fget_name(file.get(), nullptr, 0);
    if (length < 0) h5.fail(what);
    name.assign(static_cast<std::size_t>(length) + 1, '\0');
    if (H5Fget_name(file.get(), name.data(), name.size()) < 0) h5.fail(what);
    name.resize(static_cast<std::size_t>(length));
    folder = std::filesystem::path(name).parent_path();
    if (shards > 0) {
      const std::string what_runs = "read the shards' runs of a virtual merge";
      const Group order{
          h5.id(H5Gopen2(file.get(), kJobOrderGroup.c_str(), H5P_DEFAULT), what_runs)};
      std::istringstream lines(read_text_attribute(h5, order.get(), "shard_runs"));
      for (std::string line; std::getline(lines, line);) shard_runs.push_back(line);
      if (shard_runs.size() != shards) {
        h5.reject("/virtual/shard_runs names " + std::to_string(shard_runs.size()) +
                      " runs of its " + std::to_string(shards) + " shards",
                  "the file is damaged or not written by oddsweep: merge the shards again");
      }
    }
  }
  static constexpr const char* what = "read the file of a virtual dataset";
  File file;
  std::uint32_t shards = 0;
  std::string study_sha256, name;
  std::filesystem::path folder;
  std::vector<std::string> shard_runs;  ///< per shard, the run the merge checked (shard_run)
};

/// Each mapping of the job order `order` (/virtual/<name>, of `jobs` elements): shard i's
/// rows as the unlimited hyperslab i, i + n, ..., from the shard file present, of this study,
/// shard i of n, its dataset of its Shard::size(jobs) rows and stored as a writer stores it.
void check_shard_mappings(const Hdf5Calls& h5, const VirtualFile& merge, hid_t order,
                          const std::string& name, hsize_t jobs) {
  const std::string what = "read the mappings of virtual dataset '" + name + "'";
  const PropertyList create{h5.id(H5Dget_create_plist(order), what)};
  if (H5Pget_layout(create.get()) != H5D_VIRTUAL) {
    h5.reject("dataset '" + name + "' is not virtual in a virtual merge",
              "the file is damaged or not written by oddsweep: merge the shards again");
  }
  std::size_t mappings = 0;
  h5.ok(H5Pget_virtual_count(create.get(), &mappings), what);
  for (std::size_t m = 0; m < mappings; ++m) {
    const std::string source = virtual_text(h5, create.get(), m, H5Pget_virtual_filename);
    const std::string source_dataset = virtual_text(h5, create.get(), m, H5Pget_virtual_dsetname);
    const Dataspace virtual_space{h5.id(H5Pget_virtual_vspace(create.get(), m), what)};
    std::array<hsize_t, 1> start{}, stride{}, count{}, block{};
    if (source == "." || H5Sget_simple_extent_ndims(virtual_space.get()) != 1 ||
        H5Sis_regular_hyperslab(virtual_space.get()) <= 0 ||
        H5Sget_regular_hyperslab(virtual_space.get(), start.data(), stride.data(), count.data(),
                                 block.data()) < 0 ||
        start[0] >= merge.shards || stride[0] != merge.shards || block[0] != 1 ||
        count[0] != H5S_UNLIMITED) {
      h5.reject("virtual dataset '" + name + "' maps " + source +
                    " to elements that are not "
                    "one shard's jobs",
                "the file is damaged or not written by oddsweep: merge the shards again");
    }
    const Shard shard{static_cast<std::uint32_t>(start[0]), merge.shards};
    const std::filesystem::path path = std::filesystem::path(source).is_absolute()
                                           ? std::filesystem::path(source)
                                           : merge.folder / source;
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path, ec)) {
      h5.reject("its shard " + std::to_string(shard.index) + " of " + std::to_string(shard.count) +
                    ", " + path.string() + ", is missing",
                "a virtual merge (`merge --virtual`) reads its rows from its shards where it "
                "found them, by paths relative to its own folder: put the shard back, or merge "
                "the shards again");
    }
    const OpenedResults rows_file(path.string());
    const Hdf5Calls& s5 = rows_file.h5;
    const hid_t shard_root = rows_file.file.get();
    const Shard stored = stored_shard(s5, shard_root);
    if (read_text_attribute(s5, shard_root, "study_sha256") != merge.study_sha256 ||
        stored.index != shard.index || stored.count != shard.count) {
      s5.reject("it is not shard " + std::to_string(shard.index) + "/" +
                    std::to_string(shard.count) + " of this study, which the virtual merge " +
                    merge.name + " reads its rows from (replaced since the merge?)",
                "put the shard back, or merge the shards again");
    }
    if (shard_run(s5, shard_root) != merge.shard_runs.at(shard.index)) {
      s5.reject("it is another run of shard " + std::to_string(shard.index) + "/" +
                    std::to_string(shard.count) + " than the one the virtual merge " + merge.name +
                    " checked (" + merge.shard_runs.at(shard.index) +
                    "; this one: " + shard_run(s5, shard_root) + ")",
                "merge the shards again: its rows are checked once, when it is made");
    }
    const Dataset rows{s5.id(H5Dopen2(shard_root, source_dataset.c_str(), H5P_DEFAULT),
                             "open dataset '" + source_dataset + "'")};
    require_written_storage(s5, rows.get(), source_dataset);
    const Dataspace rows_space{s5.id(H5Dget_space(rows.get()), what)};
    if (extent(s5, rows_space.get()) != std::vector<hsize_t>{shard.size(jobs)}) {
      s5.reject("dataset '" + source_dataset + "' is not of the shape the virtual merge " +
                    merge.name + " maps (replaced since the merge?)",
                "put the shard back, or merge the shards again");
    }
  }
}

}  // namespace

void require_virtual_sources(const Hdf5Calls& h5, hid_t dataset, const std::string& name) {
  const auto damaged = [&](const std::string& why) {
    h5.reject("virtual dataset '" + name + "' " + why,
              "the file is damaged or not written by oddsweep: merge the shards again");
  };
  const VirtualFile merge(h5, dataset);
  if (merge.shards == 0) {
    damaged("is in a file that `oddsweep merge --virtual` did not make (no virtual_shards)");
  }
  // One mapping: the whole dataset from the whole of its job order in this file.
  const std::string what = "read the mappings of virtual dataset '" + name + "'";
  const PropertyList create{h5.id(H5Dget_create_plist(dataset), what)};
  std::size_t mappings = 0;
  h5.ok(H5Pget_virtual_count(create.get(), &mappings), what);
  const std::string job_order = "/" + kJobOrderGroup + "/" + name;
  if (mappings != 1 || virtual_text(h5, create.get(), 0, H5Pget_virtual_filename) != "." ||
      virtual_text(h5, create.get(), 0, H5Pget_virtual_dsetname) != job_order) {
    damaged("does not map its job order " + job_order + " as oddsweep writes it");
  }
  const Dataspace space{h5.id(H5Dget_space(dataset), what)};
  const hsize_t jobs = element_count(extent(h5, space.get()));
  const Dataset order{h5.id(H5Dopen2(merge.file.get(), job_order.c_str(), H5P_DEFAULT), what)};
  check_shard_mappings(h5, merge, order.get(), job_order, jobs);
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
  // Which run of each shard the merge checks: a reader refuses another (check_shard_mappings).
  std::string runs;
  for (const auto& shard : shards.files) {
    const OpenedResults rows(shard);
    runs += shard_run(rows.h5, rows.file.get()) + "\n";
  }
  const Group order{impl_->h5.id(H5Gopen2(impl_->file.get(), kJobOrderGroup.c_str(), H5P_DEFAULT),
                                 "open /" + kJobOrderGroup)};
  attribute_text(impl_->h5, order.get(), "shard_runs", runs);
}

}  // namespace oddsweep
