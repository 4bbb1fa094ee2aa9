#include "omni/detect/dem_obstacles.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "omni/dem/synthetic_cloud.hpp"

namespace omni {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kDeg = kPi / 180.0;

Cuboid box_at(double x, double y, double l, double w, double h, double yaw_deg) {
  Cuboid c;
  c.center = {x, y, h / 2};
  c.size = {l, w, h};
  c.yaw = yaw_deg * kDeg;
  return c;
}

Dem dem_of(const SyntheticScene& scene, const DemOptions& o = {}) {
  Dem dem;
  build_dem(make_synthetic_cloud(scene), o, dem);
  return dem;
}

// A DEM with every area cell ground and the cells whose centres satisfy `inside` obstacles.
template <class F>
Dem painted(F inside, float height = 1.0f) {
  Dem dem{DemOptions{}};
  for (int i = 0; i < dem.num_cells(); ++i) {
    if (!dem.in_aoi(i)) continue;
    const Eigen::Vector2d p = dem.cell_center(i);
    const bool obstacle = inside(p.x(), p.y());
    dem.set_state(i, obstacle ? CellState::kObstacle : CellState::kGround);
    dem.set_height(i, obstacle ? height : 0.0f);
  }
  return dem;
}

// Yaw difference modulo pi (a rectangle's heading is ambiguous by half a turn).
double yaw_error(double a, double b) {
  double d = std::fmod(std::abs(a - b), kPi);
  return std::min(d, kPi - d);
}

bool polygon_contains(const std::vector<Eigen::Vector2d>& poly, const Eigen::Vector2d& p) {
  bool in = false;
  for (std::size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
    const Eigen::Vector2d &a = poly[i], &b = poly[j];
    if ((a.y() > p.y()) != (b.y() > p.y()) &&
        p.x() < (b.x() - a.x()) * (p.y() - a.y()) / (b.y() - a.y()) + a.x())
      in = !in;
  }
  return in;
}

double signed_area(const std::vector<Eigen::Vector2d>& poly) {
  double a = 0;
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const auto &p = poly[i], &q = poly[(i + 1) % poly.size()];
    a += p.x() * q.y() - p.y() * q.x();
  }
  return a / 2;
}

// The obstacle whose cuboid centre is nearest (x, y).
const Obstacle* nearest(const std::vector<Obstacle>& obs, double x, double y) {
  const Obstacle* best = nullptr;
  double bd = 1e9;
  for (const Obstacle& o : obs) {
    const double d = (o.cuboid.center.head<2>() - Eigen::Vector2d(x, y)).norm();
    if (d < bd) {
      bd = d;
      best = &o;
    }
  }
  return best;
}

TEST(DemObstacles, AClusterCutByTheClassifiedRegionsEdgeIsClipped) {
  // Painted over the whole classified region (area 11 x 4 m and the 1 m margin): a box reaching
  // past the grid's end at x = 12 m, one across the area's edge at y = -4 m (the margin's part is
  // clustered apart), one well inside, and one that ends inside the area but 2 m high beside a
  // low box in the margin (no part of it: beyond the height step); one up to the area's edge
  // with unknown cells beyond and one with ground beyond.
  Dem dem{DemOptions{}};
  for (int i = 0; i < dem.num_cells(); ++i) {
    if (!dem.classified(i)) continue;
    const Eigen::Vector2d p = dem.cell_center(i);
    const bool far = p.x() > 9.0 && std::abs(p.y()) < 0.5;
    const bool across = std::abs(p.x()) < 0.6 && p.y() < -3.4;
    const bool inside = p.x() > 3.0 && p.x() < 4.0 && p.y() > 1.0 && p.y() < 2.0;
    const bool tall = std::abs(p.x() + 5.0) < 0.5 && p.y() > 2.7 && dem.in_aoi(i);
    const bool low = std::abs(p.x() + 5.0) < 0.5 && p.y() > 2.7 && !dem.in_aoi(i);
    // Up to the area's edge at y = 4 m with nothing seen beyond (unknown), or with ground beyond.
    const bool unseen = std::abs(p.x()) < 0.6 && p.y() > 3.4;
    const bool ends = std::abs(p.x() - 5.5) < 0.5 && p.y() > 3.1 && dem.in_aoi(i);
    const bool obstacle = far || across || inside || tall || low || (unseen && dem.in_aoi(i)) || ends;
    dem.set_state(i, obstacle ? CellState::kObstacle
                     : unseen ? CellState::kUnknown
                              : CellState::kGround);
    dem.set_height(i, tall ? 2.0f : obstacle ? 1.0f : 0.0f);
  }
  const std::vector<Obstacle> obs = detect_dem_obstacles(dem, DetectOptions{});
  ASSERT_EQ(obs.size(), 6u);
  EXPECT_TRUE(nearest(obs, 0.0, 3.7)->clipped);
  EXPECT_FALSE(nearest(obs, 5.5, 3.3)->clipped);
  EXPECT_TRUE(nearest(obs, 10.5, 0.0)->clipped);
  EXPECT_TRUE(nearest(obs, 0.0, -3.7)->clipped);
  EXPECT_FALSE(nearest(obs, 3.5, 1.5)->clipped);
  EXPECT_FALSE(nearest(obs, -5.0, 3.0)->clipped);
}

TEST(DemClusters, PaintedRectangleGivesItsExactCuboid) {
  const Dem dem = painted([](double x, double y) { return x > 5.0 && x < 6.0 && y > 1.0 && y < 1.5; });
  DemClusters cl;
  DemClusterOptions o;
  o.footprint_inset_m = 0.0;  // the painted cells are the object
  cluster_dem(dem, o, cl);
  ASSERT_EQ(cl.clusters.size(), 1u);
  const Cuboid& c = cl.clusters[0].cuboid;
  EXPECT_NEAR(c.center.x(), 5.5, 1e-9);
  EXPECT_NEAR(c.center.y(), 1.25, 1e-9);
  EXPECT_NEAR(c.center.z(), 0.5, 1e-6);
  EXPECT_NEAR(c.size.x(), 1.0, 1e-9);
  EXPECT_NEAR(c.size.y(), 0.5, 1e-9);
  EXPECT_NEAR(c.size.z(), 1.0, 1e-6);
  EXPECT_NEAR(yaw_error(c.yaw, 0.0), 0.0, 1e-9);
  EXPECT_EQ(cl.clusters[0].num_cells(), 50);
  for (int k = cl.clusters[0].begin; k < cl.clusters[0].end; ++k) EXPECT_EQ(cl.label[cl.cells[k]], 0);
}

TEST(DemClusters, PaintedRotatedRectangleGivesItsYaw) {
  for (const double yaw_deg : {-60.0, -20.0, 15.0, 35.0, 80.0}) {
    const Cuboid truth = box_at(-5.0, 1.0, 2.0, 0.8, 1.0, yaw_deg);
    const Dem dem = painted([&](double x, double y) { return truth.footprint_contains({x, y}); });
    DemClusters cl;
    DemClusterOptions o;
    o.footprint_inset_m = 0.0;
    cluster_dem(dem, o, cl);
    ASSERT_EQ(cl.clusters.size(), 1u) << yaw_deg;
    const Cuboid& c = cl.clusters[0].cuboid;
    EXPECT_NEAR(c.center.x(), truth.center.x(), 0.1) << yaw_deg;
    EXPECT_NEAR(c.center.y(), truth.center.y(), 0.1) << yaw_deg;
    EXPECT_NEAR(c.size.x(), 2.0, 0.2) << yaw_deg;
    EXPECT_NEAR(c.size.y(), 0.8, 0.2) << yaw_deg;
    EXPECT_LT(yaw_error(c.yaw, truth.yaw), 4 * kDeg) << yaw_deg;
    EXPECT_GE(c.size.x(), c.size.y());
    EXPECT_GT(c.yaw, -kPi / 2);
    EXPECT_LE(c.yaw, kPi / 2);
  }
}

TEST(DemClusters, SmallAndLowClustersAreDropped) {
  const Dem dem = painted([](double x, double y) {
    return (std::abs(x - 3.05) < 0.06 && std::abs(y - 1.1) < 0.06) ||  // 2 cells
           (std::abs(x - 6.0) < 0.3 && std::abs(y) < 0.3);
  });
  DemClusterOptions o;
  DemClusters cl;
  cluster_dem(dem, o, cl);
  EXPECT_EQ(cl.clusters.size(), 1u);
  o.min_cells = 1;
  cluster_dem(dem, o, cl);
  EXPECT_EQ(cl.clusters.size(), 2u);
  o.min_height_m = 1.5;
  cluster_dem(dem, o, cl);
  EXPECT_EQ(cl.clusters.size(), 0u);
  for (const auto l : cl.label) EXPECT_EQ(l, -1);
}

TEST(DemObstacles, BoxesFromACloudMatchTheirCuboids) {
  SyntheticScene scene;
  scene.noise_base_m = 0.02;
  scene.boxes = {box_at(5.0, 1.5, 1.2, 0.6, 1.0, 30), box_at(-6.0, -1.5, 1.6, 0.8, 1.4, -50),
                 box_at(8.0, -1.0, 2.0, 1.0, 1.2, 5), box_at(-3.0, 2.5, 1.0, 0.5, 0.3, 80)};
  const Dem dem = dem_of(scene);
  const std::vector<Obstacle> obs = detect_dem_obstacles(dem, DetectOptions{});
  ASSERT_EQ(obs.size(), scene.boxes.size());
  for (const Cuboid& truth : scene.boxes) {
    const Obstacle* o = nearest(obs, truth.center.x(), truth.center.y());
    ASSERT_NE(o, nullptr);
    const Cuboid& c = o->cuboid;
    EXPECT_NEAR(c.center.x(), truth.center.x(), 0.15) << truth.center.transpose();
    EXPECT_NEAR(c.center.y(), truth.center.y(), 0.15) << truth.center.transpose();
    EXPECT_NEAR(c.size.x(), truth.size.x(), 0.25) << truth.center.transpose();
    EXPECT_NEAR(c.size.y(), truth.size.y(), 0.25) << truth.center.transpose();
    EXPECT_NEAR(c.size.z(), truth.size.z(), 0.08) << truth.center.transpose();
    EXPECT_NEAR(c.center.z(), truth.center.z(), 0.05) << truth.center.transpose();
    EXPECT_LT(yaw_error(c.yaw, truth.yaw), 5 * kDeg) << truth.center.transpose();
    EXPECT_EQ(o->source, "dem");
    EXPECT_EQ(o->cls, truth.size.z() > 0.5 ? ObjectClass::kLargeObstacle
                                           : ObjectClass::kSmallObstacle);
    EXPECT_EQ(o->polygon.size(), o->polygon_visible.size());
    EXPECT_GE(o->polygon.size(), 3u);
  }
}

TEST(DemObstacles, PersonSizedCylinderHasAHalfMetreFootprint) {
  SyntheticScene scene;
  scene.noise_base_m = 0.02;
  scene.cylinders = {{{4.0, -2.0, 0.0}, 0.25, 1.8}, {{-7.0, 1.0, 0.0}, 0.25, 1.7}};
  const std::vector<Obstacle> obs = detect_dem_obstacles(dem_of(scene), DetectOptions{});
  ASSERT_EQ(obs.size(), 2u);
  for (const SynthCylinder& cy : scene.cylinders) {
    const Obstacle* o = nearest(obs, cy.base.x(), cy.base.y());
    EXPECT_NEAR(o->cuboid.center.x(), cy.base.x(), 0.12);
    EXPECT_NEAR(o->cuboid.center.y(), cy.base.y(), 0.12);
    EXPECT_GT(o->cuboid.size.x(), 0.35);
    EXPECT_LT(o->cuboid.size.x(), 0.75);
    EXPECT_GT(o->cuboid.size.y(), 0.35);
    EXPECT_LT(o->cuboid.size.y(), 0.75);
    EXPECT_NEAR(o->cuboid.size.z(), cy.height, 0.1);
    EXPECT_EQ(o->cls, ObjectClass::kLargeObstacle);
  }
}

TEST(DemObstacles, GapToleranceSeparatesOrMergesNearbyObjects) {
  SyntheticScene scene;
  // Side by side across the line of sight, 0.3 m apart (y in [0.3, 1.0] and [-0.7, 0.0]).
  scene.boxes = {box_at(5.0, 0.65, 0.8, 0.7, 1.0, 0), box_at(5.0, -0.35, 0.8, 0.7, 1.0, 0)};
  const Dem dem = dem_of(scene);
  DetectOptions o;
  o.cluster.gap_tolerance_cells = 0;
  EXPECT_EQ(detect_dem_obstacles(dem, o).size(), 2u);
  o.cluster.gap_tolerance_cells = 4;
  const auto merged = detect_dem_obstacles(dem, o);
  ASSERT_EQ(merged.size(), 1u);
  EXPECT_NEAR(merged[0].cuboid.center.y(), 0.15, 0.1);
  EXPECT_NEAR(std::max(merged[0].cuboid.size.x(), merged[0].cuboid.size.y()), 1.7, 0.25);
}

TEST(BorderScanner, PolygonHugsTheVisibleSide) {
  SyntheticScene scene;
  scene.boxes = {box_at(6.0, 0.0, 1.0, 1.0, 1.0, 0), box_at(-4.0, 2.0, 1.2, 0.8, 1.2, 30),
                 box_at(3.0, -2.5, 1.5, 0.6, 0.8, -40)};
  const Dem dem = dem_of(scene);
  const std::vector<Obstacle> obs = detect_dem_obstacles(dem, DetectOptions{});
  ASSERT_EQ(obs.size(), 3u);
  const Obstacle& front = *nearest(obs, 6.0, 0.0);
  int visible = 0;
  for (std::size_t i = 0; i < front.polygon.size(); ++i) {
    const Eigen::Vector2d& p = front.polygon[i];
    if (front.polygon_visible[i]) {
      ++visible;
      EXPECT_NEAR(p.x(), 5.5, 0.12) << p.transpose();  // the face towards the cameras
      EXPECT_LT(std::abs(p.y()), 0.62) << p.transpose();
    }
  }
  EXPECT_GE(visible, 2);
  for (const Cuboid& truth : scene.boxes) {
    const Obstacle& o = *nearest(obs, truth.center.x(), truth.center.y());
    EXPECT_GT(signed_area(o.polygon), 0.0);  // counter-clockwise
    EXPECT_TRUE(polygon_contains(o.polygon, truth.center.head<2>()));
    Cuboid grown = truth, shrunk = truth;
    grown.size.head<2>() += Eigen::Vector2d::Constant(0.3);
    shrunk.size.head<2>() -= Eigen::Vector2d::Constant(0.2);
    for (std::size_t i = 0; i < o.polygon.size(); ++i) {
      const Eigen::Vector2d& p = o.polygon[i];
      EXPECT_TRUE(grown.footprint_contains(p)) << p.transpose();  // within a cell or so
      EXPECT_FALSE(shrunk.footprint_contains(p)) << p.transpose();  // on the border
      if (!o.polygon_visible[i]) continue;
      // A visible vertex faces the cameras: just before it, towards the origin, is free space.
      const Eigen::Vector2d before = p - 0.2 * p.normalized();
      EXPECT_FALSE(truth.footprint_contains(before)) << p.transpose();
      EXPECT_LT(p.norm(), truth.center.head<2>().norm() + 0.3);
    }
  }
}

TEST(BorderScanner, ObjectsBehindOthersHaveOccludedDelimiters) {
  SyntheticScene scene;
  scene.boxes = {box_at(4.0, 0.0, 0.4, 0.4, 0.3, 0), box_at(6.5, 0.0, 1.0, 2.0, 1.0, 0)};
  const std::vector<Obstacle> obs = detect_dem_obstacles(dem_of(scene), DetectOptions{});
  ASSERT_EQ(obs.size(), 2u);
  const Obstacle& back = *nearest(obs, 6.5, 0.0);
  int hidden_front = 0, visible_front = 0;
  for (std::size_t i = 0; i < back.polygon.size(); ++i) {
    const Eigen::Vector2d& p = back.polygon[i];
    if (p.x() > 6.3) continue;  // far side
    (back.polygon_visible[i] ? visible_front : hidden_front) += 1;
    if (back.polygon_visible[i]) {
      EXPECT_GT(std::abs(p.y()), 0.15) << p.transpose();
    }
  }
  EXPECT_GE(hidden_front, 1);
  EXPECT_GE(visible_front, 2);
}

TEST(BorderScanner, ClusterAcrossTheRearSeamStaysWhole) {
  // Straddles bearing 180 deg, where the ray angle wraps.
  const Dem dem = painted([](double x, double y) { return x > -7.0 && x < -6.0 && std::abs(y) < 1.0; });
  DemClusters cl;
  cluster_dem(dem, DemClusterOptions{}, cl);
  ASSERT_EQ(cl.clusters.size(), 1u);
  BorderScan bs;
  BorderScanOptions o;
  border_scan(dem, cl, o, bs);
  const BorderPolygon& p = bs.polygons[0];
  EXPECT_NEAR(signed_area(p.points), 2.0, 0.15);
  for (std::size_t i = 0; i < p.points.size(); ++i) {
    EXPECT_LT(p.points[i].x(), -5.99);
    if (p.visible[i]) {
      EXPECT_NEAR(p.points[i].x(), -6.0, 1e-6);
    }
  }
  // Without simplification every ray contributes a vertex on each side.
  o.simplify_tolerance_m = 0;
  border_scan(dem, cl, o, bs);
  EXPECT_GT(bs.polygons[0].points.size(), 2u * 30u);
}

TEST(BorderScanner, TinyClusterFallsBackToItsFootprint) {
  const Dem dem = painted([](double x, double y) { return std::abs(x - 10.0) < 0.06 && std::abs(y - 1.0) < 0.06; });
  DemClusters cl;
  DemClusterOptions co;
  co.min_cells = 1;
  cluster_dem(dem, co, cl);
  ASSERT_EQ(cl.clusters.size(), 1u);
  BorderScan bs;
  BorderScanOptions o;
  o.angle_step_deg = 5.0;  // rays far apart miss it
  border_scan(dem, cl, o, bs);
  ASSERT_EQ(bs.polygons[0].points.size(), 4u);
  EXPECT_GT(signed_area(bs.polygons[0].points), 0.0);
  int visible = 0;
  for (const auto v : bs.polygons[0].visible) visible += v;
  EXPECT_EQ(visible, 3);  // two faces see the origin: three corners
}

TEST(DemObstacles, DetectorReusesBuffersAndIsDeterministic) {
  SyntheticScene scene;
  scene.boxes = {box_at(5.0, 1.5, 1.2, 0.6, 1.0, 30), box_at(-6.0, -1.5, 1.6, 0.8, 1.4, -50)};
  const Dem dem = dem_of(scene);
  DemObstacleDetector det;
  std::vector<Obstacle> a, b;
  det.detect(dem, DetectOptions{}, a);
  det.detect(painted([](double, double) { return false; }), DetectOptions{}, b);
  EXPECT_TRUE(b.empty());
  det.detect(dem, DetectOptions{}, b);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].id, static_cast<std::int64_t>(i));
    EXPECT_EQ(a[i].cuboid.center, b[i].cuboid.center);
    EXPECT_EQ(a[i].polygon, b[i].polygon);
  }
  EXPECT_EQ(det.clusters().clusters.size(), a.size());
}

TEST(DetectOptions, CheckAndLoad) {
  DetectOptions o;
  EXPECT_NO_THROW(check_options(o));
  try {
    load_options(YAML::Load("cluster: {gap_tolerance_cells: 20}"), o, "d.yaml");
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("cluster.gap_tolerance_cells"), std::string::npos);
  }
  DetectOptions p;
  load_options(YAML::Load("border: {angle_step_deg: 1.0}\ncluster: {min_cells: 5}"), p);
  EXPECT_DOUBLE_EQ(p.border.angle_step_deg, 1.0);
  EXPECT_EQ(p.cluster.min_cells, 5);
  EXPECT_THROW(load_options(YAML::Load("border: {step: 1}"), p), Error);
}

}  // namespace
}  // namespace omni
