#include "omni/camera/pinhole.hpp"

#include <cmath>
#include <numbers>

#include "omni/core/error.hpp"

namespace omni {

Pinhole::Pinhole(int width, int height, double fx, double fy, double cx, double cy)
    : width_(width), height_(height), fx_(fx), fy_(fy), cx_(cx), cy_(cy) {
  if (width <= 0 || height <= 0) throw Error("", "image_size", "positive width and height");
  if (!(fx > 0 && fy > 0)) throw Error("", "fx/fy", "positive focal lengths");
}

Pinhole Pinhole::from_fov(int width, int height, double hfov_deg, double vfov_deg) {
  if (!(hfov_deg > 0 && hfov_deg < 180 && vfov_deg > 0 && vfov_deg < 180))
    throw Error("", "fov_deg", "pinhole fields of view in (0, 180) degrees");
  const double fx = 0.5 * width / std::tan(hfov_deg * std::numbers::pi / 360.0);
  const double fy = 0.5 * height / std::tan(vfov_deg * std::numbers::pi / 360.0);
  return Pinhole(width, height, fx, fy, 0.5 * (width - 1), 0.5 * (height - 1));
}

Eigen::Matrix3d Pinhole::K() const {
  Eigen::Matrix3d k;
  k << fx_, 0, cx_, 0, fy_, cy_, 0, 0, 1;
  return k;
}

Projection Pinhole::project(const Eigen::Vector3d& p, Eigen::Matrix<double, 2, 3>* jacobian) const {
  Projection out;
  if (p.z() <= 0) return out;
  const double iz = 1.0 / p.z();
  out.valid = true;
  out.pixel = {cx_ + fx_ * p.x() * iz, cy_ + fy_ * p.y() * iz};
  if (jacobian)
    *jacobian << fx_ * iz, 0, -fx_ * p.x() * iz * iz, 0, fy_ * iz, -fy_ * p.y() * iz * iz;
  return out;
}

Unprojection Pinhole::unproject(const Eigen::Vector2d& px) const {
  return {Eigen::Vector3d((px.x() - cx_) / fx_, (px.y() - cy_) / fy_, 1.0).normalized(), true};
}

}  // namespace omni
