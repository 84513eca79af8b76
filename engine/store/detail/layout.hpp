// The layout of names in a results file that the writer, the readers and the groups share:
// the study's root attributes, the recorded series and their columns, the row checksum,
// and an opened file checked to be oddsweep's.
#pragma once

#include "checksum.hpp"
#include "store.hpp"
#include "hdf5_datasets.hpp"
#include "job_result.hpp"
#include "plan.hpp"
#include "registry.hpp"
#include "study.hpp"

#include <hdf5.h>

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <limits>
#include <map>
#include <span>
#include <string>
#include <utility>
#include <vector>

namespace oddsweep::h5io {

// ---- the study's description -------------------------------------------------------------

/// What a dataset says of itself: its CF `units`, its `long_name` (a short label that plots
/// use whole, at most kMaxLabelLength characters) and its `description` (the table's whole
/// sentence; not written when empty).
struct Description {
  Description(std::string units_, std::string long_name_, std::string description_ = {})
      : units(std::move(units_)),
        long_name(std::move(long_name_)),
        description(std::move(description_)) {}

  std::string units;
  std::string long_name;
  std::string description;
};

inline void describe(const Hdf5Calls& h5, hid_t object, const Description& d) {
  describe(h5, object, d.units, d.long_name);
  if (!d.description.empty()) attribute_text(h5, object, "description", d.description);
}

/// The descriptions of a study's symbols: the model's parameters and observables (label and
/// doc), and its constants and pseudo axes (units from the study's `units:`, "1" otherwise).
using Descriptions = std::map<std::string, Description>;

inline Descriptions study_descriptions(const Study& study, const ModelInfo& model) {
  Descriptions descriptions;
  for (const auto& p : model.parameters) {
    descriptions.insert_or_assign(p.name, Description(p.unit, label_of(p), p.doc));
  }
  for (const auto& q : model.observables) {
    descriptions.insert_or_assign(q.name, Description(q.unit, label_of(q), q.doc));
  }
  const auto unit_of = [&](const std::string& name) {
    for (const auto& [symbol, unit] : study.units) {
      if (symbol == name) return unit;
    }
    return std::string("1");
  };
  const auto pseudo = [&](const std::string& name) {
    descriptions.insert_or_assign(
        name, Description(unit_of(name), "pseudo-parameter " + name,
                          "used in derived expressions, not passed to the model"));
  };
  for (const auto& [name, value] : study.constants) pseudo(name);
  for (const auto& axis : study.axes) {
    if (model.parameter_index(axis.name) < 0) pseudo(axis.name);
  }
  return descriptions;
}

/// The description of a study symbol (study_descriptions); a name it does not know reads as
/// a dimensionless pseudo-parameter.
inline Description symbol_description(const Descriptions& descriptions, const std::string& name) {
  const auto found = descriptions.find(name);
  if (found != descriptions.end()) return found->second;
  return {"1", "pseudo-parameter " + name, "used in derived expressions, not passed to the model"};
}

/// A status dataset's CF flags, flag_values and flag_meanings (status_table()), which xarray
/// and ncdump show as names: the grid's /status and /refined/status.
inline void describe_status_flags(const Hdf5Calls& h5, hid_t status) {
  std::vector<std::int32_t> flag_values;
  std::vector<std::string> flag_meanings;
  for (const auto& [code, name] : status_table()) {
    flag_values.push_back(code);
    flag_meanings.push_back(name);
  }
  attribute_array<std::int32_t>(h5, status, "flag_values", flag_values);
  attribute_text(h5, status, "flag_meanings", join(flag_meanings));
}

inline std::string axis_names(const std::vector<Axis>& axes) {
  std::vector<std::string> names;
  for (const auto& axis : axes) names.push_back(axis.name);
  return join(names);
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

inline RecordedSeries recorded_series_of(const Study& study, const ModelInfo& model) {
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

/// CRC-32 of a job's row as the file stores it: index, the job's point (its axis values:
/// the grid's from the study text, a refined job's from /refined), status, solver steps, the
/// settings it ran with, message (to its first NUL, as HDF5 keeps it), observables, sample
/// times and the recorded columns of the series. Written by every file (/row_checksum) and
/// checked by every reader of rows, so a damaged or edited shard or results file is refused
/// instead of merged or reused: a row moved to another point no longer matches.
/// A job's row, field by field, wherever it is held (a JobResult, a merge's RowBlock).
struct RowFields {
  std::uint64_t index = 0;
  std::int32_t status = 0;
  std::int64_t solver_steps = 0;
  RowSettings settings;
  const char* message = "";  ///< to its first NUL
  std::span<const double> observables, series_times, series;
};

inline RowFields fields_of(const JobResult& r) {
  return {r.index,           static_cast<std::int32_t>(r.status),
          r.solver_steps,    r.settings,
          r.message.c_str(), r.observables,
          r.series_times,    r.series};
}

inline std::uint32_t row_checksum(const RowFields& r, std::span<const double> point,
                                  const RecordedSeries& recorded) {
  std::uint32_t crc = 0;
  const auto add = [&](const void* data, std::size_t n) { crc = crc32(data, n, crc); };
  const std::uint64_t dimensions = point.size();
  add(&r.index, sizeof r.index);
  add(&dimensions, sizeof dimensions);
  add(point.data(), point.size() * sizeof(double));
  add(&r.status, sizeof r.status);
  add(&r.solver_steps, sizeof r.solver_steps);
  add(&r.settings.rtol, sizeof r.settings.rtol);
  add(&r.settings.atol, sizeof r.settings.atol);
  add(&r.settings.max_steps, sizeof r.settings.max_steps);
  const std::uint64_t message_length = std::strlen(r.message);
  add(&message_length, sizeof message_length);
  add(r.message, message_length);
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

inline std::uint32_t row_checksum(const JobResult& r, std::span<const double> point,
                                  const RecordedSeries& recorded) {
  return row_checksum(fields_of(r), point, recorded);
}

/// The root attributes every results file and shard has (ResultWriter writes them all when
/// it creates the file): a file without one of them is not oddsweep's. Every opener checks this
/// one list: OpenedResults, and postprocess/oddsweep_results.py's _REQUIRED_ROOT_ATTRIBUTES,
/// which tests/postprocess/test_results.py compares with it.
inline constexpr std::array<const char*, 6> kRequiredRootAttributes = {
    "study_sha256", "study_text", "job_count", "engine_version", "axes", "observables"};

/// An open results file whose root is checked to be oddsweep's.
struct OpenedResults {
  ReadWatch watch;
  Hdf5Calls h5;
  File file;
  OpenedResults(const std::string& path)
      : watch(path), h5(path, "is the file complete, and written by `oddsweep run`?") {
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
    file = File{h5.id(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), "open the file")};
    for (const char* required : kRequiredRootAttributes) {
      if (!has_attribute(file.get(), required)) {
        h5.reject(std::string("an HDF5 file but not an oddsweep results file (no root "
                              "attribute '") +
                      required + "')",
                  "give the .h5 file written by `oddsweep run`");
      }
    }
  }
};

[[noreturn]] inline void damaged(const Hdf5Calls& h5, const std::string& what) {
  h5.reject(what, "the file is damaged: run the study (or the shard) again");
}

/// The shard a file holds (root attributes shard_index, shard_count; 0 of 1 without them).
inline Shard stored_shard(const Hdf5Calls& h5, hid_t root) {
  if (!has_attribute(root, "shard_index") && !has_attribute(root, "shard_count")) return {};
  const auto index = read_number_attribute<std::int64_t>(h5, root, "shard_index");
  const auto count = read_number_attribute<std::int64_t>(h5, root, "shard_count");
  // A shard i of n has 0 <= i < n (`run --shard` refuses anything else).
  if (count < 1 || count > std::numeric_limits<std::int32_t>::max() || index < 0 ||
      index >= count) {
    damaged(h5, "shard_index " + std::to_string(index) + " of shard_count " +
                    std::to_string(count) + " is not a shard (0 <= index < count)");
  }
  return {static_cast<std::uint32_t>(index), static_cast<std::uint32_t>(count)};
}

/// A virtual merge's shard count (root attribute virtual_shards, `merge --virtual`); 0 for a
/// file that holds its rows.
inline std::uint32_t stored_virtual_shards(const Hdf5Calls& h5, hid_t root) {
  if (!has_attribute(root, "virtual_shards")) return 0;
  const auto count = read_number_attribute<std::int64_t>(h5, root, "virtual_shards");
  if (count < 1 || count > std::numeric_limits<std::int32_t>::max()) {
    damaged(h5, "virtual_shards " + std::to_string(count) + " is not a count of shards");
  }
  return static_cast<std::uint32_t>(count);
}

}  // namespace oddsweep::h5io
