// Checks of a model's resolved parameters that its table cannot express.
#pragma once

#include "error.hpp"
#include "model.hpp"

#include <initializer_list>
#include <string>

namespace oddsweep::studies {

/// Throws ModelError unless every named parameter is > 0 (a table's bounds are inclusive, so a
/// lower bound of 0 cannot exclude 0 itself). `model` names the model in the message.
inline void require_positive(const std::string& model, const ParameterValues& p,
                             std::initializer_list<const char*> names) {
  for (const char* name : names) {
    if (!(p(name) > 0)) {
      throw ModelError(model + ": " + name + " must be positive (got " +
                       std::to_string(p(name)) + ")");
    }
  }
}

}  // namespace oddsweep::studies
