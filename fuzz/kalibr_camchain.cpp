// Kalibr camchain.yaml (yaml-cpp) through parse_kalibr_camchain.
#include "fuzz_util.hpp"
#include "omni/camera/rig_io.hpp"
#include "omni/core/error.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    omni::parse_kalibr_camchain(omni::fuzz::text(data, size), "camchain.yaml",
                                omni::default_forklift_rig().left().vehicle_from_camera);
  } catch (const omni::Error&) {
  }
  return 0;
}
