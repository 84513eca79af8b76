#include "register.hpp"

#include "climbing_wheel.hpp"
#include "continuum_models.hpp"
#include "hexagon_wheel.hpp"
#include "honeycomb_wall.hpp"
#include "odd_block.hpp"
#include "odd_ratio.hpp"
#include "ring_impact.hpp"
#include "shear_box.hpp"
#include "wall_impact.hpp"

namespace oddsweep::studies {

// One line per model; each model's unit defines its `*_info()`.
void register_models(ModelRegistry& registry) {
  registry.add(odd_block_info());
  registry.add(chain_dispersion_info());
  registry.add(odd_moduli_info());
  registry.add(rayleigh_wave_info());
  registry.add(point_force_info());
  registry.add(hexagon_wheel_info());
  registry.add(wall_geometry_info());
  registry.add(odd_ratio_info());
  registry.add(odd_ratio_bulk_info());
  registry.add(wall_impact_info());
  registry.add(shear_box_info());
  registry.add(ring_impact_info());
  registry.add(climbing_wheel_info());
}

}  // namespace oddsweep::studies
