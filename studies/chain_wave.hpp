// The odd chain's wave equation (Eq. (4)) integrated in time by the method of lines: Fig. 3e's
// inset (docs/physics/continuum.md#time-evolution). Equations, discretisation and observables
// at the top of chain_wave.cpp.
#pragma once

#include "registry.hpp"

namespace oddsweep::studies {

/// `chain_wave`: h(lambda, t) of Eq. (4) on the periodic chain, spectral in lambda, integrated
/// by the engine; the flux estimators of the ring on its second harmonic.
ModelInfo chain_wave_info();

}  // namespace oddsweep::studies
