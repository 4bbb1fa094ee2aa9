#include "omni/io/recording.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <set>

#include "omni/core/error.hpp"
#include "omni/core/input_limits.hpp"

namespace omni {

namespace fs = std::filesystem;

namespace {

bool is_image_file(const fs::path& p) {
  static const std::set<std::string> kExtensions = {".png", ".jpg", ".jpeg", ".bmp", ".pgm",
                                                    ".ppm", ".tif", ".tiff"};
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return kExtensions.count(ext) > 0;
}

// ns per unit; 0 for an unknown unit.
double unit_ns(const std::string& unit) {
  if (unit == "ns") return 1;
  if (unit == "us") return 1e3;
  if (unit == "ms") return 1e6;
  if (unit == "s") return 1e9;
  return 0;
}

// The number the stem ends in ("left_1700000000.033" -> "1700000000.033"), "" when none.
std::string trailing_number(const std::string& stem) {
  std::size_t b = stem.size();
  while (b > 0 && std::isdigit(static_cast<unsigned char>(stem[b - 1]))) --b;
  if (b == stem.size()) return "";
  // A decimal point with digits before it belongs to the number.
  if (b >= 2 && stem[b - 1] == '.' && std::isdigit(static_cast<unsigned char>(stem[b - 2]))) {
    --b;
    while (b > 0 && std::isdigit(static_cast<unsigned char>(stem[b - 1]))) --b;
  }
  return stem.substr(b);
}

}  // namespace

std::vector<TimedImage> list_timed_images(const fs::path& dir, const TimeUnit& unit,
                                          const std::string& unit_field) {
  if (!unit.name.empty() && unit_ns(unit.name) == 0)
    throw Error("", unit_field, "ns, us, ms or s", "'" + unit.name + "'");
  std::error_code ec;
  if (!fs::is_directory(dir, ec))
    throw Error(dir.string(), "", "a folder of image files", fs::exists(dir, ec) ? "not a folder" : "no such folder");
  std::vector<TimedImage> out;
  for (const fs::directory_entry& e : fs::directory_iterator(dir)) {
    if (!e.is_regular_file(ec) || !is_image_file(e.path())) continue;
    const std::string number = trailing_number(e.path().stem().string());
    if (number.empty())
      throw Error(e.path().string(), "file name", "a name ending in its capture time (e.g. 1700000000123456789.png)");
    const bool decimal = number.find('.') != std::string::npos;
    const double scale = unit_ns(unit.name.empty() ? (decimal ? "s" : "ns") : unit.name);
    TimedImage im{0, e.path()};
    if (!decimal && scale == 1) {  // exact for integer nanoseconds
      try {
        std::size_t used = 0;
        im.timestamp_ns = std::stoll(number, &used);
      } catch (const std::exception&) {
        throw Error(e.path().string(), "file name", "a time that fits in 64-bit nanoseconds", number);
      }
    } else {
      const double ns = std::stod(number) * scale;
      if (!(ns < 9.2e18)) throw Error(e.path().string(), "file name", "a time that fits in 64-bit nanoseconds", number);
      im.timestamp_ns = std::llround(ns);
    }
    out.push_back(std::move(im));
    if (static_cast<std::int64_t>(out.size()) > limits::kMaxFrames)
      throw Error(dir.string(), "", "at most " + std::to_string(limits::kMaxFrames) + " images");
  }
  if (out.empty()) throw Error(dir.string(), "", "a folder of image files", "no image file");
  std::sort(out.begin(), out.end(), [](const TimedImage& a, const TimedImage& b) {
    return a.timestamp_ns != b.timestamp_ns ? a.timestamp_ns < b.timestamp_ns : a.path < b.path;
  });
  for (std::size_t i = 1; i < out.size(); ++i)
    if (out[i].timestamp_ns == out[i - 1].timestamp_ns)
      throw Error(out[i].path.string(), "file name", "a capture time of its own",
                  "the same time as " + out[i - 1].path.filename().string());
  return out;
}

StereoPairing pair_by_time(const std::vector<std::int64_t>& left, const std::vector<std::int64_t>& right,
                           std::int64_t max_skew_ns) {
  StereoPairing p;
  std::size_t i = 0, j = 0;
  const auto gap = [](std::int64_t a, std::int64_t b) { return a > b ? a - b : b - a; };
  while (i < left.size() && j < right.size()) {
    const std::int64_t d = gap(left[i], right[j]);
    // A later frame of either camera nearer to this one's partner: that one is the pair.
    if (j + 1 < right.size() && gap(left[i], right[j + 1]) < d) {
      ++p.right_unpaired, ++j;
    } else if (i + 1 < left.size() && gap(left[i + 1], right[j]) < d) {
      ++p.left_unpaired, ++i;
    } else if (d <= max_skew_ns) {
      p.pairs.emplace_back(i++, j++);
      p.worst_skew_ns = std::max(p.worst_skew_ns, d);
    } else if (left[i] < right[j]) {
      ++p.left_unpaired, ++i;
    } else {
      ++p.right_unpaired, ++j;
    }
  }
  p.left_unpaired += left.size() - i;
  p.right_unpaired += right.size() - j;
  return p;
}

struct VideoFrames::Impl {
  cv::VideoCapture capture;
  cv::Mat frame;
};

VideoFrames::VideoFrames(const fs::path& path, const std::string& field, double fps)
    : impl_(std::make_unique<Impl>()), path_(path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec))
    throw Error(path.string(), field, "a video file", fs::exists(path, ec) ? "not a regular file" : "no such file");
  if (!impl_->capture.open(path.string(), cv::CAP_FFMPEG) || !impl_->capture.isOpened())
    throw Error(path.string(), field, "a video file FFmpeg can decode");
  fps_ = fps > 0 ? fps : impl_->capture.get(cv::CAP_PROP_FPS);
  if (!(fps_ > 0 && fps_ < 10000))
    throw Error(path.string(), "--fps", "a frame rate (the video records none)");
}

VideoFrames::~VideoFrames() = default;
VideoFrames::VideoFrames(VideoFrames&&) noexcept = default;
VideoFrames& VideoFrames::operator=(VideoFrames&&) noexcept = default;

bool VideoFrames::next(cv::Mat& gray, std::int64_t& timestamp_ns) {
  if (!impl_->capture.read(impl_->frame) || impl_->frame.empty()) return false;
  if (impl_->frame.channels() == 1) {
    impl_->frame.copyTo(gray);
  } else {
    cv::cvtColor(impl_->frame, gray, impl_->frame.channels() == 4 ? cv::COLOR_BGRA2GRAY : cv::COLOR_BGR2GRAY);
  }
  if (gray.depth() != CV_8U) gray.convertTo(gray, CV_8U);
  timestamp_ns = std::llround(frames_read_ * 1e9 / fps_);
  ++frames_read_;
  return true;
}

}  // namespace omni
