#include "omni/core/polygon.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace omni {
namespace {

TEST(Polygon, AreaOfARectangleEitherWayRoundAndOfDegenerateOnes) {
  const std::vector<Eigen::Vector2d> ccw = {{0, 0}, {2, 0}, {2, 0.5}, {0, 0.5}};
  const std::vector<Eigen::Vector2d> cw(ccw.rbegin(), ccw.rend());
  EXPECT_DOUBLE_EQ(polygon_area(ccw), 1.0);
  EXPECT_DOUBLE_EQ(polygon_area(cw), 1.0);
  EXPECT_EQ(polygon_area({}), 0.0);
  EXPECT_EQ(polygon_area({{1, 1}, {2, 2}}), 0.0);
  // An L of three unit squares.
  EXPECT_DOUBLE_EQ(polygon_area({{0, 0}, {2, 0}, {2, 1}, {1, 1}, {1, 2}, {0, 2}}), 3.0);
}

TEST(Polygon, SpanAlongADirection) {
  const std::vector<Eigen::Vector2d> square = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  const Span x = span_along(square, {1, 0});
  EXPECT_EQ(x.lo, 0.0);
  EXPECT_EQ(x.hi, 1.0);
  const double r = std::sqrt(0.5);
  const Span d = span_along(square, {r, r});
  EXPECT_DOUBLE_EQ(d.lo, 0.0);
  EXPECT_DOUBLE_EQ(d.hi, 2 * r);
  const Span none = span_along({}, {1, 0});
  EXPECT_TRUE(std::isinf(none.lo) && none.lo > 0);
  EXPECT_TRUE(std::isinf(none.hi) && none.hi < 0);
}

}  // namespace
}  // namespace omni
