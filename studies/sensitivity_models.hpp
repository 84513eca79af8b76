// Closed-form test functions of sensitivity analysis (docs/physics/sensitivity.md): outputs
// whose moments and Sobol' indices are known exactly, the known answers of `sample:` studies.
#pragma once

#include "registry.hpp"

namespace oddsweep::studies {

/// `ishigami`: f = sin x1 + a sin^2 x2 + b x3^4 sin x1 (Ishigami & Homma 1990).
ModelInfo ishigami_info();
/// `linear_form`: y = c0 + c1 x1 + c2 x2 + c3 x3.
ModelInfo linear_form_info();

}  // namespace oddsweep::studies
