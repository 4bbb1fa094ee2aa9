// stream_obstacles: omni::Pipeline in a program of one's own (docs/api.md). Feeds a sequence
// folder's stereo pairs to the pipeline one at a time, as a camera driver would deliver them, and
// prints the tracked obstacles of each frame: id, class, position and ground velocity in the
// vehicle frame (x forward, y left).
//
//   stream_obstacles SEQ [FPS]
//
// SEQ holds rig.yaml and the pairs left/NAME.png, right/NAME.png (taken in name order; what
// `omnistereo simulate` writes, docs/formats.md). FPS stamps the frames (default 10 Hz). The
// frames carry no ego pose here, so tracking takes the vehicle as standing still; a program on a
// moving vehicle passes its odometry in FrameRecord::world_from_vehicle.
// Exit codes: 0 success, 1 bad input, 2 bad usage.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

#include "omni/camera/rig_io.hpp"
#include "omni/core/error.hpp"
#include "omni/core/log.hpp"
#include "omni/pipeline/pipeline.hpp"

namespace fs = std::filesystem;

namespace {

// The PNG files of a folder, in name order.
std::vector<fs::path> png_files(const fs::path& dir) {
  std::vector<fs::path> out;
  for (const fs::directory_entry& e : fs::directory_iterator(dir))
    if (e.is_regular_file() && e.path().extension() == ".png") out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

cv::Mat read_gray(const fs::path& p) {
  cv::Mat im = cv::imread(p.string(), cv::IMREAD_GRAYSCALE);
  if (im.empty()) throw omni::Error(p.string(), "", "a readable image");
  return im;
}

// "-" while a track has no velocity estimate yet (NaN).
std::string speed_text(double v) {
  if (!std::isfinite(v)) return "    -";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%5.2f", v);
  return buf;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || argc > 3) {
    std::fprintf(stderr, "usage: stream_obstacles SEQ [FPS]\n");
    return 2;
  }
  double fps = 10.0;
  if (argc == 3) {
    char* end = nullptr;
    fps = std::strtod(argv[2], &end);
    if (*end != '\0' || !(fps > 0 && fps <= 1000)) {
      std::fprintf(stderr, "stream_obstacles: FPS: expected a rate in (0, 1000] Hz, got '%s'\n", argv[2]);
      return 2;
    }
  }
  // The library's log on stderr, warnings and errors only: stdout is this program's own.
  omni::log::init(omni::log::Level::kWarn);
  try {
    const fs::path seq = argv[1];
    // Construct once: the rig, and the default options (the paper's parameters) with the shipped
    // pedestrian detector and obstacle classifier of the package this program was built against
    // (CMakeLists.txt). The options' default, "auto", looks in the working folder's models/, then
    // beside the executable, in the source tree and at the configured install prefix
    // (core/shipped_files.hpp), which need not be where this package lies.
    omni::PipelineOptions options;
    options.detector.model = OMNISTEREO_SHARE_DIR "/models/pedestrian-acf.json";
    options.classifier.model = OMNISTEREO_SHARE_DIR "/models/obstacle-classifier.json";
    omni::Pipeline pipeline(omni::read_rig((seq / "rig.yaml").string()), options);
    std::printf("window detector: %s\nobstacle classifier: %s\n",
                pipeline.window_detector().empty() ? "off" : pipeline.window_model_path().c_str(),
                pipeline.classifier().empty() ? "off" : pipeline.classifier().model_path().c_str());

    const std::vector<fs::path> lefts = png_files(seq / "left");
    if (lefts.empty()) throw omni::Error((seq / "left").string(), "", "a folder of PNG images");
    for (std::size_t k = 0; k < lefts.size(); ++k) {
      const omni::StereoImages images{read_gray(lefts[k]),
                                      read_gray(seq / "right" / lefts[k].filename())};
      const omni::FrameRecord frame{.index = std::int64_t(k),
                                    .timestamp_ns = std::llround(double(k) * 1e9 / fps),
                                    .world_from_vehicle = {},  // no odometry here
                                    .has_pose = false};
      // One pair in, its result out: the fused, classified and tracked obstacles.
      const omni::FrameOutput out = pipeline.process(frame, images);
      std::printf("frame %lld  t %.3f s  %zu obstacles\n", static_cast<long long>(frame.index),
                  frame.timestamp_ns * 1e-9, out.result.obstacles.size());
      for (const omni::Obstacle& o : out.result.obstacles) {
        const std::string_view cls = omni::class_name(o.cls);
        std::printf("  id %3lld  %-14.*s  x %6.2f  y %6.2f m  vx %s  vy %s m/s  %s\n",
                    static_cast<long long>(o.id), int(cls.size()), cls.data(),
                    o.cuboid.center.x(), o.cuboid.center.y(), speed_text(o.velocity.x()).c_str(),
                    speed_text(o.velocity.y()).c_str(), o.track_state.c_str());
      }
    }
    return 0;
  } catch (const omni::Error& e) {
    std::fprintf(stderr, "stream_obstacles: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {  // a folder that cannot be listed (filesystem_error), ...
    std::fprintf(stderr, "stream_obstacles: %s\n", e.what());
    return 1;
  }
}
