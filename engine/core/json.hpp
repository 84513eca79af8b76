// JSON text for the `--json` output of `oddsweep info`, `status`, `models` and `validate`
// (RFC 8259; the schema of each is in docs/json.md). A writer that puts the commas and the
// escapes where they belong, so that no command builds JSON by hand:
//     JsonWriter json;
//     json.begin_object();
//     json.key("jobs").value(48);
//     json.end_object();   // json.text() == "{\"jobs\":48}"
// Numbers are written exactly (the shortest text that reads back as the same double);
// NaN and the infinities, which JSON has not, are null.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace oddsweep {

class JsonWriter {
 public:
  JsonWriter& begin_object();
  JsonWriter& end_object();
  JsonWriter& begin_array();
  JsonWriter& end_array();
  /// The key of the next member of the object being written.
  JsonWriter& key(const std::string& name);
  JsonWriter& value(const std::string& text);
  JsonWriter& value(const char* text) { return value(std::string(text)); }
  JsonWriter& value(double number);
  JsonWriter& value(std::int64_t number);
  JsonWriter& value(std::uint64_t number);
  JsonWriter& value(int number) { return value(static_cast<std::int64_t>(number)); }
  JsonWriter& value(bool flag);
  JsonWriter& null();
  /// A list of strings, or of numbers, as one array.
  JsonWriter& value(const std::vector<std::string>& texts);
  JsonWriter& value(const std::vector<double>& numbers);
  /// The document, with a final newline once the outermost value is closed.
  std::string text() const { return text_ + (depth_ == 0 ? "\n" : ""); }

 private:
  void before_value();
  std::string text_;
  std::vector<bool> first_;  ///< per open container: no member written yet
  bool after_key_ = false;
  int depth_ = 0;
};

/// `text` as a JSON string, quotes included (control characters as \u00XX).
std::string json_quoted(const std::string& text);

}  // namespace oddsweep
