// A sequence's gt/objects.jsonl (evaluate --gt) through read_gt_objects.
#include "fuzz_util.hpp"
#include "omni/core/error.hpp"
#include "omni/io/ground_truth.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = omni::fuzz::write_temp("objects.jsonl", data, size);
  try {
    omni::read_gt_objects(path);
  } catch (const omni::Error&) {
  }
  return 0;
}
