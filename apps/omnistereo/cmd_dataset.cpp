// `omnistereo dataset NAME`: training-data writers (RegisterCommand with parent "dataset").
#include "command.hpp"

namespace omni::cli {
namespace {

const RegisterCommand kDataset(
    "dataset", "Write training data from the simulator (omnistereo dataset --help lists them)",
    group_of("dataset"));

}  // namespace
}  // namespace omni::cli
