// Integrators: RAII owners of SUNDIALS state (context, vectors, CVODE/ARKODE memory, matrix,
// linear solver), configured once per thread and reinitialised for each job.
//
// One run integrates y' = f(t, y) from 0 to t_end (or a terminal event), stopping at every
// sample time t_k = k sample_dt to hand the state to the model's Observer, and at every record
// time for recorded series. Failures (a SUNDIALS error flag, the step budget, a non-finite
// state) become a JobStatus with a message; they never escape as exceptions from run().
#pragma once

#include "model.hpp"
#include "registry.hpp"

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace oddsweep {

/// Per-job outcome. Codes are stored in results files (attribute flag_meanings).
enum class JobStatus : std::int32_t {
  not_run = -1,            ///< fill value: the job has not been computed
  ok = 0,
  solver_failure = 1,      ///< SUNDIALS returned an error flag
  too_many_steps = 2,      ///< max_steps exhausted before t_end
  non_finite = 3,          ///< the state or an observable became NaN/Inf
  invalid_parameters = 4,  ///< resolved parameters outside the model's bounds
  model_failure = 5,       ///< the model threw while being built or evaluated
  interrupted = 6,         ///< abandoned on a stop request (never stored: rerun on resume)
};
const char* status_name(JobStatus status);
/// "not_run ok solver_failure ..." in code order, and the codes, for file attributes.
std::vector<std::pair<std::int32_t, std::string>> status_table();

/// Counters summed over one run (SUNDIALS' own statistics).
struct SolverStats {
  long steps = 0;
  long rhs_evaluations = 0;
  long jacobian_evaluations = 0;
  long linear_setups = 0;
  long error_test_failures = 0;
  long nonlinear_failures = 0;
  long root_evaluations = 0;
  /// Wall time inside the linear solver (factorisations and solves of M = I - gamma J,
  /// dense LU or KLU), s. Measured, so not reproducible: printed, never stored in results.
  double linear_solver_seconds = 0.0;
};

struct RunResult {
  JobStatus status = JobStatus::not_run;
  std::string message;               ///< empty when ok
  double t_final = 0.0;              ///< time reached (t_end, event time or failure time)
  SolverStats stats;
  std::vector<double> observables;   ///< the model's full observable table; NaN on failure
  std::vector<double> series;        ///< samples x (sum of series widths), row-major
  std::vector<double> series_times;  ///< time of each recorded sample
};

class Integrator {
 public:
  explicit Integrator(const IntegratorSettings& settings);
  ~Integrator();
  Integrator(const Integrator&) = delete;
  Integrator& operator=(const Integrator&) = delete;

  /// Integrates one model instance. Reuses SUNDIALS memory when the state size and solver
  /// kind match the previous run (ReInit), and rebuilds it otherwise.
  RunResult run(const Model& model, const ModelInfo& info, bool record_series);

  const IntegratorSettings& settings() const;

  /// Polled between output times; when it returns true the run ends with status interrupted.
  using AbandonCheck = bool (*)();
  void set_abandon_check(AbandonCheck check);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Method / linear solver names as written in study files ("cvode_bdf", "dense", ...).
const char* method_name(Method method);
const char* linear_solver_name(LinearSolver solver);

}  // namespace oddsweep
