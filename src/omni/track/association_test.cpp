#include "omni/track/association.hpp"

#include <gtest/gtest.h>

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

}  // namespace
}  // namespace omni
