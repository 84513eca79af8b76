#include "register.hpp"

#include "continuum_models.hpp"
#include "odd_block.hpp"

namespace oddsweep::studies {

// One line per model; each model's unit defines its `*_info()`.
void register_models(ModelRegistry& registry) {
  registry.add(odd_block_info());
  registry.add(chain_dispersion_info());
  registry.add(odd_moduli_info());
  registry.add(rayleigh_wave_info());
  registry.add(point_force_info());
}

}  // namespace oddsweep::studies
