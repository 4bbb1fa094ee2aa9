#include "omni/io/png_header.hpp"

#include <cstdio>
#include <cstring>

#include "omni/core/error.hpp"

namespace omni {

PngSize read_png_size(const std::filesystem::path& path) {
  unsigned char h[24];
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) throw Error(path.string(), "", "a readable PNG image", "unreadable");
  const std::size_t n = std::fread(h, 1, sizeof h, f);
  std::fclose(f);
  static const unsigned char kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (n < sizeof h || std::memcmp(h, kSignature, 8) != 0 || std::memcmp(h + 12, "IHDR", 4) != 0)
    throw Error(path.string(), "", "a PNG image", n < sizeof h ? "a truncated file" : "another format");
  auto be32 = [&](int at) {
    using LL = long long;
    return (LL(h[at]) << 24) | (LL(h[at + 1]) << 16) | (LL(h[at + 2]) << 8) | LL(h[at + 3]);
  };
  return {be32(16), be32(20)};
}

void check_png_size(const std::filesystem::path& path, int width, int height,
                    const std::string& what) {
  const PngSize s = read_png_size(path);
  if (s.width != width || s.height != height)
    throw Error(path.string(), "image size",
                std::to_string(width) + "x" + std::to_string(height) + " (" + what + ")",
                std::to_string(s.width) + "x" + std::to_string(s.height) + " in the PNG header");
}

}  // namespace omni
