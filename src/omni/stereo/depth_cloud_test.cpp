#include "omni/stereo/depth_cloud.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "omni/camera/batch.hpp"
#include "omni/core/error.hpp"

namespace omni {
namespace {

// Range along each left fisheye ray to the floor z = 0 or a box standing on it.
const Eigen::Vector3d kBoxMin{3.0, 1.0, 0.0}, kBoxMax{4.0, 2.0, 1.5};

double range_to_scene(const Eigen::Vector3d& o, const Eigen::Vector3d& d) {
  double t = d.z() < -1e-9 ? -o.z() / d.z() : 0.0;
  double t0 = 0, t1 = 1e9;
  for (int i = 0; i < 3; ++i) {
    if (std::abs(d[i]) < 1e-12) {
      if (o[i] < kBoxMin[i] || o[i] > kBoxMax[i]) t1 = -1;
      continue;
    }
    double a = (kBoxMin[i] - o[i]) / d[i], b = (kBoxMax[i] - o[i]) / d[i];
    if (a > b) std::swap(a, b);
    t0 = std::max(t0, a);
    t1 = std::min(t1, b);
  }
  if (t0 <= t1 && t0 > 0 && (t <= 0 || t0 < t)) t = t0;
  return t;
}

cv::Mat depth_image(const RigCamera& cam) {
  const RayImage rays = unproject_image(cam.model);
  cv::Mat depth(cam.model.height(), cam.model.width(), CV_32FC1, cv::Scalar(0));
  const Eigen::Vector3d o = cam.vehicle_from_camera.translation();
  for (int v = 0; v < depth.rows; ++v)
    for (int u = 0; u < depth.cols; ++u) {
      if (!rays.valid.at<std::uint8_t>(v, u)) continue;
      const cv::Vec3f r = rays.rays.at<cv::Vec3f>(v, u);
      const Eigen::Vector3d d =
          cam.vehicle_from_camera.rotate(Eigen::Vector3d(r[0], r[1], r[2])).normalized();
      depth.at<float>(v, u) = float(range_to_scene(o, d));
    }
  return depth;
}

TEST(DepthCloud, PointsLieOnTheSurfacesOfTheDepthImage) {
  const Rig rig = default_forklift_rig();
  const MultiChannelRectifier rectifier(rig);
  const cv::Mat depth = depth_image(rig.left());
  PointCloud cloud;
  cloud_from_depth(rectifier, depth, CloudOptions{}, cloud);
  ASSERT_GT(cloud.size(), 100000u);
  int on_box_top = 0;
  std::vector<double> off;  // distance to the nearest surface, m
  for (const CloudPoint& p : cloud.points) {
    const Eigen::Vector3d q = p.p_vehicle.cast<double>();
    const bool in_footprint = q.x() >= kBoxMin.x() - 0.05 && q.x() <= kBoxMax.x() + 0.05 &&
                              q.y() >= kBoxMin.y() - 0.05 && q.y() <= kBoxMax.y() + 0.05;
    double e = std::abs(q.z());
    if (in_footprint) {
      const Eigen::Vector3d inner = q.cwiseMax(kBoxMin).cwiseMin(kBoxMax);
      e = std::min(e, (q - inner).norm());
      // Inside the box: the distance to its nearest face.
      if ((inner - q).norm() == 0)
        e = std::min({q.x() - kBoxMin.x(), kBoxMax.x() - q.x(), q.y() - kBoxMin.y(),
                      kBoxMax.y() - q.y(), kBoxMax.z() - q.z()});
      if (std::abs(q.z() - kBoxMax.z()) < 0.02) ++on_box_top;
    }
    if (std::hypot(q.x(), q.y()) < 11) off.push_back(e);
  }
  std::sort(off.begin(), off.end());
  // Nearest-pixel sampling of the fisheye depth: off by a fraction of a pixel's footprint.
  EXPECT_LT(off[off.size() / 2], 0.005);  // measured 3.3 mm
  EXPECT_LT(off[off.size() * 99 / 100], 0.03);  // 15.7 mm
  EXPECT_GT(on_box_top, 500);
}

TEST(DisparityToPoints, WeakMatchesGoToTheirOwnCloud) {
  const Rig rig = default_forklift_rig();
  const MultiChannelRectifier rectifier(rig);
  const RectifiedChannel& ch = rectifier.channels()[1];
  const cv::Mat disparity(ch.camera.height(), ch.camera.width(), CV_32FC1, cv::Scalar(20));
  cv::Mat confidence(disparity.size(), CV_32FC1, cv::Scalar(0.8));
  confidence.colRange(0, confidence.cols / 2).setTo(0.3);  // the left half is weak
  CloudOptions o;
  o.min_confidence = 0.55;
  std::vector<CloudPoint> strong, weak, none;
  disparity_to_points(ch, 1, disparity, confidence, o, rig.body(), strong, &weak, 0.1);
  ASSERT_FALSE(strong.empty());
  ASSERT_FALSE(weak.empty());
  for (const CloudPoint& p : strong) EXPECT_GE(p.u, confidence.cols / 2);
  for (const CloudPoint& p : weak) EXPECT_LT(p.u, confidence.cols / 2);
  // Without a weak cloud, or above the weak matches' confidence, they are dropped.
  std::vector<CloudPoint> only;
  disparity_to_points(ch, 1, disparity, confidence, o, rig.body(), only);
  EXPECT_EQ(only.size(), strong.size());
  only.clear();
  disparity_to_points(ch, 1, disparity, confidence, o, rig.body(), only, &none, 0.5);
  EXPECT_TRUE(none.empty());
  EXPECT_EQ(only.size(), strong.size());
}

TEST(DepthCloud, WrongDepthImageIsAnError) {
  const Rig rig = default_forklift_rig();
  const MultiChannelRectifier rectifier(rig);
  PointCloud cloud;
  EXPECT_THROW(cloud_from_depth(rectifier, cv::Mat(10, 10, CV_32FC1, cv::Scalar(1)),
                                CloudOptions{}, cloud),
               Error);
  EXPECT_THROW(cloud_from_depth(rectifier, cv::Mat(rig.left().model.height(),
                                                   rig.left().model.width(), CV_8UC1),
                                CloudOptions{}, cloud),
               Error);
}

}  // namespace
}  // namespace omni
