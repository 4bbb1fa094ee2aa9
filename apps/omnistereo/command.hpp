#pragma once
// The subcommand registry: each cmd_*.cpp registers one subcommand (or bench) with a static
// Register object, so adding a command never touches main.cpp.
#include <CLI/CLI.hpp>

#include <functional>
#include <string>
#include <vector>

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
std::vector<CommandInfo>& commands();

struct RegisterCommand {
  RegisterCommand(std::string name, std::string help, Setup setup) {
    commands().push_back({std::move(name), std::move(help), std::move(setup)});
  }
};

// `omnistereo bench NAME`: benchmarks that compare implementations in one run.
struct BenchInfo {
  std::string name, help;
  Setup setup;
};
std::vector<BenchInfo>& benches();
struct RegisterBench {
  RegisterBench(std::string name, std::string help, Setup setup) {
    benches().push_back({std::move(name), std::move(help), std::move(setup)});
  }
};

// `omnistereo evaluate NAME`: evaluations other than the default (detection) one.
std::vector<BenchInfo>& evaluators();
struct RegisterEvaluator {
  RegisterEvaluator(std::string name, std::string help, Setup setup) {
    evaluators().push_back({std::move(name), std::move(help), std::move(setup)});
  }
};

// Adds --dump-config style helpers: checks that a path given by the user exists (CLI11 validator
// messages name the option).
inline const auto& kExistingPath = CLI::ExistingPath;

}  // namespace omni::cli
