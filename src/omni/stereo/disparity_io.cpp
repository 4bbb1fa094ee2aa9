#include "omni/stereo/disparity_io.hpp"

#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <memory>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "omni/core/error.hpp"
#include "omni/core/input_limits.hpp"

namespace omni {

namespace {

// Reads a PFM of file_bytes bytes: the header's size is checked against limits::kMaxImageSide
// and against the bytes actually there before the image is allocated.
cv::Mat read_pfm_stream(std::istream& in, std::uintmax_t file_bytes, const std::string& path) {
  // The header is three short whitespace-separated tokens and a scale: read it in a bounded way.
  std::string magic;
  char c = 0;
  while (magic.size() < 3 && in.get(c) && !std::isspace(static_cast<unsigned char>(c))) magic += c;
  if (magic != "Pf")
    throw Error(path, "header", "a single-channel PFM ('Pf')", quote_for_message(magic));
  long long w = 0, h = 0;
  double scale = 0;
  in >> w >> h >> scale;
  const std::string side = std::to_string(limits::kMaxImageSide);
  if (!in || w <= 0 || h <= 0 || w > limits::kMaxImageSide || h > limits::kMaxImageSide ||
      scale == 0 || !std::isfinite(scale))
    throw Error(path, "header",
                "'Pf', width and height in [1, " + side + "] and a finite non-zero scale");
  in.get();  // the single whitespace after the scale
  const std::uintmax_t need = std::uintmax_t(w) * std::uintmax_t(h) * sizeof(float);
  const std::streamoff at = in.tellg();
  if (at < 0 || std::uintmax_t(at) + need > file_bytes)
    throw Error(path, "data",
                std::to_string(w * h) + " float values (" + std::to_string(w) + "x" +
                    std::to_string(h) + ")",
                "a file of " + std::to_string(file_bytes) + " bytes");
  cv::Mat image(int(h), int(w), CV_32FC1);
  const bool swap = scale > 0;  // positive scale: big-endian
  for (int y = int(h) - 1; y >= 0; --y) {
    float* row = image.ptr<float>(y);
    in.read(reinterpret_cast<char*>(row), std::streamsize(sizeof(float)) * w);
    if (!in) throw Error(path, "data", std::to_string(w * h) + " float values", "a truncated file");
    if (swap) {
      for (int x = 0; x < int(w); ++x) {
        std::uint32_t u;
        std::memcpy(&u, &row[x], 4);
        u = __builtin_bswap32(u);
        std::memcpy(&row[x], &u, 4);
      }
    }
  }
  return image;
}

}  // namespace

void write_pfm(const std::string& path, const cv::Mat& image) {
  OMNI_CHECK(image.type() == CV_32FC1) << "write_pfm needs CV_32FC1";
  std::ofstream out(path, std::ios::binary);
  if (!out) throw Error(path, "", "a writable file path");
  out << "Pf\n" << image.cols << " " << image.rows << "\n-1\n";
  for (int y = image.rows - 1; y >= 0; --y)
    out.write(reinterpret_cast<const char*>(image.ptr<float>(y)),
              std::streamsize(sizeof(float)) * image.cols);
  if (!out) throw Error(path, "", "a writable file (write failed)");
}

cv::Mat read_pfm(const std::string& path) {
  const std::uintmax_t size = check_readable_file(path, "a PFM file", limits::kMaxImageBytes);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path, "", "an existing, readable PFM file");
  return read_pfm_stream(in, size, path);
}

cv::Mat parse_pfm(const std::string& bytes, const std::string& path) {
  std::istringstream in(bytes);
  return read_pfm_stream(in, bytes.size(), path);
}

cv::Mat colorize_disparity(const cv::Mat& disparity, double max_disparity) {
  OMNI_CHECK(disparity.type() == CV_32FC1) << "colorize_disparity needs CV_32FC1";
  cv::Mat gray(disparity.size(), CV_8UC1), mask(disparity.size(), CV_8UC1);
  const double s = max_disparity > 0 ? 255.0 / max_disparity : 1.0;
  for (int y = 0; y < disparity.rows; ++y) {
    const float* d = disparity.ptr<float>(y);
    auto* g = gray.ptr<std::uint8_t>(y);
    auto* m = mask.ptr<std::uint8_t>(y);
    for (int x = 0; x < disparity.cols; ++x) {
      const bool ok = std::isfinite(d[x]);
      g[x] = ok ? cv::saturate_cast<std::uint8_t>(d[x] * s) : 0;
      m[x] = ok ? 0 : 255;
    }
  }
  cv::Mat color;
  cv::applyColorMap(gray, color, cv::COLORMAP_TURBO);
  color.setTo(cv::Scalar::all(0), mask);
  return color;
}

double valid_fraction(const cv::Mat& disparity) {
  if (disparity.empty()) return 0.0;
  std::size_t n = 0;
  for (int y = 0; y < disparity.rows; ++y) {
    const float* d = disparity.ptr<float>(y);
    for (int x = 0; x < disparity.cols; ++x) n += std::isfinite(d[x]) ? 1 : 0;
  }
  return double(n) / double(disparity.total());
}

// The same bytes as write_pfm, for writing them some other way (atomically, output_file.hpp).
std::string encode_pfm(const cv::Mat& image) {
  OMNI_CHECK(image.type() == CV_32FC1) << "encode_pfm needs CV_32FC1";
  std::string out = "Pf\n" + std::to_string(image.cols) + " " + std::to_string(image.rows) + "\n-1\n";
  const std::size_t row_bytes = sizeof(float) * std::size_t(image.cols);
  out.reserve(out.size() + row_bytes * std::size_t(image.rows));
  for (int y = image.rows - 1; y >= 0; --y)
    out.append(reinterpret_cast<const char*>(image.ptr<float>(y)), row_bytes);
  return out;
}

}  // namespace omni
