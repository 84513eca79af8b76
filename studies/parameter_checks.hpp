// Checks of a model's resolved parameters beyond what the engine checks on every job.
#pragma once

#include "error.hpp"
#include "model.hpp"
#include "registry.hpp"

#include <initializer_list>
#include <string>

namespace oddsweep::studies {

/// Marks the lower bounds of the named parameters of `info` as open: their tables then say
/// (0, inf), and the engine refuses a study that sets one to its bound before any job runs.
/// Throws ModelError for a name not in the table (a typo would silently allow the bound).
inline void open_lower_bounds(ModelInfo& info, std::initializer_list<const char*> names) {
  for (const char* name : names) {
    const int index = info.parameter_index(name);
    if (index < 0) throw ModelError(info.name + ": no parameter '" + name + "' to mark positive");
    info.parameters[static_cast<std::size_t>(index)].lower_open = true;
  }
}

/// Throws ModelError unless every parameter whose table marks an open lower bound lies above
/// it: the same check the engine makes, for a model built directly from values (tests, tools).
/// `model` names the model in the message.
inline void require_positive(const std::string& model, const ParameterValues& p) {
  const auto& specs = p.specs();
  for (std::size_t i = 0; i < specs.size(); ++i) {
    if (specs[i].lower_open && !(p.values()[i] > specs[i].lower)) {
      throw ModelError(model + ": " + specs[i].name + " must be above " +
                       format_number(specs[i].lower) + " (got " + format_number(p.values()[i]) +
                       ")");
    }
  }
}

}  // namespace oddsweep::studies
