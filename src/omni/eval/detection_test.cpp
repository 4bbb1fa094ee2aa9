#include "omni/eval/detection.hpp"

#include <gtest/gtest.h>

#include "omni/core/testing.hpp"

#include <cmath>
#include <cstdlib>
#include <fstream>

#include "omni/core/error.hpp"

// GCC 12 warns about copying a disengaged std::optional<RotatedBox> (GtObject::image_box_left)
// out of brace-initialised lists: a known false positive (GCC bug 80635).
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

namespace omni {
namespace {

namespace fs = std::filesystem;

GtObject gt_object(std::int64_t id, ObjectClass cls, double x, double y, double visible = 1.0) {
  GtObject g;
  g.id = id;
  g.cls = cls;
  const bool ped = cls == ObjectClass::kPedestrian;
  g.cuboid.center = {x, y, ped ? 0.9 : 0.5};
  g.cuboid.size = ped ? Eigen::Vector3d(0.5, 0.5, 1.8) : Eigen::Vector3d(1.2, 0.8, 1.0);
  g.visible_left = visible;
  g.visible_right = visible * 0.5;
  return g;
}

Obstacle prediction(ObjectClass cls, double x, double y, double size = 0.4,
                    const std::string& source = "dem") {
  Obstacle o;
  o.cls = cls;
  o.source = source;
  o.cuboid.center = {x, y, 0.5};
  o.cuboid.size = {size, size, 1.0};
  return o;
}

Obstacle as_prediction(const GtObject& g, const std::string& source) {
  Obstacle o;
  o.id = g.id;
  o.cls = g.cls;
  o.source = source;
  o.cuboid = g.cuboid;
  return o;
}

// A busy scene: counted pedestrians and objects, a wall, a hidden and an outside object.
std::vector<GtFrame> scene(int frames) {
  std::vector<GtFrame> out;
  for (int f = 0; f < frames; ++f) {
    GtFrame fr;
    fr.frame = f;
    fr.timestamp_ns = f * 100'000'000LL;
    const double s = 0.1 * f;
    fr.objects = {gt_object(1, ObjectClass::kPedestrian, 3 + s, 1),
                  gt_object(2, ObjectClass::kPedestrian, -5, -2 + s),
                  gt_object(3, ObjectClass::kPedestrian, 3.6 + s, 1.3),  // close to 1
                  gt_object(4, ObjectClass::kLargeObstacle, 6, -1.5),
                  gt_object(5, ObjectClass::kAgv, -2, 2.5),
                  gt_object(6, ObjectClass::kSmallObstacle, 1, -3),
                  gt_object(7, ObjectClass::kPedestrian, 8, 0, 0.2),  // hidden
                  gt_object(8, ObjectClass::kLargeObstacle, 0, 6)};   // outside the ellipse
    GtObject wall = gt_object(9, ObjectClass::kStructure, 0, -3.8);
    wall.cuboid.size = {20, 0.4, 3};
    fr.objects.push_back(wall);
    out.push_back(fr);
  }
  return out;
}

// Every GT object fed back, as the fused output and as each detector's hypotheses.
std::vector<ResultFrame> feed_back(const std::vector<GtFrame>& gt) {
  std::vector<ResultFrame> out;
  for (const GtFrame& g : gt) {
    ResultFrame r;
    r.frame = g.frame;
    r.timestamp_ns = g.timestamp_ns;
    for (const GtObject& o : g.objects) {
      r.obstacles.push_back(as_prediction(o, "both"));
      r.hypotheses["dem"].push_back(as_prediction(o, "dem"));
      if (o.cls == ObjectClass::kPedestrian)
        r.hypotheses["window"].push_back(as_prediction(o, "window"));
    }
    out.push_back(r);
  }
  return out;
}

TEST(Eval, GroundTruthFedBackIsPerfect) {
  const auto gt = scene(5);
  const EvalReport r = evaluate(gt, feed_back(gt), EvalOptions{});
  EXPECT_EQ(r.frames, 5);
  ASSERT_EQ(r.sources.size(), 3u);
  for (const char* src : {"fused", "dem", "window"}) {
    SCOPED_TRACE(src);
    const SourceResult& s = r.sources.at(src);
    EXPECT_DOUBLE_EQ(s.pedestrian.counts.recall(), 1.0);
    EXPECT_DOUBLE_EQ(s.pedestrian.counts.precision(), 1.0);
    EXPECT_EQ(s.pedestrian.counts.tp, 5 * 3);  // the hidden pedestrian does not count
    EXPECT_EQ(s.pedestrian.counts.fp, 0);
    EXPECT_DOUBLE_EQ(s.all.counts.precision(), 1.0);
  }
  for (const char* src : {"fused", "dem"}) {
    EXPECT_DOUBLE_EQ(r.sources.at(src).all.counts.recall(), 1.0);
    EXPECT_EQ(r.sources.at(src).all.counts.tp, 5 * 6);
    EXPECT_EQ(r.sources.at(src).all.counts.ignored, 5 * 3);  // hidden, outside, wall
  }
  // The window detector sees only pedestrians: all-obstacle recall 3 of 6.
  EXPECT_DOUBLE_EQ(r.sources.at("window").all.counts.recall(), 0.5);
  EXPECT_EQ(r.gt_counted, 5 * 6);
  EXPECT_EQ(r.gt_pedestrians_counted, 5 * 3);
  EXPECT_EQ(r.gt_not_counted, 5 * 3);
  EXPECT_EQ(r.sources.at("window").all.by_class.at("agv").tp, 0);
  EXPECT_EQ(r.sources.at("window").all.by_class.at("agv").fn, 5);
  EXPECT_EQ(r.sources.at("dem").all.by_class.at("pedestrian").tp, 5 * 3);
  EXPECT_FALSE(r.sources.at("dem").class_aware);
  EXPECT_TRUE(r.sources.at("window").class_aware);
}

TEST(Eval, EmptyPredictionHasZeroRecall) {
  const auto gt = scene(3);
  std::vector<ResultFrame> pred(3);
  for (int f = 0; f < 3; ++f) {
    pred[f].frame = f;
    pred[f].hypotheses["dem"] = {};
  }
  const EvalReport r = evaluate(gt, pred, EvalOptions{});
  for (const char* src : {"fused", "dem"}) {
    const SourceResult& s = r.sources.at(src);
    EXPECT_EQ(s.all.counts.recall(), 0.0);
    EXPECT_EQ(s.pedestrian.counts.recall(), 0.0);
    EXPECT_EQ(s.all.counts.fn, 3 * 6);
    EXPECT_TRUE(std::isnan(s.all.counts.precision()));  // nothing claimed: undefined, not 1
  }
  EXPECT_TRUE(to_json(r)["detection"]["dem"]["all"]["precision"].is_null());
  const std::string table = format_report(r);
  EXPECT_NE(table.find("not in the results"), std::string::npos) << table;  // no window source
  EXPECT_NE(table.find("n/a"), std::string::npos) << table;
  // The fused row is class-aware and has no pedestrian prediction; the DEM row is not.
  const std::size_t note = table.find("  (no prediction of class pedestrian)");
  ASSERT_NE(note, std::string::npos) << table;
  EXPECT_EQ(note, table.rfind("  (no prediction of class pedestrian)")) << table;
  const std::size_t line = table.rfind('\n', note) + 1;
  EXPECT_EQ(table.compare(line, 20, "DEM + Sliding Window"), 0) << table;
}

TEST(Eval, PredictionsShiftedByOneAndAHalfMetresMatchNoPedestrian) {
  auto gt = scene(4);
  auto pred = feed_back(gt);
  for (ResultFrame& f : pred) {
    for (Obstacle& o : f.obstacles) o.cuboid.center.x() += 1.5;
    for (auto& [name, list] : f.hypotheses)
      for (Obstacle& o : list) o.cuboid.center.x() += 1.5;
  }
  const EvalReport r = evaluate(gt, pred, EvalOptions{});
  for (const char* src : {"fused", "dem", "window"}) {
    SCOPED_TRACE(src);
    EXPECT_EQ(r.sources.at(src).pedestrian.counts.tp, 0);
    EXPECT_EQ(r.sources.at(src).pedestrian.counts.recall(), 0.0);
  }
}

TEST(Eval, HiddenAndOutsideObjectsAreNeitherTrueNorFalse) {
  const std::vector<GtObject> gt = {gt_object(1, ObjectClass::kPedestrian, 5, 0, 0.49),
                                    gt_object(2, ObjectClass::kLargeObstacle, 11.5, 0),
                                    gt_object(3, ObjectClass::kLargeObstacle, 0, 4.2)};
  EvalOptions o;
  for (const GtObject& g : gt) EXPECT_FALSE(counts_towards_recall(g, o));
  GtObject half = gt[0];
  half.visible_left = 0.1;
  half.visible_right = 0.5;  // either camera is enough
  EXPECT_TRUE(counts_towards_recall(half, o));

  const std::vector<Obstacle> preds = {prediction(ObjectClass::kPedestrian, 5.1, 0),
                                       prediction(ObjectClass::kLargeObstacle, 11.2, 0.3),
                                       prediction(ObjectClass::kLargeObstacle, 0.2, 3.9)};
  for (bool class_aware : {false, true}) {
    const FrameSourceResult r = evaluate_frame(preds, gt, o, class_aware);
    EXPECT_EQ(r.all.counts.tp, 0);
    EXPECT_EQ(r.all.counts.fp, 0);
    EXPECT_EQ(r.all.counts.fn, 0);
    EXPECT_EQ(r.all.counts.ignored, 3);
    EXPECT_EQ(r.pedestrian.counts.fp, 0);
    EXPECT_EQ(r.pedestrian.counts.fn, 0);
  }
}

TEST(Eval, UnmatchedPredictionsOutsideTheAreaOfInterestAreIgnored) {
  // The ellipse is 11 x 4 m: (0, 5) and (12, 0) lie outside it, (8, -2) inside.
  GtFrame g;
  g.objects = {gt_object(1, ObjectClass::kPedestrian, 3, 0),
               gt_object(2, ObjectClass::kPedestrian, 0, 5.2)};  // outside: not counted
  ResultFrame p;
  p.hypotheses["window"] = {prediction(ObjectClass::kPedestrian, 3, 0.1),    // hit
                            prediction(ObjectClass::kPedestrian, 8, -2),     // phantom inside
                            prediction(ObjectClass::kPedestrian, 12, 0),     // phantom outside
                            prediction(ObjectClass::kPedestrian, 0, 5.1)};   // on the outside one
  const Counts c = evaluate({g}, {p}, EvalOptions{}).sources.at("window").pedestrian.counts;
  EXPECT_EQ(c.tp, 1);
  EXPECT_EQ(c.fp, 1);
  EXPECT_EQ(c.ignored, 2);
  // Counted wherever a detector looks: the phantom outside is false.
  EvalOptions everywhere;
  everywhere.ignore_outside_predictions = false;
  const Counts e = evaluate({g}, {p}, everywhere).sources.at("window").pedestrian.counts;
  EXPECT_EQ(e.fp, 2);
  EXPECT_EQ(e.ignored, 1);
  // A prediction just outside matched to a counted GT object inside is still a hit.
  GtFrame edge;
  edge.objects = {gt_object(1, ObjectClass::kPedestrian, 0, 3.8)};
  ResultFrame q;
  q.hypotheses["dem"] = {prediction(ObjectClass::kLargeObstacle, 0, 4.2)};
  EXPECT_EQ(evaluate({edge}, {q}, EvalOptions{}).sources.at("dem").pedestrian.counts.tp, 1);
}

TEST(Eval, PredictionsOnStructureAreIgnored) {
  GtObject rack = gt_object(1, ObjectClass::kStructure, 5, 3);
  rack.cuboid.size = {8, 1, 3};
  const std::vector<GtObject> gt = {rack};
  // Three clusters along one rack: one matches it, the others lie on its footprint.
  const std::vector<Obstacle> preds = {prediction(ObjectClass::kLargeObstacle, 5, 3),
                                       prediction(ObjectClass::kLargeObstacle, 2, 3.2),
                                       prediction(ObjectClass::kPedestrian, 8, 2.8),
                                       prediction(ObjectClass::kLargeObstacle, 5, 1.5)};
  for (bool class_aware : {false, true}) {
    const FrameSourceResult r = evaluate_frame(preds, gt, EvalOptions{}, class_aware);
    EXPECT_EQ(r.all_outcome[0], Outcome::kIgnored);
    EXPECT_EQ(r.all_outcome[1], Outcome::kIgnored);
    EXPECT_EQ(r.all_outcome[2], Outcome::kIgnored);
    EXPECT_EQ(r.all_outcome[3], Outcome::kFalsePositive);  // off the rack: false
    EXPECT_EQ(r.all.counts.fn, 0);                         // structure never counts
    EXPECT_EQ(r.pedestrian_outcome[2], Outcome::kIgnored);
  }
}

TEST(Eval, PedestrianRowDependsOnWhetherTheSourceClassifies) {
  const std::vector<GtObject> gt = {gt_object(1, ObjectClass::kLargeObstacle, 4, 0),
                                    gt_object(2, ObjectClass::kPedestrian, -3, 1)};
  const std::vector<Obstacle> preds = {prediction(ObjectClass::kPedestrian, 4.2, 0),  // on pallet
                                       prediction(ObjectClass::kLargeObstacle, -3.1, 1),
                                       prediction(ObjectClass::kLargeObstacle, 0, -2)};  // nothing
  // DEM: class-agnostic; the hypothesis on the pallet is ignored, the one on nothing is false, the
  // one on the pedestrian is a pedestrian hit whatever class it carries.
  const FrameSourceResult dem = evaluate_frame(preds, gt, EvalOptions{}, false);
  EXPECT_EQ(dem.pedestrian_outcome[0], Outcome::kIgnored);
  EXPECT_EQ(dem.pedestrian_outcome[1], Outcome::kTruePositive);
  EXPECT_EQ(dem.pedestrian_outcome[2], Outcome::kFalsePositive);
  EXPECT_EQ(dem.pedestrian.counts.tp, 1);
  EXPECT_EQ(dem.pedestrian.counts.fp, 1);
  EXPECT_EQ(dem.pedestrian.counts.fn, 0);
  // Class-aware: only pedestrian predictions count; the one on the pallet is false, and the
  // pedestrian labelled large_obstacle is missed.
  const FrameSourceResult fused = evaluate_frame(preds, gt, EvalOptions{}, true);
  EXPECT_EQ(fused.pedestrian_outcome[0], Outcome::kFalsePositive);
  EXPECT_EQ(fused.pedestrian_outcome[1], Outcome::kNotCounted);
  EXPECT_EQ(fused.pedestrian_outcome[2], Outcome::kNotCounted);
  EXPECT_EQ(fused.pedestrian.counts.tp, 0);
  EXPECT_EQ(fused.pedestrian.counts.fp, 1);
  EXPECT_EQ(fused.pedestrian.counts.fn, 1);
  // The all-obstacles row is the same for both: pallet and pedestrian found, one false.
  EXPECT_EQ(fused.all.counts.tp, 2);
  EXPECT_EQ(fused.all.counts.fp, 1);
}

// A window hypothesis with its model score, as the pipeline writes it before classification.
Obstacle window_hit(double x, double y, double score) {
  Obstacle o = prediction(ObjectClass::kPedestrian, x, y, 0.5, "window");
  o.scores["pedestrian"] = 0.9;
  o.window = WindowBox{0, 0, 80, 80, score};
  return o;
}

// Two frames, two GT pedestrians and a pallet each; the window detector fires on both people
// and on the pallet; a classifier then calls one person and the pallet "large_obstacle".
std::pair<std::vector<GtFrame>, std::vector<ResultFrame>> window_scene(bool classified) {
  std::vector<GtFrame> gt;
  std::vector<ResultFrame> pred;
  for (int f = 0; f < 2; ++f) {
    GtFrame g;
    g.frame = f;
    g.objects = {gt_object(1, ObjectClass::kPedestrian, 3, 1),
                 gt_object(2, ObjectClass::kPedestrian, -4, -1),
                 gt_object(3, ObjectClass::kLargeObstacle, 5, -2)};
    gt.push_back(g);
    ResultFrame p;
    p.frame = f;
    std::vector<Obstacle>& w = p.hypotheses["window"];
    w = {window_hit(3.1, 1, 30), window_hit(-4, -1.2, 15), window_hit(5, -2, 22)};
    if (classified) {
      for (Obstacle& o : w) o.scores = {{"pedestrian", 0.8}, {"agv", 0.1}};
      w[1].cls = ObjectClass::kLargeObstacle;
      w[2].cls = ObjectClass::kLargeObstacle;
    }
    pred.push_back(p);
  }
  return {gt, pred};
}

TEST(Eval, SlidingWindowRowIsTheDetectorAlone) {
  // Unclassified: every window counts as a pedestrian; the one on the pallet is false.
  const auto [gt, plain] = window_scene(false);
  const EvalReport r = evaluate(gt, plain, EvalOptions{});
  const Counts& alone = r.sources.at("window").pedestrian.counts;
  EXPECT_EQ(alone.tp, 4);
  EXPECT_EQ(alone.fp, 2);
  EXPECT_EQ(alone.fn, 0);
  EXPECT_EQ(r.sources.count("window+classifier"), 0u);  // nothing relabelled them
  EXPECT_EQ(format_report(r).find("Sliding Window + classifier"), std::string::npos);

  // Classified: the row stays the detector's (the same counts); the classifier's row keeps the
  // window it calls pedestrian only: the pallet's false positive is gone, one person missed.
  const auto [gt2, classified] = window_scene(true);
  const EvalReport c = evaluate(gt2, classified, EvalOptions{});
  const Counts& same = c.sources.at("window").pedestrian.counts;
  EXPECT_EQ(same.tp, 4);
  EXPECT_EQ(same.fp, 2);
  ASSERT_EQ(c.sources.count("window+classifier"), 1u);
  const SourceResult& wc = c.sources.at("window+classifier");
  EXPECT_EQ(wc.pedestrian.counts.tp, 2);
  EXPECT_EQ(wc.pedestrian.counts.fp, 0);
  EXPECT_EQ(wc.pedestrian.counts.fn, 2);
  EXPECT_EQ(wc.frames, 2);
  EXPECT_EQ(wc.predictions, 6);
  EXPECT_EQ(wc.all.counts.tp, 6);  // the all-obstacles row does not look at classes
  const std::string table = format_report(c);
  EXPECT_NE(table.find("Sliding Window + classifier"), std::string::npos) << table;
  const nlohmann::json j = to_json(c);
  EXPECT_EQ(j["detection"]["window"]["pedestrian"]["tp"], 4);
  EXPECT_EQ(j["detection"]["window+classifier"]["pedestrian"]["tp"], 2);

  // A source not named a pedestrian detector keeps the classes it carries.
  EvalOptions o;
  o.pedestrian_detector_sources = {};
  const EvalReport k = evaluate(gt2, classified, o);
  EXPECT_EQ(k.sources.at("window").pedestrian.counts.tp, 2);
  EXPECT_EQ(k.sources.count("window+classifier"), 0u);
  EXPECT_TRUE(k.curves.empty());
}

TEST(Eval, CurveOverTheDetectorThreshold) {
  // Scores 30 (person), 15 (person), 22 (pallet): thresholds 15 ... 30 in steps of 5.
  const auto [gt, pred] = window_scene(true);
  EvalOptions o;
  o.curve_step = 5;
  const EvalReport r = evaluate(gt, pred, o);
  ASSERT_EQ(r.curves.count("window"), 1u);
  const std::vector<CurvePoint>& c = r.curves.at("window");
  ASSERT_EQ(c.size(), 4u);
  const double t[] = {15, 20, 25, 30};
  const std::int64_t tp[] = {4, 2, 2, 2}, fp[] = {2, 2, 0, 0}, fn[] = {0, 2, 2, 2};
  for (std::size_t i = 0; i < c.size(); ++i) {
    SCOPED_TRACE(i);
    EXPECT_DOUBLE_EQ(c[i].threshold, t[i]);
    EXPECT_EQ(c[i].counts.tp, tp[i]);
    EXPECT_EQ(c[i].counts.fp, fp[i]);
    EXPECT_EQ(c[i].counts.fn, fn[i]);
  }
  // Its lowest threshold keeps everything: the Sliding Window row itself.
  EXPECT_EQ(c[0].counts.tp, r.sources.at("window").pedestrian.counts.tp);
  EXPECT_EQ(c[0].counts.fp, r.sources.at("window").pedestrian.counts.fp);
  const nlohmann::json j = to_json(r);
  ASSERT_EQ(j["curves"]["window"].size(), 4u);
  EXPECT_EQ(j["curves"]["window"][2]["threshold"], 25.0);
  EXPECT_EQ(j["curves"]["window"][2]["precision"], 1.0);
  EXPECT_EQ(j["curves"]["window"][2]["recall"], 0.5);
  const std::string table = format_curves(r);
  EXPECT_NE(table.find("   25.00 |    50.0 % |   100.0 % |"), std::string::npos) << table;
  // Without windows there is no curve.
  EXPECT_TRUE(format_curves(evaluate(gt, {}, o)).empty());
}

TEST(Eval, CurveThresholds) {
  EXPECT_TRUE(curve_thresholds({}, 1).empty());
  EXPECT_EQ(curve_thresholds({12.3, 14.9, 13}, 1), (std::vector<double>{12, 13, 14}));
  EXPECT_EQ(curve_thresholds({-1.5, 0.2}, 0.5), (std::vector<double>{-1.5, -1, -0.5, 0}));
  // A range too wide for the step gets a wider one, at most kMaxCurvePoints points.
  const std::vector<double> wide = curve_thresholds({0, 1e6}, 1);
  EXPECT_LE(int(wide.size()), kMaxCurvePoints);
  EXPECT_GE(int(wide.size()), kMaxCurvePoints - 2);
  EXPECT_DOUBLE_EQ(wide.front(), 0);
}

TEST(Eval, GreedyMatchesClosestPairsFirst) {
  const std::vector<GtObject> gt = {gt_object(1, ObjectClass::kLargeObstacle, 0, 0),
                                    gt_object(2, ObjectClass::kLargeObstacle, 0.8, 0)};
  // Prediction 0 is nearer GT 1 than GT 0, but prediction 1 is nearer still: GT 1 goes to it.
  const std::vector<Obstacle> preds = {prediction(ObjectClass::kLargeObstacle, 0.5, 0, 0.2),
                                       prediction(ObjectClass::kLargeObstacle, 0.85, 0, 0.2)};
  EXPECT_EQ(greedy_match(preds, gt, EvalOptions{}), (std::vector<int>{0, 1}));
  // One-to-one: a second prediction on the same object is false.
  const std::vector<GtObject> one = {gt[0]};
  const std::vector<Obstacle> two = {prediction(ObjectClass::kLargeObstacle, 0.3, 0, 0.2),
                                     prediction(ObjectClass::kLargeObstacle, 0.1, 0, 0.2)};
  EXPECT_EQ(greedy_match(two, one, EvalOptions{}), (std::vector<int>{-1, 0}));
  EXPECT_EQ(evaluate_frame(two, one, EvalOptions{}, false).all.counts.fp, 1);
}

TEST(Eval, MatchDistancesByClassAndFootprint) {
  EvalOptions o;
  const GtObject ped = gt_object(1, ObjectClass::kPedestrian, 2, 2);
  EXPECT_TRUE(can_match(prediction(ObjectClass::kPedestrian, 2.49, 2), ped, o));
  EXPECT_FALSE(can_match(prediction(ObjectClass::kPedestrian, 2.6, 2), ped, o));
  // A large predicted footprint does not widen the pedestrian radius.
  EXPECT_FALSE(can_match(prediction(ObjectClass::kLargeObstacle, 2.8, 2, 3.0), ped, o));
  const GtObject pallet = gt_object(2, ObjectClass::kLargeObstacle, 2, 2);
  EXPECT_TRUE(can_match(prediction(ObjectClass::kLargeObstacle, 2.99, 2), pallet, o));
  EXPECT_FALSE(can_match(prediction(ObjectClass::kLargeObstacle, 3.6, 2), pallet, o));
  // ... but an object whose centre lies inside the predicted footprint matches at any distance.
  EXPECT_TRUE(can_match(prediction(ObjectClass::kLargeObstacle, 3.6, 2, 3.5), pallet, o));
}

TEST(Eval, MissingFramesAreReportedNotFatal) {
  auto gt = scene(4);
  auto pred = feed_back(gt);
  pred.erase(pred.begin() + 1);
  ResultFrame extra;
  extra.frame = 99;
  pred.push_back(extra);
  const EvalReport r = evaluate(gt, pred, EvalOptions{});
  EXPECT_EQ(r.frames, 3);
  EXPECT_EQ(r.missing_in_pred, (std::vector<std::int64_t>{1}));
  EXPECT_EQ(r.missing_in_gt, (std::vector<std::int64_t>{99}));
  EXPECT_DOUBLE_EQ(r.sources.at("fused").all.counts.recall(), 1.0);
}

TEST(Eval, DetailsListHitsFalsePositivesAndMisses) {
  GtFrame g;
  g.frame = 3;
  g.objects.push_back(gt_object(7, ObjectClass::kPedestrian, 2, 1));
  g.objects.push_back(gt_object(8, ObjectClass::kLargeObstacle, 5, -1));
  ResultFrame p;
  p.frame = 3;
  p.obstacles.push_back(prediction(ObjectClass::kPedestrian, 2.1, 1));
  p.obstacles.push_back(prediction(ObjectClass::kLargeObstacle, -4, 0));
  const EvalReport r = evaluate({g}, {p}, EvalOptions{}, {}, /*details=*/true);
  ASSERT_EQ(r.details.size(), 1u);
  const nlohmann::json& d = r.details[0];
  EXPECT_EQ(d["frame"], 3);
  const nlohmann::json& all = d["sources"]["fused"]["all"];
  ASSERT_EQ(all["tp"].size(), 1u);
  EXPECT_EQ(all["tp"][0]["gt_id"], 7);
  EXPECT_NEAR(all["tp"][0]["distance_m"].get<double>(), 0.1, 1e-9);
  ASSERT_EQ(all["fp"].size(), 1u);
  EXPECT_EQ(all["fp"][0]["index"], 1);
  ASSERT_EQ(all["fn"].size(), 1u);
  EXPECT_EQ(all["fn"][0]["gt_id"], 8);
  const nlohmann::json& ped = d["sources"]["fused"]["pedestrian"];
  EXPECT_EQ(ped["tp"].size(), 1u);
  EXPECT_EQ(ped["fp"].size(), 0u);  // the large obstacle prediction does not count here
  EXPECT_EQ(ped["fn"].size(), 0u);
  EXPECT_TRUE(evaluate({g}, {p}, EvalOptions{}).details.empty());
}

TEST(Eval, FalsePositivesArePutWithTheObjectNearestThem) {
  GtObject agv = gt_object(1, ObjectClass::kAgv, 6, 0);
  agv.cuboid.size = {2, 1, 2.2};  // x in [5, 7]
  GtObject rack = gt_object(2, ObjectClass::kStructure, 0, 3);
  rack.cuboid.size = {6, 0.5, 3};  // x in [-3, 3], y in [2.75, 3.25]
  GtFrame g;
  g.objects = {agv, rack, gt_object(3, ObjectClass::kPedestrian, 3, 0)};
  ResultFrame p;
  p.hypotheses["dem"] = {
      prediction(ObjectClass::kLargeObstacle, 3.05, 0),  // the pedestrian
      prediction(ObjectClass::kLargeObstacle, 6, 0),     // the AGV
      prediction(ObjectClass::kLargeObstacle, 7.2, 0.2, 0.2),  // a second piece of it: 0.2 m off
      prediction(ObjectClass::kLargeObstacle, 2, 2.5, 0.2),    // rack smear, 0.25 m in front
      prediction(ObjectClass::kLargeObstacle, 8, -2, 0.2)};  // a phantom
  const EvalReport r = evaluate({g}, {p}, EvalOptions{}, {}, /*details=*/true);
  const std::map<std::string, std::int64_t> want = {{"agv", 1}, {"structure", 1}, {"none", 1}};
  const SourceResult& dem = r.sources.at("dem");
  EXPECT_EQ(dem.pedestrian.counts.fp, 3);
  EXPECT_EQ(dem.pedestrian.fp_near, want);
  EXPECT_EQ(dem.all.fp_near, want);
  const nlohmann::json& fp = r.details[0]["sources"]["dem"]["pedestrian"]["fp"];
  ASSERT_EQ(fp.size(), 3u);
  EXPECT_EQ(fp[0]["near"], "agv");
  EXPECT_EQ(fp[1]["near"], "structure");
  EXPECT_EQ(fp[2]["near"], "none");
  EXPECT_EQ(to_json(r)["detection"]["dem"]["pedestrian"]["fp_near"]["agv"], 1);
  const std::string text = format_report(r);
  EXPECT_NE(text.find("False positives by the GT object nearest them"), std::string::npos);
  // A smaller radius leaves the smear and the AGV piece with no object near.
  EvalOptions tight;
  tight.fp_near_m = 0.1;
  EXPECT_EQ(evaluate({g}, {p}, tight).sources.at("dem").pedestrian.fp_near,
            (std::map<std::string, std::int64_t>{{"none", 3}}));
}

TEST(Eval, RecallByDistance) {
  EvalOptions o;
  o.distance_bins_m = {0, 5, 11};
  std::vector<GtObject> gt;
  for (double x : {2.0, 8.0, 9.0}) gt.push_back(gt_object(1, ObjectClass::kPedestrian, x, 0));
  const std::vector<Obstacle> preds = {prediction(ObjectClass::kPedestrian, 2, 0),
                                       prediction(ObjectClass::kPedestrian, 8, 0)};
  const FrameSourceResult r = evaluate_frame(preds, gt, o, true);
  ASSERT_EQ(r.pedestrian.by_distance.size(), 2u);
  EXPECT_DOUBLE_EQ(r.pedestrian.by_distance[0].recall(), 1.0);
  EXPECT_DOUBLE_EQ(r.pedestrian.by_distance[1].recall(), 0.5);
}

DemCells truth_cells(const std::vector<GtObject>& gt) {
  DemCells c;
  c.x_min = -11;
  c.y_min = -4;
  c.cell_m = 0.1;
  c.states = cv::Mat(80, 220, CV_8U, cv::Scalar(std::uint8_t(DemCellState::kGround)));
  for (int iy = 0; iy < 80; ++iy)
    for (int ix = 0; ix < 220; ++ix)
      for (const GtObject& g : gt)
        if (g.cuboid.footprint_contains(c.cell_center(ix, iy)))
          c.states.at<std::uint8_t>(iy, ix) = std::uint8_t(DemCellState::kObstacle);
  return c;
}

TEST(Eval, DemCellsAgainstFootprints) {
  const std::vector<GtObject> gt = scene(1)[0].objects;
  DemCells cells = truth_cells(gt);
  DemCellCounts perfect = evaluate_dem_cells(cells, gt, EvalOptions{});
  EXPECT_DOUBLE_EQ(perfect.accuracy(), 1.0);
  EXPECT_DOUBLE_EQ(perfect.obstacle_recall(), 1.0);
  EXPECT_GT(perfect.obstacle_tp, 100);  // the wall's cells count as obstacle too
  EXPECT_EQ(perfect.unknown, 0);
  EXPECT_GT(perfect.mixed, 0);  // cells the footprints' edges cross
  EXPECT_DOUBLE_EQ(perfect.centre_accuracy(), 1.0);
  // The corner cells lie outside the ellipse and never count.
  const std::int64_t inside = perfect.observed();
  EXPECT_LT(inside, 220 * 80);
  EXPECT_GT(inside, 220 * 80 * 0.7);

  const int ix = 140, iy = 50;  // the centre of pedestrian 1 at (3, 1)
  ASSERT_EQ(cells.at(ix, iy), DemCellState::kObstacle);
  cells.states.at<std::uint8_t>(iy, ix) = std::uint8_t(DemCellState::kGround);
  cells.states.at<std::uint8_t>(40, 110) = std::uint8_t(DemCellState::kObstacle);  // free floor
  cells.states.at<std::uint8_t>(41, 110) = std::uint8_t(DemCellState::kUnknown);
  cells.states.at<std::uint8_t>(42, 110) = std::uint8_t(DemCellState::kOutside);
  const DemCellCounts c = evaluate_dem_cells(cells, gt, EvalOptions{});
  EXPECT_EQ(c.obstacle_fn, 1);
  EXPECT_EQ(c.obstacle_fp, 1);
  EXPECT_EQ(c.unknown, 1);
  EXPECT_EQ(c.observed(), inside - 2);
  EXPECT_NEAR(c.accuracy(), double(inside - 4) / double(inside - 2), 1e-12);
}

TEST(Eval, DemCellsAFootprintsEdgeMakesMixedCells) {
  // A 0.5 m square from (2.77, 0.77) to (3.27, 1.27): 4 x 4 cells lie wholly inside it, the ring
  // of 20 around them is crossed by its edges, and 5 x 5 cells have their centre inside.
  const std::vector<GtObject> gt = {gt_object(1, ObjectClass::kPedestrian, 3.02, 1.02)};
  DemCells cells = truth_cells({});
  const DemCellCounts ground = evaluate_dem_cells(cells, gt, EvalOptions{});
  EXPECT_EQ(ground.obstacle_fn, 16);
  EXPECT_EQ(ground.mixed, 20);
  EXPECT_EQ(ground.obstacle_tp + ground.obstacle_fp, 0);
  EXPECT_EQ(ground.centre_correct, ground.observed() + ground.mixed - 25);

  cells = truth_cells(gt);  // obstacle where the centre is inside
  const DemCellCounts c = evaluate_dem_cells(cells, gt, EvalOptions{});
  EXPECT_EQ(c.obstacle_tp, 16);
  EXPECT_EQ(c.obstacle_fp, 0);
  EXPECT_EQ(c.mixed, 20);
  EXPECT_DOUBLE_EQ(c.accuracy(), 1.0);
  EXPECT_DOUBLE_EQ(c.centre_accuracy(), 1.0);
  // A mixed cell is right either way: flipping one changes only the centre rule's figure.
  const int ix = 137, iy = 47;  // (2.75, 0.75): its centre lies outside, part of it inside
  ASSERT_EQ(cells.at(ix, iy), DemCellState::kGround);
  cells.states.at<std::uint8_t>(iy, ix) = std::uint8_t(DemCellState::kObstacle);
  const DemCellCounts flipped = evaluate_dem_cells(cells, gt, EvalOptions{});
  EXPECT_EQ(flipped.obstacle_fp, 0);
  EXPECT_DOUBLE_EQ(flipped.accuracy(), 1.0);
  EXPECT_EQ(flipped.centre_correct, c.centre_correct - 1);
}

fs::path temp_dir(const std::string& name) { return testing::fresh_temp_dir("eval_" + name); }

TEST(Eval, FilesEndToEnd) {
  const fs::path dir = temp_dir("files");
  const auto gt = scene(3);
  fs::create_directories(dir / "seq" / "gt");
  {
    std::ofstream out(dir / "seq" / "gt" / "objects.jsonl");
    for (const GtFrame& f : gt) out << to_json(f).dump() << "\n";
  }
  fs::create_directories(dir / "out");
  {
    ObstaclesWriter w(dir / "out" / "obstacles.jsonl");
    for (const ResultFrame& f : feed_back(gt)) w.write(f);
    DemCellsWriter d(dir / "out" / "dem");
    d.write(0, truth_cells(gt[0].objects));
    d.write(2, truth_cells(gt[2].objects));
  }
  const std::string pred = (dir / "out" / "obstacles.jsonl").string();
  const EvalReport r = evaluate_files((dir / "seq").string(), pred, EvalOptions{});
  EXPECT_EQ(r.frames, 3);
  ASSERT_TRUE(r.dem_cells.has_value());
  EXPECT_EQ(r.dem_cells->frames, 2);
  EXPECT_DOUBLE_EQ(r.dem_cells->accuracy(), 1.0);
  EXPECT_EQ(r.dem_frames_missing, (std::vector<std::int64_t>{1}));

  const nlohmann::json j = to_json(r);
  EXPECT_EQ(j["frames"], 3);
  EXPECT_EQ(j["detection"]["dem"]["pedestrian"]["recall"], 1.0);
  EXPECT_EQ(j["detection"]["fused"]["all"]["precision"], 1.0);
  EXPECT_EQ(j["detection"]["window"]["pedestrian"]["fp"], 0);
  EXPECT_EQ(j["dem_cells"]["accuracy"], 1.0);
  const std::string table = format_report(r);
  EXPECT_NE(table.find("DEM + Sliding Window"), std::string::npos) << table;
  EXPECT_NE(table.find("100.0 %"), std::string::npos) << table;

  // A corrupt line names file:line; skipping it keeps the good frames.
  std::ofstream(pred, std::ios::app) << "{\"frame\": 7, \"timest\n";
  try {
    evaluate_files((dir / "seq").string(), pred, EvalOptions{});
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("obstacles.jsonl:4"), std::string::npos) << e.what();
  }
  const EvalReport skipped = evaluate_files((dir / "seq").string(), pred, EvalOptions{}, true);
  EXPECT_EQ(skipped.frames, 3);
  ASSERT_EQ(skipped.notes.size(), 1u);
  EXPECT_NE(skipped.notes[0].find("obstacles.jsonl:4"), std::string::npos);

  EXPECT_THROW(evaluate_files((dir / "nope").string(), pred, EvalOptions{}), Error);
  EXPECT_THROW(evaluate_files((dir / "seq").string(), pred + ".x", EvalOptions{}), Error);
}

TEST(Eval, OptionsLoadAndCheck) {
  EvalOptions o;
  load_options(YAML::Load("aoi_radius_x_m: 9\ndistance_bins_m: [0, 3, 9]\n"), o, "eval.yaml");
  EXPECT_EQ(o.aoi_radius_x_m, 9);
  EXPECT_FALSE(inside_area_of_interest({9.5, 0}, o));
  EXPECT_TRUE(inside_area_of_interest({8.9, 0}, o));
  EvalOptions bad;
  EXPECT_THROW(load_options(YAML::Load("aoi_radius: 9\n"), bad, "eval.yaml"), Error);
  EXPECT_THROW(load_options(YAML::Load("distance_bins_m: [3, 1]\n"), bad, "eval.yaml"), Error);
  EXPECT_THROW(load_options(YAML::Load("fp_near_m: -1\n"), bad, "eval.yaml"), Error);
  EXPECT_THROW(load_options(YAML::Load("curve_step: 0\n"), bad, "eval.yaml"), Error);
  EXPECT_THROW(load_options(YAML::Load("pedestrian_detector_sources: [fused]\n"), bad, "eval.yaml"),
               Error);
}

}  // namespace
}  // namespace omni
