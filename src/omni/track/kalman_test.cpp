#include "omni/track/kalman.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace omni {
namespace {

TEST(Kalman, ConvergesToAConstantVelocityFromNoisyPositions) {
  KalmanOptions o;
  ConstantVelocityKalman kf;
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0.0, 0.05);
  const Eigen::Vector2d v(1.2, -0.4), p0(2.0, 1.0);
  const double dt = 0.1;
  kf.init(p0, o);
  for (int k = 1; k <= 80; ++k) {
    kf.predict(dt, o);
    const Eigen::Vector2d p = p0 + v * (k * dt) + Eigen::Vector2d(noise(rng), noise(rng));
    kf.update_position(p, o);
  }
  EXPECT_NEAR(kf.velocity().x(), v.x(), 0.15);
  EXPECT_NEAR(kf.velocity().y(), v.y(), 0.15);
  EXPECT_NEAR((kf.position() - (p0 + v * 8.0)).norm(), 0, 0.1);
}

TEST(Kalman, VelocityMeasurementsConvergeFasterThanPositionsAlone) {
  KalmanOptions o;
  ConstantVelocityKalman a, b;
  const Eigen::Vector2d v(0.0, 1.5);
  a.init({0, 0}, o);
  b.init({0, 0}, o);
  for (int k = 1; k <= 3; ++k) {
    const Eigen::Vector2d p = v * (k * 0.1);
    a.predict(0.1, o);
    b.predict(0.1, o);
    a.update_position(p, o);
    b.update(p, v, o.icp_velocity_sigma_mps, o);
  }
  EXPECT_LT((b.velocity() - v).norm(), (a.velocity() - v).norm());
  EXPECT_NEAR(b.velocity().y(), 1.5, 0.2);
  // The covariance stays symmetric and positive.
  EXPECT_TRUE(b.covariance().isApprox(b.covariance().transpose()));
  EXPECT_GT(b.covariance().diagonal().minCoeff(), 0);
}

TEST(Kalman, ResetPositionMovesThePositionAndKeepsTheVelocity) {
  KalmanOptions o;
  ConstantVelocityKalman kf;
  kf.init({0, 0}, o);
  for (int k = 1; k <= 20; ++k) {
    kf.predict(0.1, o);
    kf.update({0.1 * k, 0}, {1.0, 0}, o.icp_velocity_sigma_mps, o);
  }
  const Eigen::Vector2d v = kf.velocity();
  kf.reset_position({5.0, 1.0}, 0.1);
  EXPECT_EQ(kf.position(), Eigen::Vector2d(5.0, 1.0));
  EXPECT_EQ(kf.velocity(), v);
  EXPECT_NEAR(kf.covariance()(0, 0), 0.01, 1e-12);
  EXPECT_EQ(kf.covariance()(0, 2), 0.0);
  // A position update at the new position leaves the velocity where it was; one 1 m off moves it.
  kf.predict(0.1, o);
  kf.update_position(kf.position(), 0.1);
  EXPECT_NEAR((kf.velocity() - v).norm(), 0, 1e-9);
  ConstantVelocityKalman far = kf;
  far.update_position(kf.position() + Eigen::Vector2d(1.0, 0), 0.1);
  ConstantVelocityKalman loose = kf;
  loose.update_position(kf.position() + Eigen::Vector2d(1.0, 0), 1.0);
  EXPECT_GT(far.velocity().x() - v.x(), 5 * (loose.velocity().x() - v.x()));
}

TEST(Kalman, AVelocityAlongOneAxisMovesOnlyThatComponent) {
  KalmanOptions o;
  ConstantVelocityKalman kf;
  kf.init({0, 0}, o);
  const Eigen::Vector2d axis = Eigen::Vector2d(1, 1).normalized();
  for (int k = 0; k < 5; ++k) kf.update_velocity_along(axis, 2.0, 0.4);
  // Along the axis the velocity reaches the measurement; across it stays 0 (no correlation yet).
  EXPECT_NEAR(kf.velocity().dot(axis), 2.0, 0.05);
  EXPECT_NEAR(kf.velocity().dot(Eigen::Vector2d(-axis.y(), axis.x())), 0.0, 1e-9);
  EXPECT_LT(kf.covariance()(2, 2), o.initial_velocity_sigma_mps * o.initial_velocity_sigma_mps);
  EXPECT_TRUE(kf.covariance().isApprox(kf.covariance().transpose()));
  // A NaN measurement changes nothing.
  const ConstantVelocityKalman before = kf;
  kf.update_velocity_along(axis, std::nan(""), 0.4);
  EXPECT_EQ(kf.state(), before.state());
}

}  // namespace
}  // namespace omni
