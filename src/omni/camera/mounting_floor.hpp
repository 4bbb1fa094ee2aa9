#pragma once
// Mounting from the floor plane: a camera's height and tilt over the floor from 3D points it sees
// (e.g. the stereo front end's cloud), the floor being the dominant plane below it. Yaw and the
// position over the floor are not observable from a plane: they are kept from the present
// mounting, or the yaw set from one measured direction.
#include <Eigen/Core>
#include <optional>
#include <vector>

#include "omni/core/options.hpp"
#include "omni/core/rigid3.hpp"

namespace omni {

struct FloorPlaneOptions {
  double inlier_m = 0.05;       // m, a point this near the plane is on it, (0, 1]
  double max_range_m = 8.0;     // m, points farther from the camera are left out (depth noise grows), (0, 100]
  double max_tilt_deg = 30.0;   // deg, the floor's normal within this of the present vertical, (0, 90]
  int iterations = 500;         // RANSAC tries, [1, 100000]
  int min_inliers = 500;        // points on the floor needed, [3, 10^9]
  unsigned seed = 1;            // RANSAC's random choices
  template <class V>
  void visit(V& v) {
    v("inlier_m", inlier_m, "m, (0, 1]");
    v("max_range_m", max_range_m, "m, (0, 100]");
    v("max_tilt_deg", max_tilt_deg, "deg, (0, 90]");
    v("iterations", iterations, "RANSAC tries, [1, 100000]");
    v("min_inliers", min_inliers, "points on the floor needed, [3, 10^9]");
    v("seed", seed, "RANSAC seed");
  }
  void check() const;
};

struct FloorPlaneFit {
  Eigen::Vector3d normal_camera = Eigen::Vector3d::UnitZ();  // unit, camera frame, floor towards camera
  double distance_m = 0;   // camera centre above the plane
  int inliers = 0, used = 0;  // points on the plane, of those within range
  double rms_m = 0;        // inliers' distance from the plane
  Rigid3 vehicle_from_camera;  // the present mounting, levelled: height and tilt from the plane
};

// Fits the floor plane to points in the camera frame (m) by RANSAC, then least squares on its
// inliers, and levels `present` (vehicle_from_camera) with the smallest rotation that makes the
// plane's normal vertical, at the plane's distance above the floor; yaw_deg (when given) then
// sets the yaw (mounting_angles' convention). Throws omni::Error ("points") when too few points
// lie on a plane near the present vertical.
FloorPlaneFit fit_floor_plane(const std::vector<Eigen::Vector3d>& points_camera, const Rigid3& present,
                              const FloorPlaneOptions& options = {},
                              std::optional<double> yaw_deg = std::nullopt);

}  // namespace omni
