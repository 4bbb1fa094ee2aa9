#include "omni/track/association.hpp"

#include <gtest/gtest.h>

#include "omni/core/error.hpp"

namespace omni {
namespace {

Cuboid box(double x, double y, double l = 0.5, double w = 0.5) {
  Cuboid c;
  c.center = {x, y, 0.9};
  c.size = {l, w, 1.8};
  return c;
}

TEST(Association, OneToOneMinimumTotalDistanceNotGreedy) {
  // Track 0 predicted at 0, track 1 at 0.5; detections at 0.3 and 0.9. Greedy would give track 1
  // the detection at 0.3 (0.2 m, the closest pair) and leave track 0 with 0.9 (outside the gate):
  // one track lost. The optimum gives 0.3 to track 0 and 0.9 to track 1 (0.3 + 0.4 m).
  AssociationOptions o;
  o.gate_m = 0.6;
  o.footprint_gate_m = 0;
  AssociationScratch s;
  std::vector<int> t2d;
  associate({{0, 0}, {0.5, 0}}, {box(0.3, 0, 0.1, 0.1), box(0.9, 0, 0.1, 0.1)}, o, t2d, s);
  EXPECT_EQ(t2d, (std::vector<int>{0, 1}));
}

TEST(Association, GateKeepsFarDetectionsOutUnlessTheFootprintIsNear) {
  AssociationOptions o;  // gate 0.5 m, footprint 0.2 m
  o.coast_gate_growth_mps = 0;
  AssociationScratch s;
  std::vector<int> t2d;
  associate({{0, 0}}, {box(2.0, 0)}, o, t2d, s);
  EXPECT_EQ(t2d, (std::vector<int>{-1}));
  // A 3 m long object whose centre is 1.4 m away but whose footprint covers the prediction.
  associate({{0, 0}}, {box(1.4, 0, 3.0, 1.0)}, o, t2d, s);
  EXPECT_EQ(t2d, (std::vector<int>{0}));
  associate({}, {box(1, 1)}, o, t2d, s);
  EXPECT_TRUE(t2d.empty());
  associate({{0, 0}, {1, 1}}, {}, o, t2d, s);
  EXPECT_EQ(t2d, (std::vector<int>{-1, -1}));
}

TEST(Association, ATrackThatMissedFramesWidensItsGateUpToTheCap) {
  AssociationOptions o;
  o.gate_m = 0.5;
  o.footprint_gate_m = 0.2;
  o.coast_gate_growth_mps = 1.0;
  o.max_gate_m = 1.2;
  AssociationScratch s;
  std::vector<int> t2d;
  const std::vector<Cuboid> det = {box(0.9, 0, 0.1, 0.1)};  // 0.9 m from the prediction
  associate({{0, 0}}, det, o, t2d, s);  // detected last frame: the plain gate
  EXPECT_EQ(t2d, (std::vector<int>{-1}));
  associate({{0, 0}}, det, o, t2d, s, {0.3});  // 0.3 s missed: 0.8 m
  EXPECT_EQ(t2d, (std::vector<int>{-1}));
  associate({{0, 0}}, det, o, t2d, s, {0.5});  // 0.5 s missed: 1.0 m
  EXPECT_EQ(t2d, (std::vector<int>{0}));
  // Capped at max_gate_m (1.2 m) however long the track was missed.
  associate({{0, 0}}, {box(1.3, 0, 0.1, 0.1)}, o, t2d, s, {5.0});
  EXPECT_EQ(t2d, (std::vector<int>{-1}));
  // Only the track that missed frames widens its gate.
  associate({{0, 0}, {0, 5}}, {box(0.9, 0, 0.1, 0.1), box(0.9, 5, 0.1, 0.1)}, o, t2d, s, {0.5, 0});
  EXPECT_EQ(t2d, (std::vector<int>{0, -1}));
  // With classes: through the widened gate only a detection of the track's class.
  const std::vector<ObjectClass> ped = {ObjectClass::kPedestrian};
  associate({{0, 0}}, det, o, t2d, s, {0.5}, ped, {ObjectClass::kAgv});
  EXPECT_EQ(t2d, (std::vector<int>{-1}));
  associate({{0, 0}}, det, o, t2d, s, {0.5}, ped, ped);
  EXPECT_EQ(t2d, (std::vector<int>{0}));
  associate({{0, 0}}, {box(0.3, 0, 0.1, 0.1)}, o, t2d, s, {0.5}, ped, {ObjectClass::kAgv});
  EXPECT_EQ(t2d, (std::vector<int>{0}));  // within the plain gate: any class
  o.coast_gate_same_class = false;
  associate({{0, 0}}, det, o, t2d, s, {0.5}, ped, {ObjectClass::kAgv});
  EXPECT_EQ(t2d, (std::vector<int>{0}));
  o.max_gate_m = 0.4;  // below gate_m
  EXPECT_THROW(check_options(o), Error);
}

TEST(Association, OneClosePairBeatsAChainOfGateEdgePairs) {
  // People P1 at y = 0 and P2 at y = 0.45 (tracks 0 and 1), a coasting track 2 at y = -0.45 and a
  // scrap beyond P2 at y = 0.9. Maximising the number of pairs first shifts every track by one
  // detection (three pairs at 0.45 m: track 0 takes P2, an identity swap); the close pairs
  // (0 m each, track 2 unassigned) cost less than the chain.
  AssociationOptions o;  // gate 0.5 m
  o.footprint_gate_m = 0;
  AssociationScratch s;
  std::vector<int> t2d;
  const std::vector<Eigen::Vector2d> tracks = {{0, 0}, {0, 0.45}, {0, -0.45}};
  const std::vector<Cuboid> dets = {box(0, 0, 0.1, 0.1), box(0, 0.45, 0.1, 0.1), box(0, 0.9, 0.1, 0.1)};
  associate(tracks, dets, o, t2d, s);
  EXPECT_EQ(t2d, (std::vector<int>{0, 1, -1}));
  o.max_pairs = true;
  associate(tracks, dets, o, t2d, s);
  EXPECT_EQ(t2d, (std::vector<int>{1, 2, 0}));
}

TEST(Association, AWidenedGateNeverTakesADetectionOfARecentlyDetectedTrack) {
  // Track 0 was detected last frame, 0.3 m from the detection; track 1 has coasted 0.5 s (gate
  // 1.0 m) and lies 0.1 m from it. The plain gates go first: track 0 keeps it.
  AssociationOptions o;
  o.footprint_gate_m = 0;
  AssociationScratch s;
  std::vector<int> t2d;
  associate({{0, 0}, {0, 0.4}}, {box(0, 0.3, 0.1, 0.1)}, o, t2d, s, {0, 0.5});
  EXPECT_EQ(t2d, (std::vector<int>{-1, 0}));  // within track 1's plain gate too: the closer
  associate({{0, 0}, {0, 0.9}}, {box(0, 0.3, 0.1, 0.1)}, o, t2d, s, {0, 0.5});
  EXPECT_EQ(t2d, (std::vector<int>{0, -1}));  // only through track 1's widened gate
  // Once track 0 has taken its own detection, the coasting track takes one left within its
  // widened gate.
  associate({{0, 0}, {0, 0.9}}, {box(0, 0.3, 0.1, 0.1), box(0, 1.8, 0.1, 0.1)}, o, t2d, s, {0, 0.5});
  EXPECT_EQ(t2d, (std::vector<int>{0, 1}));
}

TEST(Association, AClassMismatchCostsThePenalty) {
  // A person's detection 0.35 m from their own track's prediction (a pedestrian track whose
  // velocity lags) and 0.3 m from a clutter track beside them (large obstacle): with the 0.1 m
  // penalty for the other class the person's track keeps it; a lone mismatched pair is still taken.
  AssociationOptions o;
  o.footprint_gate_m = 0;
  o.last_centre_gate = false;
  AssociationScratch s;
  std::vector<int> t2d;
  const std::vector<ObjectClass> tracks = {ObjectClass::kPedestrian, ObjectClass::kLargeObstacle};
  const std::vector<ObjectClass> ped = {ObjectClass::kPedestrian};
  associate({{0, 0}, {0, 0.65}}, {box(0, 0.35, 0.1, 0.1)}, o, t2d, s, {}, tracks, ped);
  EXPECT_EQ(t2d, (std::vector<int>{0, -1}));
  o.class_mismatch_penalty_m = 0;
  associate({{0, 0}, {0, 0.65}}, {box(0, 0.35, 0.1, 0.1)}, o, t2d, s, {}, tracks, ped);
  EXPECT_EQ(t2d, (std::vector<int>{-1, 0}));
  o.class_mismatch_penalty_m = 0.1;
  associate({{0, 0.65}}, {box(0, 0.2, 0.1, 0.1)}, o, t2d, s, {}, {ObjectClass::kLargeObstacle}, ped);
  EXPECT_EQ(t2d, (std::vector<int>{0}));
  o.class_mismatch_penalty_m = -1;
  EXPECT_THROW(check_options(o), Error);
}

TEST(Association, APedestrianTracksLastCentreGateTakesOnlyAPedestrian) {
  // A person's track coasted past the spot where it was last seen (last centre at (0, 0),
  // prediction 0.6 m on at (0, 0.6)); a 0.3 x 0.1 m piece of an AGV's flank has its centre
  // 0.46 m from the last centre and 1.0 m from the prediction. Through the last-centre gate
  // (cost 0.46 + 0.1 + the class penalty 0.1, under the unassigned 0.9) the track would take it;
  // a pedestrian detection there is still taken.
  AssociationOptions o;
  o.coast_gate_growth_mps = 0;
  // The footprint gate plays no part: the piece lies 0.34 m from the last centre and 0.91 m from
  // the prediction, beyond its 0.2 m.
  o.footprint_gate_pedestrians = true;
  AssociationScratch s;
  std::vector<int> t2d;
  const std::vector<Eigen::Vector2d> predicted = {{0, 0.6}}, last = {{0, 0}};
  const std::vector<ObjectClass> track = {ObjectClass::kPedestrian};
  const std::vector<Cuboid> piece = {box(0.3, -0.35, 0.3, 0.1)};
  associate(predicted, piece, o, t2d, s, {}, track, {ObjectClass::kLargeObstacle}, last);
  EXPECT_EQ(t2d, (std::vector<int>{-1}));
  associate(predicted, piece, o, t2d, s, {}, track, {ObjectClass::kPedestrian}, last);
  EXPECT_EQ(t2d, (std::vector<int>{0}));
  // An AGV's track takes its large-obstacle piece through it.
  associate(predicted, piece, o, t2d, s, {}, {ObjectClass::kAgv}, {ObjectClass::kLargeObstacle},
            last);
  EXPECT_EQ(t2d, (std::vector<int>{0}));
  o.last_centre_same_class = false;
  associate(predicted, piece, o, t2d, s, {}, track, {ObjectClass::kLargeObstacle}, last);
  EXPECT_EQ(t2d, (std::vector<int>{0}));
}

TEST(Association, APedestrianTrackTakesNoDetectionThroughTheFootprintGate) {
  // A 1.8 m AGV flank whose centre lies 1.0 m from a person's prediction and whose footprint
  // 0.1 m from it: by default a pedestrian track does not take it (centre gate only), a large
  // obstacle's track does, and with footprint_gate_pedestrians so does the pedestrian's.
  AssociationOptions o;
  o.coast_gate_growth_mps = 0;
  AssociationScratch s;
  std::vector<int> t2d;
  const std::vector<Cuboid> flank = {box(1.0, 0, 1.8, 0.5)};
  const std::vector<ObjectClass> det = {ObjectClass::kAgv};
  associate({{0, 0}}, flank, o, t2d, s, {}, {ObjectClass::kPedestrian}, det);
  EXPECT_EQ(t2d, (std::vector<int>{-1}));
  associate({{0, 0}}, flank, o, t2d, s, {}, {ObjectClass::kLargeObstacle}, det);
  EXPECT_EQ(t2d, (std::vector<int>{0}));
  o.footprint_gate_pedestrians = true;
  associate({{0, 0}}, flank, o, t2d, s, {}, {ObjectClass::kPedestrian}, det);
  EXPECT_EQ(t2d, (std::vector<int>{0}));
}

}  // namespace
}  // namespace omni
