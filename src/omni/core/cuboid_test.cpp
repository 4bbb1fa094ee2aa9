#include "omni/core/cuboid.hpp"

#include <gtest/gtest.h>

#include <numbers>

namespace omni {
namespace {

TEST(Cuboid, IouOfIdenticalShiftedAndRotatedBoxes) {
  Cuboid a{{1, 2, 1}, {2, 1, 2}, 0.3};
  EXPECT_NEAR(iou_3d(a, a), 1.0, 1e-12);
  Cuboid b = a;
  b.center.x() += 100;
  EXPECT_EQ(iou_3d(a, b), 0.0);
  // Half overlap along the box's own length axis: inter = 1/2, union = 3/2 of a volume.
  Cuboid c = a;
  c.center.head<2>() += Eigen::Vector2d(std::cos(0.3), std::sin(0.3)) * 1.0;
  EXPECT_NEAR(iou_3d(a, c), 1.0 / 3.0, 1e-9);
  // A square box rotated by 90 degrees is the same box.
  Cuboid s{{0, 0, 1}, {1, 1, 2}, 0.0}, r = s;
  r.yaw = std::numbers::pi / 2;
  EXPECT_NEAR(iou_3d(s, r), 1.0, 1e-9);
}

TEST(Cuboid, FootprintContainsAndClassNames) {
  Cuboid a{{0, 0, 1}, {2, 1, 2}, std::numbers::pi / 2};
  EXPECT_TRUE(a.footprint_contains({0.0, 0.9}));
  EXPECT_FALSE(a.footprint_contains({0.9, 0.0}));
  // Turned by 90 degrees the 2 x 1 box spans |x| <= 0.5, |y| <= 1.
  EXPECT_DOUBLE_EQ(a.footprint_distance({0.2, -0.9}), 0.0);
  EXPECT_NEAR(a.footprint_distance({0.9, 0.0}), 0.4, 1e-12);
  EXPECT_NEAR(a.footprint_distance({0.0, -1.3}), 0.3, 1e-12);
  EXPECT_NEAR(a.footprint_distance({-0.8, 1.4}), 0.5, 1e-12);  // off a corner: hypot(0.3, 0.4)
  EXPECT_EQ(class_from_name("agv"), ObjectClass::kAgv);
  EXPECT_EQ(class_name(ObjectClass::kSmallObstacle), "small_obstacle");
  EXPECT_FALSE(class_from_name("cat").has_value());
}

}  // namespace
}  // namespace omni
