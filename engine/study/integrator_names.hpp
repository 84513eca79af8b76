// The integrator's methods and linear solvers by the names study files give them.
#pragma once

#include "model.hpp"

namespace oddsweep {

/// Method / linear solver names as written in study files ("cvode_bdf", "dense", ...).
const char* method_name(Method method);
const char* linear_solver_name(LinearSolver solver);

}  // namespace oddsweep
