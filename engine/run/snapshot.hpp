// Results while a sweep runs: a results file built from the journal of a running or
// interrupted run, read-only.
//
// The journal (journal.hpp) is the truth while a run is in progress, and the results file is
// built from it at the end (run.hpp); a snapshot builds the same per-job datasets from the
// journal as it stands, without the output's lock and without writing anything next to the
// output: the running writer is not disturbed (it only ever appends, and a reader skips a
// torn last frame), and every job with a record has the values the final file will have
// (its latest record, as the final file takes it). Jobs without a record yet are NaN with
// status not_run, as in any results file. A snapshot has no /threshold (a search needs every
// job) and no /calibration; its /provenance/history says it is a snapshot and of how many
// jobs.
#pragma once

#include "registry.hpp"

#include <string>

namespace oddsweep {

/// `oddsweep snapshot OUT -o SNAP`: writes SNAP (atomically, through SNAP.partial) from
/// OUT.journal and the study text beside it (OUT.journal.study). Refuses (StoreError or
/// StudyError, before writing anything) when there is no journal (a finished run: open OUT
/// itself), when SNAP is OUT, its journal or its partial file, when SNAP exists and not
/// `overwrite`, when the journal's study does not match its text, and for a study whose
/// calibration is applied (the fitted values its jobs ran at are not in the journal).
/// Returns the exit code 0.
int snapshot_results(const std::string& output, const std::string& snapshot, bool overwrite,
                     const ModelRegistry& registry, bool quiet, const std::string& command_line);

}  // namespace oddsweep
