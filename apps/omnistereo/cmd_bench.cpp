// `omnistereo bench NAME`: benchmarks registered by the layers (RegisterBench), each comparing
// implementations side by side in one run. Micro-benchmarks live in bench/ (Google Benchmark).
#include "command.hpp"

namespace omni::cli {
namespace {

const RegisterCommand kBench("bench", "Run a benchmark (omnistereo bench --help lists them)",
                             group_of("bench"));

}  // namespace
}  // namespace omni::cli
