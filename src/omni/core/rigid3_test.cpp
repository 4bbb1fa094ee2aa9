#include "omni/core/rigid3.hpp"

#include <gtest/gtest.h>

#include <opencv2/calib3d.hpp>

#include "omni/core/error.hpp"

namespace omni {
namespace {

Rigid3 sample(double angle, Eigen::Vector3d axis, Eigen::Vector3d t) {
  return Rigid3::from_axis_angle(axis, angle, t);
}

TEST(Rigid3, ComposeAndInverseRoundTrip) {
  const Rigid3 b_from_a = sample(0.7, {1, 2, 3}, {0.1, -2, 4.5});
  const Rigid3 c_from_b = sample(-1.9, {0, 1, -1}, {3, 0, -1});
  const Eigen::Vector3d p_in_a(0.3, -0.4, 2.0);
  EXPECT_TRUE(((c_from_b * b_from_a) * p_in_a).isApprox(c_from_b * (b_from_a * p_in_a), 1e-12));
  EXPECT_TRUE((b_from_a.inverse() * (b_from_a * p_in_a)).isApprox(p_in_a, 1e-12));
  EXPECT_TRUE((b_from_a * b_from_a.inverse()).is_approx(Rigid3::identity(), 1e-12));
}

TEST(Rigid3, OpenCvRodriguesAndMatrixAgree) {
  const Rigid3 t = sample(1.1, {0.2, -0.5, 0.8}, {1, 2, 3});
  cv::Mat r, tr;
  t.to_cv(r, tr);
  cv::Mat rvec;
  cv::Rodrigues(r, rvec);
  EXPECT_TRUE(Rigid3::from_cv(rvec, tr).is_approx(t, 1e-9));
  EXPECT_TRUE(Rigid3::from_cv(r, tr).is_approx(t, 1e-12));
  EXPECT_TRUE(Rigid3::from_matrix(t.matrix()).is_approx(t, 1e-12));
}

TEST(Rigid3, RejectsNonRotation) {
  Eigen::Matrix3d m = Eigen::Matrix3d::Identity();
  m(0, 0) = 2.0;
  EXPECT_THROW(Rigid3(m, Eigen::Vector3d::Zero()), CheckFailure);
  EXPECT_THROW(Rigid3(-Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero()), CheckFailure);
}

}  // namespace
}  // namespace omni
