// The /calibration group: written from a fit, copied from another file, read back for the
// comparisons of merge and search (layout: ResultWriter::write_calibration in store.hpp).
#include "writer_impl.hpp"

#include "calibrate.hpp"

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
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace oddsweep {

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
