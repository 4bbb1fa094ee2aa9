#pragma once
// Helpers for tests only.
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <stdexcept>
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

#ifdef OMNI_DATA_DIR
// A file of the repository's data/ folder (data/README.md): its path, or an exception naming it
// when it is missing, so that a test without its data fails instead of skipping.
inline std::string data_file(const std::string& relative) {
  const std::filesystem::path p = std::filesystem::path(OMNI_DATA_DIR) / relative;
  if (!std::filesystem::is_regular_file(p))
    throw std::runtime_error("test data file missing: " + p.string() + " (see data/README.md)");
  return p.string();
}
#endif

}  // namespace omni::testing
