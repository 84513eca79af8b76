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
// A pseudo-parameter that no derived expression uses would change nothing a model sees; it is
// an error, which is also how a misspelt parameter name under `sweep` is caught.
//
// Sweep values. For [a, b, n] = linspace, x_i = i (b - a)/(n - 1) + a with x_{n-1} = b set
// exactly, as numpy.linspace; logspace gives 10^x_i for the same x_i, as numpy.logspace; for
// [a, b, step] = range, x_i = a + i ((a + step) - a) for i < ceil((b - a)/step), as
// numpy.arange (the stop is excluded). Generated axes ascend; a reversed one is an error, so a
// typo never silently yields an empty or mirrored sweep.
#include "study.hpp"

#include "calibrate.hpp"
#include "error.hpp"
#include "identity.hpp"
#include "integrate.hpp"
#include "plan.hpp"
#include "safe_file.hpp"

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

/// One axis longer than this is a typo (a range step of 1e-9), not a study.
constexpr std::size_t kMaxAxisValues = 10'000'000;
/// Longest error message: values echoed in one are excerpts, and this bounds the rest.
constexpr std::size_t kMaxMessage = 4096;
/// Longest excerpt of a value echoed in a message (safe_file.hpp's default).
constexpr std::size_t kMaxExcerpt = 64;
/// Job indices stay exact as doubles (numpy, h5py) below 2^53.
constexpr std::uint64_t kMaxJobs = std::uint64_t{1} << 53;

const std::vector<std::string> kTopKeys = {
    "study",   "model",      "description", "constants", "parameters", "sweep",  "combine",
    "derived", "integrator", "observables", "record",    "threshold",  "calibrate", "output"};
const std::vector<std::string> kIntegratorKeys = {"method",    "linear_solver", "rtol",
                                                  "atol",      "t_end",         "max_steps",
                                                  "sample_dt", "record_dt"};
const std::vector<std::string> kSpacingKeys = {"linspace", "logspace", "range"};
const std::vector<std::string> kCombineNames = {"product", "zip"};
const std::vector<std::string> kRecordKeys = {"jobs", "series"};
const std::vector<std::string> kThresholdKeys = {"parameter", "bracket",     "criterion",
                                                 "observable", "level",      "xtol",
                                                 "scan_points", "max_evaluations"};
const std::vector<std::string> kCriterionNames = {"growth_rate", "observable"};
const std::vector<std::string> kCalibrateKeys = {"parameters", "targets",         "data",
                                                 "loss",       "algorithm",       "xtol_rel",
                                                 "ftol_abs",   "max_evaluations", "apply"};
const std::vector<std::string> kCalibratedKeys = {"bounds", "start"};
const std::vector<std::string> kTargetKeys = {"observable", "value", "sigma", "at"};
const std::vector<std::string> kLossNames = {"least_squares", "absolute"};
/// Columns of a calibration data file that are not symbols.
const std::vector<std::string> kDataColumns = {"observable", "value", "sigma"};
/// Names the results file gives its own datasets and dimensions (store.hpp): a constant or a
/// pseudo axis, which becomes a dataset of that file, may not take them.
const std::vector<std::string> kReservedNames = {"job",       "status",      "message",
                                                 "solver_steps", "row_checksum", "series",
                                                 "threshold", "calibration", "provenance"};

std::string join(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& name : names) out += (out.empty() ? "" : ", ") + name;
  return out;
}

template <class Table>
std::vector<std::string> names_of(const Table& table) {
  std::vector<std::string> names;
  for (const auto& entry : table) names.push_back(entry.name);
  return names;
}

bool contains(const std::vector<std::string>& names, const std::string& name) {
  return std::find(names.begin(), names.end(), name) != names.end();
}

bool is_identifier_char(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_';
}

bool is_identifier(const std::string& name) {
  if (name.empty() || !((name[0] >= 'a' && name[0] <= 'z') || (name[0] >= 'A' && name[0] <= 'Z'))) {
    return false;
  }
  return std::all_of(name.begin(), name.end(), is_identifier_char);
}

/// What a node is, for "expected X, got Y".
std::string describe(const YAML::Node& node) {
  switch (node.Type()) {
    case YAML::NodeType::Map: return "a map";
    case YAML::NodeType::Sequence: return "a list";
    case YAML::NodeType::Scalar:
      return node.Tag() == "!" ? "the quoted string \"" + excerpt(node.Scalar()) + "\""
                               : "'" + excerpt(node.Scalar()) + "'";
    default: return "no value";
  }
}

/// Where the top node of each YAML document of a text is (the mark of its first event).
class DocumentStarts : public YAML::EventHandler {
 public:
  YAML::Mark top;
  void OnDocumentStart(const YAML::Mark&) override { seen_ = false; }
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark& mark, YAML::anchor_t) override { node(mark); }
  void OnAlias(const YAML::Mark& mark, YAML::anchor_t) override { node(mark); }
  void OnScalar(const YAML::Mark& mark, const std::string&, YAML::anchor_t,
                const std::string&) override {
    node(mark);
  }
  void OnSequenceStart(const YAML::Mark& mark, const std::string&, YAML::anchor_t,
                       YAML::EmitterStyle::value) override {
    node(mark);
  }
  void OnSequenceEnd() override {}
  void OnMapStart(const YAML::Mark& mark, const std::string&, YAML::anchor_t,
                  YAML::EmitterStyle::value) override {
    node(mark);
  }
  void OnMapEnd() override {}

 private:
  void node(const YAML::Mark& mark) {
    if (!seen_) top = mark;
    seen_ = true;
  }
  bool seen_ = false;
};

/// Where a second YAML document of `contents` starts, if it has one. yaml-cpp 0.7.0 never
/// consumes a stray ',' outside a flow collection (`,` alone, or after a block list): every
/// further document it reports is that same token again, so its LoadAll loops for ever,
/// allocating. A document whose top node is where the previous one's was is that token: it
/// is thrown as a YAML::ParserException at its mark.
std::optional<YAML::Mark> second_document(const std::string& contents) {
  std::istringstream in(contents);
  YAML::Parser parser(in);
  DocumentStarts starts;
  if (!parser.HandleNextDocument(starts)) return std::nullopt;
  const YAML::Mark first = starts.top;
  if (!parser.HandleNextDocument(starts)) return std::nullopt;
  const YAML::Mark second = starts.top;
  const auto stray = [&] {
    return YAML::ParserException(
        second, "unexpected '" + excerpt(contents.substr(static_cast<std::size_t>(second.pos), 1)) +
                    "' outside a flow collection");
  };
  if (second.pos == first.pos) throw stray();
  if (parser.HandleNextDocument(starts) && starts.top.pos == second.pos) throw stray();
  return second;
}

/// A node of the study file and its address: key path and the mark messages point at.
class Located {
 public:
  Located(YAML::Node node, std::string path, const YAML::Mark& key_mark, const std::string& file)
      : node_(std::move(node)),
        path_(std::move(path)),
        mark_(node_.IsNull() ? key_mark : node_.Mark()),
        file_(&file) {}

  const YAML::Node& node() const { return node_; }
  const std::string& path() const { return path_; }
  const std::string& file() const { return *file_; }
  int line() const { return mark_.line + 1; }
  std::string column() const { return std::to_string(std::max(mark_.column, 0) + 1); }
  /// "FILE:LINE:COLUMN", where messages point.
  std::string position() const {
    return *file_ + ":" + std::to_string(std::max(mark_.line, 0) + 1) + ":" + column();
  }

  [[noreturn]] void fail(const std::string& what) const { fail_at(path_, what); }
  /// For a key missing from this map: the map's mark, the key's path.
  [[noreturn]] void fail_key(const std::string& key, const std::string& what) const {
    fail_at(path_.empty() ? key : path_ + "." + key, what);
  }

  Located element(std::size_t index) const {
    return Located(node_[index], path_ + "[" + std::to_string(index) + "]", node_[index].Mark(),
                   *file_);
  }
  Located child(const YAML::Node& node, const std::string& key, const YAML::Mark& key_mark) const {
    const std::string name = excerpt(key);
    return Located(node, path_.empty() ? name : path_ + "." + name, key_mark, *file_);
  }

 private:
  [[noreturn]] void fail_at(const std::string& path, const std::string& what) const {
    // yaml-cpp has no mark for some empty documents: point at the start of the file.
    std::string message = position() + ": ";
    if (!path.empty()) message += path + ": ";
    throw StudyError(excerpt(message + what, kMaxMessage));
  }

  YAML::Node node_;
  std::string path_;
  YAML::Mark mark_;
  const std::string* file_;
};

struct Entry {
  std::string name;
  Located key;
  Located value;
};

/// A YAML map whose keys are plain names, each given once; with `allowed`, only those.
class Map {
 public:
  Map(const Located& at, const std::vector<std::string>* allowed) : at_(at) {
    if (!at.node().IsMap()) at.fail("expected a map, got " + describe(at.node()));
    for (auto it = at.node().begin(); it != at.node().end(); ++it) {
      if (!it->first.IsScalar()) {
        Located(it->first, at.path(), it->first.Mark(), at.file())
            .fail("a key must be a plain name, got " + describe(it->first));
      }
      const std::string name = it->first.Scalar();
      const Located named_key = at.child(it->first, name, it->first.Mark());
      if (allowed != nullptr && !contains(*allowed, name)) {
        named_key.fail("unknown key (allowed: " + join(*allowed) + ")");
      }
      if (const Entry* first = find(name)) {
        named_key.fail("duplicate key (first given at line " + std::to_string(first->key.line()) +
                       ")");
      }
      entries_.push_back({name, named_key, at.child(it->second, name, it->first.Mark())});
    }
  }

  const std::vector<Entry>& entries() const { return entries_; }
  const Entry* find(const std::string& name) const {
    for (const auto& entry : entries_) {
      if (entry.name == name) return &entry;
    }
    return nullptr;
  }
  const Entry& require(const std::string& name, const std::string& meaning) const {
    const Entry* entry = find(name);
    if (entry == nullptr) at_.fail_key(name, "required key is missing (" + meaning + ")");
    return *entry;
  }

 private:
  Located at_;
  std::vector<Entry> entries_;
};

// ---- scalars ------------------------------------------------------------------------------

enum class NumberSyntax { ok, non_finite, out_of_range, not_a_number };

/// Reads a plain number, as written in a study or a data file.
NumberSyntax parse_number(const std::string& written, double& value) {
  // YAML's spellings of infinity and NaN; from_chars' own ("inf", "nan") are caught below.
  static const std::set<std::string> kYamlNonFinite = {
      ".inf", ".Inf", ".INF", "+.inf", "+.Inf", "+.INF", "-.inf", "-.Inf", "-.INF",
      ".nan", ".NaN", ".NAN"};
  std::string_view digits = written;
  if (digits.size() > 1 && digits[0] == '+' && digits[1] != '-') digits.remove_prefix(1);
  const auto [end, error] = std::from_chars(digits.data(), digits.data() + digits.size(), value);
  if (kYamlNonFinite.count(written) > 0 || (error == std::errc() && !std::isfinite(value))) {
    return NumberSyntax::non_finite;
  }
  if (error == std::errc::result_out_of_range) return NumberSyntax::out_of_range;
  if (error != std::errc() || end != digits.data() + digits.size()) {
    return NumberSyntax::not_a_number;
  }
  return NumberSyntax::ok;
}

/// What is wrong with a number that did not parse (after "expected a number, got ...").
std::string number_problem(NumberSyntax syntax, const std::string& written,
                           const std::string& described) {
  switch (syntax) {
    case NumberSyntax::non_finite:
      return excerpt(written) + " is not finite (every number in a study must be finite)";
    case NumberSyntax::out_of_range: return excerpt(written) + " is outside the range of a double";
    default: return "expected a number, got " + described;
  }
}

double number(const Located& at) {
  const YAML::Node& node = at.node();
  if (!node.IsScalar()) at.fail("expected a number, got " + describe(node));
  if (node.Tag() == "!") {
    at.fail("expected a number, got " + describe(node) + " (write numbers without quotes)");
  }
  if (node.Tag() != "?" && node.Tag() != "tag:yaml.org,2002:float" &&
      node.Tag() != "tag:yaml.org,2002:int") {
    at.fail("expected a number, got a value tagged " + node.Tag());
  }
  double value = 0;
  const NumberSyntax syntax = parse_number(node.Scalar(), value);
  if (syntax != NumberSyntax::ok) at.fail(number_problem(syntax, node.Scalar(), describe(node)));
  return value;
}

double positive(const Located& at) {
  const double value = number(at);
  if (!(value > 0)) at.fail("must be positive, got " + format_number(value));
  return value;
}

long integer(const Located& at) {
  const double value = number(at);
  if (value != std::trunc(value) || std::fabs(value) > 9.0e15) {
    at.fail("expected an integer, got " + format_number(value));
  }
  return static_cast<long>(value);
}

std::string text(const Located& at) {
  if (!at.node().IsScalar()) at.fail("expected a string, got " + describe(at.node()));
  return at.node().Scalar();
}

/// YAML's true or false, unquoted (yes, on, y and their opposites are not booleans here).
bool boolean(const Located& at) {
  static const std::set<std::string> kTrue = {"true", "True", "TRUE"};
  static const std::set<std::string> kFalse = {"false", "False", "FALSE"};
  const YAML::Node& node = at.node();
  const bool plain = node.IsScalar() && node.Tag() != "!";
  if (!plain || (kTrue.count(node.Scalar()) == 0 && kFalse.count(node.Scalar()) == 0)) {
    at.fail("expected true or false, got " + describe(node));
  }
  return kTrue.count(node.Scalar()) > 0;
}

std::size_t choice(const Located& at, const std::vector<std::string>& names) {
  const std::string value = text(at);
  const auto it = std::find(names.begin(), names.end(), value);
  if (it == names.end()) {
    at.fail("unknown value '" + excerpt(value) + "' (allowed: " + join(names) + ")");
  }
  return static_cast<std::size_t>(it - names.begin());
}

std::vector<Located> items(const Located& at) {
  if (!at.node().IsSequence()) at.fail("expected a list, got " + describe(at.node()));
  std::vector<Located> out;
  for (std::size_t i = 0; i < at.node().size(); ++i) out.push_back(at.element(i));
  return out;
}

/// Exactly `count` numbers, written [a, b, ...].
std::vector<double> numbers(const Located& at, std::size_t count, const std::string& form) {
  const std::vector<Located> elements = items(at);
  if (elements.size() != count) {
    at.fail("expected " + form + ", got " + std::to_string(elements.size()) + " values");
  }
  std::vector<double> out;
  for (const auto& element : elements) out.push_back(number(element));
  return out;
}

/// Why `name` is not in `table` (the observables or the series of a model); empty if it is.
std::string membership_problem(const std::string& name, const std::vector<QuantitySpec>& table,
                               const std::string& table_name, const std::string& model) {
  const std::vector<std::string> known = names_of(table);
  if (contains(known, name)) return {};
  return "'" + excerpt(name) + "' is not one of the " + table_name + " of model '" + model + "' (" +
         table_name + ": " + join(known) + ")";
}

/// A name from `table`.
std::string member_of(const Located& at, const std::vector<QuantitySpec>& table,
                      const std::string& table_name, const std::string& model) {
  const std::string name = text(at);
  const std::string problem = membership_problem(name, table, table_name, model);
  if (!problem.empty()) at.fail(problem);
  return name;
}

/// A non-empty list of distinct names from `table`.
std::vector<std::string> members_of(const Located& at, const std::vector<QuantitySpec>& table,
                                    const std::string& table_name, const std::string& model) {
  const std::vector<Located> elements = items(at);
  if (elements.empty()) at.fail("empty list (leave the key out to take all " + table_name + ")");
  std::vector<std::string> names;
  for (const auto& element : elements) {
    const std::string name = member_of(element, table, table_name, model);
    if (contains(names, name)) element.fail("'" + name + "' is listed twice");
    names.push_back(name);
  }
  return names;
}

// ---- sweep values -------------------------------------------------------------------------

std::size_t checked_count(const Located& at, long n) {
  if (n < 1) at.fail("n = " + std::to_string(n) + " gives no values; n must be at least 1");
  if (static_cast<std::size_t>(n) > kMaxAxisValues) {
    at.fail("n = " + std::to_string(n) + " exceeds the limit of " +
            std::to_string(kMaxAxisValues) + " values per axis");
  }
  return static_cast<std::size_t>(n);
}

/// numpy.linspace(a, b, n), ascending: x_i = i (b - a)/(n - 1) + a, x_{n-1} = b.
std::vector<double> linspace(const Located& at, const std::string& kind) {
  const std::vector<double> abn = numbers(at, 3, "[a, b, n]");
  const double a = abn[0], b = abn[1];
  const std::size_t n = checked_count(at.element(2), integer(at.element(2)));
  if (n == 1 && a != b) {
    at.fail("n = 1 gives only a = " + format_number(a) +
            ": set b = a or write the value as a list");
  }
  if (n > 1 && a == b) {
    at.fail("a = b = " + format_number(a) + " gives " + std::to_string(n) +
            " equal values: write one value as a list");
  }
  if (a > b) {
    at.fail("reversed " + kind + ": a = " + format_number(a) + " > b = " + format_number(b) +
            "; swap a and b (generated sweeps ascend; a list may take any order)");
  }
  std::vector<double> values(n, a);
  if (n == 1) return values;
  const double step = (b - a) / static_cast<double>(n - 1);
  for (std::size_t i = 0; i < n; ++i) values[i] = static_cast<double>(i) * step + a;
  values.back() = b;
  return values;
}

/// numpy.logspace(a, b, n): 10^x for the x of linspace(a, b, n).
std::vector<double> logspace(const Located& at) {
  std::vector<double> values = linspace(at, "logspace");
  for (double& x : values) x = std::pow(10.0, x);
  if (!std::isnormal(values.front()) || !std::isfinite(values.back())) {
    at.fail("10^a to 10^b leaves the range of a double (normal doubles span about 1e-307 to "
            "1e308)");
  }
  return values;
}

/// numpy.arange(a, b, step): a + i ((a + step) - a) for i < ceil((b - a)/step).
std::vector<double> arange(const Located& at) {
  const std::vector<double> abs = numbers(at, 3, "[a, b, step]");
  const double a = abs[0], b = abs[1], step = abs[2];
  if (!(step > 0)) at.element(2).fail("step must be positive, got " + format_number(step));
  if (b < a) {
    at.fail("reversed range: a = " + format_number(a) + " > b = " + format_number(b) +
            "; swap a and b (generated sweeps ascend; a list may take any order)");
  }
  const double count = std::ceil((b - a) / step);
  if (count < 1) {
    at.fail("empty range: the stop b = " + format_number(b) +
            " is excluded, as in numpy.arange; use linspace to include it");
  }
  if (count > static_cast<double>(kMaxAxisValues)) {
    at.fail("gives " + format_number(count) + " values, more than the limit of " +
            std::to_string(kMaxAxisValues) + " per axis");
  }
  const double delta = (a + step) - a;
  std::vector<double> values(static_cast<std::size_t>(count));
  for (std::size_t i = 0; i < values.size(); ++i) values[i] = a + static_cast<double>(i) * delta;
  return values;
}

/// An axis given as a list of numbers, each once.
std::vector<double> listed_values(const Located& at) {
  const std::vector<Located> elements = items(at);
  if (elements.empty()) at.fail("empty list: an axis needs at least one value");
  if (elements.size() > kMaxAxisValues) {
    at.fail("more than the limit of " + std::to_string(kMaxAxisValues) + " values per axis");
  }
  std::vector<double> values;
  std::map<double, std::size_t> seen;
  for (std::size_t i = 0; i < elements.size(); ++i) {
    const double value = number(elements[i]);
    const auto [it, fresh] = seen.emplace(value, i);
    if (!fresh) {
      elements[i].fail(format_number(value) + " is listed twice (first as value " +
                       std::to_string(it->second + 1) + "): an axis takes each value once");
    }
    values.push_back(value);
  }
  return values;
}

/// Location of a parsed name in an expression, 0-based (the first standalone occurrence).
std::size_t find_symbol(const std::string& expression, const std::string& name) {
  for (std::size_t at = expression.find(name); at != std::string::npos;
       at = expression.find(name, at + 1)) {
    const bool starts = at == 0 || !is_identifier_char(expression[at - 1]);
    const std::size_t after = at + name.size();
    if (starts && (after == expression.size() || !is_identifier_char(expression[after]))) return at;
  }
  return 0;
}

// ---- the reader ---------------------------------------------------------------------------

constexpr Method kMethods[] = {Method::automatic, Method::cvode_bdf, Method::cvode_adams,
                               Method::arkode_erk, Method::odeint_dopri5};
constexpr LinearSolver kLinearSolvers[] = {LinearSolver::automatic, LinearSolver::dense,
                                           LinearSolver::sparse};

template <class Enum, std::size_t N>
std::vector<std::string> enum_names(const Enum (&values)[N], const char* (*name)(Enum)) {
  std::vector<std::string> names;
  for (const Enum value : values) names.emplace_back(name(value));
  return names;
}

/// The longest study name: "<name>.shard-<i>.h5.journal" and the Slurm scripts' names stay
/// within the 255 bytes a file name may have.
constexpr std::size_t kMaxStudyName = 200;

class StudyReader {
 public:
  StudyReader(const std::string& file, const ModelRegistry& registry)
      : file_(file), registry_(registry) {}

  Study read(const std::string& contents);

 private:
  void read_header(const Map& top);
  void read_constants(const Map& top);
  void read_parameters(const Map& top);
  void read_sweep(const Map& top);
  void read_combine(const Map& top);
  void read_derived(const Map& top);
  void require_pseudo_parameters_used() const;
  void read_integrator(const Map& top);
  void read_record(const Map& top);
  void read_threshold(const Map& top);
  void read_calibrate(const Map& top);
  void read_output(const Map& top);
  /// Builds the model at the fixed values and at the extremes of every axis, after the
  /// derived expressions, so that what a job would reject is refused before any job.
  void check_model_accepts(const Map& top) const;
  CalibrationParameter read_calibrated(const Entry& entry) const;
  CalibrationTarget read_target(const Located& at) const;
  void read_target_data(const Located& at, CalibrationSpec& spec) const;
  /// Why `name` cannot be a condition of a calibration target (empty when it can), and, for a
  /// model parameter, why `value` is not allowed for it.
  std::string condition_problem(const std::string& name) const;
  std::string condition_value_problem(const std::string& name, double value) const;

  std::vector<double> axis_values(const Located& spec) const;
  void check_new_symbol(const Located& key, const std::string& name) const;
  void check_parameter_values(const Located& spec, const ParameterSpec& parameter,
                              const std::vector<double>& values) const;
  /// "fixed under parameters (line 4)", "swept (line 9)", ...: where a name was declared.
  std::string declared_as(const std::string& name) const;
  /// The symbols an expression uses with their 0-based positions, in order of appearance.
  std::vector<std::pair<std::string, std::size_t>> used_symbols(const Located& at,
                                                                const std::string& expression);
  std::string model_phrase() const { return "model '" + model_->name + "'"; }

  const std::string& file_;
  const ModelRegistry& registry_;
  const ModelInfo* model_ = nullptr;
  Study study_;
  mu::Parser expression_parser_;
  // The key that declared each name, for "also ... (line L)" and the unused-name check.
  std::map<std::string, Located> fixed_, constants_, axes_, derived_, calibrated_;
  std::vector<std::string> pseudo_axes_;
  std::set<std::string> used_by_derived_;
  std::uint64_t job_count_ = 1;
};

Study StudyReader::read(const std::string& contents) {
  study_.path = file_;
  study_.text = contents;
  study_.text_sha256 = sha256_hex(contents);

  YAML::Node document;
  std::optional<YAML::Mark> second;
  try {
    second = second_document(contents);
    document = YAML::Load(contents);
  } catch (const YAML::Exception& error) {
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
    root.fail("expected a map with the keys " + join(kTopKeys) + ", got " +
              describe(root.node()));
  }
  const Map top(root, &kTopKeys);

  read_header(top);
  read_constants(top);
  read_parameters(top);
  read_sweep(top);
  read_combine(top);
  read_derived(top);
  require_pseudo_parameters_used();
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
  read_output(top);
  check_model_accepts(top);
  study_.sha256 = study_identity(study_);
  return study_;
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
    output->value.fail("'" + study_.output + "' is absolute: a study's output is relative to the "
                       "working directory (give another path with --output)");
  }
  for (const auto& part : path) {
    if (part == "..") {
      output->value.fail("'" + study_.output + "' leaves the working directory: a study's output "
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
  const bool valid_name =
      !study_.name.empty() && study_.name[0] != '.' && study_.name[0] != '-' &&
      std::all_of(study_.name.begin(), study_.name.end(),
                  [](char c) { return is_identifier_char(c) || c == '-' || c == '.'; });
  if (!valid_name) {
    name.value.fail("'" + excerpt(study_.name) + "' is not a valid study name: use letters, digits, '_', "
                    "'-' and '.', starting with a letter or digit (it names the results file)");
  }
  const Entry& model = top.require("model", "the registered name of the model");
  study_.model = text(model.value);
  if (!registry_.contains(study_.model)) {
    model.value.fail("unknown model '" + excerpt(study_.model) + "' (registered models: " +
                     join(registry_.names()) + ")");
  }
  model_ = &registry_.find(study_.model);
  if (const Entry* description = top.find("description")) {
    study_.description = text(description->value);
  }
}

void StudyReader::check_new_symbol(const Located& key, const std::string& name) const {
  if (!is_identifier(name)) {
    key.fail("'" + name + "' is not a valid name: use letters, digits and '_', starting with a "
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
    key.fail("is reserved for the results file's own datasets (reserved: " +
             join(kReservedNames) + ")");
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

void StudyReader::read_parameters(const Map& top) {
  const Entry* entry = top.find("parameters");
  if (entry == nullptr) return;
  const Map parameters(entry->value, nullptr);
  for (const Entry& parameter : parameters.entries()) {
    const int index = model_->parameter_index(parameter.name);
    if (index < 0) {
      parameter.key.fail("not a parameter of " + model_phrase() + " (parameters: " +
                         join(names_of(model_->parameters)) + ")");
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
    spec.fail("expected a list of values or a map with one of " + join(kSpacingKeys) +
              ", got " + describe(spec.node()));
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
      axis.key.fail("is also " + declared_as(axis.name) +
                    ": a parameter is either fixed or swept");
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
        lengths += (lengths.empty() ? "" : ", ") + axis.name + ": " +
                   std::to_string(axis.values.size());
      }
      if (!equal) {
        combine->value.fail("zip walks the axes together and needs equal lengths, got " +
                            lengths);
      }
    }
  }
  if (study_.axes.empty()) return;
  if (study_.combine == Combine::zip) {
    job_count_ = study_.axes.front().values.size();
    return;
  }
  for (const Axis& axis : study_.axes) {
    if (job_count_ > kMaxJobs / axis.values.size()) {
      top.find("sweep")->value.fail("the product of the axis lengths exceeds the limit of 2^53 "
                                    "jobs");
    }
    job_count_ *= axis.values.size();
  }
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
    at.fail("\"" + expression + "\" does not parse " + where + ": " + reason);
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
      formula.key.fail("not a parameter of " + model_phrase() +
                       ": only model parameters are derived (parameters: " +
                       join(names_of(model_->parameters)) + ")");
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
      const std::string where =
          " at character " + std::to_string(position + 1) + " of \"" + expression + "\"";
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
        formula.value.fail("unknown symbol '" + excerpt(symbol) + "'" + where + " (symbols: " +
                           join(symbols) + ")");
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
      constants_.at(name).fail("is not used by any derived expression: a constant is not "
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
    settings.max_steps = integer(max_steps->value);
    if (settings.max_steps < 1) {
      max_steps->value.fail("must be positive, got " + std::to_string(settings.max_steps));
    }
  }
  if (settings.sample_dt > settings.t_end) {
    if (const Entry* sample_dt = integrator.find("sample_dt")) {
      sample_dt->value.fail(format_number(settings.sample_dt) + " exceeds t_end = " +
                            format_number(settings.t_end));
    }
    if (const Entry* t_end = integrator.find("t_end")) {
      t_end->value.fail(format_number(settings.t_end) + " is shorter than the model's sample_dt "
                        "= " + format_number(settings.sample_dt) + " (set a smaller sample_dt)");
    }
  }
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
    const long job = integer(element);
    if (job < 0) element.fail("job indices start at 0, got " + std::to_string(job));
    const auto index = static_cast<std::uint64_t>(job);
    if (index >= job_count_) {
      element.fail("job " + std::to_string(job) + " does not exist (jobs are numbered 0 to " +
                   std::to_string(job_count_ - 1) + ")");
    }
    if (!listed.insert(index).second) {
      element.fail("job " + std::to_string(job) + " is listed twice");
    }
    spec.jobs.push_back(index);
  }
  if (const Entry* series = record.find("series")) {
    spec.series = members_of(series->value, model_->series, "series", model_->name);
  }
  study_.record = std::move(spec);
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
  if (index < 0 && constants_.count(spec.parameter) == 0 && axes_.count(spec.parameter) == 0) {
    std::vector<std::string> searchable;
    for (const auto& p : model_->parameters) {
      if (derived_.count(p.name) == 0 && !p.integer) searchable.push_back(p.name);
    }
    for (const auto& [name, value] : study_.constants) searchable.push_back(name);
    searchable.insert(searchable.end(), pseudo_axes_.begin(), pseudo_axes_.end());
    parameter.value.fail("unknown symbol '" + excerpt(spec.parameter) + "' (searchable: " +
                         join(searchable) + ")");
  }
  if (index >= 0 && model_->parameters[index].integer) {
    parameter.value.fail("'" + spec.parameter + "' is an integer parameter: a threshold "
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
    spec.observable =
        member_of(observable.value, model_->observables, "observables", model_->name);
    spec.level = number(threshold.require("level", "for criterion: observable, the crossing "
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
    const long value = integer(given->value);
    if (value < minimum || value > 1'000'000) {
      given->value.fail("must be from " + std::to_string(minimum) + " to 1000000, got " +
                        std::to_string(value));
    }
    *field = static_cast<int>(value);
  }
  study_.threshold = spec;
}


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
    std::vector<std::string> calibratable;
    for (const auto& p : model_->parameters) {
      if (derived_.count(p.name) == 0 && axes_.count(p.name) == 0 && !p.integer) {
        calibratable.push_back(p.name);
      }
    }
    for (const auto& [constant, value] : study_.constants) calibratable.push_back(constant);
    entry.key.fail("unknown symbol (calibratable: " + join(calibratable) + ")");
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
      entry.key.fail("starts at its value in the study, " + format_number(parameter.start) +
                     " (" + origin + "), which is outside the bounds " + range +
                     ": give a start");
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
  if (model_->parameter_index(name) >= 0 || constants_.count(name) > 0 ||
      axes_.count(name) > 0) {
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
  return "is not a symbol of the study (symbols: " + join(symbols) + ")";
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
  t.observable =
      member_of(target.require("observable", "the observable to match").value,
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
    const bool given = std::any_of(t.at.begin(), t.at.end(),
                                   [&](const auto& c) { return c.first == axis.name; });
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
                                 ": calibrate.data" + (key.empty() ? "" : "." + key) + ": " +
                                 what,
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
            fail(number_of_line, field.column, "", "column '" + excerpt(field.text) + "' " + problem);
          }
        }
        columns.push_back(field.text);
      }
      for (const char* required : {"observable", "value"}) {
        if (!contains(columns, required)) {
          fail(number_of_line, 1, "",
               std::string("the header has no column '") + required + "' (columns: " +
                   excerpt(join(columns), 2 * kMaxExcerpt) + "; a data file has observable, value, optionally sigma, "
                   "and one column per symbol set for the row's run)");
        }
      }
      for (const Axis& axis : study_.axes) {
        if (!contains(columns, axis.name)) {
          fail(number_of_line, 1, "",
               "no column for the swept axis " + axis.name + " (each row is one run of the "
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
    at.fail("the data file " + file + " holds no target rows (a header line, then one line "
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
    const long value = integer(evaluations->value);
    if (value < 1 || value > 1'000'000) {
      evaluations->value.fail("must be from 1 to 1000000, got " + std::to_string(value));
    }
    spec.max_evaluations = static_cast<int>(value);
  }
  if (const Entry* apply = calibrate.find("apply")) spec.apply = boolean(apply->value);
  study_.calibration = std::move(spec);
}

}  // namespace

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
    return "the path has " + std::to_string(path.size()) + " characters, more than the file "
           "system takes (" + std::to_string(kPathMax) + ")";
  }
  for (const auto& part : std::filesystem::path(path)) {
    if (part.string().size() + kSuffix > kNameMax) {
      return "the name '" + part.string().substr(0, 40) + "...' has " +
             std::to_string(part.string().size()) + " characters: with the journal's suffix it "
             "exceeds the " + std::to_string(kNameMax) + " a file name may have (at most " +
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
