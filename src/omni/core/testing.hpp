#pragma once
// Helpers for tests only.
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <string>

namespace omni::testing {

// A fresh, empty folder for one test: under $OMNI_TEST_TMP (set by ctest, one per build folder)
// and keyed by the process, because ctest runs the tests of several builds and processes at once.
inline std::filesystem::path fresh_temp_dir(const std::string& name) {
  const char* root = std::getenv("OMNI_TEST_TMP");
  const auto base = root && *root ? std::filesystem::path(root) : std::filesystem::temp_directory_path();
  const auto p = base / ("omni_" + name + "_" + std::to_string(getpid()));
  std::filesystem::remove_all(p);
  std::filesystem::create_directories(p);
  return p;
}

}  // namespace omni::testing
