#include "omni/track/tracker.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>

namespace omni {
namespace {

constexpr std::int64_t kDt = 100'000'000;  // 0.1 s in ns

// A 0.5 m square "person" at (x, y) of the vehicle frame, with its contour.
Obstacle person(double x, double y) {
  Obstacle o;
  o.cls = ObjectClass::kLargeObstacle;
  o.cuboid.center = {x, y, 0.9};
  o.cuboid.size = {0.5, 0.5, 1.8};
  o.polygon = {{x - 0.25, y - 0.25}, {x + 0.25, y - 0.25}, {x + 0.25, y + 0.25}, {x - 0.25, y + 0.25}};
  o.polygon_visible = {1, 1, 0, 0};
  return o;
}

Rigid3 pose(double x, double y, double yaw) {
  return Rigid3::from_axis_angle(Eigen::Vector3d::UnitZ(), yaw, Eigen::Vector3d(x, y, 0));
}

TEST(Tracker, LifeCycleTentativeConfirmedCoastingDeleted) {
  TrackerOptions o;
  o.confirm_hits = 3;
  o.max_misses = 2;
  o.report_coast_frames = 1;
  Tracker t(o);
  const Rigid3 p = Rigid3::identity();
  std::vector<Obstacle> list;
  for (int k = 0; k < 3; ++k) {
    list = {person(3, 1)};
    t.update(k * kDt, &p, list);
    ASSERT_EQ(list.size(), 1u);
    EXPECT_EQ(list[0].id, 0);
    EXPECT_EQ(list[0].track_age, k + 1);
    EXPECT_EQ(list[0].track_state, k < 2 ? "tentative" : "confirmed");
  }
  // A new track has no velocity yet; a standing one's is near 0.
  EXPECT_NEAR(list[0].speed, 0, 0.05);
  // Miss 1: coasting and still reported; miss 2: coasting, not reported; miss 3: deleted.
  list.clear();
  t.update(3 * kDt, &p, list);
  ASSERT_EQ(list.size(), 1u);
  EXPECT_EQ(list[0].track_state, "coasting");
  EXPECT_EQ(list[0].motion_source, "none");
  EXPECT_EQ(list[0].id, 0);
  list.clear();
  t.update(4 * kDt, &p, list);
  EXPECT_TRUE(list.empty());
  ASSERT_EQ(t.tracks().size(), 1u);
  // Back within max_misses: the same id, confirmed again.
  list = {person(3, 1)};
  t.update(5 * kDt, &p, list);
  EXPECT_EQ(list[0].id, 0);
  EXPECT_EQ(list[0].track_state, "confirmed");
  for (int k = 6; k < 9; ++k) {
    list.clear();
    t.update(k * kDt, &p, list);
  }
  EXPECT_TRUE(t.tracks().empty());
  // A tentative track dies at its first miss (tentative_max_misses 0) and a new id follows.
  list = {person(3, 1)};
  t.update(9 * kDt, &p, list);
  EXPECT_EQ(list[0].id, 1);
  EXPECT_TRUE(std::isnan(list[0].speed));
  list.clear();
  t.update(10 * kDt, &p, list);
  EXPECT_TRUE(t.tracks().empty());
}

TEST(Tracker, GroundVelocityInVehicleAxesWhileTheEgoDrivesAndTurns) {
  // The ego drives at 1 m/s along world x while turning at 0.2 rad/s; a person walks at 1.2 m/s
  // along world +y. The tracker reports the person's ground velocity in the vehicle's axes.
  Tracker t;
  std::vector<Obstacle> list;
  for (int k = 0; k < 30; ++k) {
    const double s = k * 0.1;
    const Rigid3 ego = pose(1.0 * s, 0, 0.2 * s);
    const Eigen::Vector3d world(5.0, -2.0 + 1.2 * s, 0);
    const Eigen::Vector3d veh = ego.inverse() * world;
    list = {person(veh.x(), veh.y())};
    t.update(k * kDt, &ego, list);
  }
  ASSERT_EQ(list.size(), 1u);
  EXPECT_EQ(list[0].id, 0);
  EXPECT_EQ(list[0].track_state, "confirmed");
  EXPECT_EQ(list[0].motion_source, "icp");
  const double yaw = 0.2 * 2.9;
  const Eigen::Vector2d expected(1.2 * std::sin(yaw), 1.2 * std::cos(yaw));  // R(-yaw) (0, 1.2)
  EXPECT_NEAR(list[0].velocity.x(), expected.x(), 0.05);
  EXPECT_NEAR(list[0].velocity.y(), expected.y(), 0.05);
  EXPECT_NEAR(list[0].speed, 1.2, 0.05);
  EXPECT_NEAR(list[0].heading, std::atan2(expected.y(), expected.x()), 0.05);
  EXPECT_EQ(t.tracks()[0].trail.size(), 30u);
  EXPECT_EQ(t.tracks()[0].class_history.size(), 30u);
}

TEST(Tracker, TwoPeopleCrossingKeepTheirIds) {
  // Two people walk towards each other along y = 0 and y = 0.4 at 1.3 m/s and pass.
  Tracker t;
  const Rigid3 p = Rigid3::identity();
  std::vector<Obstacle> list;
  for (int k = 0; k < 40; ++k) {
    const double s = k * 0.1;
    list = {person(1.0 + 1.3 * s, 0.0), person(6.2 - 1.3 * s, 0.4)};
    t.update(k * kDt, &p, list);
    ASSERT_EQ(list.size(), 2u);
    EXPECT_EQ(list[0].id, 0) << k;
    EXPECT_EQ(list[1].id, 1) << k;
  }
  EXPECT_NEAR(list[0].velocity.x(), 1.3, 0.1);
  EXPECT_NEAR(list[1].velocity.x(), -1.3, 0.1);
}

TEST(Tracker, APersonOccludedForAsecondTakesBackTheSameId) {
  // A person walks along x at 1.2 m/s, is hidden for 12 frames (1.2 s) and slows to 0.6 m/s
  // meanwhile: when they reappear they are 0.72 m behind the constant-velocity prediction. The
  // track, kept through the misses (max_misses) with a gate that widens while it is missed
  // (coast_gate_growth_mps), takes them back; with neither a new track starts.
  for (const bool lost_memory : {true, false}) {
    TrackerOptions o;
    o.max_misses = lost_memory ? 20 : 5;
    o.association.coast_gate_growth_mps = lost_memory ? 1.0 : 0.0;
    o.association.max_gate_m = 1.5;
    Tracker t(o);
    const Rigid3 p = Rigid3::identity();
    std::vector<Obstacle> list;
    double x = 1.0;
    for (int k = 0; k < 40; ++k) {
      const bool hidden = k >= 15 && k < 27;
      x += (k >= 15 ? 0.06 : 0.12);
      list.clear();
      if (!hidden) list.push_back(person(x, 2.0));
      t.update(k * kDt, &p, list);
      if (k == 14) {
        ASSERT_EQ(list[0].id, 0);
      }
      if (k >= 15 && k < 27) {
        // Reported for report_coast_frames (1) miss, then kept but not reported.
        EXPECT_EQ(list.size(), k == 15 ? 1u : 0u) << k;
      }
    }
    ASSERT_EQ(list.size(), 1u);
    EXPECT_EQ(list[0].id == 0, lost_memory) << lost_memory;
    if (lost_memory) {
      EXPECT_EQ(list[0].track_state, "confirmed");
      EXPECT_NEAR(list[0].velocity.x(), 0.6, 0.25);
    }
  }
}

TEST(Tracker, PeoplePassingCloseStayConfirmedWhileTwoPiecesOfOneObjectDoNot) {
  // Two people walk towards each other along y = 0 and y = 0.3 at 1.3 m/s and pass closer than
  // duplicate_distance_m (0.5 m): their velocities differ by 2.6 m/s, so neither is taken for
  // the other's duplicate. Without the velocity condition the younger is demoted to tentative.
  for (const double max_dv : {1.0, 1e9}) {
    TrackerOptions o;
    o.duplicate_max_velocity_difference_mps = max_dv;
    Tracker t(o);
    const Rigid3 p = Rigid3::identity();
    std::vector<Obstacle> list;
    bool demoted = false;
    for (int k = 0; k < 40; ++k) {
      const double s = k * 0.1;
      // The second person appears one frame later (fewer hits: the one demoted).
      list = {person(1.0 + 1.3 * s, 0.0)};
      if (k > 0) list.push_back(person(6.2 - 1.3 * s, 0.3));
      t.update(k * kDt, &p, list);
      if (k > 5) {
        ASSERT_EQ(list.size(), 2u);
        EXPECT_EQ(list[0].id, 0);
        EXPECT_EQ(list[1].id, 1);
        EXPECT_EQ(list[0].track_state, "confirmed") << k;
        demoted = demoted || list[1].track_state != "confirmed";
      }
    }
    EXPECT_EQ(demoted, max_dv > 100) << max_dv;
  }
  // Two pieces of one object 0.3 m apart that move together: the younger is a duplicate.
  Tracker t;
  const Rigid3 p = Rigid3::identity();
  std::vector<Obstacle> list;
  for (int k = 0; k < 10; ++k) {
    const double x = 2.0 + 0.1 * k;
    list = {person(x, 0.0)};
    if (k > 0) list.push_back(person(x, 0.3));
    t.update(k * kDt, &p, list);
  }
  ASSERT_EQ(list.size(), 2u);
  EXPECT_EQ(list[0].track_state, "confirmed");
  EXPECT_EQ(list[1].track_state, "tentative");
}

TEST(Tracker, ReportedTracksAreAssociatedBeforeTentativeOnes) {
  // A person confirmed at (3, 0); a clutter blob at (3.4, 0) starts a tentative track; then one
  // detection at (3.3, 0): nearer the tentative track, but the confirmed one takes it first (the
  // cascade); with all tracks in one round the tentative track would.
  for (const bool cascade : {true, false}) {
    TrackerOptions o;
    o.cascade = cascade;
    Tracker t(o);
    const Rigid3 p = Rigid3::identity();
    std::vector<Obstacle> list;
    for (int k = 0; k < 3; ++k) {
      list = {person(3, 0)};
      t.update(k * kDt, &p, list);
    }
    list = {person(3, 0), person(3.4, 0)};
    t.update(3 * kDt, &p, list);
    ASSERT_EQ(list[1].track_state, "tentative");
    const std::int64_t clutter = list[1].id;
    list = {person(3.3, 0)};
    t.update(4 * kDt, &p, list);
    EXPECT_EQ(list[0].id, cascade ? 0 : clutter) << cascade;
  }
}

TEST(Tracker, CentroidMotionWhenTheContourIsTooSmall) {
  Tracker t;
  const Rigid3 p = Rigid3::identity();
  std::vector<Obstacle> list;
  for (int k = 0; k < 5; ++k) {
    Obstacle o = person(2 + 0.1 * k, 0);
    o.polygon.clear();
    o.polygon_visible.clear();
    list = {o};
    t.update(k * kDt, &p, list);
  }
  EXPECT_EQ(list[0].motion_source, "centroid");
  EXPECT_GT(list[0].velocity.x(), 0.5);
}

TEST(Tracker, PoseJumpResetsAndNoPoseTakesTheEgoAsStanding) {
  Tracker t;
  std::vector<Obstacle> list;
  Rigid3 ego = pose(0, 0, 0);
  for (int k = 0; k < 4; ++k) {
    list = {person(3, 0)};
    EXPECT_EQ(t.update(k * kDt, &ego, list), PoseEvent::kOk);
  }
  EXPECT_EQ(list[0].id, 0);
  ego = pose(10, 0, 0);  // a 10 m jump in 0.1 s
  list = {person(3, 0)};
  EXPECT_EQ(t.update(4 * kDt, &ego, list), PoseEvent::kPoseJump);
  EXPECT_EQ(list[0].id, 1);
  EXPECT_EQ(list[0].track_state, "tentative");
  EXPECT_EQ(t.resets(), 1);
  // Poses stop: reset once, then the ego is standing still: a fixed object keeps its id.
  list = {person(3, 0)};
  EXPECT_EQ(t.update(5 * kDt, nullptr, list), PoseEvent::kPoseLost);
  EXPECT_EQ(list[0].id, 2);
  for (int k = 6; k < 10; ++k) {
    list = {person(3, 0)};
    EXPECT_EQ(t.update(k * kDt, nullptr, list), PoseEvent::kNoPose);
    EXPECT_EQ(list[0].id, 2);
  }
  EXPECT_EQ(t.frames_without_pose(), 5);
  // Time going backwards resets too.
  list = {person(3, 0)};
  EXPECT_EQ(t.update(2 * kDt, nullptr, list), PoseEvent::kTimeGap);
  EXPECT_EQ(list[0].id, 3);
  // Garbage positions do not crash.
  Obstacle bad = person(std::nan(""), 1e300);
  list = {bad, person(3, 0)};
  t.update(3 * kDt, nullptr, list);
  EXPECT_EQ(list.size(), 2u);
}

// The part of a standing 3 x 1 m box (world x in [10, 13], y in [2, 3]) inside a detector's
// region that ends 9 m ahead of the ego at world x = ego_x: what a DEM cut by the area's edge
// sees. Empty when nothing of it is inside; clipped while the edge cuts it.
std::vector<Obstacle> box_seen_from(double ego_x) {
  const double x0 = 10.0, x1 = std::min(13.0, ego_x + 9.0);
  if (x1 <= x0 + 0.2) return {};
  Obstacle o;
  o.cls = ObjectClass::kLargeObstacle;
  const double cx = 0.5 * (x0 + x1) - ego_x;
  o.cuboid.center = {cx, 2.5, 1.0};
  o.cuboid.size = {x1 - x0, 1.0, 2.0};
  o.polygon = {{x0 - ego_x, 2.0}, {x1 - ego_x, 2.0}, {x1 - ego_x, 3.0}, {x0 - ego_x, 3.0}};
  o.polygon_visible = {1, 1, 1, 1};
  o.clipped = x1 < 13.0;
  return {o};
}

TEST(Tracker, AStandingObjectCutByTheMovingEdgeKeepsNoSpeed) {
  // The ego drives at 1.5 m/s towards the box; the region's edge sweeps over it, so its visible
  // part grows and the part's centre moves at 0.75 m/s while the box stands.
  for (const bool handled : {true, false}) {
    TrackerOptions o;
    o.clipped.enabled = handled;
    o.edge.enabled = false;  // the clipped rule alone (the edge rule: the tests below)
    Tracker t(o);
    std::int64_t id = -1;
    double clipped_speed = 0, whole_speed = 0;
    for (int k = 8; k <= 40; ++k) {
      const double ego_x = 0.15 * k;
      const Rigid3 p = pose(ego_x, 0, 0);
      std::vector<Obstacle> list = box_seen_from(ego_x);
      t.update(k * kDt, &p, list);
      if (list.empty()) continue;
      ASSERT_EQ(list.size(), 1u);
      if (id < 0) id = list[0].id;
      EXPECT_EQ(list[0].id, id) << "frame " << k;  // one track throughout
      const double speed = std::isnan(list[0].speed) ? 0.0 : list[0].speed;
      if (k >= 15 && k <= 26) clipped_speed = std::max(clipped_speed, speed);
      if (k >= 32) whole_speed = std::max(whole_speed, speed);
      if (handled && k <= 26) {
        EXPECT_EQ(list[0].motion_source, "none");
      }
    }
    if (handled) {
      EXPECT_LT(clipped_speed, 0.1);
      EXPECT_LT(whole_speed, 0.15);  // the jump of the centre when the cut ends is no motion
    } else {
      EXPECT_GT(clipped_speed, 0.4);  // without the flag the cut part's centre is taken as motion
    }
  }
}

TEST(Tracker, TheNearEdgeOfAStandingBoxCutByTheMovingEdgeGivesNoSpeed) {
  // The box above with the edge rule: its near end (world x = 10) stands while the cut sweeps
  // over its far end, so the clipped frames measure a speed of about 0 (motion "edge").
  TrackerOptions o;
  Tracker t(o);
  double speed = 0;
  int edge_frames = 0;
  for (int k = 8; k <= 40; ++k) {
    const double ego_x = 0.15 * k;
    const Rigid3 p = pose(ego_x, 0, 0);
    std::vector<Obstacle> list = box_seen_from(ego_x);
    t.update(k * kDt, &p, list);
    if (list.empty()) continue;
    edge_frames += list[0].motion_source == "edge";
    if (std::isfinite(list[0].speed)) speed = std::max(speed, list[0].speed);
  }
  EXPECT_GT(edge_frames, 10);
  EXPECT_LT(speed, 0.1);
}

// An AGV 3 m long (world y in [2, 3]) driving at -1.6 m/s along x towards the ego standing at
// the origin, its front at x = 9 - 0.16 k in frame k; the cluster seen is its front part, which
// grows from 0.4 m by 0.5 m a frame (the rest comes into view): ICP fails (the shapes differ)
// and the cluster's centre moves at about +0.9 m/s.
std::vector<Obstacle> agv_coming_into_view(int k, bool clipped) {
  const double x0 = 9.0 - 0.16 * k, x1 = x0 + std::min(3.0, 0.4 + 0.5 * k);
  Obstacle o;
  o.cls = ObjectClass::kAgv;
  o.cuboid.center = {0.5 * (x0 + x1), 2.5, 1.0};
  o.cuboid.size = {x1 - x0, 1.0, 2.0};
  o.polygon = {{x0, 2.0}, {x1, 2.0}, {x1, 3.0}, {x0, 3.0}};
  o.polygon_visible = {1, 1, 0, 0};
  o.clipped = clipped;
  return {o};
}

TEST(Tracker, AGrowingClusterOfADrivingAgvGetsItsSpeedFromTheNearEdge) {
  for (const bool edge : {true, false})
    for (const bool clipped : {false, true}) {
      TrackerOptions o;
      o.edge.enabled = edge;
      Tracker t(o);
      const Rigid3 p = Rigid3::identity();
      std::vector<Obstacle> list;
      for (int k = 0; k < 6; ++k) {
        list = agv_coming_into_view(k, clipped);
        t.update(k * kDt, &p, list);
        ASSERT_EQ(list.size(), 1u);
        EXPECT_EQ(list[0].id, 0);
      }
      if (edge) {
        EXPECT_EQ(list[0].motion_source, "edge");
        EXPECT_NEAR(list[0].velocity.x(), -1.6, 0.25) << clipped;
        EXPECT_NEAR(list[0].velocity.y(), 0.0, 0.1) << clipped;
      } else if (clipped) {
        EXPECT_TRUE(std::isnan(list[0].speed));  // the clipped rule alone measures nothing
      } else {
        EXPECT_GT(list[0].velocity.x(), -0.8);  // the centroid motion: the wrong way or far too slow
      }
    }
}

TEST(Tracker, ALooseClippedPositionStillFollowsAnObjectThatMoves) {
  // position_sigma_m > 0: a clipped detection's centre updates the position (a track is not lost
  // while the edge cuts it), but gives no motion: a box driving at 1 m/s, cut throughout.
  TrackerOptions o;
  o.clipped.position_sigma_m = 0.5;
  Tracker t(o);
  const Rigid3 p = Rigid3::identity();
  std::vector<Obstacle> list;
  for (int k = 0; k < 10; ++k) {
    list = {person(2 + 0.1 * k, 1)};
    list[0].clipped = true;
    t.update(k * kDt, &p, list);
    EXPECT_EQ(list[0].id, 0);
    EXPECT_EQ(list[0].motion_source, "none");
  }
  ASSERT_EQ(t.tracks().size(), 1u);
  EXPECT_FALSE(t.tracks()[0].has_velocity);
  EXPECT_GT(t.tracks()[0].filter.position().x(), 2.3);  // followed, loosely
}

TEST(Tracker, AClippedPedestrianStillGivesMotionUnlessPedestriansAreIncluded) {
  // A person walking at 1 m/s along x, flagged clipped throughout (walking along the area's edge).
  for (const bool include : {false, true}) {
    TrackerOptions o;
    o.clipped.pedestrians = include;
    Tracker t(o);
    const Rigid3 p = Rigid3::identity();
    std::vector<Obstacle> list;
    for (int k = 0; k < 10; ++k) {
      list = {person(2 + 0.1 * k, 1)};
      list[0].cls = ObjectClass::kPedestrian;
      list[0].clipped = true;
      t.update(k * kDt, &p, list);
    }
    if (include) {
      EXPECT_TRUE(std::isnan(list[0].speed));
    } else {
      EXPECT_NEAR(list[0].speed, 1.0, 0.2);
    }
  }
}

TEST(Tracker, OptionsAreChecked) {
  TrackerOptions o;
  o.report_coast_frames = o.max_misses + 1;
  EXPECT_THROW(Tracker{o}, Error);
  o = {};
  o.icp.min_points = 2;
  EXPECT_THROW(Tracker{o}, Error);
  o = {};
  o.clipped.position_sigma_m = -0.1;
  EXPECT_THROW(Tracker{o}, Error);
  o = {};
  o.edge.velocity_sigma_mps = 0;
  EXPECT_THROW(Tracker{o}, Error);
}

}  // namespace
}  // namespace omni

namespace omni {
namespace {

TEST(Tracker, PredictedFootprintsOfReportedTracksInTheNewVehicleFrame) {
  TrackerOptions o;
  o.confirm_hits = 2;
  Tracker t(o);
  std::vector<TrackFootprint> f;
  t.predicted_footprints(0, nullptr, f);
  EXPECT_TRUE(f.empty());  // nothing tracked yet
  const Rigid3 p0 = pose(0, 0, 0);
  std::vector<Obstacle> list;
  for (int k = 0; k < 2; ++k) {
    list = {person(3, 1), person(-2, 0)};
    list[1].cuboid.size.x() = 2.0;
    list[1].cls = ObjectClass::kAgv;
    t.update(k * kDt, &p0, list);
  }
  // The ego drives 1 m forward and turns 90 deg left: a standing object at (3, 1) is now at
  // (1, -2) of the vehicle frame, its yaw -90 deg.
  const Rigid3 p1 = pose(1, 0, std::numbers::pi / 2);
  t.predicted_footprints(2 * kDt, &p1, f);
  ASSERT_EQ(f.size(), 2u);
  EXPECT_NEAR(f[0].cuboid.center.x(), 1.0, 0.05);
  EXPECT_NEAR(f[0].cuboid.center.y(), -2.0, 0.05);
  EXPECT_NEAR(std::abs(f[0].cuboid.yaw), std::numbers::pi / 2, 1e-6);
  EXPECT_EQ(f[1].cls, ObjectClass::kAgv);
  EXPECT_DOUBLE_EQ(f[1].cuboid.size.x(), 2.0);
  // A frame without a pose would reset the tracks: no prediction.
  t.predicted_footprints(2 * kDt, nullptr, f);
  EXPECT_TRUE(f.empty());
}

}  // namespace
}  // namespace omni

namespace omni {
namespace {

// One detection covering both people of a pair walking side by side at y = 0 and y = 0.7 (their
// DEM clusters merged): a box from y = -0.25 to 0.95.
Obstacle merged_pair(double x) {
  Obstacle o = person(x, 0.35);
  o.cuboid.size = {0.5, 1.2, 1.8};
  o.polygon = {{x - 0.25, -0.25}, {x + 0.25, -0.25}, {x + 0.25, 0.95}, {x - 0.25, 0.95}};
  return o;
}

// Two people walk side by side along +x at 1.2 m/s, 0.7 m apart; their clusters merge into one
// detection in frames 10 .. 10 + merge_frames - 1. Returns the output lists of all frames.
std::vector<std::vector<Obstacle>> walk_side_by_side(const TrackerOptions& o, int merge_frames) {
  Tracker t(o);
  const Rigid3 p = Rigid3::identity();
  std::vector<std::vector<Obstacle>> out;
  for (int k = 0; k < 10 + merge_frames + 8; ++k) {
    const double x = 2 + 0.12 * k;
    std::vector<Obstacle> list;
    if (k >= 10 && k < 10 + merge_frames)
      list = {merged_pair(x)};
    else
      list = {person(x, 0), person(x, 0.7)};
    t.update(k * kDt, &p, list);
    out.push_back(list);
  }
  return out;
}

TEST(Tracker, TwoTracksAreHeldThroughAShortMergeOfTheirClusters) {
  TrackerOptions o;
  o.merge_hold_frames = 3;
  o.split.enabled = false;  // the hold alone (the default; the split is tested below)
  // The merged cluster is 1.2 m wide and not of class pedestrian, so the edge rule would measure
  // its near edge rather than its centre (no sideways drag without the hold either): the hold
  // alone is tested here.
  o.edge.enabled = false;
  const auto frames = walk_side_by_side(o, 3);
  ASSERT_EQ(frames[9].size(), 2u);
  const std::int64_t low = frames[9][0].id, high = frames[9][1].id;
  ASSERT_NE(low, high);
  // During the merge both are reported: the detection under one id, the other at its prediction,
  // each still moving along x at its own velocity.
  for (int k = 10; k < 13; ++k) {
    ASSERT_EQ(frames[k].size(), 2u) << k;
    EXPECT_EQ(frames[k][1].track_state, "coasting");
    EXPECT_NE(frames[k][0].id, frames[k][1].id);
    for (const Obstacle& ob : frames[k]) {
      EXPECT_TRUE(ob.id == low || ob.id == high);
      EXPECT_NEAR(ob.velocity.x(), 1.2, 0.15) << k;
      EXPECT_NEAR(ob.velocity.y(), 0, 0.1) << k;
    }
  }
  // After the split each person has their own id back, with a velocity along x.
  for (std::size_t k = 13; k < frames.size(); ++k) {
    ASSERT_EQ(frames[k].size(), 2u) << k;
    EXPECT_EQ(frames[k][0].id, low) << k;
    EXPECT_EQ(frames[k][1].id, high) << k;
    for (const Obstacle& ob : frames[k]) {
      EXPECT_EQ(ob.track_state, "confirmed");
      EXPECT_NEAR(ob.velocity.y(), 0, 0.15) << k;
    }
  }
  // Without the hold the merged centre drags the track that takes it sideways.
  const auto worst_sideways = [](const std::vector<std::vector<Obstacle>>& f) {
    double worst = 0;
    for (std::size_t k = 10; k < f.size(); ++k)
      for (const Obstacle& ob : f[k]) worst = std::max(worst, std::abs(ob.velocity.y()));
    return worst;
  };
  o.merge_hold_frames = 0;
  const double held = worst_sideways(frames), plain = worst_sideways(walk_side_by_side(o, 3));
  EXPECT_LT(held, 0.1);
  EXPECT_GT(plain, 0.2);
}

TEST(Tracker, AMergeLongerThanTheHoldEndsIt) {
  TrackerOptions o;
  o.merge_hold_frames = 3;
  o.split.enabled = false;
  // The merged cluster is 1.2 m wide and not of class pedestrian: the edge rule would move the
  // track that takes it to its centre, 0.35 m from the other track, which then is its duplicate
  // and is no longer reported as coasting. The hold alone is tested here.
  o.edge.enabled = false;
  o.report_coast_frames = 1;
  const auto frames = walk_side_by_side(o, 8);
  for (int k = 10; k < 13; ++k) EXPECT_EQ(frames[k].size(), 2u) << k;
  // Frame 13: one track takes the detection, the other misses it and is reported once more
  // (report_coast_frames); then the detection alone.
  ASSERT_EQ(frames[13].size(), 2u);
  EXPECT_EQ(frames[13][0].track_state, "confirmed");
  EXPECT_EQ(frames[13][1].track_state, "coasting");
  for (int k = 14; k < 18; ++k) EXPECT_EQ(frames[k].size(), 1u) << k;
}

TEST(Tracker, AMergedClusterIsSplitAmongItsTracks) {
  // The same two people, merged for 8 frames (longer than the hold): with the split each track
  // is measured on its own half of the cluster, so both are reported as detections (split
  // pieces) at their own positions, keep their ids and walk along x.
  TrackerOptions o;
  o.edge.enabled = false;
  o.split.enabled = true;
  // The test's people are of class large obstacle (no classifier): by default a split takes at
  // most one track not voted pedestrian, so theirs is held, not split.
  const auto two_others = walk_side_by_side(o, 8);
  for (int k = 10; k < 13; ++k) {
    ASSERT_EQ(two_others[k].size(), 2u) << k;
    EXPECT_FALSE(two_others[k][0].split) << k;
    EXPECT_EQ(two_others[k][1].track_state, "coasting") << k;
  }
  o.split.max_other_tracks = 2;
  const auto frames = walk_side_by_side(o, 8);
  ASSERT_EQ(frames[9].size(), 2u);
  const std::int64_t low = frames[9][0].id, high = frames[9][1].id;
  for (std::size_t k = 10; k < frames.size(); ++k) {
    ASSERT_EQ(frames[k].size(), 2u) << k;
    const double x = 2 + 0.12 * double(k);
    for (const Obstacle& ob : frames[k]) {
      // The person at y = 0 keeps id `low` (the pieces come in either order).
      const bool first = ob.cuboid.center.y() < 0.35;
      EXPECT_EQ(ob.id, first ? low : high) << k;
      EXPECT_EQ(ob.track_state, "confirmed") << k;
      EXPECT_EQ(ob.split, k < 18) << k;
      EXPECT_NEAR(ob.cuboid.center.x(), x, 1e-9) << k;
      // On pieces each person takes half the 0.2 m gap between them: 0.05 m off their centre.
      const double y = ob.split ? (first ? 0.05 : 0.65) : (first ? 0.0 : 0.7);
      EXPECT_NEAR(ob.cuboid.center.y(), y, 1e-9) << k;
      EXPECT_NEAR(ob.velocity.x(), 1.2, 0.15) << k;
      EXPECT_NEAR(ob.velocity.y(), 0, 0.1) << k;
    }
  }

  // With split.max_frames 3 the split ends after three frames, then the hold's three.
  o.split.max_frames = 3;
  const auto limited = walk_side_by_side(o, 8);
  for (int k = 10; k < 13; ++k) {
    ASSERT_EQ(limited[k].size(), 2u) << k;
    EXPECT_TRUE(limited[k][0].split && limited[k][1].split) << k;
  }
  for (int k = 13; k < 16; ++k) {
    ASSERT_EQ(limited[k].size(), 2u) << k;
    EXPECT_FALSE(limited[k][0].split) << k;
    EXPECT_EQ(limited[k][1].track_state, "coasting") << k;
  }
  // From frame 16 the track that took the cluster is updated by it whole, as without the split
  // and the hold: its centre drags it to the other's, which misses and is its duplicate.
  for (int k = 16; k < 18; ++k) {
    ASSERT_EQ(limited[k].size(), 1u) << k;
    EXPECT_FALSE(limited[k][0].split) << k;
    EXPECT_EQ(limited[k][0].track_state, "confirmed") << k;
  }
}

TEST(Tracker, ASplitPieceKeepsTheTracksVoteAndTheWholeDetectionsFrameClass) {
  // Two people (class pedestrian) side by side for 10 frames, then their merged cluster,
  // classified large obstacle: each piece reports its track's vote (pedestrian) and, as its
  // single-frame class, the whole detection's (large obstacle), which stays out of the history.
  TrackerOptions o;
  o.edge.enabled = false;
  o.split.enabled = true;
  Tracker t(o);
  const Rigid3 p = Rigid3::identity();
  std::vector<Obstacle> list;
  for (int k = 0; k < 11; ++k) {
    const double x = 2 + 0.12 * k;
    list = k < 10 ? std::vector<Obstacle>{person(x, 0), person(x, 0.7)}
                  : std::vector<Obstacle>{merged_pair(x)};
    for (Obstacle& ob : list)
      ob.cls = k < 10 ? ObjectClass::kPedestrian : ObjectClass::kLargeObstacle;
    t.update(k * kDt, &p, list);
    apply_class_vote(t, o.vote, list);
  }
  ASSERT_EQ(list.size(), 2u);
  for (const Obstacle& ob : list) {
    EXPECT_TRUE(ob.split);
    EXPECT_EQ(ob.cls, ObjectClass::kPedestrian);
    EXPECT_EQ(ob.frame_class, ObjectClass::kLargeObstacle);
    ASSERT_FALSE(ob.class_history.empty());
    EXPECT_EQ(ob.class_history.back(), ObjectClass::kPedestrian);
  }
}

TEST(Tracker, TwoTracksOnPiecesAreDuplicatesOnlyWhenVeryClose) {
  // Two people 0.6 m apart walk side by side; for 8 frames their clusters merge into one whose
  // outer sides stereo lost (y in [-0.1, 0.7]): cut half-way, at 0.3, the pieces' centres lie
  // 0.4 m apart, inside the plain duplicate distance (0.5 m), and with it the younger track
  // would be demoted to tentative. On pieces the duplicate distance is 0.3 m: both stay
  // confirmed.
  const auto confirmed_pairs = [](double piece_duplicate_m) {
    TrackerOptions o;
    o.edge.enabled = false;
    o.split.enabled = true;
    o.split.max_other_tracks = 2;
    o.split.duplicate_distance_m = piece_duplicate_m;
    Tracker t(o);
    const Rigid3 p = Rigid3::identity();
    int pairs = 0;
    for (int k = 0; k < 18; ++k) {
      const double x = 2 + 0.12 * k;
      std::vector<Obstacle> list;
      if (k >= 10) {
        Obstacle m = person(x, 0.3);
        m.cuboid.size = {0.5, 0.8, 1.8};
        m.polygon = {{x - 0.25, -0.1}, {x + 0.25, -0.1}, {x + 0.25, 0.7}, {x - 0.25, 0.7}};
        list = {m};
      } else {
        list = {person(x, 0), person(x, 0.6)};
      }
      t.update(k * kDt, &p, list);
      if (k >= 10 && list.size() == 2 && list[0].track_state == "confirmed" &&
          list[1].track_state == "confirmed")
        ++pairs;
    }
    return pairs;
  };
  EXPECT_EQ(confirmed_pairs(0.3), 8);
  EXPECT_LT(confirmed_pairs(0.5), 8);
}

TEST(Tracker, ACoastingNeighbourAndAScrapDoNotSwapTwoPeopleWalkingSideBySide) {
  // People A (y = 0) and B (y = 0.6) walk along +x at 1.2 m/s beside a cart (y = -0.6) that is
  // missed from frame 10 on; from frame 12 a scrap shows 0.6 m beyond B. Within the 0.7 m gates
  // the cart's track could take A's detection, A's track B's and B's track the scrap: three pairs
  // against two. The people keep their ids.
  TrackerOptions o;
  o.association.gate_m = 0.7;
  o.association.max_gate_m = 1.5;
  const Rigid3 p = Rigid3::identity();
  const auto run = [&](const TrackerOptions& opt) {
    Tracker t(opt);
    std::vector<std::vector<Obstacle>> out;
    for (int k = 0; k < 18; ++k) {
      const double x = 2 + 0.12 * k;
      std::vector<Obstacle> list = {person(x, 0), person(x, 0.6)};
      if (k < 10) list.push_back(person(x, -0.6));
      if (k >= 12) list.push_back(person(x, 1.2));
      t.update(k * kDt, &p, list);
      out.push_back(list);
    }
    return out;
  };
  const auto swapped = [](const std::vector<std::vector<Obstacle>>& f) {
    const std::int64_t a = f[9][0].id, b = f[9][1].id;
    bool any = false;
    for (std::size_t k = 10; k < f.size(); ++k) any = any || f[k][0].id != a || f[k][1].id != b;
    return any;
  };
  EXPECT_FALSE(swapped(run(o)));
  o.association.max_pairs = true;
  EXPECT_TRUE(swapped(run(o)));
}

TEST(Tracker, APersonWhoTurnsRoundKeepsTheirTrack) {
  // A person walks along +x at 1.5 m/s for 3 s and turns round within one frame (as the
  // simulator's people do); their contour is too small for ICP (centroid motion, weighted low).
  // The constant-velocity prediction overshoots by 0.3 m a frame after the turn and leaves the
  // person outside its gate; the gate around the track's last detected centre keeps them.
  const Rigid3 p = Rigid3::identity();
  const auto ids_after_turn = [&](const TrackerOptions& o) {
    Tracker t(o);
    std::vector<std::int64_t> ids;
    double x = 0;
    for (int k = 0; k < 45; ++k) {
      x += k <= 30 ? 0.15 : -0.15;
      Obstacle ob = person(x, 0);
      ob.polygon.clear();
      ob.polygon_visible.clear();
      std::vector<Obstacle> list = {ob};
      t.update(k * kDt, &p, list);
      if (k >= 28) ids.push_back(list[0].id);
    }
    return ids;
  };
  TrackerOptions o;
  o.association.last_centre_gate = true;
  const auto kept = ids_after_turn(o);
  EXPECT_EQ(std::count(kept.begin(), kept.end(), kept.front()), std::ptrdiff_t(kept.size()));
  o.association.last_centre_gate = false;
  const auto lost = ids_after_turn(o);
  EXPECT_LT(std::count(lost.begin(), lost.end(), lost.front()), std::ptrdiff_t(lost.size()));
}

}  // namespace
}  // namespace omni
