#include "omni/eval/tracking.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace omni {
namespace {

GtObject gt(std::int64_t id, double x, double y, ObjectClass cls = ObjectClass::kPedestrian,
            double visible = 1.0) {
  GtObject g;
  g.id = id;
  g.cls = cls;
  g.cuboid.center = {x, y, 0.9};
  g.cuboid.size = cls == ObjectClass::kPedestrian ? Eigen::Vector3d(0.5, 0.5, 1.8) : Eigen::Vector3d(2, 1, 1.5);
  g.visible_left = g.visible_right = visible;
  return g;
}

Obstacle pred(std::int64_t id, double x, double y, const std::string& state = "confirmed") {
  Obstacle o;
  o.id = id;
  o.cls = ObjectClass::kPedestrian;
  o.cuboid.center = {x, y, 0.9};
  o.cuboid.size = {0.5, 0.5, 1.8};
  o.track_state = state;
  return o;
}

struct Sequence {
  std::vector<GtFrame> gt;
  std::vector<ResultFrame> pred;
  void frame(std::vector<GtObject> g, std::vector<Obstacle> p) {
    const std::int64_t i = std::int64_t(gt.size());
    gt.push_back({i, i * 100'000'000, {}, std::move(g)});
    ResultFrame r;
    r.frame = i;
    r.timestamp_ns = i * 100'000'000;
    r.obstacles = std::move(p);
    pred.push_back(std::move(r));
  }
  TrackingSourceResult run(const TrackingEvalOptions& t = {}) const {
    return evaluate_tracking(gt, pred, EvalOptions{}, t).sources.at("fused");
  }
};

TEST(Tracking, PerfectTracksScoreOne) {
  Sequence s;
  for (int k = 0; k < 5; ++k) s.frame({gt(1, 2, 0), gt(2, 4, 1)}, {pred(10, 2, 0), pred(11, 4, 1)});
  const MotCounts c = s.run().pedestrian.counts;
  EXPECT_EQ(c.gt, 10);
  EXPECT_DOUBLE_EQ(c.mota(), 1.0);
  EXPECT_DOUBLE_EQ(c.idf1(), 1.0);
  EXPECT_DOUBLE_EQ(c.motp_m(), 0.0);
  EXPECT_EQ(c.id_switches, 0);
  EXPECT_EQ(c.mostly_tracked, 2);
}

TEST(Tracking, HandWorkedMotaIdf1AndSwitches) {
  // Two GT pedestrians, A (id 1) at (2, 0) and B (id 2) at (2, 2), six frames; predictions 0.1 m
  // off in x:
  //   f0, f1: 10 on A, 11 on B
  //   f2:     10 on A, B missed                      -> FN 1
  //   f3:     12 on A (A's id changes 10 -> 12), 11 on B (back) -> IDSW 1, B fragmented once
  //   f4:     12 on A, 11 on B, 13 far from anyone   -> FP 1
  //   f5:     12 on A, 11 on B
  // GT detections 12: MOTA = 1 - (FN 1 + FP 1 + IDSW 1) / 12 = 0.75; MOTP = 0.1 m.
  // IDF1: overlaps (A,10) = 3, (A,12) = 3, (B,11) = 5 frames; the best one-to-one assignment
  // takes B-11 and one of A's (3): IDTP = 8. Predicted detections 3 + 5 + 3 + 1 = 12, so
  // IDFP = 12 - 8 = 4, IDFN = 12 - 8 = 4: IDF1 = 16 / (16 + 4 + 4) = 2/3, IDP = IDR = 8/12.
  // A tracked 6/6, B 5/6 (>= 0.8): both mostly tracked.
  Sequence s;
  const double d = 0.1;
  s.frame({gt(1, 2, 0), gt(2, 2, 2)}, {pred(10, 2 + d, 0), pred(11, 2 + d, 2)});
  s.frame({gt(1, 2, 0), gt(2, 2, 2)}, {pred(10, 2 + d, 0), pred(11, 2 + d, 2)});
  s.frame({gt(1, 2, 0), gt(2, 2, 2)}, {pred(10, 2 + d, 0)});
  s.frame({gt(1, 2, 0), gt(2, 2, 2)}, {pred(12, 2 + d, 0), pred(11, 2 + d, 2)});
  s.frame({gt(1, 2, 0), gt(2, 2, 2)}, {pred(12, 2 + d, 0), pred(11, 2 + d, 2), pred(13, 6, -2)});
  s.frame({gt(1, 2, 0), gt(2, 2, 2)}, {pred(12, 2 + d, 0), pred(11, 2 + d, 2)});
  const TrackingSourceResult r = s.run();
  for (const MotRow* row : {&r.pedestrian, &r.all}) {
    const MotCounts& c = row->counts;
    EXPECT_EQ(c.gt, 12);
    EXPECT_EQ(c.tp, 11);
    EXPECT_EQ(c.fn, 1);
    EXPECT_EQ(c.fp, 1);
    EXPECT_EQ(c.id_switches, 1);
    ASSERT_EQ(row->id_switches.size(), 1u);  // A in f3: 10 (last in f2) -> 12
    EXPECT_EQ(row->id_switches[0].frame, 3);
    EXPECT_EQ(row->id_switches[0].last_frame, 2);
    EXPECT_EQ(row->id_switches[0].gt_id, 1);
    EXPECT_EQ(row->id_switches[0].from, 10);
    EXPECT_EQ(row->id_switches[0].to, 12);
    EXPECT_EQ(c.fragmentations, 1);
    EXPECT_NEAR(c.mota(), 0.75, 1e-12);
    EXPECT_NEAR(c.motp_m(), 0.1, 1e-12);
    EXPECT_EQ(c.idtp, 8);
    EXPECT_EQ(c.idfp, 4);
    EXPECT_EQ(c.idfn, 4);
    EXPECT_NEAR(c.idf1(), 2.0 / 3.0, 1e-12);
    EXPECT_NEAR(c.idp(), 8.0 / 12.0, 1e-12);
    EXPECT_NEAR(c.idr(), 8.0 / 12.0, 1e-12);
    EXPECT_EQ(c.gt_tracks, 2);
    EXPECT_EQ(c.mostly_tracked, 2);
  }
}

TEST(Tracking, LastFramesCorrespondenceIsKeptWhileItStillMatches) {
  // CLEAR-MOT: GT 1 is matched to 20 (0.2 m off) in frame 0; in frame 1 a closer 21 (0.1 m)
  // appears. The kept pair 20 wins, no switch; 21 is a false positive.
  // GT 2 detections, TP 2, FP 1: MOTA = 1 - 1/2 = 0.5; IDF1: (1,20) = 2 frames, IDTP 2,
  // predicted detections 3 -> IDFP 1, IDFN 0: IDF1 = 4 / 5.
  Sequence s;
  s.frame({gt(1, 3, 0)}, {pred(20, 3.2, 0)});
  s.frame({gt(1, 3, 0)}, {pred(20, 3.2, 0), pred(21, 3.1, 0)});
  const MotCounts c = s.run().pedestrian.counts;
  EXPECT_EQ(c.id_switches, 0);
  EXPECT_EQ(c.fp, 1);
  EXPECT_NEAR(c.mota(), 0.5, 1e-12);
  EXPECT_NEAR(c.idf1(), 0.8, 1e-12);
}

TEST(Tracking, IgnoredAndUncountedFollowTheDetectionRule) {
  // Frame 0: a prediction on a hidden pedestrian (10 % visible) and one on an AGV; a tentative
  // prediction on a visible pedestrian. The predictions carry no pedestrian class (a list
  // without classes): the pedestrian row is class-agnostic, the AGV hit is ignored there and a
  // true positive in the all row; the hidden one is ignored in both; the tentative track does not
  // count (track_states), so the visible pedestrian is missed.
  Sequence s;
  Obstacle on_hidden = pred(1, 2, 0), on_agv = pred(2, 5, -1), tentative = pred(3, 2, 2, "tentative");
  for (Obstacle* o : {&on_hidden, &on_agv, &tentative}) o->cls = ObjectClass::kLargeObstacle;
  s.frame({gt(7, 2, 0, ObjectClass::kPedestrian, 0.1), gt(8, 5, -1, ObjectClass::kAgv), gt(9, 2, 2)},
          {on_hidden, on_agv, tentative});
  const TrackingSourceResult r = s.run();
  EXPECT_FALSE(r.class_aware);
  EXPECT_EQ(r.pedestrian.counts.gt, 1);
  EXPECT_EQ(r.pedestrian.counts.fn, 1);
  EXPECT_EQ(r.pedestrian.counts.fp, 0);
  EXPECT_EQ(r.pedestrian.counts.ignored, 2);
  EXPECT_EQ(r.pedestrian.counts.mota(), 0.0);
  EXPECT_EQ(r.all.counts.gt, 2);
  EXPECT_EQ(r.all.counts.tp, 1);
  EXPECT_EQ(r.all.counts.ignored, 1);
  // With tentative tracks counted, the pedestrian is found.
  TrackingEvalOptions t;
  t.track_states = {"tentative", "confirmed", "coasting"};
  EXPECT_EQ(s.run(t).pedestrian.counts.tp, 1);
}

TEST(Tracking, VelocityAndHeadingErrorOfWalkingPedestriansAndMovingAgvs) {
  // A pedestrian walking at 1.2 m/s along x, estimated (1.0, 0.1): error sqrt(0.2^2 + 0.1^2),
  // heading off by atan(0.1) = 5.71 deg. An AGV at 2 m/s estimated exactly. A standing person is
  // not measured; a prediction without an estimate (NaN) is counted apart.
  Sequence s;
  GtObject walker = gt(1, 2, 0), agv = gt(2, 6, -2, ObjectClass::kAgv), stander = gt(3, 3, 2);
  walker.velocity = {1.2, 0};
  agv.velocity = {0, 2};
  Obstacle pw = pred(10, 2, 0), pa = pred(11, 6, -2), ps = pred(12, 3, 2);
  pw.velocity = {1.0, 0.1};
  pa.velocity = {0, 2};
  pa.cls = ObjectClass::kAgv;
  s.frame({walker, agv, stander}, {pw, pa, ps});
  Obstacle fresh = pw;
  fresh.velocity.setConstant(std::nan(""));
  s.frame({walker}, {fresh});
  const TrackingSourceResult r = s.run();
  const VelocityErrors& v = r.pedestrian.velocity.at("pedestrian");
  ASSERT_EQ(v.speed_error_mps.size(), 1u);
  EXPECT_EQ(v.without_estimate, 1);
  EXPECT_NEAR(v.rmse_mps(), std::sqrt(0.05), 1e-12);
  EXPECT_NEAR(v.heading_p95_deg(), std::atan(0.1) * 180 / M_PI, 1e-9);
  EXPECT_FALSE(r.pedestrian.velocity.count("agv"));
  EXPECT_NEAR(r.all.velocity.at("agv").rmse_mps(), 0, 1e-12);
  // The JSON report and the text carry them.
  const nlohmann::json j = to_json(evaluate_tracking(s.gt, s.pred, EvalOptions{}));
  EXPECT_NEAR(j["sources"]["fused"]["pedestrian"]["velocity"]["pedestrian"]["rmse_mps"].get<double>(),
              std::sqrt(0.05), 1e-12);
  EXPECT_NE(format_tracking(evaluate_tracking(s.gt, s.pred, EvalOptions{})).find("MOTA"), std::string::npos);
}

TEST(Tracking, SpeedOfStandingObjectsPerGtClassAndOnStructure) {
  // Frame 0: a standing box tracked at 0.3 m/s, a standing person at 0.4 m/s, a walking person
  // (not static), and a rack piece tracked at 1.0 m/s on a rack's footprint (structure, matched
  // to nothing). Frame 1: the box again at 0.1 m/s, the rack piece without an estimate.
  Sequence s;
  GtObject box = gt(1, 4, 2, ObjectClass::kLargeObstacle), stander = gt(2, 2, -1),
           walker = gt(3, -3, 0), rack = gt(4, 0, 3.5, ObjectClass::kStructure);
  walker.velocity = {1.2, 0};
  box.velocity = {0.05, 0};  // slower than 0.1 m/s: standing
  rack.cuboid.size = {20, 1.1, 4};
  rack.visible_left = rack.visible_right = 0.5;
  Obstacle pb = pred(10, 4, 2), ps = pred(11, 2, -1), pw = pred(12, -3, 0), pr = pred(13, 6, 3.5);
  pb.cls = pr.cls = ObjectClass::kLargeObstacle;
  pb.velocity = {0.3, 0};
  ps.velocity = {0, -0.4};
  pw.velocity = {1.2, 0};
  pr.velocity = {1.0, 0};
  s.frame({box, stander, walker, rack}, {pb, ps, pw, pr});
  pb.velocity = {0, 0.1};
  pr.velocity.setConstant(std::nan(""));
  s.frame({box, rack}, {pb, pr});
  const TrackingSourceResult r = s.run();
  const auto& st = r.all.static_speed;
  ASSERT_EQ(st.size(), 3u);  // large_obstacle, pedestrian, structure; the walker is not static
  EXPECT_NEAR(st.at("large_obstacle").rms_mps(), std::sqrt((0.09 + 0.01) / 2), 1e-12);
  EXPECT_NEAR(st.at("large_obstacle").p95_mps(), 0.3, 1e-12);
  EXPECT_NEAR(st.at("pedestrian").rms_mps(), 0.4, 1e-12);
  ASSERT_EQ(st.at("structure").speed_mps.size(), 1u);
  EXPECT_NEAR(st.at("structure").rms_mps(), 1.0, 1e-12);
  EXPECT_EQ(st.at("structure").without_estimate, 1);
  EXPECT_TRUE(r.pedestrian.static_speed.empty());  // the all row only
  // A lower threshold leaves the box (0.05 m/s) out.
  TrackingEvalOptions strict;
  strict.static_max_speed_mps = 0.01;
  EXPECT_FALSE(s.run(strict).all.static_speed.count("large_obstacle"));
  const TrackingReport report = evaluate_tracking(s.gt, s.pred, EvalOptions{});
  const nlohmann::json j = to_json(report);
  EXPECT_NEAR(j["sources"]["fused"]["all"]["static_speed"]["structure"]["rms_mps"].get<double>(), 1.0,
              1e-12);
  EXPECT_EQ(j["static_max_speed_mps"], 0.1);
  EXPECT_NE(format_tracking(report).find("Speed of standing objects"), std::string::npos);
}

// The window detector's source is scored as the detector alone, as in Table II: a hypothesis the
// classifier called large_obstacle still counts as the detector's pedestrian.
TEST(Tracking, WindowHypothesesArePedestrianClaims) {
  Sequence s;
  for (int k = 0; k < 3; ++k) {
    s.frame({gt(1, 2, 0), gt(2, 6, 1, ObjectClass::kLargeObstacle)}, {});
    Obstacle on_person = pred(k, 2, 0, ""), on_box = pred(k + 10, 6, 1, "");
    on_person.cls = ObjectClass::kLargeObstacle;  // relabelled by a classifier
    s.pred.back().hypotheses["window"] = {on_person, on_box};
  }
  const MotCounts c =
      evaluate_tracking(s.gt, s.pred, EvalOptions{}, {}).sources.at("window").pedestrian.counts;
  EXPECT_EQ(c.tp, 3);
  EXPECT_EQ(c.fp, 3);  // the one on the box, a pedestrian claim
  EXPECT_EQ(c.fn, 0);
  EvalOptions classes;
  classes.pedestrian_detector_sources = {};
  const MotCounts k =
      evaluate_tracking(s.gt, s.pred, classes, {}).sources.at("window").pedestrian.counts;
  EXPECT_EQ(k.tp, 0);
  EXPECT_EQ(k.fp, 3);
  EXPECT_EQ(k.fn, 3);
}

TEST(Tracking, EmptyPredictionsAndEmptyScenes) {
  Sequence s;
  s.frame({gt(1, 2, 0)}, {});
  EXPECT_EQ(s.run().pedestrian.counts.mota(), 0.0);
  EXPECT_TRUE(std::isnan(s.run().pedestrian.counts.idf1()) || s.run().pedestrian.counts.idf1() == 0);
  Sequence e;
  e.frame({}, {});
  EXPECT_TRUE(std::isnan(e.run().pedestrian.counts.mota()));
}

}  // namespace
}  // namespace omni
