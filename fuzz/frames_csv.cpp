// A sequence's frames.csv through SequenceReader's text constructor.
#include "fuzz_util.hpp"
#include "omni/core/error.hpp"
#include "omni/io/sequence.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const omni::Rig rig = omni::default_forklift_rig();
  try {
    omni::SequenceReader seq(rig, omni::fuzz::text(data, size), "frames.csv");
  } catch (const omni::Error&) {
  }
  return 0;
}
