#pragma once
// Object classes and the oriented 3D cuboid shared by ground truth, detection, tracking and
// evaluation. A cuboid stands on the ground plane: centre in the vehicle frame, size (length along
// the yaw direction, width, height), yaw about +z.
#include <Eigen/Core>
#include <array>
#include <optional>
#include <string>
#include <string_view>

namespace omni {

enum class ObjectClass { kPedestrian, kAgv, kLargeObstacle, kSmallObstacle, kStructure };

std::string_view class_name(ObjectClass c);  // "pedestrian", "agv", "large_obstacle", ...
std::optional<ObjectClass> class_from_name(std::string_view name);
// Obstacles that are neither pedestrian nor AGV are large above this height (the paper: 0.5 m).
inline constexpr double kLargeObstacleHeightM = 0.5;

struct Cuboid {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();  // m, vehicle frame (z: half-way up the box)
  Eigen::Vector3d size = Eigen::Vector3d::Zero();    // m: length (along yaw), width, height
  double yaw = 0.0;                                  // rad, about +z, from +x

  // The 4 ground-plane corners (x, y), counter-clockwise.
  std::array<Eigen::Vector2d, 4> footprint() const;
  // The 8 corners: bottom 4 (counter-clockwise) then top 4.
  std::array<Eigen::Vector3d, 8> corners() const;
  // Whether the ground-plane point (x, y) lies inside the footprint.
  bool footprint_contains(const Eigen::Vector2d& xy) const;
  // Ground-plane distance from (x, y) to the footprint, 0 inside it.
  double footprint_distance(const Eigen::Vector2d& xy) const;
  double volume() const { return size.x() * size.y() * size.z(); }
};

// Intersection over union of two cuboids' volumes (footprints intersected as polygons, heights as
// intervals): the paper's fusion criterion (> 0.5 means the same object).
double iou_3d(const Cuboid& a, const Cuboid& b);

}  // namespace omni
