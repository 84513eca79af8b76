#include "register.hpp"

namespace oddsweep::studies {

// One line per model; each model's unit defines its `*_info()`.
void register_models(ModelRegistry& registry) {
  (void)registry;
}

}  // namespace oddsweep::studies
