#include "identity.hpp"

#include "error.hpp"
#include "integrator_names.hpp"
#include "sample.hpp"

#include <algorithm>
#include <map>

namespace oddsweep {

namespace {

/// Axes up to this length are listed value by value, so a change names the value.
constexpr std::size_t kListedValues = 100000;

std::string numbers_text(const std::vector<double>& values) {
  std::string text;
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (i) text += ' ';
    text += format_number(values[i]);
  }
  return text;
}

/// sha256_hex(numbers_text(values)), one number at a time.
std::string numbers_sha256(const std::vector<double>& values) {
  Sha256 hash;
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (i) hash.update(" ");
    hash.update(format_number(values[i]));
  }
  return hash.hex();
}

void add_sorted(std::vector<std::pair<std::string, std::string>>& out, const std::string& prefix,
                std::vector<std::pair<std::string, double>> values) {
  std::sort(values.begin(), values.end());
  for (const auto& [name, value] : values) out.emplace_back(prefix + name, format_number(value));
}

/// At most `limit` characters of a section's text, for messages.
std::string excerpt(const std::string& text, std::size_t limit = 120) {
  return text.size() <= limit ? text : text.substr(0, limit) + "...";
}

/// A section written "key value, key value, ..." (the integrator's, the refinement's) as its
/// pairs in order; empty when the text is not of that form.
std::vector<std::pair<std::string, std::string>> key_values(const std::string& text) {
  std::vector<std::pair<std::string, std::string>> pairs;
  std::size_t at = 0;
  while (at < text.size()) {
    const std::size_t end = std::min(text.find(", ", at), text.size());
    const std::string item = text.substr(at, end - at);
    const std::size_t space = item.find(' ');
    if (space == std::string::npos || space == 0) return {};
    pairs.emplace_back(item.substr(0, space), item.substr(space + 1));
    at = end + 2;
  }
  return pairs;
}

/// The keys of a "key value, ..." section that differ, each as "section.key: new, was old"
/// (an added or removed key likewise); empty when either text is not of that form.
std::vector<std::string> changed_keys(const std::string& section, const std::string& now,
                                      const std::string& was) {
  const auto after = key_values(now);
  const auto before = key_values(was);
  if (after.empty() || before.empty()) return {};
  const std::map<std::string, std::string> old_values(before.begin(), before.end());
  const std::map<std::string, std::string> new_values(after.begin(), after.end());
  std::vector<std::string> changes;
  for (const auto& [key, value] : after) {
    const auto it = old_values.find(key);
    if (it == old_values.end()) {
      changes.push_back(section + "." + key + ": " + excerpt(value) + ", was not set");
    } else if (it->second != value) {
      changes.push_back(section + "." + key + ": " + excerpt(value) + ", was " +
                        excerpt(it->second));
    }
  }
  for (const auto& [key, value] : before) {
    if (new_values.count(key) == 0) {
      changes.push_back(section + "." + key + ": not set, was " + excerpt(value));
    }
  }
  return changes;
}

std::vector<double> split_numbers(const std::string& text) {
  std::vector<double> values;
  std::size_t at = 0;
  while (at < text.size()) {
    const std::size_t end = std::min(text.find(' ', at), text.size());
    values.push_back(std::stod(text.substr(at, end - at)));
    at = end + 1;
  }
  return values;
}

}  // namespace

std::vector<std::pair<std::string, std::string>> canonical_sections(const Study& study) {
  std::vector<std::pair<std::string, std::string>> out;
  out.emplace_back("model", study.model);
  add_sorted(out, "constants.", study.constants);
  add_sorted(out, "parameters.", study.parameters);
  for (std::size_t a = 0; a < study.axes.size(); ++a) {
    const Axis& axis = study.axes[a];
    // A long axis enters by the hash of its values' text, a text of tens of megabytes that
    // is never built.
    out.emplace_back(
        "sweep." + axis.name,
        "axis " + std::to_string(a) + ", " + std::to_string(axis.values.size()) + " values: " +
            (axis.values.size() <= kListedValues ? numbers_text(axis.values)
                                                 : "sha256 " + numbers_sha256(axis.values)));
  }
  out.emplace_back("combine", study.combine == Combine::zip ? "zip" : "product");
  if (study.sample) {
    // What fixes the draws; quantiles, bootstrap and confidence shape only /sensitivity.
    const SampleSpec& sample = *study.sample;
    std::string text = std::string("method ") + sample_method_name(sample.method) + ", design " +
                       (sample.design == SampleDesignKind::saltelli ? "saltelli" : "plain") +
                       ", size " + std::to_string(sample.size) + ", seed " +
                       std::to_string(sample.seed);
    for (const UncertainInput& input : sample.inputs) {
      text += "; " + input.name + " " + distribution_name(input.distribution.kind) + " " +
              numbers_text(input.distribution.parameters);
    }
    out.emplace_back("sample", text);
  }
  for (std::size_t d = 0; d < study.derived.size(); ++d) {
    out.emplace_back("derived." + study.derived[d].name,
                     "position " + std::to_string(d) + ": " + study.derived[d].expression);
  }
  const IntegratorSettings& s = study.integrator;
  out.emplace_back("integrator",
                   std::string("method ") + method_name(s.method) + ", linear_solver " +
                       linear_solver_name(s.linear_solver) + ", rtol " + format_number(s.rtol) +
                       ", atol " + format_number(s.atol) + ", t_end " + format_number(s.t_end) +
                       ", max_steps " + std::to_string(s.max_steps) + ", sample_dt " +
                       format_number(s.sample_dt) + ", record_dt " + format_number(s.record_dt));
  std::string observables;
  for (const auto& name : study.observables) {
    if (!observables.empty()) observables += ' ';
    observables += name;
  }
  out.emplace_back("observables", observables);
  if (study.record) {
    std::string record = "jobs";
    for (const auto job : study.record->jobs) {
      record += ' ';
      record += std::to_string(job);
    }
    record += "; series";
    for (const auto& name : study.record->series) record += " " + name;
    out.emplace_back("record", record);
  }
  if (study.refine) {
    const RefineSpec& r = *study.refine;
    std::string text =
        "observable " + r.observable + ", criterion " + refine_criterion_name(r.criterion);
    if (r.criterion == RefineCriterion::jump) text += ", tolerance " + format_number(r.tolerance);
    text += ", axes";
    for (const auto& axis : r.axes) text += " " + axis;
    text += ", depth " + std::to_string(r.depth) + ", max_jobs " + std::to_string(r.max_jobs);
    out.emplace_back("refine", text);
  }
  if (study.calibration && study.calibration->apply) {
    const CalibrationSpec& c = *study.calibration;
    std::string text = "algorithm " + c.algorithm + ", loss " +
                       (c.loss == CalibrationLoss::absolute ? "absolute" : "least_squares") +
                       ", xtol_rel " + format_number(c.xtol_rel) + ", ftol_abs " +
                       format_number(c.ftol_abs) + ", max_evaluations " +
                       std::to_string(c.max_evaluations) + ", data sha256 " + c.data_sha256;
    for (const auto& p : c.parameters) {
      text += "; fit " + p.name + " in [" + format_number(p.lower) + ", " + format_number(p.upper) +
              "] from " + format_number(p.start);
    }
    for (const auto& t : c.targets) {
      text += "; target " + t.observable + " = " + format_number(t.value) + " +- " +
              format_number(t.sigma) + " at";
      for (const auto& [name, value] : t.at) text += " " + name + "=" + format_number(value);
    }
    out.emplace_back("calibrate", text);
  }
  return out;
}

std::string study_identity(const Study& study) {
  std::string canonical;
  for (const auto& [name, text] : canonical_sections(study)) canonical += name + "\n" + text + "\n";
  return sha256_hex(canonical);
}

std::string describe_study_change(const Study& was, const Study& now) {
  const auto before = canonical_sections(was);
  const auto after = canonical_sections(now);
  const std::map<std::string, std::string> old_sections(before.begin(), before.end());
  const std::map<std::string, std::string> new_sections(after.begin(), after.end());
  std::vector<std::string> changes;
  for (const auto& [name, text] : after) {
    const auto it = old_sections.find(name);
    if (it == old_sections.end()) {
      changes.push_back(name + " was added (" + excerpt(text) + ")");
    } else if (it->second != text) {
      const bool keyed = name == "integrator" || name == "refine";
      if (const auto keys =
              keyed ? changed_keys(name, text, it->second) : std::vector<std::string>{};
          !keys.empty()) {
        changes.insert(changes.end(), keys.begin(), keys.end());
        continue;
      }
      std::string change = name + ": " + excerpt(text) + ", was " + excerpt(it->second);
      if (name.rfind("sweep.", 0) == 0 && text.find("sha256") == std::string::npos &&
          it->second.find("sha256") == std::string::npos) {
        const auto a = split_numbers(text.substr(text.find(": ") + 2));
        const auto b = split_numbers(it->second.substr(it->second.find(": ") + 2));
        std::size_t k = 0;
        while (k < a.size() && k < b.size() && a[k] == b[k]) ++k;
        if (a.size() != b.size()) {
          change =
              name + ": " + std::to_string(a.size()) + " values, was " + std::to_string(b.size());
        } else if (k < a.size()) {
          change = name + ": value " + std::to_string(k + 1) + " is " + format_number(a[k]) +
                   ", was " + format_number(b[k]);
        }
      }
      changes.push_back(change);
    }
  }
  for (const auto& [name, text] : before) {
    if (new_sections.count(name) == 0) changes.push_back(name + " was removed");
  }
  std::string joined;
  for (const auto& change : changes) {
    if (!joined.empty()) joined += "; ";
    joined += change;
  }
  return joined;
}

}  // namespace oddsweep
