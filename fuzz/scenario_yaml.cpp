// Simulator scenario YAML through parse_scenario.
#include "fuzz_util.hpp"
#include "omni/core/error.hpp"
#include "omni/sim/scenario.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    omni::sim::parse_scenario(omni::fuzz::text(data, size), "scenario.yaml");
  } catch (const omni::Error&) {
  }
  return 0;
}
