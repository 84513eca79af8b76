// What a job yields, as every layer passes it on: the status codes stored in results files,
// the integrator's result of one run (RunResult) and the stored row of one job (JobResult),
// which journals, MPI messages, shard merges and the results file move around.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace oddsweep {

/// Per-job outcome. Codes are stored in results files (attribute flag_meanings).
enum class JobStatus : std::int32_t {
  not_run = -1,  ///< fill value: the job has not been computed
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
  std::string message;   ///< empty when ok
  double t_final = 0.0;  ///< time reached (t_end, event time or failure time)
  SolverStats stats;
  std::vector<double> observables;   ///< the model's full observable table; NaN on failure
  std::vector<double> series;        ///< samples x (sum of series widths), row-major
  std::vector<double> series_times;  ///< time of each recorded sample
};

/// The integrator settings a row was computed with that a retry may change
/// (`run --retry-failed --rtol/--atol/--max-steps`): the study's own, or a retry's. A row
/// carries them, so that neither `--reuse` nor a merge takes a retried row for one of the
/// study's settings.
struct RowSettings {
  double rtol = 0.0;
  double atol = 0.0;
  std::int64_t max_steps = 0;
  bool operator==(const RowSettings&) const = default;
};

/// One finished job: the row the journal, MPI messages, shard merges and the results file
/// move around.
struct JobResult {
  std::uint64_t index = 0;
  JobStatus status = JobStatus::not_run;
  std::string message;
  std::vector<double> observables;  ///< the study's stored observables, in study order
  long solver_steps = 0;
  RowSettings settings;        ///< what the job ran with (also when it failed)
  std::vector<double> series;  ///< only for recorded jobs (RunResult::series)
  std::vector<double> series_times;
};

}  // namespace oddsweep
