// obstacles.jsonl and scan.jsonl (evaluate --pred) through read_obstacles / read_scan, strict
// and skipping bad lines.
#include "fuzz_util.hpp"
#include "omni/core/error.hpp"
#include "omni/io/results.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = omni::fuzz::write_temp("obstacles.jsonl", data, size);
  std::vector<std::string> bad;
  try {
    omni::read_obstacles(path, &bad);
    omni::read_scan(path, &bad);
    omni::read_obstacles(path);
  } catch (const omni::Error&) {
  }
  return 0;
}
