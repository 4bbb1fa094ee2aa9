#include "omni/track/footprint_split.hpp"

#include <gtest/gtest.h>

#include "omni/core/polygon.hpp"

#include <numbers>

namespace omni {
namespace {

std::vector<Eigen::Vector2d> rect(double x0, double y0, double x1, double y1) {
  return {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};
}

TEST(FootprintSplit, HalfExtentAlongDirections) {
  const Eigen::Vector2d size(2.0, 1.0);
  EXPECT_NEAR(half_extent_along(size, 0, {1, 0}), 1.0, 1e-12);
  EXPECT_NEAR(half_extent_along(size, 0, {0, 1}), 0.5, 1e-12);
  EXPECT_NEAR(half_extent_along(size, std::numbers::pi / 2, {1, 0}), 0.5, 1e-12);
  const double r = std::sqrt(0.5);
  EXPECT_NEAR(half_extent_along(size, 0, {r, r}), 0.5 * (2 * r + r), 1e-12);
}

TEST(FootprintSplit, TwoEqualPeopleSideBySideAreCutHalfWay) {
  // A 1.2 x 0.5 m cluster over two people 0.5 m across whose tracks predict them at x = 0.3 and
  // 0.9: each gets its half, centred on it.
  const auto cluster = rect(0, 0, 1.2, 0.5);
  std::vector<SplitSeed> seeds = {{{0.3, 0.25}, {0.5, 0.5}, 0}, {{0.9, 0.25}, {0.5, 0.5}, 0}};
  std::vector<FootprintPiece> pieces;
  split_footprint(cluster, {}, seeds, pieces);
  ASSERT_EQ(pieces.size(), 2u);
  for (int k = 0; k < 2; ++k) {
    EXPECT_NEAR(pieces[k].area_m2, 0.3, 1e-12);
    Eigen::Vector2d c, s;
    piece_bounds(pieces[k].polygon, 0, c, s);
    EXPECT_NEAR(c.x(), seeds[k].centre.x(), 1e-12);
    EXPECT_NEAR(c.y(), 0.25, 1e-12);
    EXPECT_NEAR(s.x(), 0.6, 1e-12);
    EXPECT_NEAR(s.y(), 0.5, 1e-12);
  }
  // The cut's two vertices are not seen boundary; the cluster's own corners are.
  int cut = 0;
  for (std::uint8_t v : pieces[0].visible) cut += v == 0;
  EXPECT_EQ(cut, 2);
  EXPECT_EQ(pieces[0].visible.size(), 4u);
}

TEST(FootprintSplit, APersonBesideALongObjectIsCutNearThePerson) {
  // A person (0.5 m) at x = 0.25 against a 2 m pallet row centred at x = 1.5: their cluster spans
  // x in [0, 2.5]. The centres are 1.25 m apart, the extents along x 0.25 and 1.0: the cut lies
  // 1.25 * 0.25 / 1.25 = 0.25 m from the person, at x = 0.5, the pallet's edge.
  const auto cluster = rect(0, 0, 2.5, 0.5);
  std::vector<SplitSeed> seeds = {{{0.25, 0.25}, {0.5, 0.5}, 0}, {{1.5, 0.25}, {2.0, 0.5}, 0}};
  std::vector<FootprintPiece> pieces;
  split_footprint(cluster, {}, seeds, pieces);
  Eigen::Vector2d c, s;
  piece_bounds(pieces[0].polygon, 0, c, s);
  EXPECT_NEAR(c.x(), 0.25, 1e-12);
  EXPECT_NEAR(s.x(), 0.5, 1e-12);
  piece_bounds(pieces[1].polygon, 0, c, s);
  EXPECT_NEAR(c.x(), 1.5, 1e-12);
  EXPECT_NEAR(s.x(), 2.0, 1e-12);
}

TEST(FootprintSplit, ThreeSeedsPartitionTheContour) {
  // Three people in a row along y, in a rotated frame: the pieces' areas add up to the contour's.
  const double yaw = 0.4, c = std::cos(yaw), s = std::sin(yaw);
  const auto turn = [&](double x, double y) {
    return Eigen::Vector2d(c * x - s * y, s * x + c * y);
  };
  std::vector<Eigen::Vector2d> cluster = {turn(0, 0), turn(0.5, 0), turn(0.5, 1.8), turn(0, 1.8)};
  std::vector<SplitSeed> seeds;
  for (double y : {0.3, 0.9, 1.5}) seeds.push_back({turn(0.25, y), {0.5, 0.5}, yaw});
  std::vector<FootprintPiece> pieces;
  split_footprint(cluster, {}, seeds, pieces);
  double sum = 0;
  for (const FootprintPiece& p : pieces) {
    EXPECT_NEAR(p.area_m2, 0.3, 1e-9);
    sum += p.area_m2;
  }
  EXPECT_NEAR(sum, polygon_area(cluster), 1e-9);
  Eigen::Vector2d centre, size;
  piece_bounds(pieces[1].polygon, yaw, centre, size);
  EXPECT_NEAR((centre - seeds[1].centre).norm(), 0, 1e-9);
}

TEST(FootprintSplit, SeedOutsideTheContourGetsNothingOrItsSide) {
  // The second seed lies far beyond the contour's end: the first keeps all of it up to the cut.
  const auto cluster = rect(0, 0, 1, 0.5);
  std::vector<SplitSeed> seeds = {{{0.5, 0.25}, {0.5, 0.5}, 0}, {{3.0, 0.25}, {0.5, 0.5}, 0}};
  std::vector<FootprintPiece> pieces;
  split_footprint(cluster, {}, seeds, pieces);
  EXPECT_NEAR(pieces[0].area_m2, 0.5, 1e-12);
  EXPECT_TRUE(pieces[1].polygon.empty());
  EXPECT_EQ(pieces[1].area_m2, 0);
}

}  // namespace
}  // namespace omni
