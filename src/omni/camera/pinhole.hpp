#pragma once
// An ideal pinhole camera (no distortion): the virtual cameras of rectification.
#include <Eigen/Core>

#include "omni/camera/fisheye.hpp"

namespace omni {

class Pinhole {
 public:
  Pinhole() = default;
  Pinhole(int width, int height, double fx, double fy, double cx, double cy);
  // A camera of the given size whose horizontal field of view is hfov_deg, centred principal point.
  static Pinhole from_fov(int width, int height, double hfov_deg, double vfov_deg);

  int width() const { return width_; }
  int height() const { return height_; }
  double fx() const { return fx_; }
  double fy() const { return fy_; }
  double cx() const { return cx_; }
  double cy() const { return cy_; }
  Eigen::Matrix3d K() const;

  // Valid for points in front of the camera (z > 0).
  Projection project(const Eigen::Vector3d& p_in_camera,
                     Eigen::Matrix<double, 2, 3>* jacobian = nullptr) const;
  Unprojection unproject(const Eigen::Vector2d& pixel) const;
  bool in_image(const Eigen::Vector2d& px) const {
    return px.x() >= -0.5 && px.y() >= -0.5 && px.x() < width_ - 0.5 && px.y() < height_ - 0.5;
  }

 private:
  int width_ = 0, height_ = 0;
  double fx_ = 1, fy_ = 1, cx_ = 0, cy_ = 0;
};

}  // namespace omni
