#include "omni/detect/border_scanner.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <numbers>

#include "omni/detect/grid_ray.hpp"

namespace omni {
namespace {

// A DEM whose area cells are ground, and obstacles 1 m high where `inside` holds.
Dem painted(const std::function<bool(double, double)>& inside) {
  Dem dem{DemOptions{}};
  for (int i = 0; i < dem.num_cells(); ++i) {
    if (!dem.classified(i)) continue;
    const Eigen::Vector2d p = dem.cell_center(i);
    const bool obstacle = inside(p.x(), p.y());
    dem.set_state(i, obstacle ? CellState::kObstacle : CellState::kGround);
    dem.set_height(i, obstacle ? 1.0f : 0.0f);
  }
  return dem;
}

// The reach border_scan walks to is a bound: a full walk of each ray meets every cluster cell it
// meets nearer than the ray's reach, and meets none on rays without one. Scenes: clusters near
// and far, across the rear seam, tiny, elongated, around the ego body; origins on and off (0, 0);
// ray spacings fine and coarse.
TEST(BorderScanner, RayReachBoundsEveryClusterCellARayMeets) {
  const std::vector<std::function<bool(double, double)>> scenes = {
      [](double x, double y) { return std::hypot(x - 3.0, y - 1.0) < 0.3; },
      [](double x, double y) { return x > -7.0 && x < -6.0 && std::abs(y) < 1.0; },  // the seam
      [](double x, double y) { return std::abs(x - 10.0) < 0.06 && std::abs(y - 1.0) < 0.06; },
      [](double x, double y) { return std::abs(y - 2.0) < 0.15 && std::abs(x) < 10.0; },  // a rack
      [](double x, double y) {  // a ring of boxes around the ego body, and far people
        const bool inner = std::abs(x) < 2.2 && std::abs(y) < 1.2;
        return (std::abs(x) < 2.5 && std::abs(y) < 1.5 && !inner) ||
               std::hypot(x + 9.5, y - 0.5) < 0.3 || std::hypot(x - 10.5, y + 1.0) < 0.25;
      },
      [](double x, double y) { return std::fmod(std::abs(x * 1.3 + y * 0.7), 2.0) < 0.25; },
  };
  const std::vector<Eigen::Vector2d> origins = {{0.0, 0.0}, {0.37, -0.21}, {-2.0, 1.0}};
  for (std::size_t s = 0; s < scenes.size(); ++s) {
    const Dem dem = painted(scenes[s]);
    DemClusters clusters;
    DemClusterOptions co;
    co.min_cells = 1;
    cluster_dem(dem, co, clusters);
    ASSERT_FALSE(clusters.clusters.empty()) << s;
    int met = 0;
    for (const Eigen::Vector2d& origin : origins) {
      for (const int rays : {720, 97, 4000}) {
        std::vector<double> reach;
        border_ray_reach(dem, clusters, origin, rays, reach);
        ASSERT_EQ(reach.size(), static_cast<std::size_t>(rays));
        for (int r = 0; r < rays; ++r) {
          const double a = r * 2.0 * std::numbers::pi / rays;
          walk_ray(dem, origin, Eigen::Vector2d(std::cos(a), std::sin(a)),
                   [&](int cell, double t_in, double) {
                     if (clusters.label[cell] < 0) return true;
                     ++met;
                     EXPECT_GE(reach[r], t_in) << "scene " << s << " ray " << r << " of " << rays;
                     return true;
                   });
        }
      }
    }
    EXPECT_GT(met, 0) << s;
  }
}

}  // namespace
}  // namespace omni
