// dem/grid.json of a run (evaluate reads it) through parse_dem_grid, and timing.json.
#include "fuzz_util.hpp"
#include "omni/core/error.hpp"
#include "omni/io/dem_file.hpp"
#include "omni/io/results.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    omni::parse_dem_grid(omni::fuzz::text(data, size), "grid.json");
  } catch (const omni::Error&) {
  }
  try {
    omni::read_timing(omni::fuzz::write_temp("timing.json", data, size));
  } catch (const omni::Error&) {
  }
  return 0;
}
