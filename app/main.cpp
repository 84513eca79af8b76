// The oddsweep executable: the engine's command line with the models of studies/ registered.
#include "cli.hpp"
#include "register.hpp"

int main(int argc, char** argv) {
  oddsweep::ModelRegistry registry;
  oddsweep::studies::register_models(registry);
  return oddsweep::run_cli(argc, argv, registry);
}
