// The command line as a user meets it: help, version, exit codes.
#include <gtest/gtest.h>

#include <regex>
#include <sstream>
#include <vector>

#include "cli_support.hpp"

namespace omni::test {
namespace {

TEST(Cli, HelpListsSubcommandsAndEachHasHelp) {
  const CommandResult help = omnistereo("--help");
  ASSERT_EQ(help.exit_code, 0) << help.output;
  const auto sub = help.output.find("Subcommands:");
  ASSERT_NE(sub, std::string::npos) << help.output;
  std::istringstream lines(help.output.substr(sub));
  std::string line;
  std::getline(lines, line);
  int count = 0;
  const std::regex entry(R"(^  ([a-z-]+) .*)");
  while (std::getline(lines, line)) {
    std::smatch m;
    if (!std::regex_match(line, m, entry)) continue;
    const CommandResult h = omnistereo(m[1].str() + " --help");
    EXPECT_EQ(h.exit_code, 0) << m[1] << ": " << h.output;
    EXPECT_NE(h.output.find("Usage:"), std::string::npos) << m[1];
    ++count;
  }
  EXPECT_GE(count, 2);
  EXPECT_NE(help.output.find("calibrate"), std::string::npos);
}

// `omnistereo help CMD` is `omnistereo CMD --help` (issue 19, trap 8).
TEST(Cli, HelpCommandShowsTheCommandsHelp) {
  for (const std::string cmd : {"run", "bench scenes", "calibrate"}) {
    const CommandResult a = omnistereo("help " + cmd), b = omnistereo(cmd + " --help");
    EXPECT_EQ(a.exit_code, 0) << a.output;
    EXPECT_EQ(a.output, b.output) << cmd;
    EXPECT_NE(a.output.find("Usage: " + cmd), std::string::npos) << a.output;
  }
  EXPECT_EQ(omnistereo("help").output, omnistereo("--help").output);
  EXPECT_EQ(omnistereo("-q help run").output, omnistereo("run --help").output);
  EXPECT_EQ(omnistereo("help nosuchcommand").exit_code, 2);
}

TEST(Cli, VersionAndExitCodes) {
  const CommandResult v = omnistereo("--version");
  EXPECT_EQ(v.exit_code, 0);
  EXPECT_NE(v.output.find("omnistereo 0."), std::string::npos) << v.output;
  EXPECT_EQ(omnistereo("no-such-command").exit_code, 2);
  EXPECT_EQ(omnistereo("").exit_code, 2);
  EXPECT_EQ(omnistereo("calibrate --no-such-flag").exit_code, 2);
}

// What the commands check themselves (a required flag missing, flags that exclude each other, a
// malformed flag value) is bad usage too: exit 2, the flag named, as for CLI11's own checks.
TEST(Cli, UsageErrorsTheCommandsCheckExitTwo) {
  const std::string dir = fresh_dir("usage").string();
  const std::string file = std::string(OMNI_SOURCE_DIR) + "/README.md";  // any existing file
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"run --out " + dir + "/o", "--input"},
      {"run --input " + dir, "--out"},
      {"evaluate --gt " + file, "--pred"},
      {"evaluate --pred " + file, "--gt"},
      {"disparity --left " + file, "--right"},
      {"disparity --left " + file + " --right " + file + " --max-disp 17", "--max-disp"},
      {"stereo --input " + dir, "--out"},
      {"stereo --out " + dir + "/s", "--input"},
      {"stereo --left " + file + " --out " + dir + "/s", "--right"},
      {"stereo --left " + file + " --right " + file + " --out " + dir + "/s", "--rig/--t265"},
      {"stereo --left " + file + " --right " + file + " --t265 nope --out " + dir + "/s", "--t265"},
      {"simulate --frames 1", "--out"},
      {"calibrate --left-corners a", "--out"},
      {"calibrate --out " + dir + "/r.yaml", "input"},
      {"calibrate --left-corners a --out " + dir + "/r.yaml", "--left-corners"},
      {"calibrate --left-images a --left-corners b --out " + dir + "/r.yaml", "input"},
      {"calibrate --left-corners a --right-corners b --object-points c --image-size 12 --out " + dir + "/r.yaml",
       "--image-size"},
      {"calibrate --synthesize " + dir + "/syn --board 9by6", "--board"},
  };
  for (const auto& [args, flag] : cases) {
    const CommandResult r = omnistereo(args);
    EXPECT_EQ(r.exit_code, 2) << args << "\n" << r.output;
    EXPECT_NE(r.output.find("'" + flag + "'"), std::string::npos) << args << "\n" << r.output;
  }
  EXPECT_FALSE(std::filesystem::exists(dir + "/o"));
  EXPECT_FALSE(std::filesystem::exists(dir + "/s"));
}

}  // namespace
}  // namespace omni::test

namespace omni::test {
namespace {

// simulate --list names each built-in scenario with its one-line description.
TEST(Cli, SimulateListDescribesEachScenario) {
  const CommandResult r = omnistereo("simulate --list");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* line : {"warehouse-busy ", "occlusion ", "calibration-board "})
    EXPECT_NE(r.output.find(line), std::string::npos) << line << "\n" << r.output;
  EXPECT_NE(r.output.find("A chessboard moved in front of the rig at 24 poses"), std::string::npos)
      << r.output;
}

}  // namespace
}  // namespace omni::test
