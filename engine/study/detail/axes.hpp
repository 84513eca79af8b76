// The generated axes of a sweep (linspace, logspace, range) and listed values; the rules
// are in study_reader.cpp's opening comment and configs/README.md.
#pragma once

#include "yaml_read.hpp"

#include <cstddef>
#include <string>
#include <vector>

namespace oddsweep::study_reading {

// ---- sweep values -------------------------------------------------------------------------

/// The n of linspace and logspace.
inline std::size_t checked_count(const Located& at) {
  const std::optional<long> n = exact_integer(at);
  if (number(at) < 1) at.fail("n = " + written(at) + " gives no values; n must be at least 1");
  if (!n || static_cast<std::size_t>(*n) > kMaxAxisValues) {
    at.fail("n = " + written(at) + " exceeds the limit of " + std::to_string(kMaxAxisValues) +
            " values per axis");
  }
  return static_cast<std::size_t>(*n);
}

/// numpy.linspace(a, b, n), ascending: x_i = i (b - a)/(n - 1) + a, x_{n-1} = b.
inline std::vector<double> linspace(const Located& at, const std::string& kind) {
  const std::vector<double> abn = numbers(at, 3, "[a, b, n]");
  const double a = abn[0], b = abn[1];
  const std::size_t n = checked_count(at.element(2));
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
inline std::vector<double> logspace(const Located& at) {
  std::vector<double> values = linspace(at, "logspace");
  for (double& x : values) x = std::pow(10.0, x);
  if (!std::isnormal(values.front()) || !std::isfinite(values.back())) {
    at.fail(
        "10^a to 10^b leaves the range of a double (normal doubles span about 1e-307 to "
        "1e308)");
  }
  return values;
}

/// numpy.arange(a, b, step): a + i ((a + step) - a) for i < ceil((b - a)/step).
inline std::vector<double> arange(const Located& at) {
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
inline std::vector<double> listed_values(const Located& at) {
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

}  // namespace oddsweep::study_reading
