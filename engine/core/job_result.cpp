#include "job_result.hpp"

namespace oddsweep {

const char* status_name(JobStatus status) {
  switch (status) {
    case JobStatus::not_run:
      return "not_run";
    case JobStatus::ok:
      return "ok";
    case JobStatus::solver_failure:
      return "solver_failure";
    case JobStatus::too_many_steps:
      return "too_many_steps";
    case JobStatus::non_finite:
      return "non_finite";
    case JobStatus::invalid_parameters:
      return "invalid_parameters";
    case JobStatus::model_failure:
      return "model_failure";
    case JobStatus::interrupted:
      return "interrupted";
  }
  return "unknown";
}

std::vector<std::pair<std::int32_t, std::string>> status_table() {
  std::vector<std::pair<std::int32_t, std::string>> table;
  for (auto s : {JobStatus::not_run, JobStatus::ok, JobStatus::solver_failure,
                 JobStatus::too_many_steps, JobStatus::non_finite, JobStatus::invalid_parameters,
                 JobStatus::model_failure, JobStatus::interrupted}) {
    table.emplace_back(static_cast<std::int32_t>(s), status_name(s));
  }
  return table;
}

}  // namespace oddsweep
