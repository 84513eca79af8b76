#include "register.hpp"

#include "chain_wave.hpp"
#include "circular_chain.hpp"
#include "climbing_wheel.hpp"
#include "continuum_models.hpp"
#include "hexagon_wheel.hpp"
#include "honeycomb_wall.hpp"
#include "odd_block.hpp"
#include "odd_ratio.hpp"
#include "ring_impact.hpp"
#include "sensitivity_models.hpp"
#include "shear_box.hpp"
#include "wall_impact.hpp"

#include <array>
#include <utility>

namespace oddsweep::studies {

namespace {

/// Names some models once gave a quantity that every model now calls by one name: a study
/// that still writes one is refused with the current name.
constexpr std::array<std::pair<const char*, const char*>, 7> kFormerNames{{
    {"m", "vertex_mass"},
    {"k", "bond_stiffness"},
    {"wall_stiffness", "contact_stiffness"},
    {"wall_damping", "contact_damping"},
    {"wall_smoothing", "contact_smoothing"},
    {"wall_friction", "friction"},
    {"wall_slip_velocity", "slip_velocity"},
}};

/// `info` with the former names of the parameters it has (and does not use otherwise).
ModelInfo with_former_names(ModelInfo info) {
  for (const auto& [former, current] : kFormerNames) {
    if (info.parameter_index(current) >= 0 && info.parameter_index(former) < 0) {
      info.renamed_parameters.emplace_back(former, current);
    }
  }
  return info;
}

}  // namespace

// One line per model; each model's unit defines its `*_info()`.
void register_models(ModelRegistry& registry) {
  for (ModelInfo info :
       {odd_block_info(), chain_dispersion_info(), odd_moduli_info(), rayleigh_wave_info(),
        point_force_info(), hexagon_wheel_info(), wall_geometry_info(), odd_ratio_info(),
        odd_ratio_bulk_info(), wall_impact_info(), shear_box_info(), ring_impact_info(),
        climbing_wheel_info(), circular_chain_info(), chain_wave_info(), ishigami_info(),
        linear_form_info()}) {
    registry.add(with_former_names(std::move(info)));
  }
}

}  // namespace oddsweep::studies
