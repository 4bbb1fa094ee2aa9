// `omnistereo import`: a sequence folder (docs/formats.md) from a real rig's recording, two
// folders of image files named by their capture time or two video files, plus its rig.yaml.
// Left and right frames are paired by time (folders) or by position (videos); frames.csv gets
// the times and no poses: without odometry, tracking takes the vehicle as standing still.
#include <filesystem>
#include <fmt/format.h>
#include <iostream>
#include <optional>

#include "command.hpp"
#include "image_mask.hpp"
#include "omni/camera/rig_io.hpp"
#include "omni/core/error.hpp"
#include "omni/core/log.hpp"
#include "omni/core/progress.hpp"
#include "omni/io/output_file.hpp"
#include "omni/io/recording.hpp"
#include "omni/io/sequence.hpp"

namespace omni::cli {
namespace {

namespace fs = std::filesystem;

struct ImportArgs {
  std::string left, right, rig, out, time_unit;
  double max_skew_ms = 5, fps = 0;
  std::int64_t frames = 0;
  bool force = false;
};

// The image as the rig's camera must have taken it: 8-bit gray of the camera's size.
void check_frame(const cv::Mat& gray, const Fisheye& cam, const std::string& file, const char* field) {
  if (gray.cols != cam.width() || gray.rows != cam.height())
    throw Error(file, field, fmt::format("the rig's image size {}x{}", cam.width(), cam.height()),
                fmt::format("{}x{}", gray.cols, gray.rows));
}

int run_import(const ImportArgs& a) {
  if (a.left.empty() || a.right.empty() || a.rig.empty() || a.out.empty())
    throw UsageError("", a.left.empty() ? "--left" : a.right.empty() ? "--right" : a.rig.empty() ? "--rig" : "--out",
                     "--left, --right (two folders or two videos), --rig rig.yaml and --out SEQ");
  std::error_code ec;
  const bool folders = fs::is_directory(a.left, ec);
  if (folders != fs::is_directory(a.right, ec))
    throw UsageError("", "--left/--right", "two folders of images or two video files, not one of each");
  for (const auto& [path, flag] : {std::pair{a.left, "--left"}, std::pair{a.right, "--right"}, std::pair{a.rig, "--rig"}})
    if (fs::exists(a.out) && fs::exists(path) && fs::equivalent(a.out, path, ec))
      throw UsageError(a.out, "--out", std::string("a folder other than ") + flag);
  if (fs::exists(a.out, ec) && !fs::is_empty(a.out, ec) && !a.force)
    throw Error(a.out, "--out", "an empty or new folder (or --force)", "a non-empty folder");
  const Rig rig = read_rig(a.rig);
  const std::int64_t max_skew_ns = static_cast<std::int64_t>(a.max_skew_ms * 1e6);
  const std::size_t limit = a.frames > 0 ? static_cast<std::size_t>(a.frames) : SIZE_MAX;

  // The frames to write: (left time, left image, right image), read lazily for folders.
  std::vector<TimedImage> left_files, right_files;
  StereoPairing pairing;
  std::unique_ptr<VideoFrames> left_video, right_video;
  if (folders) {
    left_files = list_timed_images(a.left, {a.time_unit});
    right_files = list_timed_images(a.right, {a.time_unit});
    std::vector<std::int64_t> lt, rt;
    for (const auto& f : left_files) lt.push_back(f.timestamp_ns);
    for (const auto& f : right_files) rt.push_back(f.timestamp_ns);
    pairing = pair_by_time(lt, rt, max_skew_ns);
    if (pairing.pairs.empty())
      throw Error(a.left, "--max-skew-ms",
                  fmt::format("left and right images taken within {} ms of each other", a.max_skew_ms),
                  "no pair");
  } else {
    left_video = std::make_unique<VideoFrames>(a.left, "--left", a.fps);
    right_video = std::make_unique<VideoFrames>(a.right, "--right", a.fps);
  }

  // Opened at the first frame that fits the rig, so that a recording of the wrong size or kind
  // leaves no folder behind.
  std::optional<SequenceWriter> writer;
  std::size_t written = 0;
  const auto write = [&](std::int64_t timestamp_ns, const StereoImages& im) {
    if (!writer) writer.emplace(a.out, rig, a.force, /*with_poses=*/false);
    FrameRecord f;
    f.index = static_cast<std::int64_t>(written++);
    f.timestamp_ns = timestamp_ns;
    f.has_pose = false;
    writer->write(f, im);
  };
  const std::size_t total = folders ? std::min(pairing.pairs.size(), limit) : 0;
  Progress progress("import", total, globals().quiet);
  StereoImages images;
  if (folders) {
    for (const auto& [li, ri] : pairing.pairs) {
      if (written >= limit) break;
      images.left = load_gray(left_files[li].path.string(), "--left");
      images.right = load_gray(right_files[ri].path.string(), "--right");
      check_frame(images.left, rig.left().model, left_files[li].path.string(), "--left");
      check_frame(images.right, rig.right().model, right_files[ri].path.string(), "--right");
      write(left_files[li].timestamp_ns, images);
      progress.step();
    }
  } else {
    std::int64_t tl = 0, tr = 0;
    bool more_left = true, more_right = true;
    while (written < limit) {
      more_left = left_video->next(images.left, tl);
      more_right = right_video->next(images.right, tr);
      if (!more_left || !more_right) break;
      check_frame(images.left, rig.left().model, a.left, "--left");
      check_frame(images.right, rig.right().model, a.right, "--right");
      write(tl, images);
      if (written % 50 == 0) log::info("import: {} frames", written);
    }
    if (written < limit && more_left != more_right)
      log::warn("{} has more frames than {}: the pairs stop at {} frames", more_left ? a.left : a.right,
                more_left ? a.right : a.left, written);
  }
  progress.finish();
  if (written == 0) throw Error(a.left, "--left", "at least one frame", "none");

  std::cout << fmt::format("imported {} stereo frames into {}", written, a.out);
  if (folders) {
    std::cout << fmt::format(" (paired by time: worst skew {:.3f} ms; {} left and {} right images "
                             "unpaired, --max-skew-ms {})",
                             pairing.worst_skew_ns * 1e-6, pairing.left_unpaired, pairing.right_unpaired,
                             a.max_skew_ms);
  } else {
    std::cout << fmt::format(" (paired by position, times from {:.3f} frames/s)", left_video->fps());
  }
  std::cout << "\nframes.csv has no ego poses: tracking takes the vehicle as standing still "
               "(add them as docs/formats.md says)\n";
  return 0;
}

const RegisterCommand kImport(
    "import", "Build a sequence folder from a recording: two folders of timed images or two videos",
    [](CLI::App& app) -> std::function<int()> {
      auto a = std::make_shared<ImportArgs>();
      app.add_option("--left", a->left, "Left camera: a folder of images named by capture time, or a video file");
      app.add_option("--right", a->right, "Right camera: the same kind as --left");
      app.add_option("--rig", a->rig, "The rig's rig.yaml (copied, checked, into the sequence)");
      app.add_option("--out", a->out, "Sequence folder to write");
      app.add_option("--time-unit", a->time_unit,
                     "Unit of the number image names end in: ns, us, ms or s (default: ns for "
                     "integers, s for decimals)");
      app.add_option("--max-skew-ms", a->max_skew_ms, "Largest left-right time difference of a pair, ms")
          ->check(CLI::Range(0.0, 1000.0));
      app.add_option("--fps", a->fps, "Videos: frame rate for the times (default: the video's)")
          ->check(CLI::Range(0.0, 10000.0));
      app.add_option("--frames", a->frames, "Import only the first N pairs (0 = all)")
          ->check(CLI::Range(std::int64_t{0}, limits::kMaxFrames));
      app.add_flag("--force", a->force, "Write into a non-empty output folder");
      return [a] { return run_import(*a); };
    });

}  // namespace
}  // namespace omni::cli
