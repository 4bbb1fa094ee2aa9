#include "omni/stereo/frontend.hpp"

#include <gtest/gtest.h>

#include <cstdlib>

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "omni/camera/batch.hpp"
#include "omni/core/error.hpp"

namespace omni {
namespace {

// A small synthetic world for end-to-end depth checks (until the simulator's clips are used):
// a textured ground plane z = 0 and one textured box, ray-cast through the rig's fisheye model.
struct Scene {
  cv::Mat texture;        // CV_32F, tiled
  double texel_m = 0.03;  // ground texture resolution
  Eigen::Vector3d box_min{3.0, 1.0, 0.0}, box_max{4.0, 2.0, 1.5};

  Scene() {
    cv::Mat t(1024, 1024, CV_32FC1);
    cv::RNG rng(11);
    rng.fill(t, cv::RNG::UNIFORM, 0.0, 1.0);
    cv::GaussianBlur(t, texture, cv::Size(0, 0), 1.5);
    cv::normalize(texture, texture, 0, 1, cv::NORM_MINMAX);
  }
  double tex(double a, double b) const {
    const double fx = a / texel_m, fy = b / texel_m;
    const int x0 = int(std::floor(fx)), y0 = int(std::floor(fy));
    const double ax = fx - x0, ay = fy - y0;
    const auto at = [&](int x, int y) { return double(texture.at<float>(y & 1023, x & 1023)); };
    return (1 - ay) * ((1 - ax) * at(x0, y0) + ax * at(x0 + 1, y0)) +
           ay * ((1 - ax) * at(x0, y0 + 1) + ax * at(x0 + 1, y0 + 1));
  }
  // Distance along the unit ray to the first surface; the surface point's grey value.
  bool cast(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double& t, double& grey) const {
    t = 1e9;
    int face = -1;
    // Box (slab test).
    double t0 = 0, t1 = 1e9;
    int axis = -1;
    bool hit = true;
    for (int i = 0; i < 3 && hit; ++i) {
      if (std::abs(d[i]) < 1e-12) {
        hit = o[i] >= box_min[i] && o[i] <= box_max[i];
        continue;
      }
      double ta = (box_min[i] - o[i]) / d[i], tb = (box_max[i] - o[i]) / d[i];
      if (ta > tb) std::swap(ta, tb);
      if (ta > t0) t0 = ta, axis = i;
      t1 = std::min(t1, tb);
      hit = t0 <= t1;
    }
    if (hit && axis >= 0) t = t0, face = axis;
    if (d.z() < -1e-9) {
      const double tg = -o.z() / d.z();
      if (tg < t) t = tg, face = 3;
    }
    if (face < 0) return false;
    const Eigen::Vector3d p = o + t * d;
    if (face == 3)
      grey = tex(p.x(), p.y());
    else if (face == 2)
      grey = tex(p.x() + 7.1, p.y() + 3.3);
    else if (face == 1)
      grey = tex(p.x() + 11.7, p.z() + 5.1);
    else
      grey = tex(p.y() + 13.3, p.z() + 17.9);
    return true;
  }
};

cv::Mat render(const Scene& scene, const RigCamera& cam) {
  const RayImage rays = unproject_image(cam.model);
  cv::Mat img(cam.model.height(), cam.model.width(), CV_8UC1, cv::Scalar(0));
  const Eigen::Vector3d o = cam.vehicle_from_camera.translation();
  for (int v = 0; v < img.rows; ++v)
    for (int u = 0; u < img.cols; ++u) {
      if (!rays.valid.at<std::uint8_t>(v, u)) continue;
      const cv::Vec3f r = rays.rays.at<cv::Vec3f>(v, u);
      const Eigen::Vector3d d = cam.vehicle_from_camera.rotate(Eigen::Vector3d(r[0], r[1], r[2]));
      double t, g;
      if (scene.cast(o, d, t, g))
        img.at<std::uint8_t>(v, u) = cv::saturate_cast<std::uint8_t>(30 + 200 * g);
    }
  return img;
}

class FrontendOnSyntheticScene : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    rig_ = new Rig(default_forklift_rig());
    scene_ = new Scene();
    left_ = new cv::Mat(render(*scene_, rig_->left()));
    right_ = new cv::Mat(render(*scene_, rig_->right()));
    StereoFrontendOptions options;
    // Experiments: OMNI_STEREO_CONFIG names a StereoFrontendOptions YAML.
    if (const char* cfg = std::getenv("OMNI_STEREO_CONFIG")) load_options_file(cfg, options);
    frontend_ = new StereoFrontend(*rig_, options);
    cloud_ = new PointCloud();
    frontend_->process(*left_, *right_, *cloud_, &timing_);
  }
  static void TearDownTestSuite() {
    delete cloud_;
    delete frontend_;
    delete right_;
    delete left_;
    delete scene_;
    delete rig_;
  }
  static Rig* rig_;
  static Scene* scene_;
  static cv::Mat *left_, *right_;
  static StereoFrontend* frontend_;
  static PointCloud* cloud_;
  static StereoFrontendTiming timing_;
};
Rig* FrontendOnSyntheticScene::rig_ = nullptr;
Scene* FrontendOnSyntheticScene::scene_ = nullptr;
cv::Mat* FrontendOnSyntheticScene::left_ = nullptr;
cv::Mat* FrontendOnSyntheticScene::right_ = nullptr;
StereoFrontend* FrontendOnSyntheticScene::frontend_ = nullptr;
PointCloud* FrontendOnSyntheticScene::cloud_ = nullptr;
StereoFrontendTiming FrontendOnSyntheticScene::timing_;

double median(std::vector<double> v) {
  if (v.empty()) return 1e9;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

TEST_F(FrontendOnSyntheticScene, DepthIsAccurateOverTheAreaOfInterest) {
  ASSERT_GT(cloud_->size(), 50000u);
  const Eigen::Vector3d o = rig_->left().vehicle_from_camera.translation();
  std::vector<double> near_err, far_err;
  for (const CloudPoint& p : cloud_->points) {
    const Eigen::Vector3d q = p.p_vehicle.cast<double>();
    const Eigen::Vector3d d = (q - o).normalized();
    double t, g;
    ASSERT_TRUE(scene_->cast(o, d, t, g));
    const double true_range = t, range = (q - o).norm();
    const double ground_dist = std::hypot(q.x(), q.y());
    if (ground_dist <= 5.0) near_err.push_back(std::abs(range - true_range) / true_range);
    if (ground_dist >= 10.0 && ground_dist <= 11.0)
      far_err.push_back(std::abs(range - true_range) / true_range);
  }
  std::printf("median depth error: %.3f %% within 5 m (%zu points), %.3f %% at 10-11 m (%zu)\n",
              100 * median(near_err), near_err.size(), 100 * median(far_err), far_err.size());
  ASSERT_GT(near_err.size(), 1000u);
  ASSERT_GT(far_err.size(), 500u);
  // Measured 0.24 % and 0.82 % (512 px wide channels, f = 215 px, with the sub-pixel
  // post-filters; 1.39 % and 1.64 % without them; docs/stereo.md).
  EXPECT_LT(median(near_err), 0.004);
  EXPECT_LT(median(far_err), 0.011);
}

TEST_F(FrontendOnSyntheticScene, MostOfTheAreaOfInterestGetsADepth) {
  const Eigen::Vector3d o = rig_->left().vehicle_from_camera.translation();
  std::size_t total = 0, with_depth = 0;
  for (std::size_t k = 0; k < frontend_->num_channels(); ++k) {
    const RectifiedChannel& ch = frontend_->channel(k);
    const cv::Mat& disp = frontend_->disparity(k);
    const Eigen::Matrix3d r = ch.vehicle_from_channel.rotation();
    for (int v = ch.own_row_begin; v < ch.own_row_end; ++v)
      for (int u = 0; u < disp.cols; ++u) {
        if (!ch.valid.at<std::uint8_t>(v, u)) continue;
        const Eigen::Vector3d d = (r * Eigen::Vector3d((u - ch.camera.cx()) / ch.camera.fx(),
                                                       (v - ch.camera.cy()) / ch.camera.fy(), 1))
                                      .normalized();
        double t, g;
        if (!scene_->cast(o, d, t, g)) continue;
        const Eigen::Vector3d p = o + t * d;
        if (p.x() * p.x() / 121 + p.y() * p.y() / 16 > 1) continue;
        ++total;
        with_depth += std::isfinite(disp.at<float>(v, u)) ? 1 : 0;
      }
  }
  const double fraction = double(with_depth) / double(std::max<std::size_t>(total, 1));
  std::printf("valid depth on %.1f %% of %zu area-of-interest pixels\n", 100 * fraction, total);
  EXPECT_GT(total, 100000u);
  EXPECT_GT(fraction, 0.90);
}

TEST_F(FrontendOnSyntheticScene, CloudHasNoBodyPointsAndNoDoubleCounting) {
  const EgoBody& body = rig_->body();
  std::size_t per_channel[3] = {0, 0, 0};
  for (const CloudPoint& p : cloud_->points) {
    ASSERT_LT(p.channel, 3);
    ++per_channel[p.channel];
    const RectifiedChannel& ch = frontend_->channel(p.channel);
    ASSERT_GE(p.v, ch.own_row_begin);
    ASSERT_LT(p.v, ch.own_row_end);
    ASSERT_TRUE(ch.valid.at<std::uint8_t>(p.v, p.u));
    const Eigen::Vector3d q = p.p_vehicle.cast<double>();
    EXPECT_FALSE(((q - body.center).cwiseAbs() - body.size / 2).maxCoeff() < 0);
    EXPECT_GE(p.confidence, 0.0f);
    EXPECT_LE(p.confidence, 1.0f);
  }
  for (std::size_t k = 0; k < 3; ++k) EXPECT_GT(per_channel[k], 10000u) << "channel " << k;
}

// Nothing is farther than the floor: disparities below the floor's (less the gate) are invalid,
// before the post-filters (which move a disparity by at most the photometric step's 0.5 px; the
// mean stays within its neighbours).
TEST_F(FrontendOnSyntheticScene, NoDisparityBelowTheFloor) {
  const DisparityWindowOptions& o = frontend_->options().disparity_window;
  for (std::size_t k = 0; k < 3; ++k) {
    const std::vector<double> floor = floor_row_disparities(frontend_->channel(k));
    const cv::Mat& d = frontend_->disparity(k);
    for (int v = 0; v < d.rows; ++v)
      for (int u = 0; u < d.cols; ++u)
        if (std::isfinite(d.at<float>(v, u)) && floor[std::size_t(v)] > 0) {
          ASSERT_GE(d.at<float>(v, u), floor[std::size_t(v)] - o.below_floor_px - 0.5 - 1e-4)
              << "channel " << k << " pixel " << u << ", " << v;
        }
  }
}

TEST_F(FrontendOnSyntheticScene, ExposesChannelImagesAndTimings) {
  ASSERT_EQ(frontend_->num_channels(), 3u);
  for (std::size_t k = 0; k < 3; ++k) {
    EXPECT_EQ(frontend_->rectified(k, Side::kLeft).size(), frontend_->disparity(k).size());
    EXPECT_EQ(frontend_->rectified(k, Side::kRight).type(), CV_8UC1);
    EXPECT_EQ(frontend_->confidence(k).type(), CV_32FC1);
  }
  EXPECT_GT(timing_.match_ms, 0.0);
  EXPECT_GT(timing_.rectify_ms, 0.0);
}

// Each row's search window starts below the floor's disparity on that row (the farthest surface
// the row sees) by the margin, and covers the whole box of the synthetic scene.
TEST(Frontend, DisparityWindowsStartBelowTheFloor) {
  const Rig rig = default_forklift_rig();
  const StereoFrontendOptions o;
  const MultiChannelRectifier rect(rig, o.rectify);
  for (const RectifiedChannel& ch : rect.channels()) {
    const std::vector<int> first = floor_disparity_windows(ch, o.disparity_window, 64);
    ASSERT_EQ(int(first.size()), ch.camera.height());
    const Eigen::Matrix3d r = ch.vehicle_from_channel.rotation();
    const double h = ch.vehicle_from_channel.translation().z();
    for (int v = 0; v < ch.camera.height(); ++v)
      for (int u = 0; u < ch.camera.width(); u += 17) {
        const double down =
            -(r * Eigen::Vector3d((u - ch.camera.cx()) / ch.camera.fx(),
                                  (v - ch.camera.cy()) / ch.camera.fy(), 1.0)).z();
        const double floor_d = ch.camera.fx() * ch.baseline_m * down / h;
        // The floor's disparity is the same along a row: first = floor(floor_d - margin), >= 0.
        const double want = std::max(0.0, floor_d - o.disparity_window.floor_margin_px);
        EXPECT_LE(first[std::size_t(v)], want + 1e-9);
        EXPECT_GT(first[std::size_t(v)] + 1.0, want - 1e-9);
      }
  }
  // The nadir channel: floor at 14.3 px on every row, window [8, 40).
  const std::vector<int> nadir = floor_disparity_windows(rect.channels()[1], o.disparity_window, 64);
  EXPECT_EQ(*std::min_element(nadir.begin(), nadir.end()), 8);
  EXPECT_EQ(*std::max_element(nadir.begin(), nadir.end()), 8);
}

TEST(Frontend, BadInputIsAnError) {
  const Rig rig = default_forklift_rig();
  StereoFrontendOptions o;
  o.matcher.sgm.max_disparity = 50;
  EXPECT_THROW(StereoFrontend(rig, o), Error);
  StereoFrontendOptions narrow;
  narrow.rectify.width_px = 64;
  narrow.matcher.set_max_disparity(64);
  EXPECT_THROW(StereoFrontend(rig, narrow), Error);
  const StereoFrontendOptions defaults;
  StereoFrontend fe(rig, defaults);
  PointCloud cloud;
  EXPECT_THROW(fe.process(cv::Mat(), cv::Mat(), cloud), Error);
  EXPECT_THROW(fe.process(cv::Mat(1024, 1024, CV_8UC1), cv::Mat(1000, 1024, CV_8UC1), cloud),
               Error);
  // Options load from YAML with unknown keys rejected.
  StereoFrontendOptions y;
  EXPECT_THROW(load_options(YAML::Load("matcher: {sgm: {p3: 1}}"), y, "x.yaml"), Error);
  load_options(YAML::Load("matcher: {sgm: {p1: 9}}"), y, "x.yaml");
  EXPECT_EQ(y.matcher.sgm.p1, 9);
}

}  // namespace
}  // namespace omni
