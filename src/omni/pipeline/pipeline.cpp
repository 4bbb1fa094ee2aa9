#include "omni/pipeline/pipeline.hpp"

#include <filesystem>
#include <future>
#include <numbers>

#include <fmt/format.h>

#include "omni/core/error.hpp"
#include "omni/core/log.hpp"
#include "omni/core/shipped_files.hpp"
#include "omni/core/thread_pool.hpp"
#include "omni/dem/ground_evidence.hpp"
#include "omni/stereo/depth_cloud.hpp"

namespace omni {

std::string resolve_window_model(const std::string& option) {
  if (option.empty() || option == "none") return "";
  if (option != "auto") return option;
  namespace fs = std::filesystem;
  const fs::path local = fs::path("models") / "pedestrian-acf.json";
  std::error_code ec;
  if (fs::is_regular_file(local, ec)) return local.string();
  const fs::path shipped = find_shipped(local);
  return fs::is_regular_file(shipped, ec) ? shipped.string() : "";
}

Pipeline::Pipeline(const Rig& rig, const PipelineOptions& options)
    : rig_(rig), options_(options), stereo_(rig, options.stereo), fusion_(options.fusion),
      tracker_(options.track) {
  options_.dem = dem_options_for_rig(rig, options.dem);
  check_options(options_);
  classifier_ = ObstacleClassifier(rig, options_.classifier);
  if (classifier_.empty()) {
    if (options_.classifier.model == "auto")
      log::info("obstacle classifier off: no shipped model (models/obstacle-classifier.json)");
  } else {
    log::info("obstacle classifier: {}", classifier_.model_path());
  }
  window_model_path_ = resolve_window_model(options_.detector.model);
  if (window_model_path_.empty()) {
    if (options_.detector.model == "auto")
      log::info("window detector off: no shipped model (models/pedestrian-acf.json)");
    return;
  }
  window_ = WindowDetector(load_window_model(window_model_path_, options_.detector),
                           options_.detector, rig.valid_mask(Side::kLeft));
  window_3d_ = WindowTo3d(rig.left(), options_.detector.cuboid);
  log::info("window detector: {} ({} trees)", window_model_path_, window_.model().num_trees());
}

void Pipeline::check_images(const StereoImages& images) const {
  for (const Side side : {Side::kLeft, Side::kRight}) {
    const Fisheye& cam = rig_.camera(side).model;
    const cv::Mat& im = side == Side::kLeft ? images.left : images.right;
    if (im.type() != CV_8UC1 || im.cols != cam.width() || im.rows != cam.height())
      throw Error("", side == Side::kLeft ? "images.left" : "images.right",
                  fmt::format("an 8-bit gray image of {}x{} px (the rig's camera)", cam.width(),
                              cam.height()),
                  im.empty() ? "an empty image"
                             : fmt::format("{}x{} px, {} channel(s), depth {}", im.cols, im.rows,
                                           im.channels(), im.depth()));
  }
}

FrameOutput Pipeline::process(const FrameRecord& frame, const StereoImages& images) {
  FrameOutput out;
  process(frame, images, out);
  return out;
}

void Pipeline::process(const FrameRecord& frame, const StereoImages& images, FrameOutput& out,
                       StageTimer* timer, const cv::Mat* oracle_depth) {
  check_images(images);  // before any stage touches them: a wrong size is an Error, not a crash
  StereoFrontendTiming st;
  // The window detector needs only the left image: beside stereo it runs on a thread of its own
  // (single-threaded, filling the cores stereo leaves idle), else after it on the core pool.
  std::future<double> window_job;
  if (!window_.empty() && options_.window_beside_stereo)
    window_job = std::async(std::launch::async, [this, &images] {
      Stopwatch w;
      window_.detect(images.left, window_boxes_, nullptr);
      return w.ms();
    });
  Stopwatch sw;
  // Exact depth has no uncertain matches, so no weak evidence either.
  const bool weak = options_.weak_ground_confidence > 0 && !oracle_depth;
  if (oracle_depth) {
    cloud_from_depth(stereo_.rectifier(), *oracle_depth, options_.stereo.cloud, cloud_);
    st.cloud_ms = sw.ms();
  } else {
    stereo_.process(images.left, images.right, cloud_, &st, weak ? &weak_cloud_ : nullptr,
                    options_.weak_ground_confidence);
  }
  sw.restart();
  build_dem(cloud_, options_.dem, dem_);
  if (weak) add_ground_evidence(weak_cloud_, dem_, evidence_scratch_);
  const double dem_ms = sw.ms();
  sw.restart();
  std::vector<Obstacle>& dem_hyps = out.result.hypotheses["dem"];
  detector_.detect(dem_, options_.detect, dem_hyps);
  const double detect_ms = sw.ms();
  sw.restart();
  virtual_scan(dem_, options_.scan, scan_);
  const double scan_ms = sw.ms();
  // The window detector on the left image, its windows lifted with the stereo cloud.
  double window_ms = 0, window_3d_ms = 0;
  if (!window_.empty()) {
    if (window_job.valid()) {
      window_ms = window_job.get();  // rethrows the detector's error
    } else {
      sw.restart();
      window_.detect(images.left, window_boxes_, &ThreadPool::shared());
      window_ms = sw.ms();
    }
    sw.restart();
    window_hits_.clear();
    for (const ScoredBox& b : window_boxes_)
      window_hits_.push_back({b, double(options_.detector.layout().window_px())});
    std::vector<Obstacle>& hyps = out.result.hypotheses["window"];
    hyps.clear();
    // Ids after the DEM's, so that they are unique within the frame.
    window_3d_.lift(window_hits_, cloud_, hyps, std::int64_t(dem_hyps.size()),
                    &ThreadPool::shared());
    window_3d_ms = sw.ms();
  }

  // Every hypothesis classified on its own (its single-frame class and probabilities).
  double classify_ms = 0;
  if (!classifier_.empty()) {
    sw.restart();
    for (auto& [name, hyps] : out.result.hypotheses) {
      classifier_.classify(images.left, hyps, classifications_, &ThreadPool::shared());
      for (std::size_t i = 0; i < hyps.size(); ++i) {
        const Classification& c = classifications_[i];
        // The classifier's probabilities replace the detector's scores (the window model's
        // own score stays in window.score).
        hyps[i].cls = c.cls;
        hyps[i].scores.clear();
        hyps[i].scores["pedestrian"] = c.p_pedestrian;
        hyps[i].scores["agv"] = c.p_agv;
      }
    }
    classify_ms = sw.ms();
  }

  out.result.frame = frame.index;
  out.result.timestamp_ns = frame.timestamp_ns;
  const Rigid3* pose = frame.has_pose ? &frame.world_from_vehicle : nullptr;
  // Fusion into the final list, with the tracks' footprints predicted to this frame.
  sw.restart();
  static const std::vector<Obstacle> kNone;
  const auto window_it = out.result.hypotheses.find("window");
  tracker_.predicted_footprints(frame.timestamp_ns, pose, track_footprints_);
  fusion_stats_ = fusion_.fuse(dem_hyps,
                               window_it == out.result.hypotheses.end() ? kNone : window_it->second,
                               track_footprints_, out.result.obstacles);
  const double fuse_ms = sw.ms();
  // Tracking, on the final list only: the hypotheses keep their per-frame ids.
  sw.restart();
  pose_event_ = tracker_.update(frame.timestamp_ns, pose, out.result.obstacles);
  const double track_ms = sw.ms();
  sw.restart();
  apply_class_vote(tracker_, options_.track.vote, out.result.obstacles);
  const double vote_ms = sw.ms();
  out.scan.frame = frame.index;
  out.scan.timestamp_ns = frame.timestamp_ns;
  out.scan.bearing_step_deg = scan_.bearing_step_rad * 180.0 / std::numbers::pi;
  out.scan.origin = {options_.scan.origin_m[0], options_.scan.origin_m[1]};
  out.scan.ranges = scan_.range_m;
  out.scan.free_m = scan_.free_m;
  dem_to_cells(dem_, out.cells);

  if (timer) {
    if (!oracle_depth) {
      timer->add("rectify", st.rectify_ms);
      timer->add("match", st.match_ms);
    }
    timer->add("cloud", st.cloud_ms);
    timer->add("dem", dem_ms);
    timer->add("detect", detect_ms);
    timer->add("scan", scan_ms);
    if (!window_.empty()) {
      timer->add("window", window_ms);
      timer->add("window_3d", window_3d_ms);
    }
    if (!classifier_.empty()) timer->add("classify", classify_ms);
    timer->add("fuse", fuse_ms);
    timer->add("track", track_ms);
    timer->add("vote", vote_ms);
  }
}

void dem_to_cells(const Dem& dem, DemCells& out) {
  out.x_min = dem.origin().x();
  out.y_min = dem.origin().y();
  out.cell_m = dem.cell_size();
  out.states.create(dem.rows(), dem.cols(), CV_8U);
  for (int row = 0; row < dem.rows(); ++row) {
    auto* p = out.states.ptr<std::uint8_t>(row);
    for (int col = 0; col < dem.cols(); ++col) {
      const int i = dem.index(col, row);
      p[col] = dem.in_aoi(i) ? std::uint8_t(dem.state(i)) : std::uint8_t(DemCellState::kOutside);
    }
  }
}

}  // namespace omni
