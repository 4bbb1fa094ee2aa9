// Calibration corner files (OpenCV FileStorage YAML/JSON/XML) through read_corner_files: the
// input serves as the left, right and object-point file at once.
#include "fuzz_util.hpp"
#include "omni/camera/calibration.hpp"
#include "omni/core/error.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = omni::fuzz::write_temp("corners.yaml", data, size);
  try {
    omni::read_corner_files(path, path, path, {640, 480});
  } catch (const omni::Error&) {
  }
  return 0;
}
