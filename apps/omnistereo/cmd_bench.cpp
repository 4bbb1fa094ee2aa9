// `omnistereo bench NAME`: benchmarks registered by the layers (RegisterBench), each comparing
// implementations side by side in one run. Micro-benchmarks live in bench/ (Google Benchmark).
#include <algorithm>

#include "command.hpp"

namespace omni::cli {
namespace {

const RegisterCommand kBench("bench", "Run a benchmark (omnistereo bench --help lists them)",
                             [](CLI::App& app) -> std::function<int()> {
  auto& list = benches();
  std::sort(list.begin(), list.end(), [](auto& a, auto& b) { return a.name < b.name; });
  app.require_subcommand(1);
  std::vector<std::pair<CLI::App*, std::function<int()>>> runs;
  for (const auto& b : list) {
    CLI::App* sub = app.add_subcommand(b.name, b.help);
    runs.emplace_back(sub, b.setup(*sub));
  }
  return [runs] {
    for (const auto& [sub, run] : runs)
      if (sub->parsed()) return run();
    return 2;
  };
});

}  // namespace
}  // namespace omni::cli
