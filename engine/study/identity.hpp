// A study's identity: what fixes the results of its jobs, independent of how the file is
// written. It keys --resume, --retry-failed, `merge` and `search`, and is stored as the
// results file's study_sha256 (the raw text's hash is kept in /provenance).
//
// The canonical form is a list of sections, each a name and a text in which every number is
// written exactly (the shortest decimal that reads back as the same double):
//   model; constants.<name> and parameters.<name> (sorted by name: key order is not
//   meaning); sweep.<axis> (its position, since the axis order fixes the datasets' shape, and
//   every value); combine; derived.<name> (its position and expression: they are evaluated in
//   order); integrator; observables; record; refine (which jobs follow the grid); calibrate
//   (only with apply: true, where the fit becomes the jobs' values; its data file enters by
//   its SHA-256).
// Left out: comments, `description`, `study` (the name), `output`, `threshold` (a search
// over the finished jobs, redone by `oddsweep search`), `orbit` (computed after the jobs,
// from the study, into its own group; it changes no job's row) and a calibration with apply: false
// (refitted by every run, it changes no job).
#pragma once

#include "study.hpp"

#include <string>
#include <utility>
#include <vector>

namespace oddsweep {

/// The canonical sections of a study, in the order above.
std::vector<std::pair<std::string, std::string>> canonical_sections(const Study& study);

/// Lower-case hex SHA-256 of the canonical sections.
std::string study_identity(const Study& study);

/// What differs between the canonical forms of `was` and `now`, e.g. "sweep.xi: value 3 is
/// 0.5, was 0.45", and in the integrator and refine blocks key by key ("integrator.t_end: 16,
/// was 15"); several differences are joined with "; ". Empty when they agree.
std::string describe_study_change(const Study& was, const Study& now);

}  // namespace oddsweep
