// Registration of every model of studies/ in the engine's registry: the one list of models.
#pragma once

#include "registry.hpp"

namespace oddsweep::studies {

/// Adds every model of this directory to `registry` (throws ModelError on a duplicate).
void register_models(ModelRegistry& registry);

}  // namespace oddsweep::studies
