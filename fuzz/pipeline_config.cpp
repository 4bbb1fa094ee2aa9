// `omnistereo run --config`: PipelineOptions from YAML.
#include "fuzz_util.hpp"
#include "omni/core/error.hpp"
#include "omni/core/options.hpp"
#include "omni/core/yaml_input.hpp"
#include "omni/pipeline/pipeline.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    omni::PipelineOptions o;
    omni::load_options(omni::parse_yaml(omni::fuzz::text(data, size), "pipeline.yaml"), o,
                       "pipeline.yaml");
  } catch (const omni::Error&) {
  }
  return 0;
}
