#include "integrator_names.hpp"

namespace oddsweep {

const char* method_name(Method method) {
  switch (method) {
    case Method::cvode_bdf:
      return "cvode_bdf";
    case Method::cvode_adams:
      return "cvode_adams";
    case Method::arkode_erk:
      return "arkode_erk";
    case Method::arkode_dirk:
      return "arkode_dirk";
    case Method::odeint_dopri5:
      return "odeint_dopri5";
    case Method::automatic:
      return "auto";
  }
  return "unknown";
}

const char* linear_solver_name(LinearSolver solver) {
  switch (solver) {
    case LinearSolver::automatic:
      return "automatic";
    case LinearSolver::dense:
      return "dense";
    case LinearSolver::sparse:
      return "sparse";
  }
  return "unknown";
}

}  // namespace oddsweep
