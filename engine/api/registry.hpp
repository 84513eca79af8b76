// The string registry of models: name -> description, tables and factory. The executable
// fills it once at start-up (studies/register.cpp); the engine only looks names up.
#pragma once

#include "model.hpp"

#include <functional>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace oddsweep {

/// Everything the engine knows about a model before building one.
/// An observation window ending at t_end (ModelInfo::late_windows).
struct LateWindow {
  std::string parameter;                 ///< its length, a parameter in s
  std::vector<std::string> observables;  ///< the observables reduced over it
};

struct ModelInfo {
  std::string name;     ///< registered name, used as `model:` in study files
  std::string summary;  ///< one line for `oddsweep models`
  std::vector<ParameterSpec> parameters;
  std::vector<QuantitySpec> observables;  ///< scalar observables, one value per job
  std::vector<QuantitySpec> series;       ///< recordable time series
  std::vector<EventSpec> events;
  /// Continuous symmetries (Model::apply_symmetry), each with the unit of its group
  /// parameter (a translation's m, a rotation's rad).
  std::vector<QuantitySpec> symmetries;
  /// The discrete symmetry g (Model::apply_discrete_symmetry): what it does, in one line;
  /// empty when the model declares none.
  std::string discrete_symmetry;
  IntegratorSettings integrator;  ///< the model's default integrator settings
  /// Whether the equations are stiff (stiff bonds, contacts): method `auto` then takes BDF.
  bool stiff = false;
  std::function<std::unique_ptr<Model>(const ParameterValues&)> create;
  /// Former parameter names and the current ones (one quantity has one name in every model):
  /// a study that still writes a former name is refused with the current one.
  std::vector<std::pair<std::string, std::string>> renamed_parameters;
  /// Parameters (in s) that are observation windows ending at the end of the run, each with
  /// the observables reduced over it: a study that stores one of them with a t_end shorter
  /// than the window gets a warning (they then span the whole run, the transient included).
  std::vector<LateWindow> late_windows;

  /// Index of a parameter in the table, or -1.
  int parameter_index(const std::string& name) const;
  /// The current name of a parameter formerly called `name`, or "" when it had no other name.
  std::string current_parameter_name(const std::string& name) const;
  /// Index of an observable in the table, or -1.
  int observable_index(const std::string& name) const;
  /// Parameter values from the defaults, for tests and tools.
  std::vector<double> default_values() const;
};

class ModelRegistry {
 public:
  /// Adds a model; throws ModelError on a duplicate name or an inconsistent table
  /// (duplicate parameter names, default out of bounds, missing factory).
  void add(ModelInfo info);
  /// Throws ModelError listing the registered names when `name` is unknown.
  const ModelInfo& find(const std::string& name) const;
  bool contains(const std::string& name) const { return models_.count(name) > 0; }
  std::vector<std::string> names() const;

 private:
  std::map<std::string, ModelInfo> models_;
};

}  // namespace oddsweep
