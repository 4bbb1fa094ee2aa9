#pragma once
// The subcommand registry: each cmd_*.cpp registers one subcommand with a static Register object,
// so adding a command never touches main.cpp.
#include <CLI/CLI.hpp>

#include <filesystem>
#include <algorithm>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "omni/core/error.hpp"
#include "omni/io/output_file.hpp"

namespace omni::cli {

// Options every subcommand sees (set before the subcommand runs).
struct Globals {
  bool quiet = false;
  bool verbose = false;
  int threads = 0;  // 0 = all hardware threads
};
const Globals& globals();

// setup adds the subcommand's options to its CLI::App and returns the function that runs it
// (returning the process exit code).
using Setup = std::function<std::function<int()>(CLI::App&)>;

struct CommandInfo {
  std::string name, help;
  Setup setup;
};

// The subcommands of a parent command: "" is the top level; "bench" (benchmarks that compare
// implementations in one run) and "evaluate" (evaluations other than the default detection one)
// have subcommands of their own.
std::vector<CommandInfo>& commands(const std::string& parent = "");
inline std::vector<CommandInfo>& benches() { return commands("bench"); }
inline std::vector<CommandInfo>& evaluators() { return commands("evaluate"); }

struct RegisterCommand {
  RegisterCommand(std::string name, std::string help, Setup setup, const std::string& parent = "") {
    commands(parent).push_back({std::move(name), std::move(help), std::move(setup)});
  }
};
struct RegisterBench : RegisterCommand {
  RegisterBench(std::string name, std::string help, Setup setup)
      : RegisterCommand(std::move(name), std::move(help), std::move(setup), "bench") {}
};
struct RegisterEvaluator : RegisterCommand {
  RegisterEvaluator(std::string name, std::string help, Setup setup)
      : RegisterCommand(std::move(name), std::move(help), std::move(setup), "evaluate") {}
};

// Bad usage that a command checks itself (a required flag missing, flags that exclude each other,
// a flag value out of its range): main() reports it and exits 2, as CLI11's own parse errors.
class UsageError : public Error {
 public:
  using Error::Error;
  explicit UsageError(const Error& e) : Error(e) {}  // the same message, as bad usage
};

// Refuses (bad usage) an output path that names one of the command's input files, so that an
// output never destroys an input (`evaluate --pred X --report X`). Empty paths are ignored.
inline void refuse_output_is_input(const std::string& output, const std::string& output_option,
                                   const std::vector<std::pair<std::string, std::string>>& inputs) {
  if (output.empty()) return;
  for (const auto& [path, option] : inputs)
    if (!path.empty() && same_file(output, path))
      throw UsageError(output, output_option, "an output path other than the inputs",
                       "the file of " + option);
}

// The setup of a command that only groups others ("bench", "dataset", "train"): one
// subcommand a registered child of `parent`, sorted by name, exactly one of them required.
inline Setup group_of(const std::string& parent) {
  return [parent](CLI::App& app) -> std::function<int()> {
    auto& list = commands(parent);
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
  };
}

// Checks that a path given by the user exists (CLI11's message names the option).
inline const auto& kExistingPath = CLI::ExistingPath;

}  // namespace omni::cli
