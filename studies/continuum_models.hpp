// The continuum theory curves as registered models (closed form: state size 0, evaluated, not
// integrated). Tables and meanings at the top of continuum_models.cpp; the equations in
// continuum.cpp.
#pragma once

#include "registry.hpp"

namespace oddsweep::studies {

/// `chain_dispersion`: Eqs. (M12), (M14) and the flux line of Eq. (M17); its
/// linearisation is the 4 x 4 real form of the mode q~ = sgn(kappa~_a) 4 pi.
ModelInfo chain_dispersion_info();
/// `odd_moduli`: B, mu, K^o -> E, nu, nu^o (Eqs. (M31)-(M33)) and their B -> infinity limits.
ModelInfo odd_moduli_info();
/// `rayleigh_wave`: the surface-wave roots k~_x of Eqs. (M62), (M63) at nu = 1, and q~_x.
ModelInfo rayleigh_wave_info();
/// `point_force`: the displacement, slope and contact tilt of Eq. (5).
ModelInfo point_force_info();

}  // namespace oddsweep::studies
