#include "omni/camera/fisheye.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <numbers>
#include <opencv2/calib3d.hpp>
#include <random>

#include "omni/camera/batch.hpp"
#include "omni/camera/pinhole.hpp"
#include "omni/core/error.hpp"

namespace omni {
namespace {

constexpr double kPi = std::numbers::pi;

std::vector<Fisheye> lenses() {
  return {
      Fisheye(1024, 1024, 307.9, 307.9, 511.5, 511.5, {0, 0, 0, 0}, 190),
      Fisheye(1024, 1024, 300.0, 302.0, 515.0, 508.0, {0.05, -0.01, 0.002, -0.0001}, 190),
      Fisheye(848, 800, 285.722, 286.759, 420.135, 403.394,
              {-0.00659769, 0.0473251, -0.0458264, 0.00897725}, 170),  // a real T265 lens
      Fisheye(1280, 960, 420.0, 420.0, 640.0, 480.0, {-0.02, 0.003, -0.0004, 0.00002}, 180),
  };
}

// Points spread over the lens's whole field of view, at several distances.
std::vector<Eigen::Vector3d> rays_over_fov(double max_theta, int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<Eigen::Vector3d> out;
  for (int i = 0; i < n; ++i) {
    const double theta = max_theta * std::sqrt(u(rng)), phi = 2 * kPi * u(rng);
    const double range = 0.2 + 20 * u(rng);
    out.emplace_back(range * std::sin(theta) * std::cos(phi), range * std::sin(theta) * std::sin(phi),
                     range * std::cos(theta));
  }
  return out;
}

TEST(Fisheye, ProjectMatchesOpenCvFisheyeProjectPoints) {
  for (const Fisheye& cam : lenses()) {
    // OpenCV's model divides by z, so it is defined only in front of the camera (theta < 90 deg).
    const auto pts = rays_over_fov(std::min(cam.max_theta_rad(), 89.5 * kPi / 180), 2000, 1);
    std::vector<cv::Point3d> cv_pts;
    for (const auto& p : pts) cv_pts.emplace_back(p.x(), p.y(), p.z());
    const cv::Matx33d K(cam.fx(), 0, cam.cx(), 0, cam.fy(), cam.cy(), 0, 0, 1);
    const cv::Vec4d D(cam.k()[0], cam.k()[1], cam.k()[2], cam.k()[3]);
    std::vector<cv::Point2d> cv_px;
    cv::fisheye::projectPoints(cv_pts, cv_px, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, D);
    double worst = 0;
    for (std::size_t i = 0; i < pts.size(); ++i) {
      const Projection p = cam.project(pts[i]);
      ASSERT_TRUE(p.valid);
      worst = std::max(worst, (p.pixel - Eigen::Vector2d(cv_px[i].x, cv_px[i].y)).norm());
    }
    EXPECT_LT(worst, 1e-6) << "fov " << cam.fov_deg();
  }
}

TEST(Fisheye, UnprojectInvertsProjectBeyondNinetyDegrees) {
  for (const Fisheye& cam : lenses()) {
    double worst = 0;
    for (const auto& p : rays_over_fov(cam.max_theta_rad(), 5000, 2)) {
      const Projection pr = cam.project(p);
      ASSERT_TRUE(pr.valid);
      const Unprojection un = cam.unproject(pr.pixel);
      ASSERT_TRUE(un.valid);
      const double angle = std::atan2(un.ray.cross(p.normalized()).norm(), un.ray.dot(p.normalized()));
      worst = std::max(worst, angle);
    }
    EXPECT_LT(worst, 1e-9) << "fov " << cam.fov_deg();
  }
  // A 190-degree lens sees points behind its own image plane.
  const Fisheye wide = lenses()[0];
  const Projection behind = wide.project({1.0, 0.0, -0.05});
  EXPECT_TRUE(behind.valid);
  EXPECT_FALSE(wide.project({1.0, 0.0, -0.2}).valid);  // 101 degrees: outside a 190-degree lens
  EXPECT_FALSE(wide.unproject({-400.0, -400.0}).valid);
}

TEST(Fisheye, JacobianMatchesNumericDifferences) {
  for (const Fisheye& cam : lenses()) {
    for (const auto& p : rays_over_fov(cam.max_theta_rad() * 0.99, 300, 3)) {
      Eigen::Matrix<double, 2, 3> j;
      cam.project(p, &j);
      for (int k = 0; k < 3; ++k) {
        const double h = 1e-6 * std::max(1.0, p.norm());
        Eigen::Vector3d a = p, b = p;
        a[k] -= h;
        b[k] += h;
        const Eigen::Vector2d num = (cam.project(b).pixel - cam.project(a).pixel) / (2 * h);
        EXPECT_LT((num - j.col(k)).norm(), 1e-4 * std::max(1.0, num.norm())) << p.transpose();
      }
    }
  }
}

TEST(Fisheye, OnAxisAndPinholeRoundTrip) {
  const Fisheye cam = lenses()[1];
  const Projection c = cam.project({0, 0, 2});
  EXPECT_NEAR(c.pixel.x(), cam.cx(), 1e-12);
  EXPECT_TRUE(cam.unproject({cam.cx(), cam.cy()}).ray.isApprox(Eigen::Vector3d::UnitZ()));
  const Pinhole pin = Pinhole::from_fov(640, 480, 90, 70);
  const Eigen::Vector3d p(0.3, -0.2, 1.5);
  EXPECT_TRUE(pin.unproject(pin.project(p).pixel).ray.isApprox(p.normalized(), 1e-12));
  EXPECT_FALSE(pin.project({0, 0, -1}).valid);
  Eigen::Matrix<double, 2, 3> j;
  pin.project(p, &j);
  EXPECT_NEAR(j(0, 0), pin.fx() / 1.5, 1e-12);
}

TEST(Fisheye, RejectsAFieldOfViewWhereTheModelFolds) {
  // k1 = -0.3: theta_d stops growing near 60 degrees.
  EXPECT_THROW(Fisheye(100, 100, 50, 50, 50, 50, {-0.3, 0, 0, 0}, 190), Error);
  EXPECT_THROW(Fisheye(0, 100, 50, 50, 50, 50, {0, 0, 0, 0}, 190), Error);
}

TEST(Fisheye, BatchUnprojectAgreesWithSingle) {
  const Fisheye cam(64, 48, 20, 21, 31.5, 23.5, {0.01, 0, 0, 0}, 190);
  const RayImage img = unproject_image(cam);
  for (int y = 0; y < 48; y += 7)
    for (int x = 0; x < 64; x += 5) {
      const Unprojection u = cam.unproject({double(x), double(y)});
      ASSERT_EQ(img.valid.at<unsigned char>(y, x) != 0, u.valid);
      if (!u.valid) continue;
      const cv::Vec3f r = img.rays.at<cv::Vec3f>(y, x);
      EXPECT_NEAR(r[0], u.ray.x(), 1e-6);
      EXPECT_NEAR(r[2], u.ray.z(), 1e-6);
    }
  const Fisheye half = lenses()[0].scaled(0.5);
  EXPECT_EQ(half.width(), 512);
  EXPECT_NEAR(half.cx(), 255.5, 1e-12);
}

}  // namespace
}  // namespace omni
