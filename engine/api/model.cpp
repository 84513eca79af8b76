#include "model.hpp"

#include "error.hpp"

#include <cmath>
#include <limits>
#include <string>

namespace oddsweep {

std::string bounds_text(const ParameterSpec& spec) {
  const auto end = [](double v) {
    return std::isfinite(v) ? format_number(v) : v < 0 ? "-inf" : "inf";
  };
  const bool lower_open = spec.lower_open || !std::isfinite(spec.lower);
  const bool upper_open = spec.upper_open || !std::isfinite(spec.upper);
  std::string text(1, lower_open ? '(' : '[');
  text += end(spec.lower);
  text += ", ";
  text += end(spec.upper);
  text += upper_open ? ')' : ']';
  return text;
}

bool within_bounds(const ParameterSpec& spec, double value) {
  const bool above = spec.lower_open ? value > spec.lower : value >= spec.lower;
  const bool below = spec.upper_open ? value < spec.upper : value <= spec.upper;
  return above && below;
}

ParameterValues::ParameterValues(const std::vector<ParameterSpec>& specs,
                                 std::vector<double> values)
    : specs_(&specs), values_(std::move(values)) {
  if (values_.size() != specs_->size()) {
    throw ModelError("parameter values: got " + std::to_string(values_.size()) +
                     " values for a table of " + std::to_string(specs_->size()));
  }
}

double ParameterValues::operator()(std::string_view name) const {
  for (std::size_t i = 0; i < specs_->size(); ++i) {
    if ((*specs_)[i].name == name) return values_[i];
  }
  throw ModelError("no parameter named '" + std::string(name) + "' in the model's table");
}

void require_within_bounds(const ParameterValues& values) {
  const auto& specs = values.specs();
  for (std::size_t i = 0; i < specs.size(); ++i) {
    const double v = values.values()[i];
    if (!within_bounds(specs[i], v)) {
      throw ModelError("parameter '" + specs[i].name + "' = " + format_number(v) +
                       " is outside its bounds " + bounds_text(specs[i]));
    }
    if (specs[i].integer && (v != std::round(v) || std::abs(v) > std::numeric_limits<int>::max())) {
      throw ModelError("parameter '" + specs[i].name + "' = " + format_number(v) +
                       " must be an integer of at most " +
                       std::to_string(std::numeric_limits<int>::max()));
    }
  }
}

void Model::dense_jacobian(double, std::span<const double>, Eigen::Ref<Eigen::MatrixXd>) const {
  throw ModelError("this model has no dense Jacobian");
}

void Model::sparse_jacobian(double, std::span<const double>, std::span<double>) const {
  throw ModelError("this model has no sparse Jacobian");
}

void Model::events(double, std::span<const double>, std::span<double> g) const {
  if (!g.empty()) throw ModelError("this model declares events but does not compute them");
}

void Model::series(double, std::span<const double>, std::span<double> values) const {
  if (!values.empty()) throw ModelError("this model declares series but does not compute them");
}

void Model::apply_symmetry(std::size_t which, double, std::span<const double>,
                           std::span<double>) const {
  throw ModelError("this model declares no symmetry " + std::to_string(which));
}

void Model::apply_discrete_symmetry(int, std::span<const double>, std::span<double>) const {
  throw ModelError("this model declares no discrete symmetry");
}

}  // namespace oddsweep
