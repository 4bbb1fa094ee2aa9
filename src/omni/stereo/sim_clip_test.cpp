// End to end on the simulator: a short warehouse-basic clip rendered in-process, its exact
// per-pixel depth as ground truth for the front end's cloud.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <opencv2/imgproc.hpp>

#include "omni/sim/simulator.hpp"
#include "omni/stereo/depth_check.hpp"
#include "omni/stereo/frontend.hpp"

namespace omni {
namespace {

double median(std::vector<double> v) {
  if (v.empty()) return 1e9;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

TEST(SimClip, WarehouseBasicDepthAccuracyAndDensity) {
  sim::Simulator simulator(sim::load_scenario("warehouse-basic"));
  const Rig& rig = simulator.rig();
  StereoFrontendOptions options;
  // Experiments: OMNI_STEREO_CONFIG names a StereoFrontendOptions YAML.
  if (const char* cfg = std::getenv("OMNI_STEREO_CONFIG")) load_options_file(cfg, options);
  StereoFrontend fe(rig, options);
  const Rigid3 left_from_vehicle = rig.left().vehicle_from_camera.inverse();
  const Fisheye& fish = rig.left().model;
  std::vector<double> near_err, far_err, signed_err;
  TexturedCoverage coverage;
  sim::SimFrame frame;
  PointCloud cloud;
  for (const std::int64_t index : {0, 10}) {
    simulator.render(index, frame, false);
    fe.process(frame.images.left, frame.images.right, cloud);
    const cv::Mat& depth = frame.camera[0].depth;
    for (const CloudPoint& p : cloud.points) {
      const Eigen::Vector3d q = left_from_vehicle * p.p_vehicle.cast<double>();
      const double truth = gt_range_along(fish, depth, q);
      if (!(truth > 0)) continue;
      const double err = std::abs(q.norm() - truth) / truth;
      if (index == 0) signed_err.push_back((q.norm() - truth) / truth);
      const double ground = std::hypot(p.p_vehicle.x(), p.p_vehicle.y());
      if (ground <= 5.0) near_err.push_back(err);
      if (ground >= 10.0 && ground <= 11.0) far_err.push_back(err);
    }
    // Density over textured pixels (local grey-level spread) that see the area of interest.
    coverage += textured_coverage(fe, depth);
  }
  std::printf("signed median depth error %.2f %% (small against the spread: matching noise)\n",
              100 * median(signed_err));
  const double density = coverage.fraction();
  std::printf(
      "warehouse-basic: median depth error %.2f %% within 5 m (%zu points), %.2f %% at "
      "10-11 m (%zu); valid depth on %.1f %% of %zu textured area-of-interest pixels\n",
      100 * median(near_err), near_err.size(), 100 * median(far_err), far_err.size(), 100 * density,
      coverage.textured);
  ASSERT_GT(near_err.size(), 10000u);
  ASSERT_GT(far_err.size(), 1000u);
  // Regression bounds just above today's figures, which meet the targets (1 % within 5 m,
  // 3 % at 11 m): measured 0.99 % and 2.89 % on these two frames, 99.3 % valid (12 frames,
  // `omnistereo bench stereo-depth`: 0.98 % and 2.46 %; docs/stereo.md).
  EXPECT_LT(median(near_err), 0.0100);
  EXPECT_LT(median(far_err), 0.0295);
  EXPECT_GT(density, 0.98);
}

}  // namespace
}  // namespace omni
