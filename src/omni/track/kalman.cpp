#include "omni/track/kalman.hpp"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <cmath>

namespace omni {

void KalmanOptions::check() const {
  require(accel_sigma_mps2 > 0, "accel_sigma_mps2", "a positive acceleration (m/s^2)");
  require(position_sigma_m > 0, "position_sigma_m", "a positive distance (m)");
  require(icp_velocity_sigma_mps > 0, "icp_velocity_sigma_mps", "a positive speed (m/s)");
  require(centroid_velocity_sigma_mps > 0, "centroid_velocity_sigma_mps", "a positive speed (m/s)");
  require(initial_velocity_sigma_mps > 0, "initial_velocity_sigma_mps", "a positive speed (m/s)");
}

void ConstantVelocityKalman::init(const Eigen::Vector2d& p, const KalmanOptions& o) {
  x_ << p.x(), p.y(), 0, 0;
  p_.setZero();
  p_(0, 0) = p_(1, 1) = o.position_sigma_m * o.position_sigma_m;
  p_(2, 2) = p_(3, 3) = o.initial_velocity_sigma_mps * o.initial_velocity_sigma_mps;
}

void ConstantVelocityKalman::predict(double dt, const KalmanOptions& o) {
  if (!(dt > 0)) return;
  Matrix4 f = Matrix4::Identity();
  f(0, 2) = f(1, 3) = dt;
  const double a2 = o.accel_sigma_mps2 * o.accel_sigma_mps2;
  Matrix4 q = Matrix4::Zero();
  for (int k = 0; k < 2; ++k) {
    q(k, k) = a2 * dt * dt * dt * dt / 4;
    q(k, k + 2) = q(k + 2, k) = a2 * dt * dt * dt / 2;
    q(k + 2, k + 2) = a2 * dt * dt;
  }
  x_ = f * x_;
  p_ = f * p_ * f.transpose() + q;
}

void ConstantVelocityKalman::update_position(const Eigen::Vector2d& p, const KalmanOptions& o) {
  update_position(p, o.position_sigma_m);
}

void ConstantVelocityKalman::reset_position(const Eigen::Vector2d& p, double sigma_m) {
  x_.head<2>() = p;
  p_.topLeftCorner<2, 2>() = Eigen::Matrix2d::Identity() * sigma_m * sigma_m;
  p_.topRightCorner<2, 2>().setZero();
  p_.bottomLeftCorner<2, 2>().setZero();
}

void ConstantVelocityKalman::update_position(const Eigen::Vector2d& p, double sigma_m) {
  // H = [I 0]: innovation covariance S = P_pp + R.
  const Eigen::Matrix2d s = p_.topLeftCorner<2, 2>() + Eigen::Matrix2d::Identity() * sigma_m * sigma_m;
  const Eigen::Matrix<double, 4, 2> k = p_.leftCols<2>() * s.inverse();
  x_ += k * (p - x_.head<2>());
  p_ = (Matrix4::Identity() - k * Eigen::Matrix<double, 2, 4>::Identity()) * p_;
  p_ = 0.5 * (p_ + p_.transpose());
}

void ConstantVelocityKalman::update(const Eigen::Vector2d& p, const Eigen::Vector2d& v,
                                    double velocity_sigma, const KalmanOptions& o) {
  Vector4 z;
  z << p, v;
  Matrix4 r = Matrix4::Zero();
  r(0, 0) = r(1, 1) = o.position_sigma_m * o.position_sigma_m;
  r(2, 2) = r(3, 3) = velocity_sigma * velocity_sigma;
  // H = I.
  const Matrix4 s = p_ + r;
  const Matrix4 k = p_ * s.ldlt().solve(Matrix4::Identity());
  x_ += k * (z - x_);
  p_ = (Matrix4::Identity() - k) * p_;
  p_ = 0.5 * (p_ + p_.transpose());
}

void ConstantVelocityKalman::update_velocity_along(const Eigen::Vector2d& axis, double speed,
                                                   double sigma) {
  // H = [0 0 axis^T]: a scalar measurement, innovation variance H P H^T + sigma^2.
  Vector4 h = Vector4::Zero();
  h.tail<2>() = axis;
  const Vector4 ph = p_ * h;
  const double s = h.dot(ph) + sigma * sigma;
  if (!(s > 0) || !std::isfinite(speed)) return;
  const Vector4 k = ph / s;
  x_ += k * (speed - h.dot(x_));
  p_ -= k * ph.transpose();
  p_ = 0.5 * (p_ + p_.transpose());
}

}  // namespace omni
