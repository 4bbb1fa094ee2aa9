#include "omni/track/icp.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

namespace omni {
namespace {

// An L-shaped closed contour (a box corner with a bump), asymmetric so that ICP has one answer.
std::vector<Eigen::Vector2d> l_shape() {
  return {{0, 0}, {0.8, 0}, {0.8, 0.3}, {0.3, 0.3}, {0.3, 0.6}, {0, 0.6}};
}

std::vector<Eigen::Vector2d> moved(const std::vector<Eigen::Vector2d>& p, double angle,
                                   const Eigen::Vector2d& t) {
  const Eigen::Matrix2d r = Eigen::Rotation2Dd(angle).toRotationMatrix();
  std::vector<Eigen::Vector2d> q;
  for (const auto& x : p) q.push_back(r * x + t);
  return q;
}

TEST(Icp, ClosedFormFitRecoversAnExactMotion) {
  const auto p = l_shape();
  const auto q = moved(p, 0.4, {1.0, -2.0});
  Eigen::Matrix2d r;
  Eigen::Vector2d t;
  fit_rigid_2d(p, q, {0, 1, 2, 3, 4, 5}, r, t);
  EXPECT_NEAR(std::atan2(r(1, 0), r(0, 0)), 0.4, 1e-12);
  EXPECT_NEAR((t - Eigen::Vector2d(1.0, -2.0)).norm(), 0, 1e-12);
}

TEST(Icp, RecoversRotationAndTranslationOfAContour) {
  const auto model = l_shape();
  const double angle = 8.0 * M_PI / 180;
  const Eigen::Vector2d t(0.12, -0.07);
  // The data contour starts at another vertex (the resampled points differ from the model's).
  auto data = moved(model, angle, t);
  std::rotate(data.begin(), data.begin() + 2, data.end());
  IcpOptions o;
  o.sample_step_m = 0.02;
  o.max_points = 200;
  o.max_iterations = 100;
  o.tolerance_m = 1e-7;
  IcpScratch s;
  const IcpResult r = icp_2d(model, data, o, s);
  ASSERT_TRUE(r.converged) << r.iterations << " " << r.rms_m;
  // Point-to-point ICP on sampled contours stops where no sample's nearest neighbour changes any
  // more: within a fraction of the sample spacing of the true motion, not exactly on it.
  EXPECT_NEAR(std::atan2(r.rotation(1, 0), r.rotation(0, 0)), angle, 1.0 * M_PI / 180);
  EXPECT_NEAR(r.translation.x(), t.x(), 0.015);
  EXPECT_NEAR(r.translation.y(), t.y(), 0.015);
  // Every vertex lands within 1 cm (1.5 data sample spacings) of where the true motion puts it.
  const auto truth = moved(model, angle, t);
  for (std::size_t i = 0; i < model.size(); ++i)
    EXPECT_LT((r.rotation * model[i] + r.translation - truth[i]).norm(), 0.01) << i;
  EXPECT_LT(r.rms_m, 0.01);
}

TEST(Icp, TooFewPointsOrNoOverlapIsNotConverged) {
  IcpOptions o;
  IcpScratch s;
  const std::vector<Eigen::Vector2d> dot{{1, 1}};
  EXPECT_FALSE(icp_2d(dot, dot, o, s).converged);
  EXPECT_FALSE(icp_2d({}, l_shape(), o, s).converged);
  // Same centroid, shapes that cannot be aligned within max_rms_m: a long bar onto a square.
  const std::vector<Eigen::Vector2d> bar{{-1.5, -0.05}, {1.5, -0.05}, {1.5, 0.05}, {-1.5, 0.05}};
  const std::vector<Eigen::Vector2d> square{{-0.3, -0.3}, {0.3, -0.3}, {0.3, 0.3}, {-0.3, 0.3}};
  EXPECT_FALSE(icp_2d(bar, square, o, s).converged);
}

TEST(Icp, ResampleSpacesPointsAlongThePerimeter) {
  std::vector<Eigen::Vector2d> out;
  const std::vector<Eigen::Vector2d> square{{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  resample_contour(square, 0.25, 100, out);
  EXPECT_EQ(out.size(), 16u);
  resample_contour(square, 0.01, 8, out);  // capped: the step grows to 0.5 m
  EXPECT_EQ(out.size(), 8u);
  EXPECT_NEAR((out[1] - out[0]).norm(), 0.5, 1e-12);
}

TEST(Icp, AGrowingContourAlignsFromThePredictionNotTheCentroids) {
  // A vehicle driving along -x comes into view: last frame 2 m of it (x in [0, 2]), now 2.5 m
  // (x in [-0.16, 2.34]): the front moved by -0.16 m while the centroid moved by +0.09 m. From the
  // centroid offset neither end pairs up (0.25 m, beyond max_pair_m) and the sides leave the
  // motion along x where it started; from a predicted motion of -0.1 m the front ends pair (the
  // back end, a view boundary, stays beyond max_pair_m) and give the -0.16 m.
  const std::vector<Eigen::Vector2d> model = {{0, -0.5}, {2, -0.5}, {2, 0.5}, {0, 0.5}};
  const std::vector<Eigen::Vector2d> data = {{-0.16, -0.5}, {2.34, -0.5}, {2.34, 0.5}, {-0.16, 0.5}};
  IcpOptions o;
  o.max_pair_m = 0.15;
  IcpScratch s;
  const Eigen::Vector2d predicted(-0.1, 0);
  const IcpResult from_prediction = icp_2d(model, data, o, s, &predicted);
  ASSERT_TRUE(from_prediction.converged);
  EXPECT_NEAR(from_prediction.translation.x(), -0.16, 0.03);
  EXPECT_NEAR(from_prediction.translation.y(), 0, 0.03);
  const IcpResult from_centroids = icp_2d(model, data, o, s);
  EXPECT_FALSE(from_centroids.converged && std::abs(from_centroids.translation.x() + 0.16) < 0.03);
}

}  // namespace
}  // namespace omni
