// `omnistereo train NAME`: trainers (RegisterCommand with parent "train").
#include <algorithm>

#include "command.hpp"

namespace omni::cli {
namespace {

const RegisterCommand kTrain("train", "Train a model (omnistereo train --help lists them)",
                             [](CLI::App& app) -> std::function<int()> {
  auto& list = commands("train");
  std::sort(list.begin(), list.end(), [](auto& a, auto& b) { return a.name < b.name; });
  app.require_subcommand(1);
  std::vector<std::pair<CLI::App*, std::function<int()>>> runs;
  for (const auto& c : list) {
    CLI::App* sub = app.add_subcommand(c.name, c.help);
    runs.emplace_back(sub, c.setup(*sub));
  }
  return [runs] {
    for (const auto& [sub, run] : runs)
      if (sub->parsed()) return run();
    return 2;
  };
});

}  // namespace
}  // namespace omni::cli
