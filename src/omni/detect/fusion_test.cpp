#include "omni/detect/fusion.hpp"

#include <gtest/gtest.h>

#include <limits>

namespace omni {
namespace {

// An axis-aligned box obstacle: centre (x, y), size (l, w, h), with its footprint as contour.
Obstacle box(double x, double y, double l, double w, double h, ObjectClass cls,
             const char* source = "dem") {
  Obstacle o;
  o.cls = cls;
  o.source = source;
  o.cuboid.center = {x, y, h / 2};
  o.cuboid.size = {l, w, h};
  for (const Eigen::Vector2d& p : o.cuboid.footprint()) o.polygon.push_back(p);
  o.polygon_visible.assign(4, 1);
  return o;
}

Obstacle scored(Obstacle o, double ped, double agv) {
  o.scores = {{"pedestrian", ped}, {"agv", agv}};
  return o;
}

constexpr ObjectClass kPed = ObjectClass::kPedestrian;
constexpr ObjectClass kAgv = ObjectClass::kAgv;
constexpr ObjectClass kLarge = ObjectClass::kLargeObstacle;
constexpr ObjectClass kSmall = ObjectClass::kSmallObstacle;

TEST(Fusion, ClassProbabilityIsTheOwnClassScore) {
  EXPECT_DOUBLE_EQ(class_probability(scored(box(0, 0, 1, 1, 1, kPed), 0.8, 0.3)), 0.8);
  EXPECT_DOUBLE_EQ(class_probability(scored(box(0, 0, 1, 1, 1, kAgv), 0.8, 0.3)), 0.3);
  EXPECT_DOUBLE_EQ(class_probability(scored(box(0, 0, 1, 1, 1, kLarge), 0.25, 0.125)), 0.75);
  EXPECT_DOUBLE_EQ(class_probability(box(0, 0, 1, 1, 1, kLarge)), 0.0);  // no scores
}

TEST(Fusion, OverlappingDemAndWindowKeepTheMoreProbable) {
  FusionOptions o;
  Fusion f(o);
  // A person: DEM cluster 0.5 x 0.5 x 1.7 and a window cuboid 0.5 x 0.5 x 2 shifted 5 cm:
  // IoU = (0.45 * 0.5 * 1.7) / (0.5*0.5*1.7 + 0.5*0.5*2 - 0.45*0.5*1.7) = 0.3825 / 0.5425 = 0.705.
  const std::vector<Obstacle> dem = {scored(box(3, 1, 0.5, 0.5, 1.7, kPed), 0.7, 0.1),
                                     scored(box(6, -2, 1, 1, 0.4, kSmall), 0.1, 0.1)};
  std::vector<Obstacle> window = {scored(box(3.05, 1, 0.5, 0.5, 2.0, kPed, "window"), 0.9, 0.05),
                                  scored(box(0, 3, 0.5, 0.5, 2.0, kPed, "window"), 0.6, 0.0)};
  std::vector<Obstacle> out;
  const FusionStats s = f.fuse(dem, window, {}, out);
  EXPECT_EQ(s.iou_fused, 1);
  ASSERT_EQ(out.size(), 3u);  // the person once, the small box, the lone window hypothesis
  EXPECT_EQ(out[0].source, "both");
  EXPECT_DOUBLE_EQ(out[0].cuboid.center.x(), 3.05);  // the window's (0.9 > 0.7)
  EXPECT_DOUBLE_EQ(out[0].scores.at("pedestrian"), 0.9);
  EXPECT_EQ(out[1].source, "dem");
  EXPECT_EQ(out[2].source, "window");
  for (std::size_t i = 0; i < out.size(); ++i) EXPECT_EQ(out[i].id, std::int64_t(i));
  // An unpaired window hypothesis the classifier calls something else is left out.
  window[1].cls = kLarge;
  f.fuse(dem, window, {}, out);
  EXPECT_EQ(out.size(), 2u);
  FusionOptions all = o;
  all.iou.unpaired_window_pedestrians_only = false;
  Fusion keep_all(all);
  keep_all.fuse(dem, window, {}, out);
  EXPECT_EQ(out.size(), 3u);
  window[1].cls = kPed;
  // An unpaired pedestrian window placed by its ground fallback (no stereo points) is left
  // out; paired with a DEM cluster it still fuses.
  window[1].ground_fallback = true;
  window[0].ground_fallback = true;
  EXPECT_EQ(f.fuse(dem, window, {}, out).iou_fused, 1);
  EXPECT_EQ(out.size(), 2u);
  FusionOptions no_stereo_rule = o;
  no_stereo_rule.iou.unpaired_window_needs_stereo = false;
  Fusion keep_fallback(no_stereo_rule);
  keep_fallback.fuse(dem, window, {}, out);
  EXPECT_EQ(out.size(), 3u);
  window[0].ground_fallback = window[1].ground_fallback = false;
  // The DEM's is kept when it is the more probable.
  window[0].scores["pedestrian"] = 0.5;
  f.fuse(dem, window, {}, out);
  EXPECT_DOUBLE_EQ(out[0].cuboid.center.x(), 3.0);
  EXPECT_EQ(out[0].source, "both");
  // Shift 0.25 m: IoU 0.25*0.5*1.7 / (0.425+0.5-0.2125) = 0.298, but the centres lie within
  // max_centre_m (0.5 m): one obstacle. Without the centre rule, two (step 4, people, would
  // still take them for one person 0.25 m apart: it is off here).
  window[0].cuboid.center.x() = 3.25;
  EXPECT_EQ(f.fuse(dem, window, {}, out).iou_fused, 1);
  EXPECT_EQ(out.size(), 3u);
  o.iou.max_centre_m = 0;
  o.people.enabled = false;
  Fusion paper_only(o);
  EXPECT_EQ(paper_only.fuse(dem, window, {}, out).iou_fused, 0);
  EXPECT_EQ(out.size(), 4u);
}

TEST(Fusion, PedestriansCloserThanTwoPeopleCanStandAreOne) {
  FusionOptions o;
  Fusion f(o);
  // One person seen as a DEM piece (paired with nothing: its window hit went to a second DEM
  // piece 0.4 m away, another person) and as an NMS leftover window 0.15 m off; a third person
  // stands 0.6 m away, shoulder to shoulder distance, and stays.
  const std::vector<Obstacle> dem = {scored(box(3, 1, 0.4, 0.4, 1.7, kPed), 0.8, 0.0),
                                     scored(box(3, 1.6, 0.4, 0.4, 1.7, kPed), 0.7, 0.0)};
  const std::vector<Obstacle> window = {
      scored(box(3, 1.75, 0.5, 0.5, 2.0, kPed, "window"), 0.95, 0.0),   // pairs with dem[1]
      scored(box(3.15, 1, 0.5, 0.5, 2.0, kPed, "window"), 0.9, 0.0),    // pairs with dem[0]
      scored(box(3.1, 0.9, 0.5, 0.5, 2.0, kPed, "window"), 0.85, 0.0)}; // the leftover
  std::vector<Obstacle> out;
  FusionStats s = f.fuse(dem, window, {}, out);
  EXPECT_EQ(s.iou_fused, 2);
  EXPECT_EQ(s.people_merged, 1);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(out[0].source, "both");
  EXPECT_EQ(out[1].source, "both");
  for (std::size_t i = 0; i < out.size(); ++i) EXPECT_EQ(out[i].id, std::int64_t(i));
  // A non-pedestrian beside a person is never merged by this step.
  std::vector<Obstacle> dem2 = dem;
  dem2[1] = scored(box(3.1, 1.1, 0.3, 0.3, 0.3, kSmall), 0.1, 0.0);
  s = f.fuse(dem2, {}, {}, out);
  EXPECT_EQ(s.people_merged, 0);
  EXPECT_EQ(out.size(), 2u);
  // Off: the leftover stays.
  o.people.enabled = false;
  Fusion off(o);
  s = off.fuse(dem, window, {}, out);
  EXPECT_EQ(s.people_merged, 0);
  EXPECT_EQ(out.size(), 3u);
  o.people.max_centre_m = 0;
  EXPECT_THROW(Fusion{o}, Error);
}

TEST(Fusion, ClassifiedAgvAbsorbsItsPiecesButNoPedestrian) {
  FusionOptions o;
  o.agv_pieces.enabled = true;
  o.track_pieces.enabled = false;
  Fusion f(o);
  // An AGV seen as three pieces along x (body 1.2 m, mast 0.3 m after a 0.2 m gap, fork 0.5 m
  // after another 0.2 m), a person 0.1 m beside the body and a far pallet.
  const std::vector<Obstacle> dem = {
      scored(box(0.6, 2, 1.2, 1.0, 1.5, kAgv), 0.05, 0.9),
      scored(box(1.55, 2, 0.3, 0.8, 2.0, kLarge), 0.1, 0.3),
      scored(box(2.15, 2, 0.5, 0.8, 0.2, kSmall), 0.1, 0.2),
      scored(box(0.6, 2.8, 0.4, 0.4, 1.7, kPed), 0.9, 0.1),
      scored(box(6, -2, 1, 1, 0.4, kSmall), 0.1, 0.1)};
  std::vector<Obstacle> out;
  const FusionStats s = f.fuse(dem, {}, {}, out);
  EXPECT_EQ(s.agv_absorbed, 2);
  ASSERT_EQ(out.size(), 3u);
  EXPECT_EQ(out[0].cls, kAgv);
  EXPECT_DOUBLE_EQ(out[0].scores.at("agv"), 0.9);
  // One cuboid from x = 0 to 2.4, y 1.5 to 2.5, up to 2 m.
  EXPECT_NEAR(out[0].cuboid.size.x(), 2.4, 1e-5);
  EXPECT_NEAR(out[0].cuboid.size.y(), 1.0, 1e-5);
  EXPECT_NEAR(out[0].cuboid.size.z(), 2.0, 1e-9);
  EXPECT_NEAR(out[0].cuboid.center.x(), 1.2, 1e-5);
  EXPECT_NEAR(out[0].cuboid.center.y(), 2.0, 1e-5);
  EXPECT_EQ(out[0].polygon.size(), out[0].polygon_visible.size());
  EXPECT_GE(out[0].polygon.size(), 4u);
  EXPECT_EQ(out[1].cls, kPed);
  EXPECT_EQ(out[2].cls, kSmall);
  // A shorter max length stops the growth after the mast (1.2 + 0.2 + 0.3 = 1.7 m).
  o.agv_pieces.max_length_m = 2.0;
  Fusion g(o);
  EXPECT_EQ(g.fuse(dem, {}, {}, out).agv_absorbed, 1);
  EXPECT_EQ(out.size(), 4u);
  // Off: every piece stays.
  o.agv_pieces.enabled = false;
  Fusion h(o);
  h.fuse(dem, {}, {}, out);
  EXPECT_EQ(out.size(), 5u);
}

TEST(Fusion, LongTrackFootprintOwnsItsPieces) {
  FusionOptions o;
  o.agv_pieces.enabled = false;
  Fusion f(o);
  // Two unclassified pieces of one vehicle inside a 2.4 m track footprint, a third piece outside.
  const std::vector<Obstacle> dem = {box(0.5, 2, 0.8, 0.9, 1.4, kLarge),
                                     box(1.9, 2, 0.6, 0.9, 0.3, kSmall),
                                     box(4.0, 2, 0.6, 0.6, 1.0, kLarge)};
  TrackFootprint agv;
  agv.cuboid = box(1.2, 2, 2.4, 1.0, 1.5, kLarge).cuboid;
  agv.cls = kAgv;
  std::vector<Obstacle> out;
  EXPECT_EQ(f.fuse(dem, {}, {agv}, out).track_absorbed, 1);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(out[0].cls, kLarge);  // the unclassified pieces' class, by the merged height 1.4 m
  EXPECT_NEAR(out[0].cuboid.size.x(), 2.1, 1e-5);  // x from 0.1 to 2.2
  // A person's track (or a short one) owns nothing: two people side by side stay two.
  TrackFootprint person = agv;
  person.cls = kPed;
  EXPECT_EQ(f.fuse(dem, {}, {person}, out).track_absorbed, 0);
  // Nor does a track of a class not listed (by default only AGV tracks own pieces).
  TrackFootprint rack = agv;
  rack.cls = kLarge;
  EXPECT_EQ(f.fuse(dem, {}, {rack}, out).track_absorbed, 0);
  o.track_pieces.classes = {"agv", "large_obstacle"};
  Fusion g(o);
  EXPECT_EQ(g.fuse(dem, {}, {rack}, out).track_absorbed, 1);
  TrackFootprint small = agv;
  small.cuboid.size.x() = 0.8;
  small.cuboid.center.x() = 1.2;
  EXPECT_EQ(f.fuse(dem, {}, {small}, out).track_absorbed, 0);
  EXPECT_EQ(out.size(), 3u);
}

TEST(Fusion, BrokenCuboidsMergeWithNothing) {
  FusionOptions o;
  o.agv_pieces.enabled = true;
  Fusion f(o);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::vector<Obstacle> dem = {scored(box(0.6, 2, 1.2, 1.0, 1.5, kAgv), 0.05, 0.9),
                               scored(box(1.5, 2, 0.3, 0.8, 2.0, kLarge), 0.1, 0.3)};
  dem[1].cuboid.center.x() = nan;
  std::vector<Obstacle> window = {box(nan, 2, 0.5, 0.5, 2.0, kPed, "window")};
  TrackFootprint t;
  t.cuboid = box(nan, 2, 2.4, 1.0, 1.5, kLarge).cuboid;
  t.cls = kAgv;
  std::vector<Obstacle> out;
  const FusionStats s = f.fuse(dem, window, {t}, out);
  EXPECT_EQ(s.agv_absorbed + s.track_absorbed + s.iou_fused, 0);
  EXPECT_EQ(out.size(), 3u);
}

TEST(Fusion, OptionsRanges) {
  FusionOptions o;
  EXPECT_NO_THROW(check_options(o));
  o.iou.min_iou = 1.0;
  EXPECT_THROW(check_options(o), Error);
  o = {};
  o.track_pieces.classes = {"pedestrian"};
  EXPECT_THROW(check_options(o), Error);
}

}  // namespace
}  // namespace omni
