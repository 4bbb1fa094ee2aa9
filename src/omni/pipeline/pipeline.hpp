#pragma once
// The per-frame pipeline: a chain of stages with plain inputs and outputs,
//   fisheye pair -> stereo front end (rectify, match, cloud) -> DEM -> DEM obstacles + polygons
//                -> virtual laser scan,
//                -> (with a model) the sliding-window pedestrian detector on the left image, its
//                   windows lifted to 3D cuboids with the stereo cloud,
// each stage timed, then (with a model) the classification of every hypothesis
// (classify/obstacle_classifier.hpp), fusion of the hypotheses into the final list
// (detect/fusion.hpp),
// tracking of it (persistent ids, ground velocities) and the class vote over each track's
// history (track/class_vote.hpp).
#include <opencv2/core.hpp>

#include "omni/classify/obstacle_classifier.hpp"
#include "omni/dem/dem.hpp"
#include "omni/detect/dem_obstacles.hpp"
#include "omni/detect/fusion.hpp"
#include "omni/detect/virtual_scan.hpp"
#include "omni/detect/window_detector.hpp"
#include "omni/detect/window_to_3d.hpp"
#include "omni/io/dem_file.hpp"
#include "omni/io/results.hpp"
#include "omni/io/sequence.hpp"
#include "omni/pipeline/timing.hpp"
#include "omni/stereo/frontend.hpp"
#include "omni/track/tracker.hpp"

namespace omni {

struct PipelineOptions {
  // The stereo front end's defaults are tuned for depth accuracy on textured pixels; the DEM wants
  // points it can trust more than it wants density: matches whose best cost is not clearly below
  // the second best are dropped (min_confidence), mostly pixels on depth edges that range noise
  // turns into "flying" points beside and behind objects, and the 3x3 median keeps people's heads
  // and far objects that the 5x5 one erodes. The simulated clouds' height noise is far above the
  // DEM's model, so single points must rise 8 noise sigmas, not 4, to count: the cell-mean test
  // still finds low objects. The front end's sub-pixel post-filters (edge-aware mean, photometric
  // step) buy depth accuracy the 0.1 m cells cannot use and cost time and DEM precision, so they
  // are off. The measurements behind each choice: docs/dem.md and docs/dem-history.md.
  PipelineOptions() {
    stereo.matcher.sgm.median = 3;
    stereo.cloud.min_confidence = 0.65;
    stereo.subpixel_filter.radius = 0;
    stereo.photometric_refine.window_px = 0;
    dem.obstacle_sigmas = 8.0;
  }
  StereoFrontendOptions stereo;
  // Matches with a confidence in [weak_ground_confidence, stereo.cloud.min_confidence) are weak
  // ground evidence (dem/ground_evidence.hpp): they may turn unknown floor cells into ground,
  // never into obstacles, which keeps the scan's bearings known. 0 = off: such matches are
  // dropped (docs/dem.md, "weak ground evidence").
  double weak_ground_confidence = 0.1;
  DemOptions dem;  // camera height and ego box are taken from the rig
  DetectOptions detect;
  ScanOptions scan;
  // The sliding-window pedestrian detector (detect/window_detector.hpp): on when detector.model
  // names a model file, or is "auto" and the shipped models/pedestrian-acf.json exists.
  WindowDetectorOptions detector;
  // Run the window detector on a thread of its own while stereo runs (it needs only the left
  // image; its detections are lifted to 3D after stereo), instead of after stereo on the core
  // pool. Same results either way.
  bool window_beside_stereo = true;
  // The obstacle classifier (classify/obstacle_classifier.hpp): on when classifier.model names a
  // model file, or is "auto" and the shipped models/obstacle-classifier.json exists. Off, each
  // hypothesis keeps its detector's class (DEM: large/small by height; window: pedestrian).
  ClassifierOptions classifier;
  // The hypotheses' fusion into the final list (docs/fusion.md).
  FusionOptions fusion;
  TrackerOptions track;  // tracking of the final list and the class vote (docs/tracking.md)

  template <class V>
  void visit(V& v) {
    v("stereo", stereo);
    v("weak_ground_confidence", weak_ground_confidence,
      "[0, stereo.cloud.min_confidence], weaker matches may only mark floor, 0 = off");
    v("dem", dem);
    v("detect", detect);
    v("scan", scan);
    v("detector", detector);
    v("window_beside_stereo", window_beside_stereo,
      "run the window detector on its own thread beside stereo");
    v("classifier", classifier);
    v("fusion", fusion);
    v("track", track);
  }
  void check() const {
    require(weak_ground_confidence >= 0 && weak_ground_confidence <= stereo.cloud.min_confidence,
            "weak_ground_confidence", "a confidence in [0, stereo.cloud.min_confidence]");
  }
};

// Everything one frame produces.
struct FrameOutput {
  ResultFrame result;
  ScanFrame scan;
  DemCells cells;
};

// Use as a library (docs/api.md): construct once, then one call per stereo pair, oldest first:
//   omni::Pipeline pipeline(omni::read_rig("rig.yaml"));  // or omni::default_forklift_rig()
//   for (each pair) {
//     const omni::FrameOutput out = pipeline.process(
//         {.index = k, .timestamp_ns = t, .world_from_vehicle = pose, .has_pose = true},
//         {left, right});
//     for (const omni::Obstacle& o : out.result.obstacles) ...  // tracked, vehicle frame
//   }
// The pipeline keeps state between frames (the tracks): one pipeline per camera pair, frames in
// time order, one call at a time (process is not reentrant; it uses the core thread pool).
class Pipeline {
 public:
  // Builds every stage for the rig. The options' defaults are the paper's; "auto" models are
  // the shipped ones (resolve_window_model, resolve_classifier_model). Throws omni::Error on bad
  // options or a bad model file.
  explicit Pipeline(const Rig& rig, const PipelineOptions& options = {});

  // The streaming form: one stereo pair in, its result out. frame.index and frame.timestamp_ns
  // stamp the result; tracking needs increasing timestamps and, on a moving vehicle, the ego pose
  // (frame.world_from_vehicle with has_pose; without it the vehicle is taken as standing still).
  // The images are 8-bit gray (CV_8UC1) of the rig's image sizes, else omni::Error
  // ("images.left" / "images.right"). Same result as the form below into a fresh FrameOutput;
  // the form below reuses its output's buffers from frame to frame.
  FrameOutput process(const FrameRecord& frame, const StereoImages& images);

  // Runs every stage on one frame; stage times (ms) go to timer when given. With oracle_depth
  // (the left camera's GT depth, metres along the rays) the cloud comes from it instead of
  // stereo (cloud_from_depth): the stages after stereo on exact depth. The images are checked
  // as above.
  void process(const FrameRecord& frame, const StereoImages& images, FrameOutput& out,
               StageTimer* timer = nullptr, const cv::Mat* oracle_depth = nullptr);

  const Rig& rig() const { return rig_; }
  const PipelineOptions& options() const { return options_; }
  const StereoFrontend& stereo() const { return stereo_; }
  const PointCloud& cloud() const { return cloud_; }
  const Dem& dem() const { return dem_; }
  // The window detector (empty() when off) and the model file it uses ("" when off).
  const WindowDetector& window_detector() const { return window_; }
  const std::string& window_model_path() const { return window_model_path_; }
  // The obstacle classifier (empty() when off).
  const ObstacleClassifier& classifier() const { return classifier_; }
  const Tracker& tracker() const { return tracker_; }
  // What fusion did with the last frame.
  const FusionStats& last_fusion() const { return fusion_stats_; }
  // What the tracking stage did with the last frame's pose (kNoPose, kPoseJump: tracks reset).
  PoseEvent last_pose_event() const { return pose_event_; }

 private:
  // Throws omni::Error naming images.left or images.right unless each is 8-bit gray of its
  // camera's size.
  void check_images(const StereoImages& images) const;

  Rig rig_;
  PipelineOptions options_;
  StereoFrontend stereo_;
  PointCloud cloud_, weak_cloud_;  // confident matches; weak ground evidence
  std::vector<std::int32_t> evidence_scratch_;
  Dem dem_;
  DemObstacleDetector detector_;
  VirtualScan scan_;
  WindowDetector window_;
  WindowTo3d window_3d_;
  std::string window_model_path_;
  std::vector<ScoredBox> window_boxes_;
  std::vector<WindowHit> window_hits_;
  ObstacleClassifier classifier_;
  std::vector<Classification> classifications_;
  Fusion fusion_;
  FusionStats fusion_stats_;
  std::vector<TrackFootprint> track_footprints_;
  Tracker tracker_;
  PoseEvent pose_event_ = PoseEvent::kOk;
};

// The model file a detector.model option names: the path itself; for "auto" the shipped
// models/pedestrian-acf.json (looked for under the working directory, then in the shipped files'
// roots, core/shipped_files.hpp: an install's share/omnistereo, the source tree) or "" when there
// is none; "" for "" or "none".
std::string resolve_window_model(const std::string& option);

// The DEM's cell states in the file form evaluation reads (outside the area of interest: kOutside).
void dem_to_cells(const Dem& dem, DemCells& out);

}  // namespace omni
