#pragma once
// A stereo recording as it comes off a real rig, before it is a sequence folder (docs/formats.md,
// "Importing a recording"): two folders of image files named by their capture time, or two video
// files. `omnistereo import` pairs the left and right frames and writes a sequence.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <utility>
#include <vector>

namespace omni {

// The unit of the number a file name carries: "ns", "us", "ms" or "s"; "" = ns for an integer,
// s for a decimal ("1700000000.033").
struct TimeUnit {
  std::string name;
};

struct TimedImage {
  std::int64_t timestamp_ns = 0;
  std::filesystem::path path;
};

// The image files of a folder (.png, .jpg, .jpeg, .bmp, .pgm, .ppm, .tif, .tiff; other files are
// ignored), each with the time its name ends in: the last number of the stem, e.g.
// "1700000000123456789.png" or "left_1700000000.033.png". Sorted by time. Throws omni::Error
// naming the folder when it is missing or holds no image, and naming the file when its name ends
// in no number, the number is out of range, or two files carry the same time; an unknown unit
// names `unit_field`.
std::vector<TimedImage> list_timed_images(const std::filesystem::path& dir, const TimeUnit& unit,
                                          const std::string& unit_field = "--time-unit");

// The left and right frames that are one stereo pair: each pair's times differ by at most
// max_skew_ns and neither frame is nearer in time to another frame of the other camera.
struct StereoPairing {
  std::vector<std::pair<std::size_t, std::size_t>> pairs;  // (left index, right index), in time order
  std::size_t left_unpaired = 0, right_unpaired = 0;
  std::int64_t worst_skew_ns = 0;  // largest |left - right| over the pairs
};
// left and right must be sorted (non-decreasing).
StereoPairing pair_by_time(const std::vector<std::int64_t>& left,
                           const std::vector<std::int64_t>& right, std::int64_t max_skew_ns);

// The frames of a video file, decoded one at a time as 8-bit gray (OpenCV's FFmpeg backend).
class VideoFrames {
 public:
  // Throws omni::Error naming path (and field) when the file is missing or cannot be decoded.
  // fps > 0 overrides the container's frame rate for the times.
  VideoFrames(const std::filesystem::path& path, const std::string& field, double fps = 0);
  ~VideoFrames();
  VideoFrames(VideoFrames&&) noexcept;
  VideoFrames& operator=(VideoFrames&&) noexcept;

  // The next frame and its time from the video's start (index / fps, ns); false at the end.
  bool next(cv::Mat& gray, std::int64_t& timestamp_ns);
  double fps() const { return fps_; }
  const std::filesystem::path& path() const { return path_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::filesystem::path path_;
  double fps_ = 0;
  std::int64_t frames_read_ = 0;
};

}  // namespace omni
