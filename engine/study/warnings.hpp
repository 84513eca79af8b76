// What `validate` and `run` warn of in a valid study: settings that run, but not as the
// author likely meant. Today: a t_end shorter than an observation window that ends at t_end
// (ModelInfo::late_windows) while the study stores an observable reduced over it, which then
// spans the whole run, its transient included.
#pragma once

#include "registry.hpp"
#include "study.hpp"

#include <string>
#include <vector>

namespace oddsweep {

/// The warnings of `study` (of `model`), each one line naming the key and the values; empty
/// when there is none. The windows are those of the grid's jobs (every job up to
/// kWarnedJobs, else that many spread over the grid).
std::vector<std::string> study_warnings(const Study& study, const ModelInfo& model);

constexpr std::uint64_t kWarnedJobs = 10000;

}  // namespace oddsweep
