// The calibrate block of a study and its targets' data file (CSV): the schema of what the
// calibration (calibrate.hpp) fits, read with the rest of the study so that its problems too
// are reported before any work.
#include "study_reader.hpp"

#include "plan.hpp"

#include <muParser.h>
#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <string_view>

namespace oddsweep {

namespace {

/// The algorithms a calibration may name (NLopt's names, without the NLOPT_ prefix): local,
/// derivative-free, and honouring bounds, which is what a fit of a smooth (or piecewise
/// smooth, for the absolute loss) loss of a few parameters needs. Not COBYLA: its linear models
/// crawl along the curved valleys of a least-squares loss (on the two-parameter oscillator fit
/// of tests/engine/test_calibrate.cpp it had not reached xtol_rel = 1e-9 after 2000
/// evaluations, where BOBYQA needs 109, Nelder-Mead 146 and Subplex 333).
const std::vector<std::string> kCalibrationAlgorithms = {"LN_BOBYQA", "LN_NELDERMEAD", "LN_SBPLX"};

}  // namespace

const std::vector<std::string>& calibration_algorithms() { return kCalibrationAlgorithms; }

namespace study_reading {

// ---- calibrate ----------------------------------------------------------------------------

CalibrationParameter StudyReader::read_calibrated(const Entry& entry) const {
  const std::string& name = entry.name;
  const int index = model_->parameter_index(name);
  if (derived_.count(name) > 0) {
    entry.key.fail("is " + declared_as(name) + ": calibrate a symbol it is derived from");
  }
  if (axes_.count(name) > 0) {
    entry.key.fail("is " + declared_as(name) +
                   ": the sweep sets it in every job, so a fitted value could not be applied "
                   "(set it per target with at)");
  }
  if (index < 0 && constants_.count(name) == 0) {
    refuse_former_name(entry.key, name);
    std::vector<std::string> calibratable;
    for (const auto& p : model_->parameters) {
      if (derived_.count(p.name) == 0 && axes_.count(p.name) == 0 && !p.integer) {
        calibratable.push_back(p.name);
      }
    }
    for (const auto& [constant, value] : study_.constants) calibratable.push_back(constant);
    entry.key.fail(unknown_name("unknown symbol", name, "calibratable", calibratable));
  }
  if (index >= 0 && model_->parameters[static_cast<std::size_t>(index)].integer) {
    entry.key.fail("is an integer parameter: a calibration needs a continuous one");
  }

  // [lower, upper], or {bounds: [lower, upper], start: x}.
  CalibrationParameter parameter;
  parameter.name = name;
  const bool bounds_only = entry.value.node().IsSequence();
  std::optional<Map> settings;
  if (!bounds_only) settings.emplace(entry.value, &kCalibratedKeys);
  const Located& bounds =
      bounds_only ? entry.value
                  : settings->require("bounds", "[lower, upper] of the fitted value").value;
  const std::vector<double> ends = numbers(bounds, 2, "[lower, upper]");
  parameter.lower = ends[0];
  parameter.upper = ends[1];
  if (!(parameter.lower < parameter.upper)) {
    bounds.fail("needs lower < upper, got [" + format_number(parameter.lower) + ", " +
                format_number(parameter.upper) + "]");
  }
  if (index >= 0) {
    check_parameter_values(bounds, model_->parameters[static_cast<std::size_t>(index)], ends);
  }
  const std::string range =
      "[" + format_number(parameter.lower) + ", " + format_number(parameter.upper) + "]";
  const Entry* start = bounds_only ? nullptr : settings->find("start");
  if (start != nullptr) {
    parameter.start = number(start->value);
    if (parameter.start < parameter.lower || parameter.start > parameter.upper) {
      start->value.fail(format_number(parameter.start) + " is outside the bounds " + range +
                        " of the fit");
    }
  } else {
    parameter.start = study_value(study_, *model_, name);
    if (parameter.start < parameter.lower || parameter.start > parameter.upper) {
      const std::string origin = fixed_.count(name) + constants_.count(name) > 0
                                     ? declared_as(name)
                                     : std::string("the model's default");
      entry.key.fail("starts at its value in the study, " + format_number(parameter.start) + " (" +
                     origin + "), which is outside the bounds " + range + ": give a start");
    }
  }
  return parameter;
}

std::string StudyReader::condition_problem(const std::string& name) const {
  if (const auto fitted = calibrated_.find(name); fitted != calibrated_.end()) {
    return "is calibrated (line " + std::to_string(fitted->second.line()) +
           "): its value comes from the fit";
  }
  if (derived_.count(name) > 0) {
    return "is " + declared_as(name) + ": set a symbol it is derived from";
  }
  if (model_->parameter_index(name) >= 0 || constants_.count(name) > 0 || axes_.count(name) > 0) {
    return {};
  }
  std::vector<std::string> symbols;
  for (const auto& p : model_->parameters) {
    if (derived_.count(p.name) == 0 && calibrated_.count(p.name) == 0) symbols.push_back(p.name);
  }
  for (const auto& [constant, value] : study_.constants) {
    if (calibrated_.count(constant) == 0) symbols.push_back(constant);
  }
  symbols.insert(symbols.end(), pseudo_axes_.begin(), pseudo_axes_.end());
  return unknown_name("is not a symbol of the study", name, "symbols", symbols);
}

std::string StudyReader::condition_value_problem(const std::string& name, double value) const {
  const int index = model_->parameter_index(name);
  if (index < 0) return {};
  const std::string problem =
      parameter_value_problem(model_->parameters[static_cast<std::size_t>(index)], value);
  return problem.empty() ? problem : format_number(value) + " " + problem;
}

CalibrationTarget StudyReader::read_target(const Located& at) const {
  const Map target(at, &kTargetKeys);
  CalibrationTarget t;
  t.source = "study line " + std::to_string(at.line()) + ", column " + at.column();
  t.observable = member_of(target.require("observable", "the observable to match").value,
                           model_->observables, "observables", model_->name);
  t.value = number(target.require("value", "the value the observable should take").value);
  if (const Entry* sigma = target.find("sigma")) t.sigma = positive(sigma->value);
  if (const Entry* conditions = target.find("at")) {
    const Map symbols(conditions->value, nullptr);
    for (const Entry& symbol : symbols.entries()) {
      const std::string problem = condition_problem(symbol.name);
      if (!problem.empty()) symbol.key.fail(problem);
      const double value = number(symbol.value);
      const std::string bad_value = condition_value_problem(symbol.name, value);
      if (!bad_value.empty()) symbol.value.fail(bad_value);
      t.at.emplace_back(symbol.name, value);
    }
  }
  for (const Axis& axis : study_.axes) {
    const bool given =
        std::any_of(t.at.begin(), t.at.end(), [&](const auto& c) { return c.first == axis.name; });
    if (!given) {
      at.fail("sets no value for the swept axis " + axis.name +
              " (add it under at: each target is one run of the model)");
    }
  }
  return t;
}

/// One field of a line of a data file, blanks trimmed, and its 1-based column.
struct Field {
  std::string text;
  std::size_t column = 1;
};

std::vector<Field> split_fields(const std::string& line) {
  std::vector<Field> fields;
  std::size_t begin = 0;
  for (;;) {
    const std::size_t end = std::min(line.find(',', begin), line.size());
    std::size_t first = line.find_first_not_of(" \t", begin);
    if (first == std::string::npos || first > end) first = end;
    std::size_t last = end;
    while (last > first && (line[last - 1] == ' ' || line[last - 1] == '\t')) --last;
    fields.push_back({line.substr(first, last - first), first + 1});
    if (end == line.size()) return fields;
    begin = end + 1;
  }
}

// The data file (configs/README.md, calibrate): comma-separated, one target per row; the
// header names the columns: observable, value, optionally sigma, and one column per condition
// symbol. Blank lines and lines starting with # are skipped. Messages point into the file.
void StudyReader::read_target_data(const Located& at, CalibrationSpec& spec) const {
  spec.data = text(at);
  if (spec.data.empty()) at.fail("empty path");
  std::filesystem::path path(spec.data);
  if (path.is_relative()) path = std::filesystem::path(file_).parent_path() / path;
  const std::string file = path.lexically_normal().string();
  std::string contents;
  const std::string unreadable = read_regular_file(file, kMaxInputFileBytes, contents);
  if (!unreadable.empty()) {
    at.fail("cannot open the data file " + file + " (" + unreadable +
            "; a relative path starts at the study file's folder)");
  }
  spec.data_sha256 = sha256_hex(contents);

  const auto fail = [&](std::size_t line, std::size_t column, const std::string& key,
                        const std::string& what) {
    throw StudyError(excerpt(file + ":" + std::to_string(line) + ":" + std::to_string(column) +
                                 ": calibrate.data" + (key.empty() ? "" : "." + key) + ": " + what,
                             kMaxMessage));
  };
  std::istringstream lines(contents);
  std::string line;
  std::size_t number_of_line = 0;
  std::vector<std::string> columns;
  std::size_t rows = 0;
  while (std::getline(lines, line)) {
    ++number_of_line;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const std::size_t first = line.find_first_not_of(" \t");
    if (first == std::string::npos || line[first] == '#') continue;
    const std::vector<Field> fields = split_fields(line);
    if (columns.empty()) {  // the header
      for (const Field& field : fields) {
        if (field.text.empty()) fail(number_of_line, field.column, "", "empty column name");
        const auto seen = std::find(columns.begin(), columns.end(), field.text);
        if (seen != columns.end()) {
          fail(number_of_line, field.column, "",
               "column '" + excerpt(field.text) + "' appears twice (first as column " +
                   std::to_string(seen - columns.begin() + 1) + ")");
        }
        if (!contains(kDataColumns, field.text)) {
          const std::string problem = condition_problem(field.text);
          if (!problem.empty()) {
            fail(number_of_line, field.column, "",
                 "column '" + excerpt(field.text) + "' " + problem);
          }
        }
        columns.push_back(field.text);
      }
      for (const char* required : {"observable", "value"}) {
        if (!contains(columns, required)) {
          fail(number_of_line, 1, "",
               std::string("the header has no column '") + required +
                   "' (columns: " + excerpt(join(columns), 2 * kMaxExcerpt) +
                   "; a data file has observable, value, optionally sigma, "
                   "and one column per symbol set for the row's run)");
        }
      }
      for (const Axis& axis : study_.axes) {
        if (!contains(columns, axis.name)) {
          fail(number_of_line, 1, "",
               "no column for the swept axis " + axis.name +
                   " (each row is one run of the "
                   "model: add the column)");
        }
      }
      continue;
    }
    if (fields.size() != columns.size()) {
      fail(number_of_line, 1, "",
           "has " + std::to_string(fields.size()) + " fields, the header has " +
               std::to_string(columns.size()));
    }
    CalibrationTarget target;
    target.source = spec.data + ":" + std::to_string(number_of_line);
    for (std::size_t c = 0; c < columns.size(); ++c) {
      const Field& field = fields[c];
      if (columns[c] == "observable") {
        target.observable = field.text;
        const std::string problem =
            membership_problem(field.text, model_->observables, "observables", model_->name);
        if (!problem.empty()) fail(number_of_line, field.column, columns[c], problem);
        continue;
      }
      double value = 0;
      const NumberSyntax syntax = parse_number(field.text, value);
      if (syntax != NumberSyntax::ok) {
        fail(number_of_line, field.column, columns[c],
             number_problem(syntax, field.text, "'" + excerpt(field.text) + "'"));
      }
      if (columns[c] == "value") {
        target.value = value;
      } else if (columns[c] == "sigma") {
        if (!(value > 0)) {
          fail(number_of_line, field.column, columns[c],
               "must be positive, got " + format_number(value));
        }
        target.sigma = value;
      } else {
        const std::string problem = condition_value_problem(columns[c], value);
        if (!problem.empty()) fail(number_of_line, field.column, columns[c], problem);
        target.at.emplace_back(columns[c], value);
      }
    }
    spec.targets.push_back(std::move(target));
    ++rows;
  }
  if (rows == 0) {
    at.fail("the data file " + file +
            " holds no target rows (a header line, then one line "
            "per target)");
  }
}

void StudyReader::read_calibrate(const Map& top) {
  const Entry* entry = top.find("calibrate");
  if (entry == nullptr) return;
  const Map calibrate(entry->value, &kCalibrateKeys);
  CalibrationSpec spec;

  const Entry& parameters =
      calibrate.require("parameters", "the symbols fitted, each with its bounds");
  const Map fitted(parameters.value, nullptr);
  if (fitted.entries().empty()) parameters.value.fail("empty map: name the symbols to fit");
  for (const Entry& parameter : fitted.entries()) {
    spec.parameters.push_back(read_calibrated(parameter));
    calibrated_.emplace(parameter.name, parameter.key);
  }

  const Entry* targets = calibrate.find("targets");
  if (targets != nullptr) {
    const std::vector<Located> listed = items(targets->value);
    if (listed.empty()) targets->value.fail("empty list (leave the key out to use only data)");
    for (const Located& target : listed) spec.targets.push_back(read_target(target));
  }
  const Entry* data = calibrate.find("data");
  if (data != nullptr) read_target_data(data->value, spec);
  if (targets == nullptr && data == nullptr) {
    entry->value.fail("needs targets, a data file or both (what the fit should reproduce)");
  }
  if (spec.targets.size() < spec.parameters.size()) {
    entry->value.fail(std::to_string(spec.parameters.size()) + " symbols are fitted to " +
                      std::to_string(spec.targets.size()) +
                      " target(s): the fit would be underdetermined (give at least one target "
                      "per fitted symbol)");
  }

  if (const Entry* loss = calibrate.find("loss")) {
    spec.loss = choice(loss->value, kLossNames) == 0 ? CalibrationLoss::least_squares
                                                     : CalibrationLoss::absolute;
  }
  if (const Entry* algorithm = calibrate.find("algorithm")) {
    spec.algorithm = calibration_algorithms()[choice(algorithm->value, calibration_algorithms())];
  }
  if (const Entry* xtol = calibrate.find("xtol_rel")) spec.xtol_rel = positive(xtol->value);
  if (const Entry* ftol = calibrate.find("ftol_abs")) spec.ftol_abs = positive(ftol->value);
  if (const Entry* evaluations = calibrate.find("max_evaluations")) {
    spec.max_evaluations = static_cast<int>(integer(evaluations->value, 1, 1'000'000));
  }
  if (const Entry* apply = calibrate.find("apply")) spec.apply = boolean(apply->value);
  study_.calibration = std::move(spec);
}

}  // namespace study_reading

}  // namespace oddsweep
