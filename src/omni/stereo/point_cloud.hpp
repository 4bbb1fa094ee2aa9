#pragma once
// The merged 3D cloud of one stereo frame, in the vehicle frame: what stereo hands to the DEM
// and to 2D->3D cuboid estimation.
#include <Eigen/Core>
#include <cstdint>
#include <vector>

namespace omni {

struct CloudPoint {
  Eigen::Vector3f p_vehicle;    // m, vehicle frame
  float confidence = 1.0f;      // in [0, 1]
  std::uint16_t u = 0, v = 0;   // pixel in the channel's rectified left image
  std::uint8_t channel = 0;     // rectification channel index
};

struct PointCloud {
  std::vector<CloudPoint> points;
  void clear() { points.clear(); }
  std::size_t size() const { return points.size(); }
};

}  // namespace omni
