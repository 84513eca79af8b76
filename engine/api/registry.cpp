#include "registry.hpp"

#include "error.hpp"

#include <cmath>
#include <set>

namespace oddsweep {

namespace {
int index_of(const auto& table, const std::string& name) {
  for (std::size_t i = 0; i < table.size(); ++i) {
    if (table[i].name == name) return static_cast<int>(i);
  }
  return -1;
}
}  // namespace

int ModelInfo::parameter_index(const std::string& n) const { return index_of(parameters, n); }
int ModelInfo::observable_index(const std::string& n) const { return index_of(observables, n); }

std::string ModelInfo::current_parameter_name(const std::string& former_name) const {
  for (const auto& [former, current] : renamed_parameters) {
    if (former == former_name) return current;
  }
  return {};
}

std::vector<double> ModelInfo::default_values() const {
  std::vector<double> v;
  v.reserve(parameters.size());
  for (const auto& p : parameters) v.push_back(p.default_value);
  return v;
}

void ModelRegistry::add(ModelInfo info) {
  const std::string where = "model registry: model '" + info.name + "': ";
  if (info.name.empty()) throw ModelError("model registry: a model has no name");
  if (models_.count(info.name)) throw ModelError(where + "registered twice");
  if (!info.create) throw ModelError(where + "no factory");
  std::set<std::string> seen;
  for (const auto& p : info.parameters) {
    if (!seen.insert(p.name).second) throw ModelError(where + "parameter '" + p.name + "' twice");
    if (!within_bounds(p, p.default_value)) {
      throw ModelError(where + "default of '" + p.name + "' is outside its bounds " +
                       bounds_text(p));
    }
    if (p.unit.empty()) throw ModelError(where + "parameter '" + p.name + "' has no unit");
  }
  for (const auto* table : {&info.observables, &info.series}) {
    for (const auto& q : *table) {
      if (!seen.insert(q.name).second) {
        throw ModelError(where + "name '" + q.name +
                         "' used twice (parameters, observables "
                         "and series share one namespace in a results file)");
      }
    }
  }
  for (const auto& window : info.late_windows) {
    const int index = info.parameter_index(window.parameter);
    if (index < 0 || info.parameters[static_cast<std::size_t>(index)].unit != "s") {
      throw ModelError(where + "late window '" + window.parameter + "' is not a parameter in s");
    }
    for (const auto& name : window.observables) {
      if (info.observable_index(name) < 0) {
        throw ModelError(where + "late window '" + window.parameter + "': no observable '" + name +
                         "'");
      }
    }
  }
  // Every factory refuses values outside the table's bounds, however the model reads them.
  info.create = [create = std::move(info.create)](const ParameterValues& values) {
    require_within_bounds(values);
    return create(values);
  };
  models_.emplace(info.name, std::move(info));
}

const ModelInfo& ModelRegistry::find(const std::string& name) const {
  auto it = models_.find(name);
  if (it == models_.end()) {
    std::string known;
    for (const auto& [n, _] : models_) known += (known.empty() ? "" : ", ") + n;
    throw ModelError("unknown model '" + name + "' (registered: " + known + ")");
  }
  return it->second;
}

std::vector<std::string> ModelRegistry::names() const {
  std::vector<std::string> out;
  for (const auto& [n, _] : models_) out.push_back(n);
  return out;
}

}  // namespace oddsweep
