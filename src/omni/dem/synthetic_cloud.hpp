#pragma once
// Synthetic stereo clouds for tests and benchmarks: rays from a downward camera on an equidistant
// fisheye grid (so point density falls with distance as on the real rig) hit a ground plane, boxes
// and vertical cylinders; the nearest hit is kept (occlusion), with range noise along the ray that
// grows quadratically with range. Not a simulator (the sim layer is): no images, no matching.
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <vector>

#include "omni/core/cuboid.hpp"
#include "omni/stereo/point_cloud.hpp"

namespace omni {

struct SynthCylinder {
  Eigen::Vector3d base = Eigen::Vector3d::Zero();  // m, centre of the bottom disc
  double radius = 0.25;                            // m
  double height = 1.8;                             // m
};

struct SyntheticScene {
  std::array<double, 3> ground{0.0, 0.0, 0.0};  // z = a x + b y + c
  std::vector<Cuboid> boxes;                    // as given (centre z half-way up)
  std::vector<SynthCylinder> cylinders;
  double camera_height_m = 4.5;
  int grid_half_size = 300;       // rays: an equidistant grid of (2n+1)^2 directions ...
  double theta_max_deg = 80.0;    // ... up to this angle from the nadir
  std::array<double, 2> extent_m{11.5, 4.5};   // points with |x|, |y| beyond are dropped
  double noise_base_m = 0.01;     // range noise sigma along the ray: base + quad * R^2
  double noise_quad_per_m = 0.0;
  // Ground-plane boxes (x_min, x_max, y_min, y_max) where no point is produced: the ego body,
  // textureless floor.
  std::vector<std::array<double, 4>> holes{{-1.6, 0.8, -0.6, 0.6}};
  std::uint64_t seed = 7;
};

void make_synthetic_cloud(const SyntheticScene& scene, PointCloud& out);
inline PointCloud make_synthetic_cloud(const SyntheticScene& scene) {
  PointCloud c;
  make_synthetic_cloud(scene, c);
  return c;
}

}  // namespace omni
