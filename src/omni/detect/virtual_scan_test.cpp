#include "omni/detect/virtual_scan.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "omni/dem/synthetic_cloud.hpp"
#include "omni/detect/grid_ray.hpp"

namespace omni {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

// Every area cell ground except: obstacles where `obstacle`, unknown where `unknown`.
template <class F, class G>
Dem painted(F obstacle, G unknown) {
  Dem dem{DemOptions{}};
  for (int i = 0; i < dem.num_cells(); ++i) {
    if (!dem.in_aoi(i)) continue;
    const Eigen::Vector2d p = dem.cell_center(i);
    dem.set_state(i, obstacle(p.x(), p.y())  ? CellState::kObstacle
                     : unknown(p.x(), p.y()) ? CellState::kUnknown
                                             : CellState::kGround);
  }
  return dem;
}

TEST(GridRay, VisitsEveryCrossedCellInOrder) {
  DemOptions grid;
  grid.context_margin_m = 0.0;  // the grid is the ellipse's bounding box, x in [-11, 11], |y| <= 4
  const Dem dem{grid};
  const Eigen::Vector2d o(0.03, 0.02), d = Eigen::Vector2d(1.0, 0.37).normalized();
  double last = 0.0;
  int cells = 0;
  walk_ray(dem, o, d, [&](int cell, double t_in, double t_out) {
    EXPECT_NEAR(t_in, last, 1e-9);
    EXPECT_GE(t_out, t_in);
    // The segment's midpoint lies in the cell visited.
    const Eigen::Vector2d mid = o + 0.5 * (t_in + t_out) * d;
    int c, r;
    if (t_out > t_in + 1e-9) {
      EXPECT_TRUE(dem.cell_of(mid.x(), mid.y(), c, r));
      EXPECT_EQ(dem.index(c, r), cell);
    }
    last = t_out;
    ++cells;
    return true;
  });
  // Ends where the ray leaves the grid (the top edge y = 4).
  EXPECT_NEAR(o.y() + last * d.y(), 4.0, 1e-9);
  EXPECT_GT(cells, 100);
  // A ray from outside the grid starts where it enters.
  bool first = true;
  walk_ray(dem, Eigen::Vector2d(-20.0, 0.05), Eigen::Vector2d(1.0, 0.0), [&](int, double t_in, double) {
    if (first) {
      EXPECT_NEAR(t_in, 9.0, 1e-9);
    }
    first = false;
    return false;
  });
  EXPECT_FALSE(first);
}

TEST(VirtualScan, RangesAreTheAnalyticDistancesToTheNearestFace) {
  // A box x in [5.5, 6.5], y in [-1, 1], aligned with the cells; unknown floor in the rear left.
  const Dem dem = painted([](double x, double y) { return x > 5.5 && x < 6.5 && std::abs(y) < 1.0; },
                          [](double x, double y) { return x < -2.0 && y > 0.5; });
  const VirtualScan s = virtual_scan(dem, ScanOptions{});
  ASSERT_EQ(s.range_m.size(), 360u);
  EXPECT_NEAR(s.bearing_step_rad, kDeg, 1e-12);
  for (int k = -10; k <= 10; ++k) {
    const double a = k * kDeg;
    EXPECT_NEAR(s.range_m[(k + 360) % 360], 5.5 / std::cos(a), 1e-4) << k;
  }
  // Past the corners at atan(1 / 5.5) = 10.3 deg the rays miss the box.
  EXPECT_TRUE(std::isinf(s.range_m[11]));
  EXPECT_TRUE(std::isinf(s.range_m[349]));
  EXPECT_TRUE(std::isinf(s.range_m[20]) && s.range_m[20] > 0);  // free to the boundary
  EXPECT_TRUE(std::isinf(s.range_m[90]));
  EXPECT_TRUE(std::isinf(s.range_m[180]));   // through the ego body, then free
  EXPECT_TRUE(std::isinf(s.range_m[270]));
  for (int k = 150; k <= 170; ++k) EXPECT_TRUE(std::isnan(s.range_m[k])) << k;

  // How far each bearing is known free: the obstacle's range; the area's edge (the 11 m x 4 m
  // ellipse, to within a cell) for +inf; the start of the unknown floor for NaN.
  ASSERT_EQ(s.free_m.size(), 360u);
  EXPECT_FLOAT_EQ(s.free_m[0], s.range_m[0]);
  EXPECT_NEAR(s.free_m[20], 1.0 / std::hypot(std::cos(20 * kDeg) / 11.0, std::sin(20 * kDeg) / 4.0), 0.15);
  EXPECT_NEAR(s.free_m[90], 4.0, 0.15);
  EXPECT_NEAR(s.free_m[270], 4.0, 0.15);
  for (int k = 150; k <= 170; ++k) {
    EXPECT_GT(s.free_m[k], 0.0f) << k;
    // The unknown floor begins where the ray reaches both x < -2 and y > 0.5.
    const double start = std::max(2.0 / -std::cos(k * kDeg), 0.5 / std::sin(k * kDeg));
    EXPECT_NEAR(s.free_m[k], start, 0.15) << k;
  }
}

TEST(VirtualScan, ShortUnknownRunsAreToleratedLongOnesAreNot) {
  // A two-cell unknown strip across bearing 0 at x in [3.0, 3.2], a five-cell one at 90 deg.
  const Dem dem = painted([](double, double) { return false; }, [](double x, double y) {
    return (x > 3.0 && x < 3.2 && std::abs(y) < 0.5) || (y > 1.0 && y < 1.5 && std::abs(x) < 0.5);
  });
  ScanOptions o;
  o.max_unknown_run_cells = 2;
  VirtualScan s;
  virtual_scan(dem, o, s);
  EXPECT_TRUE(std::isinf(s.range_m[0]));
  EXPECT_TRUE(std::isnan(s.range_m[90]));
  o.max_unknown_run_cells = 0;
  virtual_scan(dem, o, s);
  EXPECT_TRUE(std::isnan(s.range_m[0]));
  o.max_unknown_run_cells = 5;
  o.num_bearings = 720;
  virtual_scan(dem, o, s);
  EXPECT_EQ(s.range_m.size(), 720u);
  EXPECT_TRUE(std::isinf(s.range_m[180]));
}

TEST(VirtualScan, FromASyntheticCloud) {
  SyntheticScene scene;
  Cuboid box;
  box.center = {6.0, 0.0, 0.5};
  box.size = {1.0, 2.0, 1.0};
  scene.boxes = {box};
  scene.holes.push_back({-8.0, -3.0, 1.0, 4.5});  // textureless floor: no points
  Dem dem;
  build_dem(make_synthetic_cloud(scene), DemOptions{}, dem);
  const VirtualScan s = virtual_scan(dem, ScanOptions{});
  for (int k = -8; k <= 8; ++k)
    EXPECT_NEAR(s.range_m[(k + 360) % 360], 5.5 / std::cos(k * kDeg), 0.12) << k;
  EXPECT_TRUE(std::isinf(s.range_m[45]));
  EXPECT_TRUE(std::isinf(s.range_m[270]));
  EXPECT_TRUE(std::isnan(s.range_m[165]));
}

TEST(VirtualScan, UnknownFloorHiddenByTheEgoBodyIsNoEvidence) {
  DemOptions o;
  o.ego_shadow_m = {-3.0, 1.6, -1.3, 1.3};
  Dem dem{o};
  for (int i = 0; i < dem.num_cells(); ++i) {
    if (!dem.in_aoi(i)) continue;
    const Eigen::Vector2d p = dem.cell_center(i);
    const bool hidden = p.x() >= -3.0 && p.x() <= 1.6 && std::abs(p.y()) <= 1.3;
    EXPECT_EQ(dem.in_ego_shadow(i), hidden);
    const bool obstacle = std::abs(p.x() - 1.25) < 0.1 && std::abs(p.y()) < 0.3;  // in the shadow
    dem.set_state(i, obstacle ? CellState::kObstacle : hidden ? CellState::kUnknown : CellState::kGround);
  }
  const VirtualScan s = virtual_scan(dem, ScanOptions{});
  EXPECT_NEAR(s.range_m[0], 1.1, 1e-4);  // an obstacle seen in the shadow still counts
  EXPECT_TRUE(std::isinf(s.range_m[90]));
  EXPECT_TRUE(std::isinf(s.range_m[180]));
  EXPECT_TRUE(std::isinf(s.range_m[225]));
}

TEST(ScanOptions, Check) {
  ScanOptions o;
  EXPECT_NO_THROW(check_options(o));
  o.num_bearings = 2;
  EXPECT_THROW(check_options(o), Error);
}

}  // namespace
}  // namespace omni
