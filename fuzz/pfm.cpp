// PFM disparity files (evaluate disparity, bench stereo) through parse_pfm.
#include "fuzz_util.hpp"
#include "omni/core/error.hpp"
#include "omni/stereo/disparity_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    omni::parse_pfm(omni::fuzz::text(data, size), "disp.pfm");
  } catch (const omni::Error&) {
  }
  return 0;
}
