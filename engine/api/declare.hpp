// A model's tables, each entry declared once together with the member it fills.
//
// A model keeps its parameters in a plain struct P and its observables in a plain struct O.
// One call per entry binds the name, default, unit, bounds, doc and, where the doc is longer
// than kMaxLabelLength, a short label (a plot's axis label) to the member:
//
//     struct Parameters { double kappa; int rows; };
//     const ParameterTable<Parameters> table = ParameterTable<Parameters>()
//         .add(&Parameters::kappa, "kappa", 48e-3, "N m/rad", positive, "hinge stiffness")
//         .add(&Parameters::rows, "rows", 4, "1", at_least(1), "rows of hexagons, bottom row "
//              "first (the wall's height in cells)", "rows of hexagons");
//     Parameters p = table.read(values);   // filled by position, bounds checked
//
// and likewise `QuantityTable<O>` for the observables: the observer fills an O by member and
// `write` puts it into the engine's row in table order, so no index is kept in step with a
// table by hand. The tables hand the engine the ParameterSpec and QuantitySpec lists of
// ModelInfo, so the engine sees nothing of P or O.
#pragma once

#include "error.hpp"
#include "model.hpp"

#include <cstddef>
#include <functional>
#include <span>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

namespace oddsweep {

/// The admissible interval of a parameter (ParameterSpec's lower, upper and open ends).
struct Bounds {
  double lower = -kInfinity;
  double upper = kInfinity;
  bool lower_open = false;
  bool upper_open = false;
};

inline constexpr Bounds any_value{};
/// (0, inf): masses, lengths, stiffnesses that must not vanish.
inline constexpr Bounds positive{0.0, kInfinity, true, false};
/// [0, inf).
inline constexpr Bounds non_negative{0.0, kInfinity, false, false};
/// [lower, inf).
constexpr Bounds at_least(double lower) { return {lower, kInfinity, false, false}; }
/// (lower, inf).
constexpr Bounds above(double lower) { return {lower, kInfinity, true, false}; }
/// [lower, upper].
constexpr Bounds within(double lower, double upper) { return {lower, upper, false, false}; }
/// [lower, upper).
constexpr Bounds from_below(double lower, double upper) { return {lower, upper, false, true}; }
/// (lower, upper].
constexpr Bounds up_to(double lower, double upper) { return {lower, upper, true, false}; }

/// The parameter table of a model whose parameters live in the struct P.
template <class P>
class ParameterTable {
 public:
  /// A real parameter.
  ParameterTable&& add(double P::*member, std::string name, double default_value, std::string unit,
                       Bounds bounds, std::string doc, std::string label = {}) && {
    push(member, std::move(name), default_value, std::move(unit), bounds, std::move(doc),
         std::move(label), false);
    return std::move(*this);
  }
  /// A count, size or index: the study must give an integer.
  ParameterTable&& add(int P::*member, std::string name, double default_value, std::string unit,
                       Bounds bounds, std::string doc, std::string label = {}) && {
    push(member, std::move(name), default_value, std::move(unit), bounds, std::move(doc),
         std::move(label), true);
    return std::move(*this);
  }
  /// A switch: 0 or 1.
  ParameterTable&& add(bool P::*member, std::string name, bool default_value, std::string doc,
                       std::string label = {}) && {
    push(member, std::move(name), default_value ? 1.0 : 0.0, "1", within(0, 1), std::move(doc),
         std::move(label), true);
    return std::move(*this);
  }

  /// Every entry of `table`, filling the member `part` of P (parameters shared by several
  /// models: the wall's shape and material).
  template <class S>
  ParameterTable&& include(const ParameterTable<S>& table, S P::*part) && {
    for (std::size_t i = 0; i < table.specs_.size(); ++i) {
      specs_.push_back(table.specs_[i]);
      setters_.push_back(
          [set = table.setters_[i], part](P& p, double value) { set(p.*part, value); });
    }
    return std::move(*this);
  }

  /// The table as the engine reads it (ModelInfo::parameters).
  const std::vector<ParameterSpec>& specs() const { return specs_; }

  /// The struct filled from `values`, given in the order of this table. Throws ModelError
  /// for values of another table and for a value outside its bounds or not an integer where
  /// one is declared: the engine refuses those in a study before any work; this refuses them
  /// for a model built directly (tests, tools).
  P read(const ParameterValues& values) const {
    const std::span<const double> v = values.values();
    if (v.size() != specs_.size()) {
      throw ModelError("parameter values: got " + std::to_string(v.size()) +
                       " values for a table of " + std::to_string(specs_.size()));
    }
    require_within_bounds(values);
    P p{};
    for (std::size_t i = 0; i < specs_.size(); ++i) {
      if (values.specs()[i].name != specs_[i].name) {
        throw ModelError("parameter values: entry " + std::to_string(i) + " is '" +
                         values.specs()[i].name + "', the table's is '" + specs_[i].name + "'");
      }
      setters_[i](p, v[i]);
    }
    return p;
  }

  /// The struct at the table's defaults.
  P defaults() const {
    std::vector<double> v;
    for (const auto& spec : specs_) v.push_back(spec.default_value);
    return read(ParameterValues(specs_, std::move(v)));
  }

 private:
  template <class>
  friend class ParameterTable;
  using Setter = std::function<void(P&, double)>;

  template <class Field>
  void push(Field P::*member, std::string name, double default_value, std::string unit,
            Bounds bounds, std::string doc, std::string label, bool integer) {
    ParameterSpec spec;
    spec.name = std::move(name);
    spec.default_value = default_value;
    spec.unit = std::move(unit);
    spec.lower = bounds.lower;
    spec.upper = bounds.upper;
    spec.lower_open = bounds.lower_open;
    spec.upper_open = bounds.upper_open;
    spec.doc = std::move(doc);
    spec.label = std::move(label);
    spec.integer = integer;
    specs_.push_back(std::move(spec));
    setters_.push_back([member](P& p, double value) {
      if constexpr (std::is_same_v<Field, bool>) {
        p.*member = value != 0.0;
      } else {
        p.*member = static_cast<Field>(value);
      }
    });
  }

  std::vector<ParameterSpec> specs_;
  std::vector<Setter> setters_;
};

/// The observable table of a model whose observables an observer collects in the struct O.
template <class O>
class QuantityTable {
 public:
  QuantityTable&& add(double O::*member, std::string name, std::string unit, std::string doc,
                      std::string label = {}) && {
    specs_.push_back({std::move(name), std::move(unit), std::move(doc), 1, {}, std::move(label)});
    members_.push_back(member);
    return std::move(*this);
  }

  /// The table as the engine reads it (ModelInfo::observables).
  const std::vector<QuantitySpec>& specs() const { return specs_; }

  /// Writes the members of `values` in table order (Observer::finish's row).
  void write(const O& values, std::span<double> row) const {
    if (row.size() != members_.size()) {
      throw ModelError("observables: a row of " + std::to_string(row.size()) +
                       " values for a table of " + std::to_string(members_.size()));
    }
    for (std::size_t i = 0; i < members_.size(); ++i) row[i] = values.*members_[i];
  }

 private:
  std::vector<QuantitySpec> specs_;
  std::vector<double O::*> members_;
};

}  // namespace oddsweep
