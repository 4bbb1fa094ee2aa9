#include "omni/camera/mounting_floor.hpp"

#include <cmath>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <fmt/format.h>
#include <numbers>
#include <random>

#include "omni/camera/mounting.hpp"
#include "omni/core/error.hpp"

namespace omni {

void FloorPlaneOptions::check() const {
  require(inlier_m > 0 && inlier_m <= 1, "inlier_m", "metres in (0, 1]");
  require(max_range_m > 0 && max_range_m <= 100, "max_range_m", "metres in (0, 100]");
  require(max_tilt_deg > 0 && max_tilt_deg <= 90, "max_tilt_deg", "degrees in (0, 90]");
  require(iterations >= 1 && iterations <= 100000, "iterations", "an integer in [1, 100000]");
  require(min_inliers >= 3 && min_inliers <= 1000000000, "min_inliers", "an integer in [3, 10^9]");
}

FloorPlaneFit fit_floor_plane(const std::vector<Eigen::Vector3d>& points_camera, const Rigid3& present,
                              const FloorPlaneOptions& o, std::optional<double> yaw_deg) {
  o.check();
  constexpr double kDeg = 180.0 / std::numbers::pi;
  // The present vertical (up) in the camera frame: the floor's normal should lie near it.
  const Eigen::Vector3d up = present.rotation().transpose() * Eigen::Vector3d::UnitZ();
  std::vector<Eigen::Vector3d> pts;
  for (const auto& p : points_camera)
    if (p.allFinite() && p.norm() <= o.max_range_m && p.dot(-up) > 0) pts.push_back(p);
  FloorPlaneFit fit;
  fit.used = int(pts.size());
  if (int(pts.size()) < o.min_inliers)
    throw Error("", "points", fmt::format("at least {} points below the camera within {} m", o.min_inliers, o.max_range_m),
                std::to_string(pts.size()));
  std::mt19937_64 rng(o.seed);
  std::uniform_int_distribution<std::size_t> pick(0, pts.size() - 1);
  const double cos_tilt = std::cos(o.max_tilt_deg / kDeg);
  // RANSAC over a subsample for the count (every point counts in the final fit).
  const std::size_t stride = std::max<std::size_t>(1, pts.size() / 20000);
  int best_count = -1;
  Eigen::Vector3d best_n = up;
  double best_d = 0;
  for (int it = 0; it < o.iterations; ++it) {
    const Eigen::Vector3d &a = pts[pick(rng)], &b = pts[pick(rng)], &c = pts[pick(rng)];
    Eigen::Vector3d n = (b - a).cross(c - a);
    if (n.norm() < 1e-9) continue;
    n.normalize();
    if (n.dot(up) < 0) n = -n;
    if (n.dot(up) < cos_tilt) continue;
    const double d = -n.dot(a);  // camera above the plane: n . p + d = 0 on it, d > 0
    if (d <= 0) continue;
    int count = 0;
    for (std::size_t i = 0; i < pts.size(); i += stride) count += std::abs(n.dot(pts[i]) + d) < o.inlier_m;
    if (count > best_count) best_count = count, best_n = n, best_d = d;
  }
  // Least squares on the inliers, twice (the refit may take in a few more).
  Eigen::Vector3d n = best_n;
  double d = best_d;
  std::vector<Eigen::Vector3d> in;
  for (int pass = 0; pass < 2; ++pass) {
    in.clear();
    for (const auto& p : pts)
      if (std::abs(n.dot(p) + d) < o.inlier_m) in.push_back(p);
    if (int(in.size()) < std::max(3, o.min_inliers))
      throw Error("", "points", fmt::format("at least {} points on one plane within {} deg of the present vertical",
                                            o.min_inliers, o.max_tilt_deg),
                  std::to_string(in.size()));
    // Stereo depth noise grows with the square of the range: each point weighs 1 / range^4.
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    double wsum = 0;
    for (const auto& p : in) {
      const double w = 1.0 / std::pow(std::max(0.5, p.squaredNorm()), 2);
      mean += w * p, wsum += w;
    }
    mean /= wsum;
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (const auto& p : in) cov += (p - mean) * (p - mean).transpose() / std::pow(std::max(0.5, p.squaredNorm()), 2);
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
    n = es.eigenvectors().col(0);
    if (n.dot(up) < 0) n = -n;
    d = -n.dot(mean);
  }
  double ss = 0;
  for (const auto& p : in) ss += std::pow(n.dot(p) + d, 2);
  fit.normal_camera = n;
  fit.distance_m = d;
  fit.inliers = int(in.size());
  fit.rms_m = std::sqrt(ss / double(in.size()));
  // Level the present mounting: the smallest rotation taking the plane's normal to +z.
  const Eigen::Vector3d n_vehicle = present.rotation() * n;
  const Eigen::Matrix3d level = Eigen::Quaterniond::FromTwoVectors(n_vehicle, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  Rigid3 levelled(level * present.rotation(),
                  Eigen::Vector3d(present.translation().x(), present.translation().y(), d));
  if (yaw_deg) {
    const MountingAngles m = mounting_angles(levelled);
    levelled = mounting_pose(m.x_m, m.y_m, m.height_m, *yaw_deg, m.pitch_deg, m.roll_deg);
  }
  fit.vehicle_from_camera = levelled;
  return fit;
}

}  // namespace omni
