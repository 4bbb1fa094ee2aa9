#include "omni/classify/obstacle_image.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace omni {
namespace {

Cuboid person_at(double x, double y) {
  Cuboid c;
  c.center = Eigen::Vector3d(x, y, 0.9);
  c.size = Eigen::Vector3d(0.5, 0.5, 1.8);
  return c;
}

Eigen::Vector2d project(const RigCamera& cam, const Eigen::Vector3d& p) {
  return cam.model.project(cam.vehicle_from_camera.inverse() * p).pixel;
}

// An image bright (200) where a pixel is nearer the projection of the cuboid's top centre than
// of its bottom centre, dark (50) elsewhere: upright, the obstacle image is bright at the top.
cv::Mat top_bright_image(const RigCamera& cam, const Cuboid& c) {
  const Eigen::Vector2d top = project(cam, c.center + Eigen::Vector3d(0, 0, 0.5 * c.size.z()));
  const Eigen::Vector2d bottom = project(cam, c.center - Eigen::Vector3d(0, 0, 0.5 * c.size.z()));
  cv::Mat img(cam.model.height(), cam.model.width(), CV_8UC1);
  for (int v = 0; v < img.rows; ++v)
    for (int u = 0; u < img.cols; ++u) {
      const Eigen::Vector2d p(u, v);
      img.at<std::uint8_t>(v, u) = (p - top).norm() < (p - bottom).norm() ? 200 : 50;
    }
  return img;
}

double mean_rows(const cv::Mat& img, int r0, int r1) { return cv::mean(img.rowRange(r0, r1))[0]; }

TEST(ObstacleImage, StandsUprightAtEveryBearing) {
  DefaultRigOptions ro;
  ro.image_size = 256;
  const Rig rig = default_forklift_rig(ro);
  const ObstacleImageOptions opt;
  for (int k = 0; k < 8; ++k) {
    const double b = k * std::numbers::pi / 4;
    const Cuboid c = person_at(3.0 * std::cos(b), 3.0 * std::sin(b));
    const ObstacleImageGeometry g = obstacle_image_geometry(rig.left(), c, opt);
    ASSERT_TRUE(g.valid) << k;
    EXPECT_EQ(std::max(g.size.width, g.size.height), 100) << k;
    cv::Mat out;
    ASSERT_TRUE(cut_obstacle_image(top_bright_image(rig.left(), c), g, out));
    ASSERT_EQ(out.size(), g.size);
    const int h = out.rows;
    EXPECT_GT(mean_rows(out, 0, h / 4), 180) << "bearing " << k * 45;
    EXPECT_LT(mean_rows(out, 3 * h / 4, h), 70) << "bearing " << k * 45;
  }
}

TEST(ObstacleImage, UpAngleFollowsTheBearing) {
  const Rig rig = default_forklift_rig();
  const ObstacleImageOptions opt;
  // Straight ahead (+x is the image top) the obstacle already stands upright.
  EXPECT_NEAR(obstacle_image_geometry(rig.left(), person_at(4, 0.15), opt).up_angle_rad, 0.0, 0.02);
  // A quarter turn round the vehicle turns the image direction by a quarter turn (either sense).
  const double side = obstacle_image_geometry(rig.left(), person_at(0.0, 4.0), opt).up_angle_rad;
  EXPECT_NEAR(std::abs(side), std::numbers::pi / 2, 0.05);
  const double back = obstacle_image_geometry(rig.left(), person_at(-4.0, 0.15), opt).up_angle_rad;
  EXPECT_NEAR(std::abs(back), std::numbers::pi, 0.05);
}

TEST(ObstacleImage, AspectKeptLongerSideIsSizePx) {
  const Rig rig = default_forklift_rig();
  ObstacleImageOptions opt;
  opt.size_px = 64;
  Cuboid flat;  // a long low box in front: wider than tall in the upright image
  flat.center = Eigen::Vector3d(4, 0.15, 0.2);
  flat.size = Eigen::Vector3d(0.4, 3.0, 0.4);
  const ObstacleImageGeometry g = obstacle_image_geometry(rig.left(), flat, opt);
  ASSERT_TRUE(g.valid);
  EXPECT_EQ(g.size.width, 64);
  EXPECT_LT(g.size.height, 40);
}

TEST(ObstacleImage, ShrinkingAveragesAConstantImageExactly) {
  const Rig rig = default_forklift_rig();
  Cuboid agv;  // large and near: shrinks by more than 2x
  agv.center = Eigen::Vector3d(2.5, 0.0, 1.0);
  agv.size = Eigen::Vector3d(3.0, 1.6, 2.0);
  const ObstacleImageGeometry g = obstacle_image_geometry(rig.left(), agv, {});
  ASSERT_TRUE(g.valid);
  EXPECT_LT(g.scale, 0.5);
  cv::Mat img(1024, 1024, CV_8UC1, cv::Scalar(77)), out;
  ASSERT_TRUE(cut_obstacle_image(img, g, out));
  double lo = 0, hi = 0;
  cv::minMaxLoc(out, &lo, &hi);
  EXPECT_EQ(lo, 77);
  EXPECT_EQ(hi, 77);
}

TEST(ObstacleImage, BehindTheLensIsInvalid) {
  const Rig rig = default_forklift_rig();
  Cuboid above;  // entirely above the cameras: outside a downward lens's view
  above.center = Eigen::Vector3d(1, 0, 10);
  above.size = Eigen::Vector3d(1, 1, 1);
  const ObstacleImageGeometry g = obstacle_image_geometry(rig.left(), above, {});
  EXPECT_FALSE(g.valid);
  cv::Mat img(1024, 1024, CV_8UC1, cv::Scalar(0)), out;
  EXPECT_FALSE(cut_obstacle_image(img, g, out));
}

}  // namespace
}  // namespace omni
