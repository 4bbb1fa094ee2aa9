#include "omni/camera/mounting_floor.hpp"

#include <gtest/gtest.h>

#include <random>
#include <string>

#include "omni/camera/mounting.hpp"
#include "omni/core/error.hpp"

namespace omni {
namespace {

// Points a camera at `truth` would see: the floor out to 10 m, a box and a wall standing on it,
// each point's range off by Gaussian noise growing with the square of the range.
std::vector<Eigen::Vector3d> scene(const Rigid3& truth, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  std::normal_distribution<double> n(0, 1);
  std::vector<Eigen::Vector3d> vehicle;
  for (int i = 0; i < 40000; ++i) vehicle.emplace_back(10 * u(rng), 10 * u(rng), 0.0);
  for (int i = 0; i < 8000; ++i) vehicle.emplace_back(2 + 0.5 * u(rng), -1 + 0.5 * u(rng), 1 + u(rng));  // a box
  for (int i = 0; i < 8000; ++i) vehicle.emplace_back(-4, 6 * u(rng), 2 + 2 * u(rng));                  // a wall
  std::vector<Eigen::Vector3d> out;
  const Rigid3 camera_from_vehicle = truth.inverse();
  for (const auto& p : vehicle) {
    const Eigen::Vector3d c = camera_from_vehicle * p;
    const double r = c.norm();
    out.push_back(c * (1 + 0.004 * r * n(rng)));  // 2 cm at 5 m
  }
  return out;
}

TEST(MountingFloor, RecoversHeightAndTiltAndKeepsYaw) {
  const Rigid3 truth = mounting_pose(0.0, 0.15, 3.0, 20, 8, 6);
  const Rigid3 present = mounting_pose(0.1, 0.2, 3.4, 25, 0, 0);
  const FloorPlaneFit fit = fit_floor_plane(scene(truth, 1), present);
  const MountingAngles got = mounting_angles(fit.vehicle_from_camera), want = mounting_angles(truth);
  EXPECT_NEAR(got.height_m, 3.0, 0.01);
  EXPECT_NEAR(got.tilt_deg, want.tilt_deg, 0.2);
  EXPECT_NEAR(got.x_m, 0.1, 1e-12);  // a plane does not give x and y: kept
  EXPECT_GT(fit.inliers, 5000);
  // The yaw stays about the present one (the smallest levelling rotation), or is set.
  EXPECT_NEAR(got.yaw_deg, 25, 2.0);
  const FloorPlaneFit set = fit_floor_plane(scene(truth, 1), present, {}, 20.0);
  const MountingAngles s = mounting_angles(set.vehicle_from_camera);
  EXPECT_NEAR(s.yaw_deg, 20, 1e-9);
  EXPECT_NEAR(s.pitch_deg, want.pitch_deg, 0.2);
  EXPECT_NEAR(s.roll_deg, want.roll_deg, 0.2);
  EXPECT_NEAR(s.height_m, 3.0, 0.01);
}

TEST(MountingFloor, TooFewPointsOrNoFloorIsNamed) {
  const Rigid3 present = mounting_pose(0, 0, 4.5, 0, 0, 0);
  auto message = [&](const std::vector<Eigen::Vector3d>& pts) {
    try {
      fit_floor_plane(pts, present);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  EXPECT_NE(message({}).find("points"), std::string::npos);
  // Only a wall beside the camera: no plane near the vertical.
  std::vector<Eigen::Vector3d> wall;
  for (int i = 0; i < 5000; ++i) wall.emplace_back(2.0, 0.001 * (i % 100) - 0.05, 1.0 + 0.001 * (i / 100));
  EXPECT_NE(message(wall).find("within 30 deg of the present vertical"), std::string::npos) << message(wall);
}

}  // namespace
}  // namespace omni
