#include "omni/track/edge_motion.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace omni {
namespace {

// An axis-aligned rectangle [x0, x1] x [y0, y1] as a closed contour.
std::vector<Eigen::Vector2d> rect(double x0, double x1, double y0, double y1) {
  return {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};
}

TEST(EdgeMotion, ANearEdgeGivesTheMotionOfACutOrGrowingCluster) {
  // An AGV 3 m ahead drives towards the sensor at the origin by 0.16 m while its cluster grows
  // backwards from 1 to 2 m: the centre moves +0.34 m, the near end -0.16 m.
  const auto before = rect(5.0, 6.0, -0.5, 0.5), after = rect(4.84, 6.84, -0.5, 0.5);
  const EdgeMotion m = edge_motion(before, after, 0.0, {0, 0}, 0.3, true);
  ASSERT_TRUE(m.measured[0]);
  EXPECT_TRUE(m.from_edge[0]);
  EXPECT_NEAR(m.motion[0], -0.16, 1e-9);
  // Across, the sensor lies within the span: the midpoint's displacement (0) for a whole cluster,
  // nothing where a side may be cut.
  EXPECT_TRUE(m.measured[1]);
  EXPECT_FALSE(m.from_edge[1]);
  EXPECT_NEAR(m.motion[1], 0.0, 1e-9);
  const EdgeMotion cut = edge_motion(before, after, 0.0, {0, 0}, 0.3, false);
  EXPECT_TRUE(cut.measured[0]);
  EXPECT_FALSE(cut.measured[1]);
  EXPECT_EQ(cut.count(), 1);
}

TEST(EdgeMotion, TheEndFacingTheSensorOnEachSideAndAlongTheFootprintsYaw) {
  // The sensor beyond the high end: the high end counts.
  const EdgeMotion hi = edge_motion(rect(-6, -5, -0.5, 0.5), rect(-6.5, -4.9, -0.5, 0.5), 0.0,
                                    {0, 0}, 0.3, false);
  ASSERT_TRUE(hi.measured[0]);
  EXPECT_NEAR(hi.motion[0], 0.1, 1e-9);
  // A footprint turned by 90 deg: the first axis is world +y.
  const EdgeMotion turned = edge_motion(rect(-0.5, 0.5, 4, 7), rect(-0.5, 0.5, 3.8, 6.0),
                                        std::numbers::pi / 2, {0, 0}, 0.3, false);
  ASSERT_TRUE(turned.measured[0]);
  EXPECT_NEAR(turned.axis[0].y(), 1.0, 1e-9);
  EXPECT_NEAR(turned.motion[0], -0.2, 1e-9);
  // Within the margin of an end the view along the axis is ambiguous: nothing.
  const EdgeMotion close = edge_motion(rect(0.1, 2, 3, 4), rect(0.2, 2, 3, 4), 0.0, {0, 0}, 0.3, false);
  EXPECT_FALSE(close.measured[0]);
  // Empty contours or a NaN yaw measure nothing.
  EXPECT_EQ(edge_motion({}, rect(0, 1, 0, 1), 0.0, {5, 5}, 0.3, true).count(), 0);
  EXPECT_EQ(edge_motion(rect(0, 1, 0, 1), rect(0, 1, 0, 1), std::nan(""), {5, 5}, 0.3, true).count(), 0);
}

TEST(EdgeMotion, OptionsAreChecked) {
  EdgeMotionOptions o;
  EXPECT_NO_THROW(o.check());
  o.velocity_sigma_mps = 0;
  EXPECT_THROW(o.check(), Error);
  o = {};
  o.margin_m = -1;
  EXPECT_THROW(o.check(), Error);
}

}  // namespace
}  // namespace omni
