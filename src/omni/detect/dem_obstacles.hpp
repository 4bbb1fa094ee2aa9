#pragma once
// The DEM detector: clusters -> cuboids -> BorderScanner polygons -> Obstacle hypotheses
// (source "dem"). Until classification exists, the class is large/small obstacle by height.
#include <vector>

#include "omni/core/options.hpp"
#include "omni/detect/border_scanner.hpp"
#include "omni/detect/dem_clusters.hpp"
#include "omni/detect/obstacle.hpp"

namespace omni {

struct DetectOptions {
  DemClusterOptions cluster;
  BorderScanOptions border;
  template <class V>
  void visit(V& v) {
    v("cluster", cluster);
    v("border", border);
  }
  void check() const {}
};

// Holds the per-frame buffers; one per pipeline thread.
class DemObstacleDetector {
 public:
  // Hypotheses for one DEM, ids 0..n-1 in cluster order. Reuses out's capacity.
  void detect(const Dem& dem, const DetectOptions& options, std::vector<Obstacle>& out);
  // The last frame's intermediate results (for viz).
  const DemClusters& clusters() const { return clusters_; }
  const BorderScan& border() const { return border_; }

 private:
  DemClusters clusters_;
  BorderScan border_;
};

// One-shot convenience around DemObstacleDetector (allocates its buffers each call).
std::vector<Obstacle> detect_dem_obstacles(const Dem& dem, const DetectOptions& options);

}  // namespace omni
