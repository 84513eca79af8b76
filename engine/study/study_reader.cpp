// Study files: a YAML document becomes a validated, typed Study. The schema, with an example
// of every feature, is configs/README.md; this file is its one implementation.
//
// The contract is strictness with a precise address. Reading stops at the first problem with
//
//     FILE:LINE:COLUMN: key.path: what is wrong (hint)
//
// LINE and COLUMN are 1-based (yaml-cpp's Mark plus one) and point at the node at fault: the
// key for an unknown, duplicate or misplaced name; the value for a bad value; the key again
// when the value is empty (yaml-cpp marks an empty value at the next token); the enclosing map
// for a missing key. Keys are checked in the order of the schema, not the order of the file,
// so one file always reports the same first problem.
//
// A study speaks of four kinds of names:
//   model parameters  from the model's table: left at their defaults, fixed under
//                     `parameters`, swept, or derived; never two of these;
//   constants         `constants:` pseudo-parameters, never passed to the model (e.g. the drive
//                     ratio xi);
//   pseudo axes       swept names that are not model parameters, pseudo-parameters too;
//   derived           model parameters computed from all of the above by muparser expressions,
//                     in file order, each seeing only the derived parameters before it.
// A model parameter's unit is the model's; `units:` gives those of constants and pseudo axes
// (metadata of the results file, not of the study's identity: it changes no value).
// A pseudo-parameter that no derived expression uses would change nothing a model sees; it is
// an error, which is also how a misspelt parameter name under `sweep` is caught.
//
// Sweep values. For [a, b, n] = linspace, x_i = i (b - a)/(n - 1) + a with x_{n-1} = b set
// exactly, as numpy.linspace; logspace gives 10^x_i for the same x_i, as numpy.logspace; for
// [a, b, step] = range, x_i = a + i ((a + step) - a) for i < ceil((b - a)/step), as
// numpy.arange (the stop is excluded). Generated axes ascend; a reversed one is an error, so a
// typo never silently yields an empty or mirrored sweep.
#include "study_reader.hpp"

#include "identity.hpp"
#include "integrator_names.hpp"
#include "plan.hpp"

#include <muParser.h>
#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <string_view>

namespace oddsweep {

namespace study_reading {

Study StudyReader::read(const std::string& contents) && {
  study_.path = file_;
  study_.text = contents;
  study_.text_sha256 = sha256_hex(contents);

  YAML::Node document;
  std::optional<YAML::Mark> second;
  try {
    second = second_document(contents);
    document = YAML::Load(contents);
  } catch (const YAML::Exception& error) {
    // A tab is no indentation in YAML, and yaml-cpp's words for it name something else
    // ("end of map not found"): the first tab that indents a line, up to the line it stopped
    // at, is named as one.
    YAML::Mark tab;
    bool indenting = true;
    for (std::size_t at = 0; at < contents.size() && tab.line <= error.mark.line; ++at) {
      if (contents[at] != ' ' && contents[at] != '\t') indenting = contents[at] == '\n';
      if (contents[at] == '\t' && indenting) {
        tab.pos = static_cast<int>(at);
        Located(YAML::Node(), "", tab, file_)
            .fail(
                "invalid YAML: a tab character; YAML indents with spaces only (replace the "
                "tab with spaces)");
      }
      if (contents[at] == '\n') {
        ++tab.line;
        tab.column = 0;
      } else {
        ++tab.column;
      }
    }
    Located(YAML::Node(), "", error.mark, file_).fail("invalid YAML: " + error.msg);
  }
  if (second) {
    Located(YAML::Node(), "", *second, file_)
        .fail("a second YAML document starts here; a study file holds one");
  }
  if (document.IsNull()) {
    Located(YAML::Node(), "", YAML::Mark(), file_)
        .fail("the file holds no study (expected a map with the keys " + join(kTopKeys) + ")");
  }
  const Located root(document, "", document.Mark(), file_);
  if (!root.node().IsMap()) {
    root.fail("expected a map with the keys " + join(kTopKeys) + ", got " + describe(root.node()));
  }
  const Map top(root, &kTopKeys);

  read_header(top);
  read_constants(top);
  read_parameters(top);
  read_sweep(top);
  read_combine(top);
  read_sample(top);
  read_derived(top);
  require_pseudo_parameters_used();
  read_units(top);
  read_integrator(top);
  if (const Entry* observables = top.find("observables")) {
    study_.observables =
        members_of(observables->value, model_->observables, "observables", model_->name);
  } else {
    study_.observables = names_of(model_->observables);
  }
  read_record(top);
  read_threshold(top);
  read_calibrate(top);
  read_refine(top);
  read_orbit(top);
  read_lyapunov(top);
  read_output(top);
  check_model_accepts(top);
  study_.sha256 = study_identity(study_);
  return std::move(study_);
}

void StudyReader::read_output(const Map& top) {
  const Entry* output = top.find("output");
  if (output == nullptr) {
    study_.output = "results/" + study_.name + ".h5";
    return;
  }
  study_.output = text(output->value);
  const std::filesystem::path path(study_.output);
  if (study_.output.empty()) output->value.fail("empty path");
  // A study file may come from someone else: its own output stays under the working
  // directory (the command line's --output may name any path).
  if (path.is_absolute()) {
    output->value.fail("'" + study_.output +
                       "' is absolute: a study's output is relative to the "
                       "working directory (give another path with --output)");
  }
  for (const auto& part : path) {
    if (part == "..") {
      output->value.fail("'" + study_.output +
                         "' leaves the working directory: a study's output "
                         "stays under it (give another path with --output)");
    }
  }
  const std::string problem = output_path_problem(study_.output);
  if (!problem.empty()) output->value.fail(problem);
}

void StudyReader::check_model_accepts(const Map& top) const {
  // The points checked: every corner of the box of the axes' extremes (a product sweep holds
  // them all as jobs), or each axis's extremes with the others at their first value when
  // there are too many corners; for a zip sweep the jobs where an axis takes its extremes.
  constexpr std::size_t kMaxCornerAxes = 6;
  const std::vector<Axis>& axes = study_.axes;
  std::vector<std::vector<double>> points;
  std::vector<double> first;
  for (const Axis& axis : axes) first.push_back(axis.values.front());
  points.push_back(first);
  const auto extremes = [](const Axis& axis) {
    const auto [lo, hi] = std::minmax_element(axis.values.begin(), axis.values.end());
    return std::make_pair(static_cast<std::size_t>(lo - axis.values.begin()),
                          static_cast<std::size_t>(hi - axis.values.begin()));
  };
  if (study_.combine == Combine::zip) {
    for (const Axis& axis : axes) {
      const auto [lo, hi] = extremes(axis);
      for (const std::size_t job : {lo, hi}) {
        std::vector<double> point;
        for (const Axis& other : axes) point.push_back(other.values[job]);
        points.push_back(std::move(point));
      }
    }
  } else if (axes.size() <= kMaxCornerAxes) {
    for (std::size_t corner = 0; corner < (std::size_t{1} << axes.size()); ++corner) {
      std::vector<double> point;
      for (std::size_t a = 0; a < axes.size(); ++a) {
        const auto [lo, hi] = extremes(axes[a]);
        point.push_back(axes[a].values[(corner >> a) & 1 ? hi : lo]);
      }
      points.push_back(std::move(point));
    }
  } else {
    for (std::size_t a = 0; a < axes.size(); ++a) {
      const auto [lo, hi] = extremes(axes[a]);
      for (const std::size_t at : {lo, hi}) {
        std::vector<double> point = first;
        point[a] = axes[a].values[at];
        points.push_back(std::move(point));
      }
    }
  }
  // A sampling study's inputs at their medians (a draw outside a parameter's bounds is refused
  // by read_sample; other values a job meets fail that job).
  if (study_.sample) {
    for (auto& point : points) {
      for (const UncertainInput& input : study_.sample->inputs) {
        point.push_back(inverse_cdf(input.distribution, 0.5));
      }
    }
  }
  ParameterResolver resolver(study_, *model_);
  for (const auto& point : points) {
    std::string problem;
    try {
      const std::vector<double> values = resolver.resolve(point);
      model_->create(ParameterValues(model_->parameters, values));
    } catch (const Error& e) {
      problem = e.what();
    }
    if (problem.empty()) continue;
    std::string where;
    for (std::size_t a = 0; a < axes.size(); ++a) {
      where += (a ? ", " : " at ") + axes[a].name + " = " + format_number(point[a]);
    }
    const std::string what = model_phrase() + " rejects the job" + where + ": " + problem;
    // Point at the first declared name the message mentions, else at the model.
    const auto mentions = [&](const std::string& name) {
      for (std::size_t at = problem.find(name); at != std::string::npos;
           at = problem.find(name, at + 1)) {
        const bool starts = at == 0 || !is_identifier_char(problem[at - 1]);
        const std::size_t end = at + name.size();
        if (starts && (end == problem.size() || !is_identifier_char(problem[end]))) return true;
      }
      return false;
    };
    for (const auto* table : {&derived_, &axes_, &fixed_, &constants_}) {
      for (const auto& [name, key] : *table) {
        if (mentions(name)) key.fail(what);
      }
    }
    top.require("model", "the registered name of the model").key.fail(what);
  }
}

void StudyReader::read_header(const Map& top) {
  const Entry& name = top.require("study", "the name of the study");
  study_.name = text(name.value);
  if (study_.name.size() > kMaxStudyName) {
    name.value.fail("the study name has " + std::to_string(study_.name.size()) +
                    " characters, at most " + std::to_string(kMaxStudyName) +
                    " fit the file names made from it (results, journal, Slurm shards)");
  }
  const bool valid_name = !study_.name.empty() && study_.name[0] != '.' && study_.name[0] != '-' &&
                          std::all_of(study_.name.begin(), study_.name.end(), [](char c) {
                            return is_identifier_char(c) || c == '-' || c == '.';
                          });
  if (!valid_name) {
    name.value.fail("'" + excerpt(study_.name) +
                    "' is not a valid study name: use letters, digits, '_', "
                    "'-' and '.', starting with a letter or digit (it names the results file)");
  }
  const Entry& model = top.require("model", "the registered name of the model");
  study_.model = text(model.value);
  if (!registry_.contains(study_.model)) {
    model.value.fail(unknown_name("unknown model '" + excerpt(study_.model) + "'", study_.model,
                                  "registered models", registry_.names()));
  }
  model_ = &registry_.find(study_.model);
  if (const Entry* description = top.find("description")) {
    study_.description = text(description->value);
  }
}

void StudyReader::refuse_former_name(const Located& key, const std::string& name) const {
  const std::string current = model_->current_parameter_name(name);
  if (!current.empty()) {
    key.fail("is now called '" + current + "' in " + model_phrase() +
             " (one quantity has one name in every model): rename it");
  }
}

void StudyReader::check_new_symbol(const Located& key, const std::string& name) const {
  refuse_former_name(key, name);
  if (!is_identifier(name)) {
    key.fail("'" + name +
             "' is not a valid name: use letters, digits and '_', starting with a "
             "letter");
  }
  if (model_->observable_index(name) >= 0) {
    key.fail("is an observable of " + model_phrase() +
             ": the results file would hold two datasets of that name");
  }
  if (contains(names_of(model_->series), name)) {
    key.fail("is a series of " + model_phrase() +
             ": the results file would hold two datasets of that name");
  }
  if (contains(kReservedNames, name)) {
    key.fail("is reserved for the results file's own datasets (reserved: " + join(kReservedNames) +
             ")");
  }
  if (expression_parser_.GetFunDef().count(name) > 0) {
    key.fail("is a built-in function of the expression language");
  }
}

void StudyReader::read_constants(const Map& top) {
  const Entry* entry = top.find("constants");
  if (entry == nullptr) return;
  const Map constants(entry->value, nullptr);
  for (const Entry& constant : constants.entries()) {
    if (model_->parameter_index(constant.name) >= 0) {
      constant.key.fail("is a parameter of " + model_phrase() +
                        ": a constant may not shadow it (fix model parameters under "
                        "parameters)");
    }
    check_new_symbol(constant.key, constant.name);
    study_.constants.emplace_back(constant.name, number(constant.value));
    constants_.emplace(constant.name, constant.key);
  }
}

void StudyReader::read_units(const Map& top) {
  const Entry* entry = top.find("units");
  if (entry == nullptr) return;
  const Map units(entry->value, nullptr);
  for (const Entry& unit : units.entries()) {
    const bool pseudo_axis =
        std::find(pseudo_axes_.begin(), pseudo_axes_.end(), unit.name) != pseudo_axes_.end();
    if (model_->parameter_index(unit.name) >= 0) {
      const auto& spec =
          model_->parameters[static_cast<std::size_t>(model_->parameter_index(unit.name))];
      unit.key.fail("is a parameter of " + model_phrase() + ", whose unit is the model's (\"" +
                    spec.unit + "\"): units names constants and pseudo axes");
    }
    if (constants_.count(unit.name) == 0 && !pseudo_axis) {
      std::vector<std::string> symbols;
      for (const auto& [name, value] : study_.constants) symbols.push_back(name);
      symbols.insert(symbols.end(), pseudo_axes_.begin(), pseudo_axes_.end());
      unit.key.fail("is neither a constant nor a pseudo axis of this study (" +
                    (symbols.empty() ? std::string("it has none") : join(symbols)) + ")");
    }
    const std::string value = text(unit.value);
    if (value.empty()) unit.value.fail("an empty unit (write \"1\" for a dimensionless one)");
    study_.units.emplace_back(unit.name, value);
  }
}

void StudyReader::read_parameters(const Map& top) {
  const Entry* entry = top.find("parameters");
  if (entry == nullptr) return;
  const Map parameters(entry->value, nullptr);
  for (const Entry& parameter : parameters.entries()) {
    const int index = model_->parameter_index(parameter.name);
    if (index < 0) {
      refuse_former_name(parameter.key, parameter.name);
      parameter.key.fail(unknown_name("not a parameter of " + model_phrase(), parameter.name,
                                      "parameters", names_of(model_->parameters)));
    }
    const double value = number(parameter.value);
    const std::string problem = parameter_value_problem(model_->parameters[index], value);
    if (!problem.empty()) parameter.value.fail(format_number(value) + " " + problem);
    study_.parameters.emplace_back(parameter.name, value);
    fixed_.emplace(parameter.name, parameter.key);
  }
}

std::string StudyReader::declared_as(const std::string& name) const {
  const std::pair<const std::map<std::string, Located>*, const char*> kinds[] = {
      {&sampled_, "sampled"},
      {&fixed_, "fixed under parameters"},
      {&constants_, "a constant"},
      {&axes_, "swept"},
      {&derived_, "derived"}};
  for (const auto& [table, phrase] : kinds) {
    const auto it = table->find(name);
    if (it != table->end()) {
      return std::string(phrase) + " (line " + std::to_string(it->second.line()) + ")";
    }
  }
  return "declared";
}

std::vector<double> StudyReader::axis_values(const Located& spec) const {
  if (spec.node().IsSequence()) return listed_values(spec);
  if (!spec.node().IsMap()) {
    spec.fail("expected a list of values or a map with one of " + join(kSpacingKeys) + ", got " +
              describe(spec.node()));
  }
  const Map spacing(spec, &kSpacingKeys);
  if (spacing.entries().empty()) {
    spec.fail("empty map: give a list of values or one of " + join(kSpacingKeys));
  }
  if (spacing.entries().size() > 1) {
    spacing.entries()[1].key.fail("give one of " + join(kSpacingKeys) + ", not several");
  }
  const Entry& rule = spacing.entries().front();
  if (rule.name == "linspace") return linspace(rule.value, "linspace");
  if (rule.name == "logspace") return logspace(rule.value);
  return arange(rule.value);
}

void StudyReader::check_parameter_values(const Located& spec, const ParameterSpec& parameter,
                                         const std::vector<double>& values) const {
  for (std::size_t i = 0; i < values.size(); ++i) {
    const std::string problem = parameter_value_problem(parameter, values[i]);
    if (problem.empty()) continue;
    if (spec.node().IsSequence()) spec.element(i).fail(format_number(values[i]) + " " + problem);
    spec.fail("generates " + format_number(values[i]) + " (value " + std::to_string(i + 1) +
              " of " + std::to_string(values.size()) + "), which " + problem);
  }
}

void StudyReader::read_sweep(const Map& top) {
  const Entry* entry = top.find("sweep");
  if (entry == nullptr) return;
  const Map sweep(entry->value, nullptr);
  for (const Entry& axis : sweep.entries()) {
    const int index = model_->parameter_index(axis.name);
    if (fixed_.count(axis.name) > 0) {
      axis.key.fail("is also " + declared_as(axis.name) + ": a parameter is either fixed or swept");
    }
    if (constants_.count(axis.name) > 0) {
      axis.key.fail("is also " + declared_as(axis.name) +
                    ", whose value the sweep would override: remove one of the two");
    }
    if (index < 0) {
      check_new_symbol(axis.key, axis.name);
      pseudo_axes_.push_back(axis.name);
    }
    std::vector<double> values = axis_values(axis.value);
    if (index >= 0) check_parameter_values(axis.value, model_->parameters[index], values);
    study_.axes.push_back({axis.name, std::move(values)});
    axes_.emplace(axis.name, axis.key);
  }
}

void StudyReader::read_combine(const Map& top) {
  if (const Entry* combine = top.find("combine")) {
    study_.combine = choice(combine->value, kCombineNames) == 0 ? Combine::product : Combine::zip;
    if (study_.combine == Combine::zip) {
      std::string lengths;
      bool equal = true;
      for (const Axis& axis : study_.axes) {
        equal = equal && axis.values.size() == study_.axes.front().values.size();
        lengths +=
            (lengths.empty() ? "" : ", ") + axis.name + ": " + std::to_string(axis.values.size());
      }
      if (!equal) {
        combine->value.fail("zip walks the axes together and needs equal lengths, got " + lengths);
      }
    }
  }
  if (study_.axes.empty()) return;
  if (study_.combine == Combine::zip) {
    job_count_ = study_.axes.front().values.size();
    return;
  }
  double jobs = 1;
  std::string lengths;
  for (const Axis& axis : study_.axes) {
    jobs *= static_cast<double>(axis.values.size());
    lengths += (lengths.empty() ? "" : " x ") + std::to_string(axis.values.size());
  }
  if (jobs > static_cast<double>(kMaxGridJobs)) {
    top.find("sweep")->value.fail(
        "the axes give " + count_text(jobs) + " jobs (" + lengths +
        "), more than the limit "
        "of " +
        std::to_string(kMaxGridJobs) +
        " per study (a run holds a flag per job, and "
        "with refine the refined observable's value): split the study into several, or sweep "
        "coarsely and refine");
  }
  for (const Axis& axis : study_.axes) job_count_ *= axis.values.size();
}

std::vector<std::pair<std::string, std::size_t>> StudyReader::used_symbols(
    const Located& at, const std::string& expression) {
  std::vector<std::pair<std::string, std::size_t>> used;
  try {
    expression_parser_.SetExpr(expression);
    for (const auto& [name, address] : expression_parser_.GetUsedVar()) {
      used.emplace_back(name, find_symbol(expression, name));
    }
  } catch (const mu::Parser::exception_type& error) {
    // muparser counts from 0 and ends its messages with " at position N": say it our way.
    std::string reason = error.GetMsg();
    const std::size_t tail = reason.rfind(" at position ");
    if (tail != std::string::npos) reason.erase(tail);
    const int position = error.GetPos();
    const bool inside = position >= 0 && static_cast<std::size_t>(position) < expression.size();
    const std::string where =
        inside ? "at character " + std::to_string(position + 1) : std::string("at its end");
    at.fail(quoted_expression(expression,
                              inside ? static_cast<std::size_t>(position) : expression.size()) +
            " does not parse " + where + ": " + reason);
  }
  std::sort(used.begin(), used.end(),
            [](const auto& a, const auto& b) { return a.second < b.second; });
  return used;
}

void StudyReader::read_derived(const Map& top) {
  const Entry* entry = top.find("derived");
  if (entry == nullptr) return;
  const Map derived(entry->value, nullptr);
  const std::vector<Entry>& entries = derived.entries();
  for (std::size_t d = 0; d < entries.size(); ++d) {
    const Entry& formula = entries[d];
    if (model_->parameter_index(formula.name) < 0) {
      refuse_former_name(formula.key, formula.name);
      formula.key.fail(unknown_name(
          "not a parameter of " + model_phrase() + ": only model parameters are derived",
          formula.name, "parameters", names_of(model_->parameters)));
    }
    if (fixed_.count(formula.name) > 0 || axes_.count(formula.name) > 0) {
      formula.key.fail("is also " + declared_as(formula.name) +
                       ": a parameter is fixed, swept or derived, only one of these");
    }
    const std::string expression = text(formula.value);
    if (expression.find_first_not_of(" \t") == std::string::npos) {
      formula.value.fail("empty expression");
    }
    const auto later = [&](const std::string& name) -> const Entry* {
      for (std::size_t k = d + 1; k < entries.size(); ++k) {
        if (entries[k].name == name) return &entries[k];
      }
      return nullptr;
    };
    for (const auto& [symbol, position] : used_symbols(formula.value, expression)) {
      const std::string where = " at character " + std::to_string(position + 1) + " of " +
                                quoted_expression(expression, position);
      if (symbol == formula.name) {
        formula.value.fail("refers to itself" + where +
                           " (a derived parameter is computed from other symbols)");
      }
      if (const Entry* defined_later = later(symbol)) {
        formula.value.fail("uses " + symbol + where + ", which is derived later (line " +
                           std::to_string(defined_later->key.line()) +
                           "): derived parameters are evaluated in file order");
      }
      if (model_->parameter_index(symbol) < 0 && constants_.count(symbol) == 0 &&
          !contains(pseudo_axes_, symbol)) {
        std::vector<std::string> symbols;
        for (const auto& parameter : model_->parameters) {
          if (parameter.name != formula.name && later(parameter.name) == nullptr) {
            symbols.push_back(parameter.name);
          }
        }
        for (const auto& [name, value] : study_.constants) symbols.push_back(name);
        symbols.insert(symbols.end(), pseudo_axes_.begin(), pseudo_axes_.end());
        formula.value.fail(unknown_name("unknown symbol '" + excerpt(symbol) + "'" + where, symbol,
                                        "symbols", symbols));
      }
      used_by_derived_.insert(symbol);
    }
    study_.derived.push_back({formula.name, expression});
    derived_.emplace(formula.name, formula.key);
  }
}

void StudyReader::require_pseudo_parameters_used() const {
  for (const auto& [name, value] : study_.constants) {
    if (used_by_derived_.count(name) == 0) {
      constants_.at(name).fail(
          "is not used by any derived expression: a constant is not "
          "passed to the model, so it would change nothing");
    }
  }
  for (const std::string& name : pseudo_axes_) {
    if (used_by_derived_.count(name) == 0) {
      axes_.at(name).fail("is neither a parameter of " + model_phrase() +
                          " nor used by a derived expression (parameters: " +
                          join(names_of(model_->parameters)) + ")");
    }
  }
}

void StudyReader::read_integrator(const Map& top) {
  IntegratorSettings& settings = study_.integrator;
  settings = model_->integrator;
  const Entry* entry = top.find("integrator");
  if (entry == nullptr) return;
  const Map integrator(entry->value, &kIntegratorKeys);
  if (const Entry* method = integrator.find("method")) {
    settings.method = kMethods[choice(method->value, enum_names(kMethods, method_name))];
  }
  if (const Entry* solver = integrator.find("linear_solver")) {
    settings.linear_solver =
        kLinearSolvers[choice(solver->value, enum_names(kLinearSolvers, linear_solver_name))];
  }
  const std::pair<const char*, double*> positives[] = {{"rtol", &settings.rtol},
                                                       {"atol", &settings.atol},
                                                       {"t_end", &settings.t_end},
                                                       {"sample_dt", &settings.sample_dt},
                                                       {"record_dt", &settings.record_dt}};
  for (const auto& [key, field] : positives) {
    if (const Entry* given = integrator.find(key)) *field = positive(given->value);
  }
  if (const Entry* max_steps = integrator.find("max_steps")) {
    settings.max_steps = integer(max_steps->value, 1, kMaxExactInteger, " (2^53 - 1)");
  }
  if (settings.sample_dt > settings.t_end) {
    if (const Entry* sample_dt = integrator.find("sample_dt")) {
      sample_dt->value.fail(format_number(settings.sample_dt) +
                            " exceeds t_end = " + format_number(settings.t_end));
    }
    if (const Entry* t_end = integrator.find("t_end")) {
      t_end->value.fail(format_number(settings.t_end) +
                        " is shorter than the model's sample_dt "
                        "= " +
                        format_number(settings.sample_dt) + " (set a smaller sample_dt)");
    }
  }
  const double samples = samples_per_job(settings.t_end, settings.sample_dt);
  if (samples > kMaxSamplesPerJob) {
    const Entry* given = integrator.find("sample_dt");
    if (given == nullptr) given = integrator.find("t_end");
    (given ? given->value : entry->key)
        .fail("t_end = " + format_number(settings.t_end) +
              " with sample_dt = " + format_number(settings.sample_dt) + " gives " +
              count_text(samples) + " samples per job, more than the limit of " +
              count_text(kMaxSamplesPerJob) + " (observers keep every sample): raise sample_dt");
  }
}

double StudyReader::samples_per_job(double t_end, double dt) { return std::ceil(t_end / dt) + 1; }

std::string StudyReader::count_text(double count) {
  if (!std::isfinite(count)) return "more than 1e308";
  if (count < 1e15) return std::to_string(static_cast<std::uint64_t>(count));
  char text[32];
  std::snprintf(text, sizeof text, "%.3g", count);
  return text;
}

void StudyReader::read_record(const Map& top) {
  const Entry* entry = top.find("record");
  if (entry == nullptr) return;
  if (model_->series.empty()) entry->key.fail(model_phrase() + " has no recordable series");
  const Map record(entry->value, &kRecordKeys);
  RecordSpec spec;
  const Entry& jobs = record.require("jobs", "the indices of the jobs whose series are stored");
  const std::vector<Located> elements = items(jobs.value);
  if (elements.empty()) jobs.value.fail("empty list: name at least one job");
  std::set<std::uint64_t> listed;
  for (const Located& element : elements) {
    const std::optional<long> job = exact_integer(element);
    if (number(element) < 0) element.fail("job indices start at 0, got " + written(element));
    if (!job || static_cast<std::uint64_t>(*job) >= job_count_) {
      element.fail("job " + written(element) + " does not exist (jobs are numbered 0 to " +
                   std::to_string(job_count_ - 1) + ")");
    }
    const auto index = static_cast<std::uint64_t>(*job);
    if (!listed.insert(index).second) {
      element.fail("job " + std::to_string(index) + " is listed twice");
    }
    spec.jobs.push_back(index);
  }
  if (const Entry* series = record.find("series")) {
    spec.series = members_of(series->value, model_->series, "series", model_->name);
  }
  study_.record = std::move(spec);
  check_recorded_size(top, *entry);
}

void StudyReader::check_recorded_size(const Map& top, const Entry& record) const {
  const IntegratorSettings& settings = study_.integrator;
  std::size_t columns = 1;  // the time
  for (const auto& series : model_->series) columns += series.width;
  const double rows = samples_per_job(settings.t_end, settings.record_dt);
  const double numbers = rows * static_cast<double>(columns);
  if (rows <= kMaxSamplesPerJob && numbers <= kMaxRecordedNumbersPerJob) return;
  // Point at record_dt where the study sets it, else at the record block.
  const Entry* integrator = top.find("integrator");
  const std::optional<Map> settings_map =
      integrator ? std::optional<Map>(std::in_place, integrator->value, &kIntegratorKeys)
                 : std::nullopt;
  const Entry* record_dt = settings_map ? settings_map->find("record_dt") : nullptr;
  const Located& at = record_dt ? record_dt->value : record.key;
  const std::string grid = "t_end = " + format_number(settings.t_end) +
                           " with record_dt = " + format_number(settings.record_dt) + " gives " +
                           count_text(rows) + " recorded rows per job";
  if (rows > kMaxSamplesPerJob) {
    at.fail(grid + ", more than the limit of " + count_text(kMaxSamplesPerJob) +
            ": raise record_dt");
  }
  at.fail(grid + " of " + std::to_string(columns) + " numbers (the series of " + model_phrase() +
          " and the time), " + count_text(numbers) +
          " numbers, more "
          "than the limit of " +
          count_text(kMaxRecordedNumbersPerJob) +
          " (800 MB) a "
          "recorded job may hold: raise record_dt");
}

void StudyReader::read_threshold(const Map& top) {
  const Entry* entry = top.find("threshold");
  if (entry == nullptr) return;
  const Map threshold(entry->value, &kThresholdKeys);
  ThresholdSpec spec;

  const Entry& parameter = threshold.require(
      "parameter", "the symbol searched: an axis, a constant or a model parameter");
  spec.parameter = text(parameter.value);
  const int index = model_->parameter_index(spec.parameter);
  if (derived_.count(spec.parameter) > 0) {
    parameter.value.fail("'" + spec.parameter + "' is " + declared_as(spec.parameter) +
                         ": search a symbol it is derived from");
  }
  if (sampled_.count(spec.parameter) > 0) {
    parameter.value.fail("'" + spec.parameter + "' is " + declared_as(spec.parameter) +
                         ": every draw sets it, so the search could not (the search runs per "
                         "draw over another symbol)");
  }
  if (index < 0 && constants_.count(spec.parameter) == 0 && axes_.count(spec.parameter) == 0) {
    std::vector<std::string> searchable;
    for (const auto& p : model_->parameters) {
      if (derived_.count(p.name) == 0 && !p.integer) searchable.push_back(p.name);
    }
    for (const auto& [name, value] : study_.constants) searchable.push_back(name);
    searchable.insert(searchable.end(), pseudo_axes_.begin(), pseudo_axes_.end());
    parameter.value.fail(unknown_name("unknown symbol '" + excerpt(spec.parameter) + "'",
                                      spec.parameter, "searchable", searchable));
  }
  if (index >= 0 && model_->parameters[index].integer) {
    parameter.value.fail("'" + spec.parameter +
                         "' is an integer parameter: a threshold "
                         "search needs a continuous one");
  }

  const Entry& bracket = threshold.require("bracket", "[lower, upper] of the search");
  const std::vector<double> ends = numbers(bracket.value, 2, "[lower, upper]");
  spec.lower = ends[0];
  spec.upper = ends[1];
  if (!(spec.lower < spec.upper)) {
    bracket.value.fail("needs lower < upper, got [" + format_number(spec.lower) + ", " +
                       format_number(spec.upper) + "]");
  }
  if (index >= 0) check_parameter_values(bracket.value, model_->parameters[index], ends);

  if (const Entry* criterion = threshold.find("criterion")) {
    spec.criterion = choice(criterion->value, kCriterionNames) == 0
                         ? ThresholdCriterion::growth_rate
                         : ThresholdCriterion::observable;
  }
  if (spec.criterion == ThresholdCriterion::observable) {
    const Entry& observable = threshold.require(
        "observable", "for criterion: observable, the observable that crosses level");
    spec.observable = member_of(observable.value, model_->observables, "observables", model_->name);
    spec.level = number(threshold
                            .require("level",
                                     "for criterion: observable, the crossing "
                                     "level")
                            .value);
  } else {
    for (const char* key : {"observable", "level"}) {
      if (const Entry* given = threshold.find(key)) {
        given->key.fail("only for criterion: observable (growth_rate crosses zero)");
      }
    }
  }
  if (const Entry* xtol = threshold.find("xtol")) spec.xtol = positive(xtol->value);
  struct Count {
    const char* key;
    int* field;
    long minimum;
  };
  const Count counts[] = {{"scan_points", &spec.scan_points, 2},  // both ends of the bracket
                          {"max_evaluations", &spec.max_evaluations, 1}};
  for (const auto& [key, field, minimum] : counts) {
    const Entry* given = threshold.find(key);
    if (given == nullptr) continue;
    *field = static_cast<int>(integer(given->value, minimum, 1'000'000));
  }
  study_.threshold = spec;
}

void StudyReader::read_refine(const Map& top) {
  const Entry* entry = top.find("refine");
  if (entry == nullptr) return;
  const Map refine(entry->value, &kRefineKeys);
  if (study_.combine != Combine::product || study_.axes.empty()) {
    entry->key.fail(study_.axes.empty() ? "refines the cells of a sweep: give `sweep` axes"
                                        : "refines the cells of a product sweep, not a zip");
  }
  RefineSpec spec;
  const Entry& observable =
      refine.require("observable", "the stored observable whose change across a cell splits it");
  spec.observable = text(observable.value);
  std::string problem =
      membership_problem(spec.observable, model_->observables, "observables", model_->name);
  if (problem.empty() && !contains(study_.observables, spec.observable)) {
    problem = "'" + spec.observable + "' is not among the study's stored observables (" +
              join(study_.observables) + ")";
  }
  if (!problem.empty()) observable.value.fail(problem);
  if (const Entry* criterion = refine.find("criterion")) {
    const RefineCriterion criteria[] = {RefineCriterion::class_change, RefineCriterion::sign,
                                        RefineCriterion::jump};
    std::vector<std::string> names;
    for (const RefineCriterion c : criteria) names.emplace_back(refine_criterion_name(c));
    spec.criterion = criteria[choice(criterion->value, names)];
  }
  if (spec.criterion == RefineCriterion::jump) {
    spec.tolerance =
        positive(refine
                     .require("tolerance",
                              "for criterion: jump, the change across a cell that splits "
                              "it, in the observable's units")
                     .value);
  } else if (const Entry* tolerance = refine.find("tolerance")) {
    tolerance->key.fail(
        "only for criterion: jump (class and sign split a cell at any change "
        "of class or sign)");
  }
  std::vector<std::string> axis_names;
  for (const auto& axis : study_.axes) axis_names.push_back(axis.name);
  if (const Entry* axes = refine.find("axes")) {
    const std::vector<Located> elements = items(axes->value);
    if (elements.empty()) axes->value.fail("empty list (leave the key out to refine every axis)");
    for (const auto& element : elements) {
      const std::string name = text(element);
      if (!contains(axis_names, name)) {
        element.fail("'" + excerpt(name) +
                     "' is not an axis of the sweep (axes: " + join(axis_names) + ")");
      }
      if (contains(spec.axes, name)) element.fail("'" + name + "' is listed twice");
      spec.axes.push_back(name);
    }
    // File order of the sweep, whatever the order of the list: the cells do not depend on it.
    std::vector<std::string> ordered;
    for (const auto& axis : study_.axes) {
      if (contains(spec.axes, axis.name)) ordered.push_back(axis.name);
    }
    spec.axes = ordered;
  } else {
    spec.axes = axis_names;
  }
  for (const auto& axis : study_.axes) {
    if (!contains(spec.axes, axis.name)) continue;
    // A cell lies between neighbouring values; a midpoint must never be a value of the grid.
    const auto& v = axis.values;
    const auto monotonic = [&](auto before) {
      return v.size() >= 2 && std::adjacent_find(v.begin(), v.end(), [&](double a, double b) {
                                return !before(a, b);
                              }) == v.end();
    };
    const bool ascending = monotonic(std::less<double>());
    const bool descending = monotonic(std::greater<double>());
    if (!ascending && !descending) {
      axes_.at(axis.name).fail(
          "a refined axis needs at least two values, strictly ascending or "
          "descending (refine.axes names the axes to refine)");
    }
    const int index = model_->parameter_index(axis.name);
    if (index >= 0 && model_->parameters[static_cast<std::size_t>(index)].integer) {
      axes_.at(axis.name).fail("'" + axis.name +
                               "' is an integer parameter: its cells cannot "
                               "be bisected (leave it out of refine.axes)");
    }
  }
  {
    const Entry& depth = refine.require("depth", "the levels of bisection, from 1 to 30");
    spec.depth = static_cast<int>(integer(depth.value, 1, 30, " levels"));
  }
  if (const Entry* max_jobs = refine.find("max_jobs")) {
    spec.max_jobs = static_cast<std::uint64_t>(
        integer(max_jobs->value, 1, static_cast<long>(kMaxRefinedJobs), " refined jobs"));
  }
  study_.refine = std::move(spec);
}

}  // namespace study_reading

using study_reading::StudyReader;

double study_value(const Study& study, const ModelInfo& model, const std::string& name) {
  for (const auto& [constant, value] : study.constants) {
    if (constant == name) return value;
  }
  for (const auto& [fixed, value] : study.parameters) {
    if (fixed == name) return value;
  }
  const int index = model.parameter_index(name);
  if (index < 0) {
    throw ModelError("'" + name + "' is neither a constant of study '" + study.name +
                     "' nor a parameter of model '" + model.name + "'");
  }
  return model.parameters[static_cast<std::size_t>(index)].default_value;
}

std::string output_path_problem(const std::string& path) {
  // The longest name made from the output: OUT.h5.journal (and .partial, .lock, .study).
  constexpr std::size_t kSuffix = 16;
  constexpr std::size_t kNameMax = 255;
  constexpr std::size_t kPathMax = 4000;
  if (path.size() > kPathMax) {
    return "the path has " + std::to_string(path.size()) +
           " characters, more than the file "
           "system takes (" +
           std::to_string(kPathMax) + ")";
  }
  for (const auto& part : std::filesystem::path(path)) {
    if (part.string().size() + kSuffix > kNameMax) {
      return "the name '" + part.string().substr(0, 40) + "...' has " +
             std::to_string(part.string().size()) +
             " characters: with the journal's suffix it "
             "exceeds the " +
             std::to_string(kNameMax) + " a file name may have (at most " +
             std::to_string(kNameMax - kSuffix) + ")";
    }
  }
  for (const char c : path) {
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) {
      return "the path holds a control character";
    }
  }
  return {};
}

Study parse_study_text(const std::string& text, const std::string& path,
                       const ModelRegistry& registry) {
  return StudyReader(path, registry).read(text);
}

Study parse_study(const std::string& path, const ModelRegistry& registry) {
  std::string text;
  const std::string problem = read_regular_file(path, kMaxInputFileBytes, text);
  if (!problem.empty()) throw StudyError(path + ": cannot open the study file (" + problem + ")");
  return parse_study_text(text, path, registry);
}

}  // namespace oddsweep
