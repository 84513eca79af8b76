// Reading YAML with an address: every value a study (or a data file) gives is taken through
// these helpers, so that every problem is reported as FILE:LINE:COLUMN: key.path: what is
// wrong (hint), before any work (study_reader.cpp says which node each points at).
#pragma once

#include "error.hpp"
#include "model.hpp"
#include "safe_file.hpp"
#include "study.hpp"
#include "suggest.hpp"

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

namespace oddsweep::study_reading {

/// One axis longer than this is a typo (a range step of 1e-9), not a study.
constexpr std::size_t kMaxAxisValues = 10'000'000;
/// Longest error message: values echoed in one are excerpts, and this bounds the rest.
constexpr std::size_t kMaxMessage = 4096;
/// Longest excerpt of a value echoed in a message (safe_file.hpp's default).
constexpr std::size_t kMaxExcerpt = 64;
/// The largest integer a study takes: every integer up to 2^53 - 1 is exact as a double,
/// which is how the results file's readers (numpy, h5py) see a number.
constexpr long kMaxExactInteger = (long{1} << 53) - 1;

inline std::string join(const std::vector<std::string>& names) {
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

inline bool contains(const std::vector<std::string>& names, const std::string& name) {
  return std::find(names.begin(), names.end(), name) != names.end();
}

/// `what` about the unknown `name`, then the nearest valid names, then all of them:
/// "unknown key: did you mean 'sweep'? (allowed: study, model, ...)" (suggest.hpp).
inline std::string unknown_name(const std::string& what, const std::string& name,
                                const std::string& label, const std::vector<std::string>& valid) {
  const std::string suggestion = did_you_mean(name, valid);
  return what + (suggestion.empty() ? " " : ": " + suggestion) + "(" + label + ": " + join(valid) +
         ")";
}

inline bool is_identifier_char(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_';
}

inline bool is_identifier(const std::string& name) {
  if (name.empty() || !((name[0] >= 'a' && name[0] <= 'z') || (name[0] >= 'A' && name[0] <= 'Z'))) {
    return false;
  }
  return std::all_of(name.begin(), name.end(), is_identifier_char);
}

/// What a node is, for "expected X, got Y".
inline std::string describe(const YAML::Node& node) {
  switch (node.Type()) {
    case YAML::NodeType::Map:
      return "a map";
    case YAML::NodeType::Sequence:
      return "a list";
    case YAML::NodeType::Scalar:
      return node.Tag() == "!" ? "the quoted string \"" + excerpt(node.Scalar()) + "\""
                               : "'" + excerpt(node.Scalar()) + "'";
    default:
      return "no value";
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
inline std::optional<YAML::Mark> second_document(const std::string& contents) {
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
        named_key.fail(unknown_name("unknown key", name, "allowed", *allowed));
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
inline NumberSyntax parse_number(const std::string& written, double& value) {
  // YAML's spellings of infinity and NaN; from_chars' own ("inf", "nan") are caught below.
  static const std::set<std::string> kYamlNonFinite = {".inf",  ".Inf",  ".INF",  "+.inf",
                                                       "+.Inf", "+.INF", "-.inf", "-.Inf",
                                                       "-.INF", ".nan",  ".NaN",  ".NAN"};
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
inline std::string number_problem(NumberSyntax syntax, const std::string& written,
                                  const std::string& described) {
  switch (syntax) {
    case NumberSyntax::non_finite:
      return excerpt(written) + " is not finite (every number in a study must be finite)";
    case NumberSyntax::out_of_range:
      return excerpt(written) + " is outside the range of a double";
    default:
      return "expected a number, got " + described;
  }
}

inline double number(const Located& at) {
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

inline double positive(const Located& at) {
  const double value = number(at);
  if (!(value > 0)) at.fail("must be positive, got " + format_number(value));
  return value;
}

/// A whole number, exactly: written as digits (with an optional sign), or as a number whose
/// value is whole (1e6). Empty when it lies beyond +-kMaxExactInteger, where the caller says
/// which range it takes; "expected an integer" when it has a fraction.
inline std::optional<long> exact_integer(const Located& at) {
  const double value = number(at);
  std::string_view digits = at.node().Scalar();
  if (digits.size() > 1 && digits[0] == '+') digits.remove_prefix(1);
  long exact = 0;
  const auto [end, error] = std::from_chars(digits.data(), digits.data() + digits.size(), exact);
  if (end == digits.data() + digits.size() && error != std::errc::invalid_argument) {
    const bool inside =
        error == std::errc() && exact >= -kMaxExactInteger && exact <= kMaxExactInteger;
    return inside ? std::optional<long>(exact) : std::nullopt;
  }
  if (value != std::trunc(value)) at.fail("expected an integer, got " + format_number(value));
  if (std::fabs(value) > static_cast<double>(kMaxExactInteger)) return std::nullopt;
  return static_cast<long>(value);
}

/// The value as the file writes it, for messages: never a rounded double.
inline std::string written(const Located& at) { return excerpt(at.node().Scalar()); }

/// An integer from `lowest` to `highest`, else "must be from LOWEST to HIGHEST<unit>, got
/// WRITTEN".
inline long integer(const Located& at, long lowest, long highest, const std::string& unit = "") {
  const std::optional<long> value = exact_integer(at);
  if (!value || *value < lowest || *value > highest) {
    at.fail("must be from " + std::to_string(lowest) + " to " + std::to_string(highest) + unit +
            ", got " + written(at));
  }
  return *value;
}

/// An expression for a message, quoted: whole up to kMaxQuotedExpression characters, else the
/// stretch around `position` (0-based) between "...", with the expression's length.
inline std::string quoted_expression(const std::string& expression, std::size_t position) {
  if (expression.size() <= kMaxQuotedExpression) {
    return "\"" + excerpt(expression, kMaxQuotedExpression) + "\"";
  }
  constexpr std::size_t kBefore = kMaxQuotedExpression / 2;
  std::size_t first = position > kBefore ? std::min(position, expression.size()) - kBefore : 0;
  // Not inside a UTF-8 sequence: start at its lead byte's successor.
  while (first < expression.size() &&
         (static_cast<unsigned char>(expression[first]) & 0xC0) == 0x80) {
    ++first;
  }
  return "\"" + std::string(first > 0 ? "..." : "") +
         excerpt(std::string_view(expression).substr(first), kMaxQuotedExpression) +
         "\" (an expression of " + std::to_string(expression.size()) + " characters)";
}

inline std::string text(const Located& at) {
  if (!at.node().IsScalar()) at.fail("expected a string, got " + describe(at.node()));
  return at.node().Scalar();
}

/// YAML's true or false, unquoted (yes, on, y and their opposites are not booleans here).
inline bool boolean(const Located& at) {
  static const std::set<std::string> kTrue = {"true", "True", "TRUE"};
  static const std::set<std::string> kFalse = {"false", "False", "FALSE"};
  const YAML::Node& node = at.node();
  const bool plain = node.IsScalar() && node.Tag() != "!";
  if (!plain || (kTrue.count(node.Scalar()) == 0 && kFalse.count(node.Scalar()) == 0)) {
    at.fail("expected true or false, got " + describe(node));
  }
  return kTrue.count(node.Scalar()) > 0;
}

inline std::size_t choice(const Located& at, const std::vector<std::string>& names) {
  const std::string value = text(at);
  const auto it = std::find(names.begin(), names.end(), value);
  if (it == names.end()) {
    at.fail(unknown_name("unknown value '" + excerpt(value) + "'", value, "allowed", names));
  }
  return static_cast<std::size_t>(it - names.begin());
}

inline std::vector<Located> items(const Located& at) {
  if (!at.node().IsSequence()) at.fail("expected a list, got " + describe(at.node()));
  std::vector<Located> out;
  for (std::size_t i = 0; i < at.node().size(); ++i) out.push_back(at.element(i));
  return out;
}

/// Exactly `count` numbers, written [a, b, ...].
inline std::vector<double> numbers(const Located& at, std::size_t count, const std::string& form) {
  const std::vector<Located> elements = items(at);
  if (elements.size() != count) {
    at.fail("expected " + form + ", got " + std::to_string(elements.size()) + " values");
  }
  std::vector<double> out;
  for (const auto& element : elements) out.push_back(number(element));
  return out;
}

/// Why `name` is not in `table` (the observables or the series of a model); empty if it is.
inline std::string membership_problem(const std::string& name,
                                      const std::vector<QuantitySpec>& table,
                                      const std::string& table_name, const std::string& model) {
  const std::vector<std::string> known = names_of(table);
  if (contains(known, name)) return {};
  return unknown_name(
      "'" + excerpt(name) + "' is not one of the " + table_name + " of model '" + model + "'", name,
      table_name, known);
}

/// A name from `table`.
inline std::string member_of(const Located& at, const std::vector<QuantitySpec>& table,
                             const std::string& table_name, const std::string& model) {
  const std::string name = text(at);
  const std::string problem = membership_problem(name, table, table_name, model);
  if (!problem.empty()) at.fail(problem);
  return name;
}

/// A non-empty list of distinct names from `table`.
inline std::vector<std::string> members_of(const Located& at,
                                           const std::vector<QuantitySpec>& table,
                                           const std::string& table_name,
                                           const std::string& model) {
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

}  // namespace oddsweep::study_reading
