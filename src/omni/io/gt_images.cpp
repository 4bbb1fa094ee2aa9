#include "omni/io/gt_images.hpp"

#include <cstdio>
#include <opencv2/imgcodecs.hpp>

#include "omni/core/error.hpp"
#include "omni/core/input_limits.hpp"

namespace omni {

namespace fs = std::filesystem;

namespace {
std::string name(std::int64_t index, const char* ext) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%06lld.%s", static_cast<long long>(index), ext);
  return buf;
}
const char* side_name(Side s) { return s == Side::kLeft ? "left" : "right"; }

void write(const fs::path& path, const cv::Mat& img, int type, const char* what) {
  if (img.type() != type) throw Error(path.string(), "image", what, "another pixel type");
  std::error_code ec;
  fs::create_directories(path.parent_path(), ec);
  if (!cv::imwrite(path.string(), img)) throw Error(path.string(), "", "a writable image path");
}

cv::Mat read(const fs::path& path, int type, const char* what) {
  check_readable_file(path, what, limits::kMaxImageBytes);
  cv::Mat img;
  try {
    img = cv::imread(path.string(), cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    throw Error(path.string(), "", what, truncate_for_message(e.err));
  }
  if (img.empty()) throw Error(path.string(), "", what, "unreadable or corrupt");
  if (img.type() != type) throw Error(path.string(), "pixel type", what, "another pixel type");
  return img;
}
}  // namespace

fs::path gt_depth_path(Side side, std::int64_t index) {
  return fs::path("gt") / (std::string("depth_") + side_name(side)) / name(index, "tiff");
}
fs::path gt_instance_path(Side side, std::int64_t index) {
  return fs::path("gt") / (std::string("instance_") + side_name(side)) / name(index, "png");
}

void write_depth_image(const fs::path& path, const cv::Mat& depth_m) {
  write(path, depth_m, CV_32F, "a 32-bit float depth image");
}
void write_instance_image(const fs::path& path, const cv::Mat& instance) {
  write(path, instance, CV_16U, "a 16-bit instance image");
}
cv::Mat read_depth_image(const fs::path& path) {
  return read(path, CV_32F, "a 32-bit float TIFF depth image");
}
cv::Mat read_instance_image(const fs::path& path) {
  return read(path, CV_16U, "a 16-bit PNG instance image");
}

}  // namespace omni
