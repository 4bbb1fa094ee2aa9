#pragma once
// The size of a PNG image from its header, without decoding it: a PNG claiming 100000 x 100000
// pixels is refused by name before OpenCV allocates and decodes it (docs/reliability.md).
#include <filesystem>
#include <string>

namespace omni {

struct PngSize {
  long long width = 0, height = 0;  // px, as the IHDR chunk says (up to 2^31 - 1)
};

// Reads the 8-byte signature and the IHDR chunk (width and height are bytes 16-23, big-endian).
// Throws omni::Error naming the file when it is not a readable PNG.
PngSize read_png_size(const std::filesystem::path& path);

// Throws omni::Error(path, "image size", expected "WxH (what)", got the header's size) unless
// the PNG's header says width x height.
void check_png_size(const std::filesystem::path& path, int width, int height,
                    const std::string& what);

}  // namespace omni
