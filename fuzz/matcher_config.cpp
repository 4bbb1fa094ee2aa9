// `omnistereo disparity --config`: MatcherOptions from YAML.
#include "fuzz_util.hpp"
#include "omni/core/error.hpp"
#include "omni/core/options.hpp"
#include "omni/core/yaml_input.hpp"
#include "omni/stereo/matcher.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    omni::MatcherOptions o;
    omni::load_options(omni::parse_yaml(omni::fuzz::text(data, size), "matcher.yaml"), o,
                       "matcher.yaml");
  } catch (const omni::Error&) {
  }
  return 0;
}
