#pragma once
// Where the command-line tool finds the real data shipped in the repository's data/ folder
// (data/README.md): $OMNISTEREO_DATA when set, else the source tree the binary was built from.
#include <cstdlib>
#include <string>

namespace omni::cli {

inline std::string default_data_dir() {
  if (const char* env = std::getenv("OMNISTEREO_DATA"); env && *env) return env;
  return OMNI_DATA_DIR;
}

}  // namespace omni::cli
