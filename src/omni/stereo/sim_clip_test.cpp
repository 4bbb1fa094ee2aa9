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
  // 3 % at 11 m): measured 0.95 % and 2.86 % on these two frames, 99.4 % valid (12 frames,
  // `omnistereo bench stereo-depth`: 0.94 % and 2.43 %; docs/stereo.md).
  EXPECT_LT(median(near_err), 0.0100);
  EXPECT_LT(median(far_err), 0.0295);
  EXPECT_GT(density, 0.98);
}

// AD-census (the front end's default) against the census alone on the objects of a frame
// (people, boxes, racks: points whose true position is 0.3 m or more above the floor): fewer of
// their points are off by more than 5 % of the range. On the floor the two match alike.
TEST(SimClip, AdCensusPlacesObjectPointsBetter) {
  sim::Simulator simulator(sim::load_scenario("warehouse-basic"));
  const Rig& rig = simulator.rig();
  sim::SimFrame frame;
  simulator.render(0, frame, false);
  const Rigid3& vehicle_from_left = rig.left().vehicle_from_camera;
  const Rigid3 left_from_vehicle = vehicle_from_left.inverse();
  const auto gross_share = [&](const StereoFrontendOptions& options) {
    StereoFrontend fe(rig, options);
    PointCloud cloud;
    fe.process(frame.images.left, frame.images.right, cloud);
    std::size_t n = 0, gross = 0;
    for (const CloudPoint& p : cloud.points) {
      const Eigen::Vector3d q = left_from_vehicle * p.p_vehicle.cast<double>();
      const double truth = gt_range_along(rig.left().model, frame.camera[0].depth, q);
      if (!(truth > 0) || (vehicle_from_left * (q * (truth / q.norm()))).z() < 0.3) continue;
      ++n;
      gross += std::abs(q.norm() - truth) > 0.05 * truth;
    }
    EXPECT_GT(n, 20000u);
    return double(gross) / double(std::max<std::size_t>(n, 1));
  };
  StereoFrontendOptions census_only;
  census_only.matcher.sgm.ad_cap = 0;
  ASSERT_GT(StereoFrontendOptions().matcher.sgm.ad_cap, 0);
  const double without = gross_share(census_only), with = gross_share(StereoFrontendOptions());
  std::printf("object points off by > 5 %%: %.2f %% with the census alone, %.2f %% with "
              "AD-census\n",
              100 * without, 100 * with);
  EXPECT_LT(with, 0.95 * without);
}

}  // namespace
}  // namespace omni
