#include "omni/rectify/rectifier.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <opencv2/imgproc.hpp>
#include <random>

#include "omni/core/error.hpp"

namespace omni {
namespace {

// The default rig with the right camera slightly rotated and displaced: rectification must use
// the actual right_from_left, not assume aligned cameras.
Rig perturbed_rig() {
  const Rig base = default_forklift_rig();
  RigCamera right = base.right();
  const Eigen::Matrix3d tweak = (Eigen::AngleAxisd(0.02, Eigen::Vector3d::UnitX()) *
                                 Eigen::AngleAxisd(-0.015, Eigen::Vector3d::UnitY()) *
                                 Eigen::AngleAxisd(0.03, Eigen::Vector3d::UnitZ()))
                                    .toRotationMatrix();
  right.vehicle_from_camera =
      Rigid3(right.vehicle_from_camera.rotation() * tweak,
             right.vehicle_from_camera.translation() + Eigen::Vector3d(0.02, 0.01, -0.015));
  return Rig(base.left(), right, base.body());
}

// Fisheye pixel that the fixed-point remap table gives for a channel pixel (the same arithmetic
// cv::remap uses: integer part plus 1/32 fractions).
Eigen::Vector2d table_lookup(const cv::Mat& xy, const cv::Mat& frac, int u, int v) {
  const cv::Vec2s p = xy.at<cv::Vec2s>(v, u);
  const int f = frac.at<std::uint16_t>(v, u);
  return {p[0] + (f % 32) / 32.0, p[1] + (f / 32) / 32.0};
}

// Slab test: does the segment a -> b pass through the box?
bool segment_hits_box(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const EgoBody& box) {
  double t0 = 0, t1 = 1;
  for (int i = 0; i < 3; ++i) {
    const double lo = box.center[i] - box.size[i] / 2, hi = box.center[i] + box.size[i] / 2;
    const double d = b[i] - a[i];
    if (std::abs(d) < 1e-12) {
      if (a[i] < lo || a[i] > hi) return false;
      continue;
    }
    double ta = (lo - a[i]) / d, tb = (hi - a[i]) / d;
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
    if (t0 > t1) return false;
  }
  return true;
}

void check_epipolar_rows(const Rig& rig) {
  const MultiChannelRectifier rect(rig);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> ux(-11, 11), uy(-5, 5), uz(0, 2.5);
  const Rigid3 left_from_vehicle = rig.left().vehicle_from_camera.inverse();
  const Rigid3 right_from_vehicle = rig.right().vehicle_from_camera.inverse();
  int checked = 0;
  for (int i = 0; i < 4000; ++i) {
    const Eigen::Vector3d p(ux(rng), uy(rng), uz(rng));
    for (std::size_t k = 0; k < rect.size(); ++k) {
      const Projection l = rect.project(k, Side::kLeft, left_from_vehicle * p);
      const Projection r = rect.project(k, Side::kRight, right_from_vehicle * p);
      const Pinhole& cam = rect.channels()[k].camera;
      if (!l.valid || !r.valid || !cam.in_image(l.pixel) || !cam.in_image(r.pixel)) continue;
      ++checked;
      // Same row in both images of the channel, and a positive disparity.
      ASSERT_NEAR(l.pixel.y(), r.pixel.y(), 1e-6) << "channel " << k;
      ASSERT_GT(l.pixel.x() - r.pixel.x(), 0.0);
      // The remap tables send the channel pixel to where the point is in the fisheye image: the
      // rows of the rectified images agree to the table's precision.
      const int u = int(std::lround(l.pixel.x())), v = int(std::lround(l.pixel.y()));
      const RectifiedChannel& ch = rect.channels()[k];
      const Eigen::Vector3d ray =
          ch.channel_from_left.transpose() *
          Eigen::Vector3d((u - cam.cx()) / cam.fx(), (v - cam.cy()) / cam.fy(), 1);
      const Projection f = rig.left().model.project(ray);
      ASSERT_TRUE(f.valid);
      if (!rig.left().model.in_image(f.pixel)) continue;
      const Eigen::Vector2d t = table_lookup(ch.map_left_xy, ch.map_left_frac, u, v);
      EXPECT_LT((t - f.pixel).norm(), 0.05) << "channel " << k << " at " << u << "," << v;
    }
  }
  EXPECT_GT(checked, 3000);
}

TEST(Rectifier, EpipolarRowsEqualDefaultRig) { check_epipolar_rows(default_forklift_rig()); }
TEST(Rectifier, EpipolarRowsEqualPerturbedRig) { check_epipolar_rows(perturbed_rig()); }

TEST(Rectifier, ChannelsLookBackwardDownAndForward) {
  const MultiChannelRectifier rect(default_forklift_rig());
  ASSERT_EQ(rect.size(), 3u);
  const auto axis = [&](std::size_t k) {
    return Eigen::Vector3d(rect.channels()[k].vehicle_from_channel.rotation().col(2));
  };
  EXPECT_LT(axis(0).x(), -0.7);  // backward-down (50 deg)
  EXPECT_NEAR(axis(1).z(), -1.0, 1e-9);
  EXPECT_GT(axis(2).x(), 0.7);  // forward-down
  // Image x of every channel is the baseline direction (left -> right camera = vehicle -y).
  for (std::size_t k = 0; k < 3; ++k)
    EXPECT_NEAR(rect.channels()[k].vehicle_from_channel.rotation().col(0).y(), -1.0, 1e-9);
  EXPECT_NEAR(rect.channels()[1].baseline_m, 0.30, 1e-12);
}

TEST(Rectifier, ChannelsCoverTheAreaOfInterestWithoutHoles) {
  const Rig rig = default_forklift_rig();
  const MultiChannelRectifier rect(rig);
  const Rigid3 left_from_vehicle = rig.left().vehicle_from_camera.inverse();
  // The body mask is drawn conservatively (convex hulls of the faces' curved fisheye
  // projections, whole pixels): up to ~15 cm of ground beside the body's shadow is masked too.
  EgoBody body = rig.body();
  body.size += Eigen::Vector3d::Constant(0.3);
  int total = 0, covered = 0, owned_twice = 0;
  for (double x = -11; x <= 11; x += 0.1) {
    for (double y = -4; y <= 4; y += 0.1) {
      if (x * x / 121 + y * y / 16 > 1) continue;
      // Ground that the ego body hides from either camera cannot be covered.
      const Eigen::Vector3d g(x, y, 0);
      if (segment_hits_box(rig.left().vehicle_from_camera.translation(), g, body) ||
          segment_hits_box(rig.right().vehicle_from_camera.translation(), g, body))
        continue;
      ++total;
      int owners = 0;
      for (std::size_t k = 0; k < rect.size(); ++k) {
        const RectifiedChannel& ch = rect.channels()[k];
        const Projection pr =
            rect.project(k, Side::kLeft, left_from_vehicle * Eigen::Vector3d(x, y, 0));
        if (!pr.valid || !ch.camera.in_image(pr.pixel)) continue;
        const int u = int(std::lround(pr.pixel.x())), v = int(std::lround(pr.pixel.y()));
        if (u < 0 || v < 0 || u >= ch.camera.width() || v >= ch.camera.height()) continue;
        // Rows own directions up to the rounding of a pixel at the boundary between channels.
        if (v < ch.own_row_begin - 1 || v > ch.own_row_end) continue;
        if (!ch.valid.at<std::uint8_t>(v, u)) continue;
        ++owners;
      }
      covered += owners > 0;
      owned_twice += owners > 1;
    }
  }
  EXPECT_GT(total, 10000);
  EXPECT_EQ(covered, total);
  // Only the boundary row pairs may both claim a direction.
  EXPECT_LT(owned_twice, total / 50);
}

TEST(Rectifier, OwnedRowsPartitionTheTilts) {
  const MultiChannelRectifier rect(default_forklift_rig());
  const auto& ch = rect.channels();
  EXPECT_EQ(ch[0].own_row_end, ch[0].camera.height());  // the outer channels keep their outer rows
  EXPECT_EQ(ch[2].own_row_begin, 0);
  for (std::size_t k = 0; k < ch.size(); ++k) {
    const auto tilt = [&](int v) {
      return ch[k].angle_deg + std::atan((ch[k].camera.cy() - v) / ch[k].camera.fy()) * 180 / M_PI;
    };
    if (k > 0) {
      EXPECT_GE(tilt(ch[k].own_row_end - 1), 0.5 * (ch[k - 1].angle_deg + ch[k].angle_deg));
    }
    if (k + 1 < ch.size()) {
      EXPECT_LT(tilt(ch[k].own_row_begin), 0.5 * (ch[k + 1].angle_deg + ch[k].angle_deg));
    }
  }
}

TEST(Rectifier, RectifiesATexturedImage) {
  const Rig rig = default_forklift_rig();
  const MultiChannelRectifier rect(rig);
  cv::Mat img(1024, 1024, CV_8UC1);
  cv::randu(img, 0, 255);
  std::vector<cv::Mat> l, r;
  rect.rectify(img, img, l, r);
  ASSERT_EQ(l.size(), 3u);
  for (std::size_t k = 0; k < 3; ++k) {
    EXPECT_EQ(l[k].cols, rect.channels()[k].camera.width());
    EXPECT_EQ(l[k].rows, rect.channels()[k].camera.height());
    EXPECT_EQ(l[k].type(), CV_8UC1);
    EXPECT_GT(cv::mean(l[k])[0], 60.0);  // texture, not black borders
  }
}

// Our remap gives cv::remap's bits (INTER_LINEAR, fixed-point tables, zero border), SSE and the
// scalar reference alike: on the default channels' tables (border and masked pixels included)
// and on tables with every fraction, reaching past all four borders.
TEST(Rectifier, OwnRemapGivesOpenCvsBits) {
  const Rig rig = default_forklift_rig();
  const MultiChannelRectifier rect(rig);
  cv::Mat fisheye(rig.left().model.height(), rig.left().model.width(), CV_8UC1);
  cv::RNG(5).fill(fisheye, cv::RNG::UNIFORM, 0, 256);
  const auto same = [](const cv::Mat& a, const cv::Mat& b) {
    return a.size() == b.size() && cv::countNonZero(a != b) == 0;
  };
  for (const RectifiedChannel& ch : rect.channels())
    for (const bool left : {true, false}) {
      const cv::Mat& xy = left ? ch.map_left_xy : ch.map_right_xy;
      const cv::Mat& frac = left ? ch.map_left_frac : ch.map_right_frac;
      cv::Mat cv_out, ours, scalar;
      cv::remap(fisheye, cv_out, xy, frac, cv::INTER_LINEAR, cv::BORDER_CONSTANT, 0);
      remap_linear_u8(fisheye, xy, frac, ours);
      remap_linear_u8_scalar(fisheye, xy, frac, scalar);
      EXPECT_TRUE(same(cv_out, ours));
      EXPECT_TRUE(same(cv_out, scalar));
    }
  cv::Mat small(37, 53, CV_8UC1), mx(61, 83, CV_32FC1), my(61, 83, CV_32FC1);
  cv::RNG rng(6);
  rng.fill(small, cv::RNG::UNIFORM, 0, 256);
  for (int v = 0; v < mx.rows; ++v)
    for (int u = 0; u < mx.cols; ++u) {
      mx.at<float>(v, u) = float(rng.uniform(-3.0, 56.0));
      my.at<float>(v, u) = float(rng.uniform(-3.0, 40.0));
    }
  mx.at<float>(0, 0) = my.at<float>(0, 0) = 5.0f;  // a whole pixel: weight 1
  cv::Mat xy, frac, cv_out, ours;
  cv::convertMaps(mx, my, xy, frac, CV_16SC2);
  cv::remap(small, cv_out, xy, frac, cv::INTER_LINEAR, cv::BORDER_CONSTANT, 0);
  remap_linear_u8(small, xy, frac, ours);
  EXPECT_TRUE(same(cv_out, ours));
}

TEST(Rectifier, BadInputIsAnError) {
  const Rig rig = default_forklift_rig();
  RectifyOptions o;
  o.angles_deg = {10, 0};
  EXPECT_THROW(MultiChannelRectifier(rig, o), Error);
  o = {};
  o.width_px = 500;
  EXPECT_THROW(MultiChannelRectifier(rig, o), Error);
  o = {};
  o.across_fov_deg = 180;
  EXPECT_THROW(MultiChannelRectifier(rig, o), Error);
  const MultiChannelRectifier rect(rig);
  std::vector<cv::Mat> l, r;
  const cv::Mat ok(1024, 1024, CV_8UC1, cv::Scalar(0));
  EXPECT_THROW(rect.rectify(cv::Mat(), ok, l, r), Error);
  EXPECT_THROW(rect.rectify(ok, cv::Mat(512, 512, CV_8UC1), l, r), Error);
  EXPECT_THROW(rect.rectify(ok, cv::Mat(1024, 1024, CV_8UC3), l, r), Error);
  try {
    rect.rectify(ok, cv::Mat(512, 512, CV_8UC1), l, r);
  } catch (const Error& e) {
    EXPECT_EQ(e.field(), "right_image");
  }
}

}  // namespace
}  // namespace omni
