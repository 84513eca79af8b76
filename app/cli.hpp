// The `oddsweep` command line (CLI11). Subcommands: run, validate, models, info, merge, search,
// status, snapshot, slurm. It returns the exit codes of exit_codes.hpp.
#pragma once

#include "exit_codes.hpp"
#include "registry.hpp"

namespace oddsweep {

int run_cli(int argc, char** argv, const ModelRegistry& registry);

}  // namespace oddsweep
