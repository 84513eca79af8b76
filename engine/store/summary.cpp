// `oddsweep info`: the human-readable summary of a results file, and the same as JSON
// (`info --json`, docs/json.md).
#include "json.hpp"
#include "layout.hpp"
#include "store.hpp"

#include <hdf5.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <map>
#include <optional>
#include <span>
#include <sstream>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

namespace oddsweep {

using namespace h5io;

namespace {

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
  const Group parameters{
      h5.id(H5Gopen2(group.get(), "parameters", H5P_DEFAULT), "open /calibration/parameters")};
  std::vector<std::string> names;
  for_each_block<char*>(h5, parameters.get(), "name", utf8_string_type(h5).get(),
                        [&](std::span<char* const> b) {
                          for (char* s : b) {
                            names.emplace_back(s ? s : "");
                            H5free_memory(s);
                          }
                        });
  std::vector<double> values;
  for_each_block<double>(
      h5, parameters.get(), "value", H5T_NATIVE_DOUBLE,
      [&](std::span<const double> b) { values.insert(values.end(), b.begin(), b.end()); });
  out << "calibration:";
  for (std::size_t k = 0; k < names.size() && k < values.size(); ++k) {
    out << (k ? ", " : " ") << names[k] << " = " << summary_number(values[k]);
  }
  const hid_t g = group.get();
  const std::string message = read_text_attribute(h5, g, "message");
  out << " (" << read_text_attribute(h5, g, "nlopt_result") << ", "
      << read_number_attribute<std::int64_t>(h5, g, "evaluations") << " evaluations; "
      << (read_number_attribute<std::int8_t>(h5, g, "applied") ? "applied" : "not applied") << ")"
      << (message.empty() ? "" : "\n             " + message) << "\n";
}

/// "refined:     412 jobs in 4 level(s) on regime (class), 395 ok: depth 4 reached; the uniform
/// grid of the final cell size has 5055 jobs (12.3x the 412 + 8 run)".
void summarize_refined(const Hdf5Calls& h5, hid_t file, std::uint64_t grid_jobs,
                       std::ostream& out) {
  const Group group{h5.id(H5Gopen2(file, "refined", H5P_DEFAULT), "open /refined")};
  const hid_t g = group.get();
  std::uint64_t jobs = 0, ok = 0;
  for_each_block<std::int32_t>(h5, g, "status", H5T_NATIVE_INT32,
                               [&](std::span<const std::int32_t> b) {
                                 jobs += b.size();
                                 for (std::int32_t code : b) ok += code == 0;
                               });
  const auto levels = read_number_attribute<std::int64_t>(h5, g, "levels");
  out << "refined:     " << jobs << " jobs in " << levels << " level(s) on "
      << read_text_attribute(h5, g, "observable") << " (" << read_text_attribute(h5, g, "criterion")
      << "), " << ok << " ok: " << read_text_attribute(h5, g, "stop_reason");
  if (read_number_attribute<std::int8_t>(h5, g, "ran") != 0) {
    // The cells of the last level are 2^levels times finer along each refined axis.
    const std::vector<std::string> refined = split_words(read_text_attribute(h5, g, "axes"));
    double uniform = 1;
    for (const auto& axis : split_words(read_text_attribute(h5, file, "axes"))) {
      const auto n = static_cast<double>(BlockReader(h5, file, axis).size());
      uniform *= std::find(refined.begin(), refined.end(), axis) != refined.end()
                     ? (n - 1) * std::ldexp(1.0, static_cast<int>(levels)) + 1
                     : n;
    }
    const double run = static_cast<double>(jobs + grid_jobs);
    out << "; the uniform grid of the final cell size has " << summary_number(uniform) << " jobs ("
        << summary_number(uniform / run) << "x the " << jobs << " + " << grid_jobs << " run)";
  }
  out << "\n";
}

/// A dataset of flags (int8) whole: one byte a threshold point.
std::vector<std::int8_t> read_flags(const Hdf5Calls& h5, hid_t parent, const std::string& name) {
  std::vector<std::int8_t> flags;
  for_each_block<std::int8_t>(
      h5, parent, name, H5T_NATIVE_INT8,
      [&](std::span<const std::int8_t> b) { flags.insert(flags.end(), b.begin(), b.end()); });
  return flags;
}

/// The range of a dataset over the points where `where` is 1.
Range range_where(const Hdf5Calls& h5, hid_t parent, const std::string& name,
                  const std::vector<std::int8_t>& where) {
  Range range;
  for_each_block<double>(h5, parent, name, H5T_NATIVE_DOUBLE, [&](std::span<const double> b) {
    for (double v : b) {
      const bool counted = range.count < where.size() && where[range.count] == 1;
      ++range.count;
      if (!counted || !std::isfinite(v)) continue;
      ++range.finite;
      range.min = std::min(range.min, v);
      range.max = std::max(range.max, v);
    }
  });
  return range;
}

/// The message of the first point whose flag `found` is not 1, and its index.
std::pair<std::uint64_t, std::string> first_not_found(const Hdf5Calls& h5, hid_t parent,
                                                      const std::vector<std::int8_t>& found) {
  std::uint64_t index = 0;
  std::optional<std::pair<std::uint64_t, std::string>> first;
  for_each_block<char*>(h5, parent, "message", utf8_string_type(h5).get(),
                        [&](std::span<char* const> b) {
                          for (char* s : b) {
                            if (!first && (index >= found.size() || found[index] != 1)) {
                              first.emplace(index, s ? s : "");
                            }
                            ++index;
                            H5free_memory(s);
                          }
                        });
  return first.value_or(std::pair<std::uint64_t, std::string>{0, ""});
}

/// The /threshold group: p* over the points found only (a point not found stores NaN, and
/// older files 0, in what it has not), how many were not found and the first one's reason.
void summarize_threshold(const Hdf5Calls& h5, hid_t file, std::ostream& out) {
  const Group group{h5.id(H5Gopen2(file, "threshold", H5P_DEFAULT), "open /threshold")};
  const hid_t g = group.get();
  const std::string parameter = read_text_attribute(h5, g, "parameter");
  const std::string units = dataset_units(h5, g, "value");
  const std::vector<std::int8_t> found = read_flags(h5, g, "found");
  const std::vector<std::int8_t> hopf = read_flags(h5, g, "hopf");
  const Range value = range_where(h5, g, "value", found);
  const auto points = static_cast<std::uint64_t>(found.size());
  const auto found_count = static_cast<std::uint64_t>(std::count(found.begin(), found.end(), 1));
  const std::uint64_t missed = points - found_count;
  out << "threshold:   " << parameter << " by " << read_text_attribute(h5, g, "criterion") << " ("
      << read_text_attribute(h5, g, "algorithm") << "): ";
  if (points == 1) {
    if (found_count == 1) {
      out << parameter << "* = " << summary_number(value.min) << " " << units << "\n";
    } else {
      out << "not found: " << first_not_found(h5, g, found).second << "\n";
    }
  } else {
    out << found_count << " of " << points << " points found";
    if (missed > 0) out << " (" << missed << " not found)";
    if (value.finite > 0) {
      out << ", " << parameter << "* in [" << summary_number(value.min) << ", "
          << summary_number(value.max) << "] " << units;
    }
    out << "\n";
    if (missed > 0) {
      const auto [index, message] = first_not_found(h5, g, found);
      out << "             first not found: point " << index << " (row-major over the curve "
          << "axes): " << message << "\n";
    }
  }
  std::vector<std::int8_t> hopf_found(hopf.size(), 0);
  for (std::size_t i = 0; i < hopf.size() && i < found.size(); ++i) {
    hopf_found[i] = hopf[i] == 1 && found[i] == 1 ? 1 : 0;
  }
  const auto hopf_points =
      static_cast<std::uint64_t>(std::count(hopf_found.begin(), hopf_found.end(), 1));
  const Range frequency = range_where(h5, g, "frequency", hopf_found);
  if (hopf_points > 0 && frequency.finite > 0) {
    const std::string low = summary_number(frequency.min), high = summary_number(frequency.max);
    out << "             Hopf bifurcation at " << hopf_points << " point(s), frequency " << low
        << (high == low ? "" : ".." + high) << " rad/s\n";
  }
  const std::string note = read_text_attribute(h5, g, "note");
  if (!note.empty()) out << "             note: " << note << "\n";
}

/// Adds the message of each failed job (status neither ok nor not_run, as `run` counts them)
/// of a table of jobs to `failed`: the grid's at the root (row i is job i), or a shard's or
/// /refined's (its
/// `job` dataset names each row's job). Reads one chunk at a time, keeping the failed rows only.
void collect_failures(const Hdf5Calls& h5, hid_t parent, bool rows_named,
                      std::unordered_map<std::uint64_t, std::string>& failed) {
  std::vector<std::uint64_t> rows;
  std::uint64_t row = 0;
  for_each_block<std::int32_t>(h5, parent, "status", H5T_NATIVE_INT32,
                               [&](std::span<const std::int32_t> b) {
                                 for (std::int32_t code : b) {
                                   const auto status = static_cast<JobStatus>(code);
                                   if (status != JobStatus::ok && status != JobStatus::not_run) {
                                     rows.push_back(row);
                                   }
                                   ++row;
                                 }
                               });
  std::vector<std::uint64_t> jobs = rows;
  if (rows_named) {
    row = 0;
    std::size_t next = 0;
    for_each_block<std::int64_t>(h5, parent, "job", H5T_NATIVE_INT64,
                                 [&](std::span<const std::int64_t> b) {
                                   for (std::int64_t job : b) {
                                     if (next < rows.size() && rows[next] == row) {
                                       jobs[next++] = static_cast<std::uint64_t>(job);
                                     }
                                     ++row;
                                   }
                                 });
  }
  row = 0;
  std::size_t next = 0;
  for_each_block<char*>(h5, parent, "message", utf8_string_type(h5).get(),
                        [&](std::span<char* const> b) {
                          for (char* s : b) {
                            if (next < rows.size() && rows[next] == row) {
                              failed[jobs[next++]] = s ? s : "";
                            }
                            ++row;
                            H5free_memory(s);
                          }
                        });
}

/// Status name -> count over the root's jobs, in code order (codes the table does not know:
/// "code N"), and the job count.
std::vector<std::pair<std::string, std::uint64_t>> status_counts(const Hdf5Calls& h5, hid_t root,
                                                                 std::uint64_t& jobs) {
  jobs = 0;
  std::map<std::int32_t, std::uint64_t> counted;
  for_each_block<std::int32_t>(h5, root, "status", H5T_NATIVE_INT32,
                               [&](std::span<const std::int32_t> b) {
                                 jobs += b.size();
                                 for (std::int32_t code : b) ++counted[code];
                               });
  std::vector<std::pair<std::string, std::uint64_t>> counts;
  for (const auto& [code, name] : status_table()) {
    const auto found = counted.find(code);
    if (found == counted.end()) continue;
    counts.emplace_back(name, found->second);
    counted.erase(found);
  }
  for (const auto& [code, n] : counted) counts.emplace_back("code " + std::to_string(code), n);
  return counts;
}

/// A range's smallest and largest finite values, null where it has none.
void json_range(JsonWriter& json, const Range& range) {
  json.key("finite").value(range.finite);
  json.key("min").value(range.finite > 0 ? range.min : std::nan(""));
  json.key("max").value(range.finite > 0 ? range.max : std::nan(""));
}

}  // namespace

std::string summarize_results_json(const std::string& path) {
  QuietHdf5 quiet;
  const OpenedResults results(path);
  const Hdf5Calls& h5 = results.h5;
  const hid_t root = results.file.get();
  const auto text = [&](const std::string& name) { return read_text_attribute(h5, root, name); };
  const auto number = [&](const char* name) {
    return read_number_attribute<double>(h5, root, name);
  };
  JsonWriter json;
  json.begin_object();
  json.key("schema").value("oddsweep.info/1");
  json.key("results").value(path);
  json.key("study").value(text("study"));
  json.key("study_sha256").value(text("study_sha256"));
  json.key("model").value(text("model"));
  json.key("description").value(text("description"));
  json.key("engine").begin_object();
  json.key("version").value(text("engine_version"));
  json.key("git_commit").value(text("git_commit"));
  json.key("hdf5").value(text("hdf5_version"));
  json.key("sundials").value(text("sundials_version"));
  json.end_object();
  json.key("integrator").begin_object();
  json.key("method").value(text("method"));
  json.key("linear_solver").value(text("linear_solver"));
  json.key("rtol").value(number("rtol"));
  json.key("atol").value(number("atol"));
  json.key("t_end").value(number("t_end"));
  json.end_object();
  std::uint64_t jobs = 0;
  const auto counts = status_counts(h5, root, jobs);
  json.key("jobs").value(jobs);
  const Shard shard = stored_shard(h5, root);
  if (shard.count > 1) {
    json.key("shard").begin_object().key("index").value(std::uint64_t{shard.index});
    json.key("count").value(std::uint64_t{shard.count}).end_object();
  }
  if (const std::uint32_t shards = stored_virtual_shards(h5, root); shards > 0) {
    json.key("virtual_shards").value(std::uint64_t{shards});
  }
  json.key("combine").value(text("combine"));
  json.key("axes").begin_array();
  for (const auto& axis : split_words(text("axes"))) {
    const Range range = value_range(h5, root, axis);
    json.begin_object().key("name").value(axis).key("values").value(range.count);
    json.key("units").value(dataset_units(h5, root, axis));
    json_range(json, range);
    json.end_object();
  }
  json.end_array();
  json.key("observables").begin_array();
  for (const auto& name : split_words(text("observables"))) {
    const Range range = value_range(h5, root, name);
    json.begin_object().key("name").value(name).key("units").value(dataset_units(h5, root, name));
    json_range(json, range);
    json.end_object();
  }
  json.end_array();
  json.key("status").begin_object();
  for (const auto& [name, n] : counts) json.key(name).value(n);
  json.end_object();
  std::unordered_map<std::uint64_t, std::string> failed;
  collect_failures(h5, root, shard.count > 1, failed);
  if (H5Lexists(root, "refined", H5P_DEFAULT) > 0) {
    const Group refined{h5.id(H5Gopen2(root, "refined", H5P_DEFAULT), "open /refined")};
    const hid_t g = refined.get();
    collect_failures(h5, g, true, failed);
    std::uint64_t refined_jobs = 0, ok = 0;
    for_each_block<std::int32_t>(h5, g, "status", H5T_NATIVE_INT32,
                                 [&](std::span<const std::int32_t> b) {
                                   refined_jobs += b.size();
                                   for (std::int32_t code : b) ok += code == 0;
                                 });
    json.key("refined").begin_object();
    json.key("jobs").value(refined_jobs).key("ok").value(ok);
    json.key("levels").value(read_number_attribute<std::int64_t>(h5, g, "levels"));
    json.key("observable").value(read_text_attribute(h5, g, "observable"));
    json.key("criterion").value(read_text_attribute(h5, g, "criterion"));
    json.key("ran").value(read_number_attribute<std::int8_t>(h5, g, "ran") != 0);
    json.key("stop_reason").value(read_text_attribute(h5, g, "stop_reason"));
    json.end_object();
  }
  std::vector<std::uint64_t> failed_jobs;
  for (const auto& [job, message] : failed) failed_jobs.push_back(job);
  std::sort(failed_jobs.begin(), failed_jobs.end());
  json.key("failed_jobs").begin_array();
  for (const std::uint64_t job : failed_jobs) {
    json.begin_object().key("job").value(job).key("message").value(failed.at(job)).end_object();
  }
  json.end_array();
  if (H5Lexists(root, "threshold", H5P_DEFAULT) > 0) {
    const Group group{h5.id(H5Gopen2(root, "threshold", H5P_DEFAULT), "open /threshold")};
    const hid_t g = group.get();
    const std::vector<std::int8_t> found = read_flags(h5, g, "found");
    std::vector<double> values;
    for_each_block<double>(h5, g, "value", H5T_NATIVE_DOUBLE, [&](std::span<const double> b) {
      values.insert(values.end(), b.begin(), b.end());
    });
    for (std::size_t i = 0; i < values.size(); ++i) {
      if (i >= found.size() || found[i] != 1) values[i] = std::nan("");
    }
    json.key("threshold").begin_object();
    json.key("parameter").value(read_text_attribute(h5, g, "parameter"));
    json.key("criterion").value(read_text_attribute(h5, g, "criterion"));
    json.key("algorithm").value(read_text_attribute(h5, g, "algorithm"));
    json.key("units").value(dataset_units(h5, g, "value"));
    json.key("points").value(static_cast<std::uint64_t>(found.size()));
    json.key("found").value(static_cast<std::uint64_t>(std::count(found.begin(), found.end(), 1)));
    json.key("values").value(values);
    json.end_object();
  }
  if (H5Lexists(root, "provenance", H5P_DEFAULT) > 0) {
    const Group group{h5.id(H5Gopen2(root, "provenance", H5P_DEFAULT), "open /provenance")};
    const hid_t g = group.get();
    json.key("provenance").begin_object();
    for (const char* name : {"user", "host", "started", "finished", "command_line"}) {
      json.key(name);
      if (has_attribute(g, name)) {
        json.value(read_text_attribute(h5, g, name));
      } else {
        json.null();
      }
    }
    json.key("threads");
    if (has_attribute(g, "threads")) {
      json.value(read_number_attribute<std::int64_t>(h5, g, "threads"));
    } else {
      json.null();
    }
    json.end_object();
  }
  json.end_object();
  return json.text();
}

std::string summarize_results(const std::string& path) {
  QuietHdf5 quiet;
  const OpenedResults results(path);
  const Hdf5Calls& h5 = results.h5;
  const hid_t root = results.file.get();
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
  const auto status = status_counts(h5, root, jobs);
  out << "jobs:        " << jobs << " (" << text("combine") << " of " << axes.size() << " axes)\n";
  const Shard shard = stored_shard(h5, root);
  if (shard.count > 1) {
    out << "shard:       " << shard.index << "/" << shard.count << ": the study's jobs "
        << shard.index << " + k x " << shard.count << ", " << jobs << " of "
        << read_number_attribute<std::int64_t>(h5, root, "job_count") << "\n";
  }
  if (const std::uint32_t shards = stored_virtual_shards(h5, root); shards > 0) {
    out << "virtual:     a virtual merge of " << shards
        << " shards (`merge --virtual`): its per-job datasets map the shards' rows, read in "
           "place (each checked: present, this study's, the same run of the same shard)\n";
  }
  if (has_attribute(root, "sample_inputs")) {  // a sampling study: its design (sample.hpp)
    out << "sample:      " << text("sample_method") << ", " << text("sample_design") << ", size "
        << read_number_attribute<std::int64_t>(h5, root, "sample_size") << ", seed "
        << read_number_attribute<std::int64_t>(h5, root, "sample_seed") << "; inputs";
    for (const auto& input : split_words(text("sample_inputs"))) {
      const Range range = value_range(h5, root, input);
      out << " " << input << " in [" << summary_number(range.min) << ", "
          << summary_number(range.max) << "]";
    }
    out << "\n";
  }
  if (!axes.empty()) out << "axes:\n";
  for (const auto& axis : axes) {
    const Range range = value_range(h5, root, axis);
    out << "  " << axis << ": " << range.count << (shard.count > 1 ? " rows" : " values") << " in ["
        << summary_number(range.min) << ", " << summary_number(range.max) << "] "
        << dataset_units(h5, root, axis) << "\n";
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
  out << "status:";
  for (std::size_t k = 0; k < status.size(); ++k) {
    out << (k ? ", " : " ") << status[k].first << " " << status[k].second;
  }
  out << "\n";

  std::unordered_map<std::uint64_t, std::string> failed;
  collect_failures(h5, root, shard.count > 1, failed);
  if (H5Lexists(root, "refined", H5P_DEFAULT) > 0) {
    summarize_refined(h5, root, jobs, out);
    const Group refined{h5.id(H5Gopen2(root, "refined", H5P_DEFAULT), "open /refined")};
    collect_failures(h5, refined.get(), true, failed);
  }
  if (!failed.empty()) out << "failures:    " << failure_report(failed);
  if (H5Lexists(root, "threshold", H5P_DEFAULT) > 0) summarize_threshold(h5, root, out);
  if (H5Lexists(root, "calibration", H5P_DEFAULT) > 0) summarize_calibration(h5, root, out);
  if (H5Lexists(root, "series", H5P_DEFAULT) > 0) {
    const Group series{h5.id(H5Gopen2(root, "series", H5P_DEFAULT), "open /series")};
    const Attribute jobs_attribute{
        h5.id(H5Aopen(series.get(), "jobs", H5P_DEFAULT), "read attribute 'jobs'")};
    const Dataspace jobs_space{h5.id(H5Aget_space(jobs_attribute.get()), "read attribute 'jobs'")};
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
    out << "provenance:  " << (user.empty() ? "" : user + "@") << p("host") << ", " << p("started")
        << " to " << p("finished") << ", " << threads << " threads\n"
        << "command:     " << p("command_line") << "\n";
  }
  return out.str();
}

}  // namespace oddsweep
