// Helpers of the model tests in tests/studies/: a model's default parameters with some
// replaced, one run of a model instance with its observables by name, the registry of every
// model, and the path of a config.
#pragma once

#include "integrate.hpp"
#include "register.hpp"
#include "registry.hpp"

#include <gtest/gtest.h>

#include <string>
#include <utility>
#include <vector>

namespace oddsweep::studies::test_support {

using Overrides = std::vector<std::pair<std::string, double>>;

/// The model's default values with `overrides` replaced; a test fails on an unknown name.
inline ParameterValues with_overrides(const ModelInfo& info, const Overrides& overrides) {
  std::vector<double> values = info.default_values();
  for (const auto& [name, value] : overrides) {
    const int index = info.parameter_index(name);
    EXPECT_GE(index, 0) << name;
    if (index >= 0) values[static_cast<std::size_t>(index)] = value;
  }
  return ParameterValues(info.parameters, values);
}

/// One run of a model of class M (constructible from ParameterValues), built from the
/// model's defaults with `overrides`, integrated with `settings`.
template <class M>
class ModelRun {
 public:
  ModelRun(const ModelInfo& info, const Overrides& overrides, const IntegratorSettings& settings,
           bool record = false)
      : info_(info), model_(with_overrides(info, overrides)) {
    Integrator integrator(settings);
    result_ = integrator.run(model_, info_, record);
  }
  /// The observable `name` (the test fails on an unknown name).
  double operator[](const std::string& name) const {
    const int index = info_.observable_index(name);
    EXPECT_GE(index, 0) << name;
    return index >= 0 ? result_.observables[static_cast<std::size_t>(index)] : 0.0;
  }
  const RunResult& result() const { return result_; }
  const M& model() const { return model_; }

 private:
  const ModelInfo& info_;
  M model_;
  RunResult result_;
};

/// Every model of studies/, as the executable registers them.
inline ModelRegistry all_models() {
  ModelRegistry registry;
  register_models(registry);
  return registry;
}

/// configs/<name> of this checkout.
inline std::string config_path(const std::string& name) {
  return std::string(ODDSWEEP_SOURCE_DIR) + "/configs/" + name;
}

}  // namespace oddsweep::studies::test_support
