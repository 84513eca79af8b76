// libFuzzer harness: see fuzz_targets.hpp (study_input) and scripts/fuzz.
#include "fuzz_targets.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  oddsweep::fuzz::study_input({reinterpret_cast<const char*>(data), size});
  return 0;
}
