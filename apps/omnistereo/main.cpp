// omnistereo: 360-degree obstacle perception for forklift AGVs from two downward fisheye cameras.
#include <algorithm>
#include <iostream>

#include "command.hpp"
#include "omni/core/error.hpp"
#include "omni/core/log.hpp"
#include "omni/core/thread_pool.hpp"
#include "omni/core/version.hpp"

namespace omni::cli {

namespace {
Globals g_globals;
}
const Globals& globals() { return g_globals; }
std::vector<CommandInfo>& commands(const std::string& parent) {
  static std::map<std::string, std::vector<CommandInfo>> by_parent;
  return by_parent[parent];
}

int main(int argc, char** argv) {
  CLI::App app{"omnistereo: obstacle localization and recognition for forklift AGVs from a "
               "downward-looking fisheye stereo rig"};
  app.set_version_flag("--version", std::string("omnistereo ") + kVersion);
  app.add_flag("-q,--quiet", g_globals.quiet, "No progress bars, warnings and errors only");
  app.add_flag("-v,--verbose", g_globals.verbose, "Debug logging");
  app.add_option("--threads", g_globals.threads, "Worker threads (0 = all cores)")
      ->check(CLI::Range(0, 256));
  app.require_subcommand(1);
  app.fallthrough();

  auto& cmds = commands();
  std::sort(cmds.begin(), cmds.end(), [](auto& a, auto& b) { return a.name < b.name; });
  std::vector<std::pair<CLI::App*, std::function<int()>>> runs;
  for (const auto& c : cmds) {
    CLI::App* sub = app.add_subcommand(c.name, c.help);
    runs.emplace_back(sub, c.setup(*sub));
  }

  // `omnistereo help [CMD [SUB]]` is `omnistereo [CMD [SUB]] --help`.
  std::vector<std::string> args(argv + 1, argv + argc);
  for (std::size_t i = 0; i < args.size(); ++i) {
    if (args[i] == "--threads") {
      ++i;  // its value
      continue;
    }
    if (!args[i].empty() && args[i][0] == '-') continue;
    const bool known = i + 1 == args.size() ||
                       std::any_of(cmds.begin(), cmds.end(),
                                   [&](const auto& c) { return c.name == args[i + 1]; });
    if (args[i] == "help" && known) {  // an unknown command stays an error
      args.erase(args.begin() + std::ptrdiff_t(i));
      args.push_back("--help");
    }
    break;
  }
  std::reverse(args.begin(), args.end());  // CLI11 takes the arguments last first

  try {
    app.parse(args);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return 2;
  }

  log::init(g_globals.verbose ? log::Level::kDebug
                              : (g_globals.quiet ? log::Level::kWarn : log::Level::kInfo));
  ThreadPool::set_shared_size(std::size_t(g_globals.threads));
  for (auto& [sub, run] : runs) {
    if (!sub->parsed()) continue;
    try {
      return run();
    } catch (const UsageError& e) {
      log::error("{} (see {} --help)", e.what(), sub->get_name());
      return 2;
    } catch (const Error& e) {
      log::error("{}", e.what());
      return 1;
    } catch (const CheckFailure& e) {
      log::error("internal error (please report): {}", e.what());
      return 3;
    } catch (const std::exception& e) {
      log::error("{}", e.what());
      return 1;
    }
  }
  return 2;
}

}  // namespace omni::cli

int main(int argc, char** argv) { return omni::cli::main(argc, argv); }
