#pragma once
// The Kannala-Brandt fisheye model, exactly OpenCV's cv::fisheye model (fx, fy, cx, cy, k1..k4,
// zero skew), extended past 90 degrees off-axis: theta = atan2(r, z), so a 190-degree lens works.
//
//   theta_d = theta (1 + k1 theta^2 + k2 theta^4 + k3 theta^6 + k4 theta^8)
//   u = fx theta_d x / r + cx,  v = fy theta_d y / r + cy,  r = sqrt(x^2 + y^2)
#include <Eigen/Core>
#include <array>
#include <optional>
#include <string>

#include "omni/core/input_limits.hpp"

namespace omni {

struct Projection {
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();
  bool valid = false;  // the point lies inside the lens's field of view (need not be in the image)
};

struct Unprojection {
  Eigen::Vector3d ray = Eigen::Vector3d::UnitZ();  // unit vector in the camera frame
  bool valid = false;  // the pixel is within the field of view
};

class Fisheye {
 public:
  Fisheye() = default;
  // fov_deg: the full field of view; the distortion polynomial must be increasing up to fov_deg/2
  // (otherwise omni::Error naming "fov_deg").
  Fisheye(int width, int height, double fx, double fy, double cx, double cy,
          const std::array<double, 4>& k, double fov_deg);

  int width() const { return width_; }
  int height() const { return height_; }
  double fx() const { return fx_; }
  double fy() const { return fy_; }
  double cx() const { return cx_; }
  double cy() const { return cy_; }
  const std::array<double, 4>& k() const { return k_; }
  double fov_deg() const { return fov_deg_; }
  double max_theta_rad() const { return max_theta_; }

  // Camera-frame point -> pixel. jacobian (optional): d(u, v) / d(x, y, z).
  Projection project(const Eigen::Vector3d& p_in_camera,
                     Eigen::Matrix<double, 2, 3>* jacobian = nullptr) const;
  // Pixel -> unit ray; inverts project to machine precision within the field of view.
  Unprojection unproject(const Eigen::Vector2d& pixel) const;

  // theta_d(theta) and its derivative.
  double distort_theta(double theta) const;
  double distort_theta_derivative(double theta) const;
  // The theta whose distort_theta is theta_d (Newton); nullopt past the field of view.
  std::optional<double> undistort_theta(double theta_d) const;

  bool in_image(const Eigen::Vector2d& px) const {
    return px.x() >= -0.5 && px.y() >= -0.5 && px.x() < width_ - 0.5 && px.y() < height_ - 0.5;
  }

  // A copy for images resized by scale (e.g. 1024 -> 512: scale 0.5), pixel centres kept.
  Fisheye scaled(double scale) const;

 private:
  int width_ = 0, height_ = 0;
  double fx_ = 1, fy_ = 1, cx_ = 0, cy_ = 0;
  std::array<double, 4> k_{};
  double fov_deg_ = 180, max_theta_ = 1.5707963267948966, max_theta_d_ = 1.5707963267948966;
};

}  // namespace omni
