#pragma once
// Shared by the harnesses: the input as text, and a per-process temporary file for readers that
// take a path. omni::Error is the expected reaction to bad input; anything else escaping a
// reader (another exception, a crash, a sanitizer report) is a finding.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>

namespace omni::fuzz {

inline std::string text(const std::uint8_t* data, std::size_t size) {
  return std::string(reinterpret_cast<const char*>(data), size);
}

// A folder of this process's own under the system temp folder.
inline const std::filesystem::path& temp_dir() {
  static const std::filesystem::path dir = [] {
    const auto p = std::filesystem::temp_directory_path() /
                   ("omni_fuzz_" + std::to_string(getpid()));
    std::filesystem::create_directories(p);
    return p;
  }();
  return dir;
}

// Writes the bytes to temp_dir() / name and returns the path.
inline std::string write_temp(const std::string& name, const std::uint8_t* data, std::size_t size) {
  const std::string path = (temp_dir() / name).string();
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f) {
    if (size) std::fwrite(data, 1, size, f);
    std::fclose(f);
  }
  return path;
}

}  // namespace omni::fuzz
