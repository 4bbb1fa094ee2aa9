#pragma once
// Constant-velocity Kalman filter on the ground plane (Eigen, fixed-size: no allocation).
//
// State x = [px, py, vx, vy]: position (m) and velocity (m/s) in the world frame. Process model:
// p += v dt, v unchanged, driven by white acceleration noise of standard deviation
// accel_sigma_mps2 per axis (Q = sigma_a^2 [dt^4/4, dt^3/2; dt^3/2, dt^2] per axis). Measurements:
// a position (m, noise sigma position_sigma_m) and, when the frame gave one, a velocity (m/s, noise
// sigma chosen by the caller: ICP and centroid motion differ in quality).
#include <Eigen/Core>

#include "omni/core/options.hpp"

namespace omni {

struct KalmanOptions {
  // m/s^2, > 0: process noise, how fast the velocity may change. People walk and vehicles drive
  // at a steady speed most of the time; a low value averages the velocity over about a second.
  double accel_sigma_mps2 = 0.4;
  // m, > 0: measured position's noise. A DEM cluster's footprint centre moves by about 0.12 m per
  // axis from frame to frame on a walking person (its visible side changes), i.e. 0.085 m a frame.
  double position_sigma_m = 0.10;
  double icp_velocity_sigma_mps = 0.35;  // m/s, > 0: an ICP motion's velocity noise
  // m/s, > 0: a centroid motion's velocity noise. It is the difference of two positions the
  // filter already takes in (0.12 m / 0.1 s = 1.2 m/s of noise and correlated with them), so it
  // is weighted low: it mostly gives a new track its first velocity.
  double centroid_velocity_sigma_mps = 3.0;
  double initial_velocity_sigma_mps = 2.0;    // m/s, > 0: a new track's velocity uncertainty
  template <class V>
  void visit(V& v) {
    v("accel_sigma_mps2", accel_sigma_mps2, "m/s^2, > 0, white acceleration process noise");
    v("position_sigma_m", position_sigma_m, "m, > 0, measured position noise");
    v("icp_velocity_sigma_mps", icp_velocity_sigma_mps, "m/s, > 0, ICP velocity noise");
    v("centroid_velocity_sigma_mps", centroid_velocity_sigma_mps,
      "m/s, > 0, centroid-motion velocity noise");
    v("initial_velocity_sigma_mps", initial_velocity_sigma_mps,
      "m/s, > 0, a new track's velocity uncertainty (velocity starts at 0)");
  }
  void check() const;
};

class ConstantVelocityKalman {
 public:
  using Vector4 = Eigen::Matrix<double, 4, 1>;
  using Matrix4 = Eigen::Matrix<double, 4, 4>;

  // Starts at position p (m) with zero velocity of uncertainty initial_velocity_sigma_mps.
  void init(const Eigen::Vector2d& p, const KalmanOptions& o);
  // Propagates the state by dt seconds (dt >= 0).
  void predict(double dt, const KalmanOptions& o);
  // Position-only update (noise position_sigma_m, or sigma_m, m, > 0).
  void update_position(const Eigen::Vector2d& p, const KalmanOptions& o);
  void update_position(const Eigen::Vector2d& p, double sigma_m);
  // Moves the position to p (m) with uncertainty sigma_m (m, > 0), keeping the velocity and its
  // uncertainty and forgetting their correlation with the old position: a measured centre that
  // jumped because the visible part of the object changed, not because it moved.
  void reset_position(const Eigen::Vector2d& p, double sigma_m);
  // Position and velocity update; velocity_sigma (m/s) is the velocity measurement's noise.
  void update(const Eigen::Vector2d& p, const Eigen::Vector2d& v, double velocity_sigma,
              const KalmanOptions& o);
  // A velocity measured along one direction only: speed (m/s) along the unit vector axis, noise
  // sigma (m/s, > 0). The other direction is informed only through the covariance.
  void update_velocity_along(const Eigen::Vector2d& axis, double speed, double sigma);

  Eigen::Vector2d position() const { return x_.head<2>(); }
  Eigen::Vector2d velocity() const { return x_.tail<2>(); }
  const Vector4& state() const { return x_; }
  const Matrix4& covariance() const { return p_; }

 private:
  Vector4 x_ = Vector4::Zero();
  Matrix4 p_ = Matrix4::Identity();
};

}  // namespace omni
