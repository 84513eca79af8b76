// The /calibration group: written from a fit, copied from another file, read back for the
// comparisons of merge and search (layout: ResultWriter::write_calibration in store.hpp).
#include "writer_impl.hpp"

#include "calibrate.hpp"

#include <hdf5.h>

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <numeric>
#include <optional>
#include <span>
#include <string>
#include <utility>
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
  // One 1-D subgroup: an index scale and the datasets along it. Each dataset's long_name is
  // a short label, its sentence (when the label is not the whole of it) the description.
  const auto indexed = [&](const std::string& name, const std::string& dimension, std::size_t count,
                           const std::string& label, const std::string& meaning) {
    Group subgroup = create_group(h5, g, name);
    std::vector<Dataset> scale;
    scale.push_back(create_index_scale(h5, subgroup.get(), dimension, count));
    describe(h5, scale.back().get(), Description("1", label, meaning));
    return std::pair(std::move(subgroup), std::move(scale));
  };
  // Named members, not structured bindings: clang 14 (the fuzzing build) cannot capture those.
  const auto parameter_group = indexed("parameters", "parameter", c.parameters.size(),
                                       "fitted symbol", "index of the fitted symbol");
  const Group& parameters = parameter_group.first;
  const std::vector<Dataset>& parameter_scale = parameter_group.second;
  const std::array<hsize_t, 1> parameter_dims{c.parameters.size()};
  std::vector<std::string> parameter_units;
  for (const auto& p : c.parameters) parameter_units.push_back(p.units);
  const std::string value_units = common_units(parameter_units, "units");
  const auto along_parameter = [&](const std::string& name, const std::string& units,
                                   const std::string& long_name, const std::string& description,
                                   auto value_of) {
    write_described(h5, parameters.get(), name, string_type.get(), parameter_dims, parameter_scale,
                    units, long_name, values_of(c.parameters, value_of), false, description);
  };
  using Fitted = CalibratedValue;
  along_parameter("name", "1", "fitted symbol", "the study symbol the fit adjusts",
                  [](const Fitted& p) { return p.name; });
  along_parameter("units", "1", "units of the symbol", "", [](const Fitted& p) { return p.units; });
  along_parameter("value", value_units, "fitted value", "the value of least loss found",
                  [](const Fitted& p) { return p.value; });
  along_parameter("start", value_units, "start of the fit", "",
                  [](const Fitted& p) { return p.start; });
  along_parameter("lower", value_units, "lower bound of the fit", "",
                  [](const Fitted& p) { return p.lower; });
  along_parameter("upper", value_units, "upper bound of the fit", "",
                  [](const Fitted& p) { return p.upper; });
  along_parameter("at_bound", "1", "fit at a bound",
                  "-1 on the lower bound, +1 on the upper, 0 inside",
                  [&](const Fitted& p) { return static_cast<std::int8_t>(p.at_bound); });

  const auto target_group =
      indexed("targets", "target", c.targets.size(), "target", "index of the target");
  const Group& targets = target_group.first;
  const std::vector<Dataset>& target_scale = target_group.second;
  const std::array<hsize_t, 1> target_dims{c.targets.size()};
  std::vector<std::string> observable_units;
  for (const auto& t : c.targets) {
    observable_units.push_back(symbol_description(descriptions, t.target.observable).units);
  }
  const std::string target_units = common_units(observable_units, "each observable's units");
  const auto along_target = [&](hid_t parent, const std::string& name, const std::string& units,
                                const std::string& long_name, const std::string& description,
                                auto value_of) {
    std::vector<std::size_t> target_indices(c.targets.size());  // not views::iota: clang 14
    std::iota(target_indices.begin(), target_indices.end(), std::size_t{0});
    write_described(h5, parent, name, string_type.get(), target_dims, target_scale, units,
                    long_name, values_of(target_indices, value_of), false, description);
  };
  const auto& t = c.targets;
  const hid_t tg = targets.get();
  along_target(tg, "observable", "1", "observable matched", "",
               [&](std::size_t k) { return t[k].target.observable; });
  along_target(tg, "source", "1", "source of the target",
               "where the target is given (file:line[:column])",
               [&](std::size_t k) { return t[k].target.source; });
  along_target(tg, "value", target_units, "target value", "the value wanted of the observable",
               [&](std::size_t k) { return t[k].target.value; });
  along_target(tg, "sigma", target_units, "scale of the residual", "",
               [&](std::size_t k) { return t[k].target.sigma; });
  along_target(tg, "fitted", target_units, "observable at the fit", "",
               [&](std::size_t k) { return t[k].value; });
  along_target(tg, "residual", "1", "scaled residual", "(fitted - value) / sigma",
               [&](std::size_t k) { return t[k].residual; });
  const Group conditions = create_group(h5, tg, "conditions");
  for (std::size_t s = 0; s < c.condition_names.size(); ++s) {
    const std::string& symbol = c.condition_names[s];
    const Description d = symbol_description(descriptions, symbol);
    along_target(conditions.get(), symbol, d.units, d.long_name,
                 "value of " + symbol + " in each target's run" +
                     (d.description.empty() ? "" : ": " + d.description),
                 [&](std::size_t k) { return c.conditions[k][s]; });
  }

  auto [history, history_scales] =
      indexed("history", "evaluation", c.history_loss.size(), "loss evaluation",
              "index of the loss evaluation, in order");
  const std::array<hsize_t, 1> evaluations{c.history_loss.size()};
  write_described(h5, history.get(), "loss", string_type.get(), evaluations, history_scales, "1",
                  "loss", c.history_loss, false, "loss at each evaluation, in order");
  history_scales.push_back(Dataset{h5.id(H5Dopen2(g, "parameters/parameter", H5P_DEFAULT),
                                         "open calibration/parameters/parameter")});
  const std::array<hsize_t, 2> trials{c.history_loss.size(), c.parameters.size()};
  std::vector<double> values;
  for (const auto& row : c.history_values) values.insert(values.end(), row.begin(), row.end());
  write_described(h5, history.get(), "values", string_type.get(), trials, history_scales,
                  value_units, "trial values", values, false,
                  "the fitted symbols' values at each evaluation");
}

void ResultWriter::copy_calibration(const std::string& source) {
  impl_->check_first_write("calibration");
  QuietHdf5 quiet;
  const OpenedResults from(source);
  if (H5Lexists(from.file.get(), "calibration", H5P_DEFAULT) <= 0) {
    from.h5.reject("has no /calibration group", "give the file of a run of a calibrated study");
  }
  impl_->copy_group(from, source, "calibration");
}

std::optional<StoredCalibration> read_stored_calibration(const std::string& path) {
  QuietHdf5 quiet;
  const OpenedResults results(path);
  const Hdf5Calls& h5 = results.h5;
  if (H5Lexists(results.file.get(), "calibration", H5P_DEFAULT) <= 0) return std::nullopt;
  const Group group{
      h5.id(H5Gopen2(results.file.get(), "calibration", H5P_DEFAULT), "open /calibration")};
  const Group parameters{
      h5.id(H5Gopen2(group.get(), "parameters", H5P_DEFAULT), "open /calibration/parameters")};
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
