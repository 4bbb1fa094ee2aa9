#pragma once
// Where the command-line tool finds the real data shipped in the repository's data/ folder
// (data/README.md): $OMNISTEREO_DATA when set, else the shipped data/ (core/shipped_files.hpp:
// the install's share/omnistereo/data beside the binary, or the source tree the binary was built
// from).
#include <cstdlib>
#include <string>

#include "omni/core/shipped_files.hpp"

namespace omni::cli {

inline std::string default_data_dir() {
  if (const char* env = std::getenv("OMNISTEREO_DATA"); env && *env) return env;
  const std::filesystem::path shipped = find_shipped("data");
  return shipped.empty() ? "data" : shipped.string();
}

}  // namespace omni::cli
