#pragma once
// Runs the omnistereo binary for end-to-end CLI tests.
#include <array>
#include <cstdio>
#include <cstdlib>
#include <unistd.h>
#include <filesystem>
#include <string>

#include "omni/core/testing.hpp"

namespace omni::test {

struct CommandResult {
  int exit_code = -1;
  std::string output;  // stdout and stderr together
};

inline CommandResult omnistereo(const std::string& args) {
  const std::string cmd = std::string(OMNISTEREO_BIN) + " " + args + " 2>&1";
  CommandResult r;
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> buf;
  while (std::size_t n = std::fread(buf.data(), 1, buf.size(), p)) r.output.append(buf.data(), n);
  const int status = pclose(p);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

// A fresh, empty folder for one test (see omni::testing::fresh_temp_dir).
inline std::filesystem::path fresh_dir(const std::string& name) {
  return omni::testing::fresh_temp_dir("cli_" + name);
}

}  // namespace omni::test
