// rig.yaml (OpenCV FileStorage YAML) through parse_rig.
#include "fuzz_util.hpp"
#include "omni/camera/rig_io.hpp"
#include "omni/core/error.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    omni::parse_rig(omni::fuzz::text(data, size), "rig.yaml");
  } catch (const omni::Error&) {
  }
  return 0;
}
