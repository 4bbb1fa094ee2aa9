// `omnistereo train NAME`: trainers (RegisterCommand with parent "train").
#include "command.hpp"

namespace omni::cli {
namespace {

const RegisterCommand kTrain("train", "Train a model (omnistereo train --help lists them)",
                             group_of("train"));

}  // namespace
}  // namespace omni::cli
