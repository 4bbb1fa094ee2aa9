// End to end on simulated frames: the simulator renders warehouse-basic, the pipeline turns the
// fisheye pairs into obstacles, and the evaluation compares them with the exact ground truth.
#include "omni/pipeline/pipeline.hpp"

#include <gtest/gtest.h>

#include <algorithm>

#include <cmath>
#include <opencv2/imgproc.hpp>
#include <random>

#include "omni/boost/train.hpp"
#include "omni/core/random.hpp"
#include "omni/core/testing.hpp"
#include "omni/eval/detection.hpp"
#include "omni/sim/simulator.hpp"

namespace omni {
namespace {

struct Clip {
  std::vector<GtFrame> gt;
  std::vector<ResultFrame> results;
  std::vector<DemCells> cells;
  std::vector<ScanFrame> scans;
  RunTiming timing;
};

// Three frames a second apart, rendered once for all tests.
const Clip& clip() {
  static const Clip c = [] {
    Clip out;
    sim::Simulator simulator(sim::load_scenario("warehouse-basic"));
    PipelineOptions options;
    // The classes from the detectors (the classifier stage has a test of its own): the final
    // list's entries are then whole hypotheses.
    options.classifier.model = "none";
    Pipeline pipeline(simulator.rig(), options);
    StageTimer timer;
    sim::SimFrame frame;
    FrameOutput fo;
    for (std::int64_t index : {5, 15, 25}) {
      simulator.render(index, frame);
      pipeline.process(frame.record, frame.images, fo, &timer);
      out.gt.push_back(frame.gt);
      out.results.push_back(fo.result);
      out.cells.push_back(fo.cells);
      out.scans.push_back(fo.scan);
    }
    out.timing = timer.summary();
    return out;
  }();
  return c;
}

TEST(Pipeline, EveryStageProducesItsOutput) {
  const Clip& c = clip();
  ASSERT_EQ(c.results.size(), 3u);
  for (std::size_t i = 0; i < c.results.size(); ++i) {
    EXPECT_EQ(c.results[i].frame, c.gt[i].frame);
    EXPECT_FALSE(c.results[i].obstacles.empty());
    // The final list: the fused hypotheses, tracked, then any coasting tracks. Without a
    // classifier nothing is an AGV, so no DEM pieces merge: each obstacle is one hypothesis
    // (a DEM-window pair counted once, source "both").
    const std::vector<Obstacle>& dem = c.results[i].hypotheses.at("dem");
    static const std::vector<Obstacle> kNone;
    const auto w = c.results[i].hypotheses.find("window");
    const std::vector<Obstacle>& window = w == c.results[i].hypotheses.end() ? kNone : w->second;
    const auto is_one_of = [](const Obstacle& o, const std::vector<Obstacle>& list) {
      return std::any_of(list.begin(), list.end(),
                         [&](const Obstacle& h) { return h.cuboid.center == o.cuboid.center; });
    };
    int kept = 0;  // obstacles whose track goes back to the first frame
    std::size_t from_dem = 0, from_window = 0;
    for (const Obstacle& o : c.results[i].obstacles) {
      EXPECT_EQ(o.track_state.empty(), false);
      ASSERT_TRUE(o.frame_class.has_value());  // the vote ran
      kept += o.track_age == int(i) + 1;
      if (o.track_state == "coasting") continue;
      from_dem += o.source != "window";
      from_window += o.source != "dem";
      if (o.source == "dem") EXPECT_TRUE(is_one_of(o, dem));
      else if (o.source == "window") EXPECT_TRUE(is_one_of(o, window));
      else EXPECT_TRUE(is_one_of(o, dem) || is_one_of(o, window));
    }
    EXPECT_EQ(from_dem, dem.size());
    EXPECT_LE(from_window, window.size());
    EXPECT_GT(kept, 0) << "frame " << i;
    EXPECT_EQ(c.scans[i].ranges.size(), 360u);
    EXPECT_GT(cv::countNonZero(c.cells[i].states == int(DemCellState::kGround)), 1000);
    for (const Obstacle& o : c.results[i].obstacles) {
      EXPECT_TRUE(o.source == "dem" || o.source == "window" || o.source == "both") << o.source;
      EXPECT_GT(o.cuboid.size.z(), 0.0);
      EXPECT_GE(o.polygon.size(), 1u);
    }
  }
  for (const char* stage :
       {"rectify", "match", "cloud", "dem", "detect", "scan", "fuse", "track", "vote"})
    EXPECT_EQ(c.timing.stages.count(stage), 1u) << stage;
}

TEST(Pipeline, FindsTheWarehouseObstaclesAgainstGroundTruth) {
  const Clip& c = clip();
  const EvalReport r = evaluate(c.gt, c.results, EvalOptions{}, [&](std::int64_t frame) -> std::optional<DemCells> {
    for (std::size_t i = 0; i < c.gt.size(); ++i)
      if (c.gt[i].frame == frame) return c.cells[i];
    return std::nullopt;
  });
  ASSERT_EQ(r.frames, 3);
  const SourceResult& dem = r.sources.at("dem");
  // Floors under what the pipeline measures today on these frames (all 0.67 / 0.78, pedestrians
  // 1.0 / 0.64, cells 0.96): they catch regressions. The targets (pedestrians 0.90 at
  // precision 0.97 on warehouse-busy) are not reached yet (docs/dem.md).
  EXPECT_GE(dem.all.counts.recall(), 0.55) << "tp " << dem.all.counts.tp << " fn " << dem.all.counts.fn;
  EXPECT_GE(dem.all.counts.precision(), 0.6) << "fp " << dem.all.counts.fp;
  EXPECT_GE(dem.pedestrian.counts.recall(), 0.8) << "tp " << dem.pedestrian.counts.tp << " fn " << dem.pedestrian.counts.fn;
  EXPECT_GE(dem.pedestrian.counts.precision(), 0.5) << "fp " << dem.pedestrian.counts.fp;
  ASSERT_TRUE(r.dem_cells.has_value());
  EXPECT_GE(r.dem_cells->accuracy(), 0.94);
  EXPECT_GE(r.dem_cells->obstacle_recall(), 0.6);
}

TEST(Pipeline, ScanSeesTheNearestObstacle) {
  // Along each bearing the scan reports the nearest obstacle: never farther than a GT object
  // that stands fully inside the area of interest on that bearing and is well visible.
  const Clip& c = clip();
  int checked = 0, ok = 0;
  for (std::size_t i = 0; i < c.gt.size(); ++i) {
    const ScanFrame& s = c.scans[i];
    for (const GtObject& g : c.gt[i].objects) {
      if (g.cls == ObjectClass::kStructure || std::max(g.visible_left, g.visible_right) < 0.8) continue;
      const Eigen::Vector2d xy = g.cuboid.center.head<2>() - s.origin;
      const double d = xy.norm();
      if (d < 2.0 || std::pow(g.cuboid.center.x() / 10.0, 2) + std::pow(g.cuboid.center.y() / 3.5, 2) > 1) continue;
      double bearing = std::atan2(xy.y(), xy.x());
      if (bearing < 0) bearing += 2 * M_PI;
      const int k = int(std::lround(bearing * 180 / M_PI / s.bearing_step_deg)) % int(s.ranges.size());
      ++checked;
      const float r = s.ranges[k];
      if (std::isfinite(r) && r <= d + 0.5) ++ok;
    }
  }
  ASSERT_GT(checked, 5);
  // Today 0.71: bearings whose far floor stays unknown (NaN) fail this check.
  EXPECT_GE(double(ok) / checked, 0.65) << ok << " of " << checked;
}

TEST(Pipeline, WindowDetectorStageLiftsItsWindows) {
  // A tiny model trained here on random features, with a threshold every window passes: the
  // stage end to end on a simulated frame (mask, scan, NMS, 2D -> 3D with the cloud, timing).
  PipelineOptions options;
  options.detector.threshold = -1e30;
  options.detector.cascade = false;
  // Every window lifted: the person check (a standing person's height at the window's centre)
  // would drop the floor windows a random model passes.
  options.detector.cuboid.person_check = false;
  const AcfWindowLayout layout = options.detector.layout();
  const int n = layout.num_features();
  std::mt19937 rng(3);
  std::normal_distribution<float> g;
  std::vector<float> pos(std::size_t(40) * n), neg(std::size_t(40) * n);
  for (float& v : pos) v = 1 + g(rng);
  for (float& v : neg) v = g(rng);
  BoostTrainOptions bo;
  bo.num_trees = 4;
  ThreadPool pool(2);
  const BoostModel model = train_boost({pos.data(), 40, std::size_t(n)},
                                       {neg.data(), 40, std::size_t(n)}, n, layout.to_json(), bo,
                                       pool);
  const auto path = testing::fresh_temp_dir("pipeline_window") / "model.json";
  model.save(path.string());
  options.detector.model = path.string();
  options.classifier.model = "none";  // the detector's own class on its hypotheses

  sim::Simulator simulator(sim::load_scenario("warehouse-basic"));
  Pipeline pipeline(simulator.rig(), options);
  ASSERT_FALSE(pipeline.window_detector().empty());
  sim::SimFrame frame;
  simulator.render(15, frame);
  FrameOutput fo;
  StageTimer timer;
  pipeline.process(frame.record, frame.images, fo, &timer);
  EXPECT_EQ(timer.summary().stages.count("window"), 1u);
  EXPECT_EQ(timer.summary().stages.count("window_3d"), 1u);
  const std::vector<Obstacle>& hyps = fo.result.hypotheses.at("window");
  ASSERT_GT(hyps.size(), 10u);
  const RigCamera& cam = simulator.rig().left();
  const cv::Mat valid = simulator.rig().valid_mask(Side::kLeft);
  const Eigen::Vector2d centre(cam.model.cx(), cam.model.cy());
  int from_stereo = 0;
  for (const Obstacle& o : hyps) {
    EXPECT_EQ(o.source, "window");
    EXPECT_EQ(o.cls, ObjectClass::kPedestrian);
    ASSERT_TRUE(o.window.has_value());
    EXPECT_GE(o.id, std::int64_t(fo.result.hypotheses.at("dem").size()));
    const Eigen::Vector2d c(0.5 * (o.window->x0 + o.window->x1), 0.5 * (o.window->y0 + o.window->y1));
    // Scanned inside the mask: at least half of the window's centre (2 x 2 cells) valid.
    const double half_cell = (o.window->x1 - o.window->x0) / 20;  // one cell
    const cv::Rect centre_px(int(std::lround(c.x() + 0.5 - half_cell)), int(std::lround(c.y() + 0.5 - half_cell)),
                             int(2 * half_cell), int(2 * half_cell));
    EXPECT_GE(cv::mean(valid(centre_px))[0], 0.45 * 255);
    EXPECT_DOUBLE_EQ(o.cuboid.center.z(), 1.0);
    from_stereo += !o.ground_fallback;
    // The cuboid stands on the bearing the window looks along (as seen from above, the
    // image's bearing about its centre is the ground's bearing about the camera).
    const Eigen::Vector3d foot(o.cuboid.center.x(), o.cuboid.center.y(), 0.0);
    const Eigen::Vector2d p = cam.model.project(cam.vehicle_from_camera.inverse() * foot).pixel;
    if ((c - centre).norm() > 60) {
      const double a = std::atan2((p - centre).y(), (p - centre).x());
      const double b = std::atan2((c - centre).y(), (c - centre).x());
      EXPECT_LT(std::abs(std::remainder(a - b, 2 * M_PI)), 0.15);
    }
  }
  EXPECT_GT(from_stereo, int(hyps.size()) / 2);

  // After stereo on the pool instead of beside it: the same hypotheses.
  options.window_beside_stereo = !options.window_beside_stereo;
  Pipeline after(simulator.rig(), options);
  FrameOutput fo2;
  after.process(frame.record, frame.images, fo2);
  const std::vector<Obstacle>& again = fo2.result.hypotheses.at("window");
  ASSERT_EQ(again.size(), hyps.size());
  for (std::size_t i = 0; i < hyps.size(); ++i) {
    EXPECT_EQ(again[i].window->x0, hyps[i].window->x0);
    EXPECT_EQ(again[i].window->score, hyps[i].window->score);
    EXPECT_EQ(again[i].cuboid.center, hyps[i].cuboid.center);
  }
  // "none": no window detector (and no window hypotheses).
  options.detector.model = "none";
  EXPECT_TRUE(Pipeline(simulator.rig(), options).window_detector().empty());
}

TEST(Pipeline, ClassifierStageClassifiesEveryHypothesisAndTheVoteFollows) {
  // A model file whose pedestrian classifier gives every obstacle the score 1 (p = 0.881) and
  // whose AGV one gives -1 (p = 0.119): the stage's wiring, not the classifier's skill.
  ClassifierModel m;
  SplitMix64 rng{5};
  std::vector<float> centers(std::size_t(4) * Codebook::kDims);
  for (float& v : centers) v = float(rng.uniform() * 0.3);
  m.codebook = Codebook(centers);
  const auto constant = [&](float s) {
    BoostModel b(BoostVariant::kReal, 2, m.num_features(), m.layout());
    const std::int32_t f[3] = {0, 0, 0};
    const float inf = std::numeric_limits<float>::infinity();
    const float t[3] = {inf, inf, inf}, l[4] = {s, s, s, s};
    b.add_tree(f, t, l);
    return b;
  };
  m.pedestrian = constant(1.0f);
  m.agv = constant(-1.0f);
  const auto path = testing::fresh_temp_dir("pipeline_classifier") / "classifier.json";
  m.save(path.string());
  PipelineOptions options;
  options.classifier.model = path.string();
  options.detector.model = "none";
  sim::Simulator simulator(sim::load_scenario("warehouse-basic"));
  Pipeline pipeline(simulator.rig(), options);
  ASSERT_FALSE(pipeline.classifier().empty());
  sim::SimFrame frame;
  FrameOutput fo;
  StageTimer timer;
  simulator.render(15, frame);
  pipeline.process(frame.record, frame.images, fo, &timer);
  EXPECT_EQ(timer.summary().stages.count("classify"), 1u);
  const std::vector<Obstacle>& dem = fo.result.hypotheses.at("dem");
  ASSERT_FALSE(dem.empty());
  const double p = 1 / (1 + std::exp(-2.0));
  for (const Obstacle& o : dem) {
    EXPECT_EQ(o.cls, ObjectClass::kPedestrian);
    EXPECT_NEAR(o.scores.at("pedestrian"), p, 1e-3);
    EXPECT_NEAR(o.scores.at("agv"), 1 - p, 1e-3);
    EXPECT_EQ(o.scores.size(), 2u);  // the classifier's two, the detector's score replaced
  }
  ASSERT_EQ(fo.result.obstacles.size(), dem.size());
  for (const Obstacle& o : fo.result.obstacles) {
    EXPECT_EQ(o.cls, ObjectClass::kPedestrian);
    EXPECT_EQ(o.frame_class, ObjectClass::kPedestrian);
  }
}

// The streaming form (construct once, process(frame) -> result) returns what the out form fills,
// frame after frame (the tracks carry over), and rejects images that do not fit the rig.
TEST(Pipeline, StreamingProcessReturnsWhatTheOutFormFills) {
  sim::Scenario scenario = sim::load_scenario("warehouse-basic");
  scenario.rig.image_size = 384;  // small: the test is about the interface, not the figures
  sim::Simulator simulator(scenario);
  PipelineOptions options;
  options.classifier.model = "none";
  options.detector.model = "none";
  Pipeline streaming(simulator.rig(), options), filled(simulator.rig(), options);
  sim::SimFrame frame;
  FrameOutput fo;
  std::size_t obstacles = 0;
  for (std::int64_t index : {5, 6}) {
    simulator.render(index, frame);
    const FrameOutput out = streaming.process(frame.record, frame.images);
    filled.process(frame.record, frame.images, fo);
    EXPECT_EQ(out.result.frame, index);
    EXPECT_EQ(out.result.timestamp_ns, frame.record.timestamp_ns);
    EXPECT_EQ(to_json(out.result).dump(), to_json(fo.result).dump());
    EXPECT_EQ(to_json(out.scan).dump(), to_json(fo.scan).dump());
    EXPECT_EQ(cv::countNonZero(out.cells.states != fo.cells.states), 0);
    obstacles += out.result.obstacles.size();
  }
  EXPECT_GT(obstacles, 0u);

  const cv::Mat& left = frame.images.left;
  const cv::Mat small(left.rows / 2, left.cols / 2, CV_8UC1, cv::Scalar(0));
  cv::Mat color;
  cv::cvtColor(left, color, cv::COLOR_GRAY2BGR);
  for (const StereoImages& bad : {StereoImages{cv::Mat(), frame.images.right},
                                  StereoImages{left, small}, StereoImages{color, left}}) {
    try {
      streaming.process(frame.record, bad);
      ADD_FAILURE() << "accepted a bad image";
    } catch (const Error& e) {
      EXPECT_EQ(e.field(), bad.left.size() == left.size() && bad.left.type() == CV_8UC1
                               ? "images.right"
                               : "images.left");
    }
    FrameOutput reused;  // the buffer-reusing form checks the same
    EXPECT_THROW(streaming.process(frame.record, bad, reused), Error);
  }
}

}  // namespace
}  // namespace omni
