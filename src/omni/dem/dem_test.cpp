#include "omni/dem/dem.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>

#include "omni/camera/rig.hpp"
#include "omni/dem/synthetic_cloud.hpp"

namespace omni {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

Cuboid box_at(double x, double y, double l, double w, double h, double yaw_deg, double z0 = 0) {
  Cuboid c;
  c.center = {x, y, z0 + h / 2};
  c.size = {l, w, h};
  c.yaw = yaw_deg * kDeg;
  return c;
}

// Counts obstacle cells whose centre is inside the footprint shrunk by `inset` (hits) and obstacle
// cells farther than `outset` outside every footprint (false).
struct CellCheck {
  int inside = 0, inside_obstacle = 0, false_obstacle = 0;
};
CellCheck check_cells(const Dem& dem, const std::vector<Cuboid>& boxes, double inset,
                      double outset) {
  CellCheck r;
  for (int i = 0; i < dem.num_cells(); ++i) {
    if (!dem.in_aoi(i)) continue;
    const Eigen::Vector2d p = dem.cell_center(i);
    bool in = false, near = false;
    for (const Cuboid& b : boxes) {
      Cuboid shrunk = b, grown = b;
      shrunk.size.head<2>() -= Eigen::Vector2d::Constant(2 * inset);
      grown.size.head<2>() += Eigen::Vector2d::Constant(2 * outset);
      in |= shrunk.footprint_contains(p);
      near |= grown.footprint_contains(p);
    }
    const bool obstacle = dem.state(i) == CellState::kObstacle;
    if (in) {
      ++r.inside;
      r.inside_obstacle += obstacle;
    }
    if (!near && obstacle) ++r.false_obstacle;
  }
  return r;
}

TEST(Dem, GeometryCoversTheEllipseAndExcludesTheEgoBody) {
  DemOptions o;
  o.context_margin_m = 0.0;
  Dem dem{o};
  EXPECT_EQ(dem.cols(), 220);
  EXPECT_EQ(dem.rows(), 80);
  EXPECT_DOUBLE_EQ(dem.origin().x(), -11.0);
  EXPECT_DOUBLE_EQ(dem.origin().y(), -4.0);
  int col, row;
  ASSERT_TRUE(dem.cell_of(5.05, -0.05, col, row));
  EXPECT_NEAR(dem.cell_center(col, row).x(), 5.05, 1e-9);
  EXPECT_NEAR(dem.cell_center(col, row).y(), -0.05, 1e-9);
  EXPECT_TRUE(dem.in_aoi(dem.index(col, row)));
  EXPECT_TRUE(dem.classified(dem.index(col, row)));
  ASSERT_TRUE(dem.cell_of(10.0, 3.9, col, row));  // in the bounding box, outside the ellipse
  EXPECT_FALSE(dem.in_aoi(dem.index(col, row)));
  EXPECT_FALSE(dem.classified(dem.index(col, row)));
  ASSERT_TRUE(dem.cell_of(0.0, 0.0, col, row));   // under the rig: the forklift itself
  EXPECT_FALSE(dem.in_aoi(dem.index(col, row)));
  EXPECT_FALSE(dem.cell_of(11.0, 0.0, col, row));
  EXPECT_FALSE(dem.cell_of(std::nan(""), 0.0, col, row));
}

TEST(Dem, TheContextMarginIsClassifiedButOutsideTheArea) {
  Dem dem{DemOptions{}};  // default margin 1 m
  EXPECT_EQ(dem.cols(), 240);
  EXPECT_EQ(dem.rows(), 100);
  EXPECT_DOUBLE_EQ(dem.origin().x(), -12.0);
  int col, row;
  ASSERT_TRUE(dem.cell_of(0.05, 4.45, col, row));  // 0.45 m beyond the ellipse
  EXPECT_FALSE(dem.in_aoi(dem.index(col, row)));
  EXPECT_TRUE(dem.classified(dem.index(col, row)));
  ASSERT_TRUE(dem.cell_of(11.55, 0.05, col, row));
  EXPECT_FALSE(dem.in_aoi(dem.index(col, row)));
  EXPECT_TRUE(dem.classified(dem.index(col, row)));
  ASSERT_TRUE(dem.cell_of(11.95, 4.95, col, row));  // the grid's corner: outside both
  EXPECT_FALSE(dem.classified(dem.index(col, row)));
}

TEST(Dem, TheOuterEdgeIsTheClassifiedRegionsBoundaryNotTheEgoBox) {
  Dem dem{DemOptions{}};  // area 11 x 4 m plus the 1 m margin: the classified ellipse 12 x 5 m
  int col, row;
  ASSERT_TRUE(dem.cell_of(11.95, 0.05, col, row));  // the last cell along +x (off-grid neighbour)
  EXPECT_TRUE(dem.at_outer_edge(dem.index(col, row)));
  ASSERT_TRUE(dem.cell_of(0.05, -4.95, col, row));  // the last cell along -y
  EXPECT_TRUE(dem.at_outer_edge(dem.index(col, row)));
  ASSERT_TRUE(dem.cell_of(0.05, -4.75, col, row));  // two cells further in
  EXPECT_FALSE(dem.at_outer_edge(dem.index(col, row)));
  ASSERT_TRUE(dem.cell_of(11.55, 0.05, col, row));  // in the margin, not at its edge
  EXPECT_FALSE(dem.at_outer_edge(dem.index(col, row)));
  ASSERT_TRUE(dem.cell_of(0.85, 0.05, col, row));  // beside the ego box (x_max 0.8 m)
  EXPECT_TRUE(dem.classified(dem.index(col, row)));
  EXPECT_FALSE(dem.at_outer_edge(dem.index(col, row)));
  // Every edge cell is classified.
  for (int i = 0; i < dem.num_cells(); ++i)
    if (dem.at_outer_edge(i)) {
      EXPECT_TRUE(dem.classified(i));
    }
}

TEST(Dem, ThresholdsGrowAndMinimumCountsFallWithRange) {
  const DemOptions o;
  EXPECT_LT(o.obstacle_threshold_at(4.5), 0.2);
  EXPECT_GE(o.obstacle_threshold_at(4.5), o.obstacle_height_m);
  EXPECT_GT(o.obstacle_threshold_at(12.0), o.obstacle_threshold_at(8.0));
  EXPECT_GT(o.obstacle_threshold_at(12.0), o.obstacle_height_m);
  EXPECT_GT(o.min_points_at(4.5), o.min_points_at(8.0));
  EXPECT_GE(o.min_points_at(12.0), o.min_points_floor);
  Dem dem{o};
  int c0, r0, c1, r1;
  ASSERT_TRUE(dem.cell_of(2.0, 0.0, c0, r0));
  ASSERT_TRUE(dem.cell_of(10.5, 0.0, c1, r1));
  EXPECT_GT(dem.range(dem.index(c1, r1)), dem.range(dem.index(c0, r0)));
  EXPECT_GT(dem.min_points(dem.index(c0, r0)), dem.min_points(dem.index(c1, r1)));
}

TEST(Dem, FlatNoisyGroundIsGround) {
  SyntheticScene scene;
  scene.noise_base_m = 0.02;
  const PointCloud cloud = make_synthetic_cloud(scene);
  Dem dem;
  build_dem(cloud, DemOptions{}, dem);
  EXPECT_TRUE(dem.ground().fitted);
  EXPECT_NEAR(dem.ground().c, 0.0, 0.01);
  EXPECT_LT(dem.ground().tilt_deg(), 0.1);
  EXPECT_EQ(dem.count(CellState::kObstacle), 0);
  const int aoi = dem.count(CellState::kGround) + dem.count(CellState::kUnknown);
  EXPECT_GT(dem.count(CellState::kGround), 0.97 * aoi);
  // Height statistics of a ground cell.
  int col, row;
  ASSERT_TRUE(dem.cell_of(3.0, 1.0, col, row));
  const CellStats& s = dem.stats(dem.index(col, row));
  EXPECT_GT(s.count, 5);
  EXPECT_NEAR(s.mean_z(), 0.0, 0.03);
  EXPECT_GT(s.spread_m(), 0.005);
  EXPECT_LT(s.spread_m(), 0.05);
  EXPECT_GE(s.max_z, s.max2_z);
  EXPECT_LE(s.min_z, s.mean_z());
}

TEST(Dem, BoxesAndCylindersMarkTheirCells) {
  SyntheticScene scene;
  scene.boxes = {box_at(5.0, 1.5, 1.2, 0.8, 1.0, 30), box_at(-6.0, -1.0, 0.6, 0.6, 0.4, 0),
                 box_at(9.0, 0.5, 1.0, 1.0, 1.5, -20)};
  scene.cylinders = {{{3.0, -2.0, 0.0}, 0.25, 1.8}};
  const PointCloud cloud = make_synthetic_cloud(scene);
  Dem dem;
  build_dem(cloud, DemOptions{}, dem);
  std::vector<Cuboid> all = scene.boxes;
  all.push_back(box_at(3.0, -2.0, 0.5, 0.5, 1.8, 0));
  const CellCheck r = check_cells(dem, all, 0.1, 0.25);
  EXPECT_GT(r.inside, 100);
  EXPECT_EQ(r.inside_obstacle, r.inside);
  EXPECT_EQ(r.false_obstacle, 0);
  // The box top's height above the ground.
  int col, row;
  ASSERT_TRUE(dem.cell_of(5.0, 1.5, col, row));
  EXPECT_NEAR(dem.height(dem.index(col, row)), 1.0, 0.05);
  // The shadow behind the tall box is not observed.
  ASSERT_TRUE(dem.cell_of(10.0, 0.55, col, row));
  EXPECT_EQ(dem.state(dem.index(col, row)), CellState::kUnknown);
}

TEST(Dem, TiltedGroundIsFittedAndBoxesStillFound) {
  SyntheticScene scene;
  scene.ground = {std::tan(2.0 * kDeg), -std::tan(1.0 * kDeg), 0.06};
  auto on_ground = [&](double x, double y) { return scene.ground[0] * x + scene.ground[1] * y + scene.ground[2]; };
  scene.boxes = {box_at(6.0, -1.0, 1.0, 1.0, 0.6, 10, on_ground(6.0, -1.0)),
                 box_at(-4.0, 2.0, 0.8, 0.5, 1.2, 45, on_ground(-4.0, 2.0))};
  scene.noise_base_m = 0.02;
  const PointCloud cloud = make_synthetic_cloud(scene);
  Dem dem;
  build_dem(cloud, DemOptions{}, dem);
  const GroundModel& g = dem.ground();
  EXPECT_TRUE(g.fitted);
  EXPECT_NEAR(g.a, scene.ground[0], 0.002);
  EXPECT_NEAR(g.b, scene.ground[1], 0.002);
  EXPECT_NEAR(g.c, scene.ground[2], 0.01);
  EXPECT_NEAR(g.height_at(10, 0), on_ground(10, 0), 0.02);
  // The footprints are slightly slanted boxes on a slanted floor: compare in the ground plane.
  const CellCheck r = check_cells(dem, scene.boxes, 0.1, 0.3);
  EXPECT_EQ(r.inside_obstacle, r.inside);
  EXPECT_EQ(r.false_obstacle, 0);
  // Without the fit (a flat-ground assumption), the raised far floor would be obstacles.
  DemOptions flat;
  flat.ground.max_tilt_deg = 0.0;
  flat.ground.max_offset_m = 1e-6;
  flat.measure_noise = false;  // it would take the slope for noise
  Dem dem_flat;
  build_dem(cloud, flat, dem_flat);
  EXPECT_GT(check_cells(dem_flat, scene.boxes, 0.1, 0.3).false_obstacle, 50);
}

TEST(Dem, RangeDependentThresholdAbsorbsGrowingDepthNoise) {
  SyntheticScene scene;
  scene.noise_base_m = 0.01;
  scene.noise_quad_per_m = 0.002;  // 0.3 m along the ray at 12 m, 0.11 m in height
  scene.boxes = {box_at(9.5, 0.0, 0.8, 0.8, 0.8, 0), box_at(3.0, 2.0, 0.5, 0.5, 0.3, 0)};
  const PointCloud cloud = make_synthetic_cloud(scene);
  DemOptions o;
  o.noise_base_m = 0.01;
  o.noise_quad_per_m = 0.002;  // the noise model of this "stereo"
  Dem dem;
  build_dem(cloud, o, dem);
  const CellCheck r = check_cells(dem, scene.boxes, 0.1, 0.6);
  EXPECT_GE(r.inside_obstacle, 0.9 * r.inside);
  EXPECT_EQ(r.false_obstacle, 0);
  // A fixed near-range threshold everywhere turns the noisy far floor into obstacles.
  DemOptions fixed = o;  // a naive DEM: one threshold, no cell-mean test, no clean-up
  fixed.obstacle_sigmas = 0.0;
  fixed.mean_sigmas = 0.0;
  fixed.measure_noise = false;
  fixed.open_min_neighbors = 0;
  fixed.obstacle_min_fraction = 0.05;
  Dem dem_fixed;
  build_dem(cloud, fixed, dem_fixed);
  EXPECT_GT(check_cells(dem_fixed, scene.boxes, 0.1, 0.6).false_obstacle, 20);
}

TEST(Dem, NoiseIsMeasuredOnTheFloorNotOnTheRacksOfANarrowAisle) {
  // A 2.6 m aisle between two 2.5 m racks: beyond 2 m from the rig the racks fill most of each
  // range ring's cells inside the area. A person stands in the aisle 5 m out.
  SyntheticScene scene;
  scene.noise_base_m = 0.01;
  scene.boxes = {box_at(0.0, 2.6, 23.0, 2.6, 2.5, 0), box_at(0.0, -2.6, 23.0, 2.6, 2.5, 0)};
  scene.cylinders = {{{5.0, 0.0, 0.0}, 0.25, 1.8}};
  const PointCloud cloud = make_synthetic_cloud(scene);
  int col, row;
  auto person_cells = [&](const Dem& dem) {
    int n = 0;
    for (double x = 4.85; x <= 5.15; x += 0.1)
      for (double y = -0.15; y <= 0.15; y += 0.1)
        if (dem.cell_of(x, y, col, row) && dem.state(dem.index(col, row)) == CellState::kObstacle)
          ++n;
    return n;
  };
  Dem dem;
  build_dem(cloud, DemOptions{}, dem);
  ASSERT_TRUE(dem.cell_of(5.0, 0.0, col, row));
  EXPECT_LT(dem.sigma(dem.index(col, row)), 0.1);  // the floor's noise, not the racks' spread
  EXPECT_GE(person_cells(dem), 12);
  ASSERT_TRUE(dem.cell_of(5.0, 1.8, col, row));  // a rack is still an obstacle
  EXPECT_EQ(dem.state(dem.index(col, row)), CellState::kObstacle);
  // Every observed cell measuring the noise, the racks' spread raises the thresholds over the
  // person; so it does when the floor-like cells must be fewer than a tenth of the ring.
  for (const auto& [max_mean, fraction] : {std::pair{0.0, 0.5}, std::pair{0.3, 0.1}}) {
    DemOptions all_cells;
    all_cells.noise_max_mean_m = max_mean;
    all_cells.noise_min_floor_fraction = fraction;
    Dem dem_all;
    build_dem(cloud, all_cells, dem_all);
    ASSERT_TRUE(dem_all.cell_of(5.0, 0.0, col, row));
    EXPECT_GT(dem_all.sigma(dem_all.index(col, row)), 0.5);
    EXPECT_EQ(person_cells(dem_all), 0);
  }
}

TEST(Dem, ARingWithoutFloorTakesTheNearerRingsNoise) {
  // The same aisle, noisier than the DEM's model, its floor textureless (no point) 5.5-7.2 m out
  // on both sides: the range ring 7.5-8 m from the cameras holds rack cells only.
  SyntheticScene scene;
  scene.noise_base_m = 0.06;
  scene.boxes = {box_at(0.0, 2.6, 23.0, 2.6, 2.5, 0), box_at(0.0, -2.6, 23.0, 2.6, 2.5, 0)};
  scene.holes.push_back({5.5, 7.2, -1.3, 1.3});
  scene.holes.push_back({-7.2, -5.5, -1.3, 1.3});
  const PointCloud cloud = make_synthetic_cloud(scene);
  DemOptions o;
  auto ring_of = [&](const Dem& dem, double x) {
    int col, row;
    EXPECT_TRUE(dem.cell_of(x, 0.0, col, row));
    return static_cast<std::size_t>((dem.range(dem.index(col, row)) - o.camera_height_m) /
                                    o.noise_ring_m);
  };
  Dem dem;
  build_dem(cloud, o, dem);
  const std::size_t bare = ring_of(dem, 6.3), near = ring_of(dem, 4.0);
  ASSERT_LT(bare, dem.measured_sigma().size());
  ASSERT_LT(near, bare);
  EXPECT_GT(dem.measured_sigma()[near], 0.0f);
  EXPECT_GE(dem.measured_sigma()[bare], dem.measured_sigma()[near]);
  for (std::size_t k = 1; k <= bare; ++k)
    EXPECT_GE(dem.measured_sigma()[k], dem.measured_sigma()[k - 1]);
  // Off, the bare ring measures nothing and falls back to the model.
  o.noise_nondecreasing = false;
  Dem dem_off;
  build_dem(cloud, o, dem_off);
  EXPECT_EQ(dem_off.measured_sigma()[bare], 0.0f);
}

TEST(Dem, PooledTestFindsAPalletLowerThanOnePointsNoise) {
  // A single pallet (1.2 x 0.8 x 0.14 m) 5 m out, where one point's height noise (0.03 m) puts
  // the point and cell-mean thresholds above it; the pooled test finds its middle and leaves the
  // equally noisy floor alone.
  SyntheticScene scene;
  scene.noise_base_m = 0.01;
  scene.noise_quad_per_m = 0.0008;
  const Cuboid pallet = box_at(5.0, 1.5, 1.2, 0.8, 0.14, 0);
  scene.boxes = {pallet};
  const PointCloud cloud = make_synthetic_cloud(scene);
  DemOptions o;
  o.obstacle_sigmas = 8.0;  // as the pipeline runs it
  o.pool_radius_cells = 0;
  Dem dem;
  build_dem(cloud, o, dem);
  EXPECT_LT(check_cells(dem, {pallet}, 0.2, 0.3).inside_obstacle, 3);
  o.pool_radius_cells = DemOptions{}.pool_radius_cells;
  build_dem(cloud, o, dem);
  const CellCheck r = check_cells(dem, {pallet}, 0.2, 0.3);
  EXPECT_GE(r.inside_obstacle, 8);  // a cluster's worth (detect.cluster.min_cells)
  EXPECT_EQ(r.false_obstacle, 0);
}

TEST(Dem, SparseFarCellsAreObservedWithFewerPoints) {
  SyntheticScene scene;
  scene.grid_half_size = 160;  // a coarse cloud: a few points per far cell
  const PointCloud cloud = make_synthetic_cloud(scene);
  Dem dem;
  DemOptions o;
  o.ground_fill_min_neighbors = 0;  // keep the empty cells unknown here
  build_dem(cloud, o, dem);
  int far_cells = 0, far_ground = 0, far_unknown_with_points = 0;
  for (int i = 0; i < dem.num_cells(); ++i) {
    if (!dem.in_aoi(i) || dem.cell_center(i).norm() < 8.0) continue;
    const int count = dem.stats(i).count;
    if (count >= 2) {
      ++far_cells;
      far_ground += dem.state(i) == CellState::kGround;
      EXPECT_LT(count, 6);  // fewer than a near cell needs
    } else {
      EXPECT_EQ(dem.state(i), CellState::kUnknown);
      far_unknown_with_points += count;
    }
  }
  EXPECT_GT(far_cells, 100);
  EXPECT_EQ(far_ground, far_cells);
  EXPECT_EQ(dem.count(CellState::kObstacle), 0);
  // With the ground fill, empty cells inside observed floor become ground.
  const int unknown = dem.count(CellState::kUnknown);
  build_dem(cloud, DemOptions{}, dem);
  EXPECT_LT(dem.count(CellState::kUnknown), unknown);
  EXPECT_EQ(dem.count(CellState::kObstacle), 0);
}

TEST(Dem, IsolatedNoiseCellsAreRemoved) {
  SyntheticScene scene;
  PointCloud cloud = make_synthetic_cloud(scene);
  for (int k = 0; k < 6; ++k) {  // a burst of mismatches in one cell
    CloudPoint p;
    p.p_vehicle = {4.05f, 2.05f, 1.0f + 0.01f * k};
    cloud.points.push_back(p);
  }
  Dem dem;
  build_dem(cloud, DemOptions{}, dem);
  int col, row;
  ASSERT_TRUE(dem.cell_of(4.05, 2.05, col, row));
  const int i = dem.index(col, row);
  EXPECT_EQ(dem.state(i), CellState::kGround);
  EXPECT_EQ(dem.stats(i).above, 6);
  DemOptions keep;
  keep.min_obstacle_neighbors = 0;
  keep.open_min_neighbors = 0;
  build_dem(cloud, keep, dem);
  EXPECT_EQ(dem.state(i), CellState::kObstacle);
}

TEST(Dem, ObstaclesHiddenBehindATallerOneBecomeUnknown) {
  // A 3 m wall at x = 6 m, and a patch of points 1 m behind it at 1 m height: from 4.5 m up at
  // the origin the line of sight over the wall is at 2.6 m there, so those points cannot have
  // been seen (range noise smeared behind the wall). A person behind a low pallet is seen.
  SyntheticScene scene;
  scene.boxes = {box_at(6.0, 0.0, 0.3, 3.0, 3.0, 0), box_at(-4.0, 0.0, 0.6, 0.8, 0.6, 0)};
  scene.cylinders = {{{-5.0, 0.0, 0.0}, 0.25, 1.8}};
  PointCloud cloud = make_synthetic_cloud(scene);
  for (int i = 0; i < 5; ++i)
    for (int j = 0; j < 5; ++j)
      for (int k = 0; k < 4; ++k) {
        CloudPoint p;
        p.p_vehicle = {7.0f + 0.1f * i, -0.25f + 0.1f * j, 1.0f + 0.02f * k};
        cloud.points.push_back(p);
      }
  DemOptions o;
  o.occlusion_check = false;
  Dem dem;
  build_dem(cloud, o, dem);
  int col, row;
  ASSERT_TRUE(dem.cell_of(7.25, 0.05, col, row));
  const int behind = dem.index(col, row);
  EXPECT_EQ(dem.state(behind), CellState::kObstacle);
  EXPECT_TRUE(std::isnan(dem.occlusion_slack(behind)));  // no check, no slack
  o.occlusion_check = true;
  build_dem(cloud, o, dem);
  EXPECT_EQ(dem.state(behind), CellState::kUnknown);
  ASSERT_TRUE(dem.cell_of(6.0, 0.05, col, row));  // the wall itself stays
  EXPECT_EQ(dem.state(dem.index(col, row)), CellState::kObstacle);
  ASSERT_TRUE(dem.cell_of(-5.0, 0.05, col, row));  // so does the person behind the pallet
  EXPECT_EQ(dem.state(dem.index(col, row)), CellState::kObstacle);
  EXPECT_NEAR(dem.height(dem.index(col, row)), 1.8, 0.1);
  // The person's near side rises far above the line of sight over the pallet; their farther
  // cells lie behind their own near ones. The wall's face meets no nearer obstacle; the hidden
  // cell and the floor have no slack.
  float person_rise = 0;
  for (double x = -4.75; x > -5.3; x -= 0.1)
    if (dem.cell_of(x, 0.05, col, row) && dem.state(dem.index(col, row)) == CellState::kObstacle)
      person_rise = std::max(person_rise, dem.occlusion_slack(dem.index(col, row)));
  EXPECT_GT(person_rise, 1.0);
  EXPECT_LT(person_rise, 1.8);
  ASSERT_TRUE(dem.cell_of(5.9, 0.05, col, row));
  EXPECT_EQ(dem.occlusion_slack(dem.index(col, row)), std::numeric_limits<float>::infinity());
  EXPECT_TRUE(std::isnan(dem.occlusion_slack(behind)));
  ASSERT_TRUE(dem.cell_of(2.0, 2.0, col, row));
  EXPECT_EQ(dem.state(dem.index(col, row)), CellState::kGround);
  EXPECT_TRUE(std::isnan(dem.occlusion_slack(dem.index(col, row))));
}

TEST(Dem, GroundFitIgnoresLargeObstaclesAndFallsBackToTheSeed) {
  SyntheticScene scene;
  for (int k = 0; k < 6; ++k) scene.boxes.push_back(box_at(-8.0 + 3.0 * k, 2.4, 2.5, 1.2, 0.25, 0));
  scene.boxes.push_back(box_at(4.0, -2.5, 5.0, 2.0, 0.2, 0));  // a wide low platform
  const PointCloud cloud = make_synthetic_cloud(scene);
  Dem dem;
  build_dem(cloud, DemOptions{}, dem);
  EXPECT_TRUE(dem.ground().fitted);
  EXPECT_NEAR(dem.ground().c, 0.0, 0.01);
  EXPECT_LT(dem.ground().tilt_deg(), 0.1);

  PointCloud few;
  few.points.assign(cloud.points.begin(), cloud.points.begin() + 20);
  DemOptions o;
  o.ground.seed_plane = {0.0, 0.0, 0.02};
  build_dem(few, o, dem);
  EXPECT_FALSE(dem.ground().fitted);
  EXPECT_DOUBLE_EQ(dem.ground().c, 0.02);
}

TEST(Dem, DeterministicAndReusable) {
  SyntheticScene scene;
  scene.boxes = {box_at(5.0, 1.5, 1.2, 0.8, 1.0, 30)};
  scene.noise_base_m = 0.03;
  const PointCloud cloud = make_synthetic_cloud(scene);
  Dem a, b;
  build_dem(cloud, DemOptions{}, a);
  build_dem(PointCloud{}, DemOptions{}, b);  // an empty frame first: everything unknown
  EXPECT_EQ(b.count(CellState::kGround), 0);
  EXPECT_EQ(b.count(CellState::kObstacle), 0);
  build_dem(cloud, DemOptions{}, b);
  EXPECT_EQ(a.states(), b.states());
  EXPECT_EQ(a.heights(), b.heights());
  EXPECT_DOUBLE_EQ(a.ground().a, b.ground().a);
  EXPECT_DOUBLE_EQ(a.ground().c, b.ground().c);
}

TEST(Dem, ParallelBinningMatchesSerial) {
  SyntheticScene scene;
  scene.boxes = {box_at(5.0, 1.5, 1.2, 0.8, 1.0, 30), box_at(-6.0, -1.0, 0.6, 0.6, 0.4, 0)};
  scene.noise_base_m = 0.03;
  const PointCloud cloud = make_synthetic_cloud(scene);
  DemOptions serial;
  serial.bin_parts = 1;
  Dem a, b;
  build_dem(cloud, serial, a);
  for (const int parts : {2, 5}) {
    DemOptions o;
    o.bin_parts = parts;
    build_dem(cloud, o, b);
    EXPECT_EQ(a.states(), b.states()) << parts;
    for (int i = 0; i < a.num_cells(); ++i) {
      ASSERT_EQ(a.stats(i).count, b.stats(i).count);
      ASSERT_EQ(a.stats(i).above, b.stats(i).above);
      ASSERT_EQ(a.stats(i).max_z, b.stats(i).max_z);
      ASSERT_EQ(a.stats(i).max2_z, b.stats(i).max2_z);
      ASSERT_NEAR(a.stats(i).sum_z, b.stats(i).sum_z, 1e-3);
    }
  }
}

// Binning takes the points four at a time: where a point stands in the cloud must not matter.
TEST(Dem, BinningDoesNotDependOnWhereAPointStandsInTheCloud) {
  SyntheticScene scene;
  scene.boxes = {box_at(5.0, 1.5, 1.2, 0.8, 1.0, 30), box_at(-6.0, -1.0, 0.6, 0.6, 0.4, 0)};
  scene.noise_base_m = 0.03;
  const PointCloud cloud = make_synthetic_cloud(scene);
  Dem a, b;
  build_dem(cloud, DemOptions{}, a);
  CloudPoint nan_point;
  nan_point.p_vehicle.setConstant(std::numeric_limits<float>::quiet_NaN());
  for (const int shift : {1, 2, 3}) {
    PointCloud shifted;
    shifted.points.assign(shift, nan_point);  // ignored, but they move every other point
    shifted.points.insert(shifted.points.end(), cloud.points.begin(), cloud.points.end());
    build_dem(shifted, DemOptions{}, b);
    EXPECT_EQ(a.states(), b.states()) << shift;
    for (int i = 0; i < a.num_cells(); ++i) {
      const CellStats &p = a.stats(i), &q = b.stats(i);
      ASSERT_EQ(p.count, q.count) << i;
      ASSERT_EQ(p.above, q.above) << i;
      ASSERT_EQ(p.min_z, q.min_z) << i;
      ASSERT_EQ(p.max_z, q.max_z) << i;
      ASSERT_EQ(p.max2_z, q.max2_z) << i;
      ASSERT_EQ(p.sum_z, q.sum_z) << i;  // same points in the same order: the same sums
      ASSERT_EQ(p.sum_zz, q.sum_zz) << i;
    }
  }
}

TEST(Dem, BinningDropsPointsOffTheGridOrOutsideTheHeightBand) {
  constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
  const DemOptions o;  // grid x in [-12, 12), y in [-5, 5) m
  const float low = static_cast<float>(o.min_z_m), high = static_cast<float>(o.max_z_m);
  const std::vector<Eigen::Vector3f> dropped = {
      {kNaN, 0.02f, 0.0f},      {-8.0f, kNaN, 0.0f},  {-8.0f, 0.02f, kNaN},
      {-12.001f, 0.02f, 0.0f},  // just before column 0 (classified there): not truncated into it
      {12.0f, 0.02f, 0.0f},     {-8.0f, 5.0f, 0.0f},  {-8.0f, -5.001f, 0.0f},
      {-8.0f, 0.02f, low - 0.01f}, {-8.0f, 0.02f, high + 0.01f}};
  const Eigen::Vector3f kept(-11.98f, 0.02f, 0.1f);  // column 0, row 50
  // Each dropped point, and the kept one, in every position of a group of four or eight, on
  // each instruction set.
  for (int lead = 0; lead < 24; ++lead) {
    set_dem_simd(static_cast<DemSimd>(lead % 3 + 1));
    PointCloud cloud;
    for (int k = 0; k < lead; ++k) cloud.points.push_back({{kNaN, kNaN, kNaN}});
    for (const Eigen::Vector3f& p : dropped) {
      cloud.points.push_back({p});
      cloud.points.push_back({kept});
    }
    Dem dem;
    build_dem(cloud, o, dem);
    int total = 0;
    for (int i = 0; i < dem.num_cells(); ++i) total += dem.stats(i).count;
    EXPECT_EQ(total, static_cast<int>(dropped.size())) << lead;
    const CellStats& s = dem.stats(dem.index(0, 50));
    EXPECT_EQ(s.count, static_cast<int>(dropped.size())) << lead;
    EXPECT_EQ(s.max_z, 0.1f);
  }
  set_dem_simd(DemSimd::kBest);
}

// The binning's scalar, SSE4.1 and AVX2 loops (and the RANSAC scoring's, and the AVX2 build of
// the later stages) give the same cells and ground, bit for bit: on a scene with
// objects, on a tilted seed plane (its arithmetic is part of the height band test) and with
// points on cell borders, off the grid, infinite or NaN, at every offset in a SIMD group.
TEST(Dem, EveryInstructionSetBinsTheSame) {
  SyntheticScene scene;
  scene.boxes = {box_at(5.0, 1.5, 1.2, 0.8, 1.0, 30), box_at(-6.0, -1.0, 0.6, 0.6, 0.4, 0)};
  scene.cylinders = {{{2.0, -1.5, 0.0}, 0.25, 1.7}};
  scene.noise_base_m = 0.03;
  PointCloud cloud = make_synthetic_cloud(scene);
  constexpr float kInf = std::numeric_limits<float>::infinity();
  constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
  const std::vector<Eigen::Vector3f> odd = {
      {kNaN, 0.0f, 0.0f}, {0.0f, kInf, 0.0f}, {-kInf, 0.0f, 0.0f}, {1.0f, 1.0f, kInf},
      {-12.0f, -5.0f, 0.0f}, {12.0f, 0.0f, 0.0f}, {11.9999f, 4.9999f, 0.2f}, {0.1f, 0.2f, 0.3f},
      {-0.0f, -0.0f, -0.0f}, {3.0f, 1.0f, -1.0f}, {3.0f, 1.0f, 3.5f}, {1e30f, -1e30f, 0.0f}};
  for (std::size_t k = 0; k < odd.size(); ++k)
    cloud.points.insert(cloud.points.begin() + static_cast<std::ptrdiff_t>(k * 997 % cloud.size()),
                        CloudPoint{odd[k]});
  cloud.points.resize(cloud.points.size() / 8 * 8 + 5);  // a scalar tail too
  DemOptions tilted;
  tilted.ground.seed_plane = {0.01, -0.02, 0.05};
  for (const DemOptions& o : {DemOptions{}, tilted}) {
    Dem ref, dem;
    set_dem_simd(DemSimd::kScalar);
    build_dem(cloud, o, ref);
    for (const DemSimd simd : {DemSimd::kSse41, DemSimd::kAvx2, DemSimd::kBest}) {
      set_dem_simd(simd);
      build_dem(cloud, o, dem);
      EXPECT_EQ(ref.states(), dem.states()) << static_cast<int>(simd);
      EXPECT_EQ(ref.heights(), dem.heights());
      EXPECT_EQ(ref.ground().a, dem.ground().a);  // the RANSAC scoring has SIMD paths too
      EXPECT_EQ(ref.ground().b, dem.ground().b);
      EXPECT_EQ(ref.ground().c, dem.ground().c);
      EXPECT_EQ(ref.ground().inliers, dem.ground().inliers);
      for (int i = 0; i < ref.num_cells(); ++i) {
        const CellStats &p = ref.stats(i), &q = dem.stats(i);
        ASSERT_EQ(p.count, q.count) << i;
        ASSERT_EQ(p.above, q.above) << i;
        ASSERT_EQ(p.min_z, q.min_z) << i;
        ASSERT_EQ(p.max_z, q.max_z) << i;
        ASSERT_EQ(p.max2_z, q.max2_z) << i;
        ASSERT_EQ(p.sum_z, q.sum_z) << i;
        ASSERT_EQ(p.sum_zz, q.sum_zz) << i;
        ASSERT_EQ(ref.sigma(i), dem.sigma(i)) << i;  // the later stages have an AVX2 build too
        ASSERT_EQ(ref.threshold(i), dem.threshold(i)) << i;
      }
    }
  }
  set_dem_simd(DemSimd::kBest);
}

TEST(Dem, OptionsCheckLoadAndRig) {
  DemOptions o;
  EXPECT_NO_THROW(check_options(o));
  o.cell_size_m = 0.0;
  EXPECT_THROW(check_options(o), Error);
  o = {};
  o.pool_radius_cells = 6;
  EXPECT_THROW(check_options(o), Error);
  o = {};
  o.pool_height_m = 0;
  EXPECT_THROW(check_options(o), Error);
  o = {};
  o.noise_max_mean_m = -0.1;
  EXPECT_THROW(check_options(o), Error);
  o = {};
  o.noise_min_floor_fraction = 1.5;
  EXPECT_THROW(check_options(o), Error);
  try {
    DemOptions p;
    load_options(YAML::Load("ground: {max_tilt_deg: 45}"), p, "dem.yaml");
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("ground.max_tilt_deg"), std::string::npos) << e.what();
  }
  DemOptions p;
  p.cell_size_m = 0.2;
  p.ground.seed = 5;
  DemOptions q;
  load_options(YAML::Load(dump_options(p)), q);
  EXPECT_DOUBLE_EQ(q.cell_size_m, 0.2);
  EXPECT_EQ(q.ground.seed, 5);
  EXPECT_THROW(load_options(YAML::Load("cell_size: 0.1"), q), Error);

  // The default body (x in [-1.6, 0.8], y in [-0.6, 0.6], 2.2 m tall) under cameras at 4.5 m,
  // y = +-0.15: its shadow scales by 4.5 / 2.3 about each camera.
  const DemOptions r = dem_options_for_rig(default_forklift_rig());
  const double s = 4.5 / 2.3;
  EXPECT_NEAR(r.camera_height_m, 4.5, 1e-9);
  EXPECT_NEAR(r.ego_box_m[0], -1.6, 1e-9);
  EXPECT_NEAR(r.ego_box_m[3], 0.6, 1e-9);
  EXPECT_NEAR(r.ego_shadow_m[0], -1.6 * s, 1e-6);
  EXPECT_NEAR(r.ego_shadow_m[1], 0.8 * s, 1e-6);
  EXPECT_NEAR(r.ego_shadow_m[2], 0.15 + (-0.6 - 0.15) * s, 1e-6);  // the far camera's shadow
  EXPECT_NEAR(r.ego_shadow_m[3], -0.15 + (0.6 + 0.15) * s, 1e-6);
}

}  // namespace
}  // namespace omni
