// `omnistereo detect`: the sliding-window pedestrian detector on one fisheye image (any size,
// gray or colour): detections as JSON in the input image's pixels and an overlay picture.
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "command.hpp"
#include "omni/camera/rig_io.hpp"
#include "omni/core/error.hpp"
#include "omni/core/thread_pool.hpp"
#include "omni/detect/window_detector.hpp"
#include "omni/pipeline/pipeline.hpp"
#include "omni/viz/draw.hpp"

namespace omni::cli {
namespace {

struct DetectArgs {
  std::string image, model, json, png, config, rig;
  std::vector<double> scales;
  double threshold = 0;
  bool has_threshold = false, dump = false;
};

int run_detect(const DetectArgs& a) {
  WindowDetectorOptions o;
  if (!a.config.empty()) load_options_file(a.config, o);
  if (!a.model.empty()) o.model = a.model;
  if (!a.scales.empty()) o.scales = a.scales;
  if (a.has_threshold) o.threshold = a.threshold;
  check_options(o);
  if (a.dump) {
    std::cout << dump_options(o) << "\n";
    return 0;
  }
  if (a.image.empty()) throw UsageError("", "--image", "a fisheye image");
  const cv::Mat image = cv::imread(a.image, cv::IMREAD_COLOR);
  if (image.empty()) throw Error(a.image, "--image", "a readable image file");
  const std::string model_path = resolve_window_model(o.model);
  if (model_path.empty())
    throw Error("", "--model", "a model file (no shipped models/pedestrian-acf.json found)");
  // With a rig, only windows inside its left camera's image circle and off the body.
  cv::Mat mask;
  if (!a.rig.empty()) mask = read_rig(a.rig).valid_mask(Side::kLeft);
  WindowDetector detector(load_window_model(model_path, o), o, mask);
  std::vector<ScoredBox> boxes;
  detector.detect(image, boxes, &ThreadPool::shared());

  nlohmann::json dets = nlohmann::json::array();
  std::vector<WindowBox> drawn;
  for (const ScoredBox& b : boxes) {
    dets.push_back(
        {{"box", {b.x0, b.y0, b.x1, b.y1}}, {"center", {b.cx(), b.cy()}}, {"score", b.score}});
    drawn.push_back({b.x0, b.y0, b.x1, b.y1, b.score});
  }
  const nlohmann::json out = {{"image", a.image},         {"width", image.cols},
                              {"height", image.rows},     {"model", model_path},
                              {"threshold", o.threshold}, {"scales", o.scales},
                              {"detections", dets}};
  if (!a.json.empty()) {
    std::ofstream f(a.json);
    if (!(f << out.dump(2) << "\n")) throw Error(a.json, "--json", "a writable file");
  }
  if (!a.png.empty()) {
    cv::Mat overlay = image.clone();
    draw_window_boxes(overlay, drawn);
    draw_legend(overlay, {{"window detection (score)", window_color()}});
    if (!cv::imwrite(a.png, overlay)) throw Error(a.png, "--png", "a writable .png path");
  }
  const WindowDetectorTiming& t = detector.timing();
  std::printf("%zu %s found in %s (%d x %d; %d windows scanned, %.1f ms)\n", boxes.size(),
              boxes.size() == 1 ? "person" : "people", a.image.c_str(), image.cols, image.rows,
              t.windows_scanned, t.channels_ms + t.scan_ms + t.nms_ms);
  return 0;
}

const RegisterCommand kDetect(
    "detect", "Pedestrian detector (ACF sliding window) on one fisheye image",
    [](CLI::App& app) -> std::function<int()> {
      auto a = std::make_shared<DetectArgs>();
      app.add_option("--image", a->image, "Fisheye image (gray or colour, any size)")
          ->check(kExistingPath);
      app.add_option("--model", a->model, "Model file (default: the shipped pedestrian model)");
      app.add_option("--scales", a->scales, "Scan scales (image side 512 s px), default 1")
          ->expected(1, 16);
      app.add_option("--threshold", a->threshold, "Model score a detection needs")
          ->each([a](const std::string&) { a->has_threshold = true; });
      app.add_option("--json", a->json, "Write the detections (JSON)");
      app.add_option("--png", a->png, "Write an overlay picture");
      app.add_option("--rig", a->rig, "rig.yaml: scan only the left camera's valid area")
          ->check(kExistingPath);
      app.add_option("--config", a->config, "Detector options (YAML, see --dump-config)")
          ->check(kExistingPath);
      app.add_flag("--dump-config", a->dump, "Print the effective detector options and exit");
      return [a] { return run_detect(*a); };
    });

}  // namespace
}  // namespace omni::cli
