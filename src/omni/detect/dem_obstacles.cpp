#include "omni/detect/dem_obstacles.hpp"

#include <string>

namespace omni {

void DemObstacleDetector::detect(const Dem& dem, const DetectOptions& options,
                                 std::vector<Obstacle>& out) {
  cluster_dem(dem, options.cluster, clusters_);
  border_scan(dem, clusters_, options.border, border_);
  const std::size_t n = clusters_.clusters.size();
  out.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    const DemCluster& c = clusters_.clusters[k];
    Obstacle& o = out[k];
    o.id = static_cast<std::int64_t>(k);
    o.cls = c.cuboid.size.z() > kLargeObstacleHeightM ? ObjectClass::kLargeObstacle
                                                      : ObjectClass::kSmallObstacle;
    o.scores.clear();
    o.scores[std::string(class_name(o.cls))] = 1.0;
    o.source = "dem";
    o.cuboid = c.cuboid;
    o.polygon = border_.polygons[k].points;
    o.polygon_visible = border_.polygons[k].visible;
    o.clipped = c.clipped;
    o.velocity.setZero();
    o.track_age = 0;
  }
}

std::vector<Obstacle> detect_dem_obstacles(const Dem& dem, const DetectOptions& options) {
  DemObstacleDetector detector;
  std::vector<Obstacle> out;
  detector.detect(dem, options, out);
  return out;
}

}  // namespace omni
