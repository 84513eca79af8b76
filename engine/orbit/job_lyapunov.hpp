// The `lyapunov:` block of a study, run: at every job of the grid the model is built at the
// job's point and its largest Lyapunov exponent, return map and drift rate are computed from
// its initial state (lyapunov.hpp). A stage after the sweep, like the orbits: it reads no row
// of the jobs and changes none.
#pragma once

#include "lyapunov.hpp"
#include "plan.hpp"
#include "registry.hpp"
#include "study.hpp"

#include <cstdint>
#include <string>
#include <vector>

namespace oddsweep {

struct JobLyapunov {
  std::uint64_t job = 0;
  Lyapunov result;
};

struct LyapunovTable {
  LyapunovSpec spec;
  std::string rate_unit;          ///< of the rate's symmetry (ModelInfo::symmetries); "" if none
  std::size_t state_size = 0;     ///< of the crossings' states (the largest of the jobs')
  std::vector<JobLyapunov> jobs;  ///< the grid's, in job order
};

/// The settings of the block at a study (its sample_dt locates the section's crossings).
LyapunovSettings lyapunov_settings(const Study& study, const ModelInfo& info);

/// The exponent of one model instance as the study's block asks.
Lyapunov job_lyapunov(const Study& study, const ModelInfo& info, const Model& model);

/// Every grid job's exponent on `threads` threads (each job's result depends on its point
/// alone). A job whose model cannot be built is a row with that reason.
LyapunovTable job_lyapunovs(const Study& study, const ModelInfo& info, const Plan& plan,
                            int threads);

/// "lyapunov: 4 of 4 jobs (largest exponent 0.91 ... 0.93 1/s)" for the run's messages.
std::string lyapunov_summary(const LyapunovTable& table);

}  // namespace oddsweep
