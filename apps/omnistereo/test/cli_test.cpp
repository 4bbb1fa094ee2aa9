// The command line as a user meets it: help, version, exit codes.
#include <gtest/gtest.h>

#include <regex>
#include <sstream>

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

TEST(Cli, VersionAndExitCodes) {
  const CommandResult v = omnistereo("--version");
  EXPECT_EQ(v.exit_code, 0);
  EXPECT_NE(v.output.find("omnistereo 0."), std::string::npos) << v.output;
  EXPECT_EQ(omnistereo("no-such-command").exit_code, 2);
  EXPECT_EQ(omnistereo("").exit_code, 2);
  EXPECT_EQ(omnistereo("calibrate --no-such-flag").exit_code, 2);
}

}  // namespace
}  // namespace omni::test
