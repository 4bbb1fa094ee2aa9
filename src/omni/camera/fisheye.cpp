#include "omni/camera/fisheye.hpp"

#include <cmath>
#include <numbers>

#include "omni/core/error.hpp"

namespace omni {

Fisheye::Fisheye(int width, int height, double fx, double fy, double cx, double cy,
                 const std::array<double, 4>& k, double fov_deg)
    : width_(width), height_(height), fx_(fx), fy_(fy), cx_(cx), cy_(cy), k_(k), fov_deg_(fov_deg) {
  if (width <= 0 || height <= 0 || width > limits::kMaxImageSide || height > limits::kMaxImageSide)
    throw Error("", "image_size",
                "width and height in [1, " + std::to_string(limits::kMaxImageSide) + "] px",
                std::to_string(width) + "x" + std::to_string(height));
  if (!(fx > 0 && fy > 0)) throw Error("", "fx/fy", "positive focal lengths");
  if (!(fov_deg > 0 && fov_deg < 360)) throw Error("", "fov_deg", "a field of view in (0, 360)");
  max_theta_ = fov_deg * std::numbers::pi / 360.0;
  // The model is only invertible while theta_d grows with theta.
  for (int i = 0; i <= 1000; ++i) {
    const double t = max_theta_ * i / 1000.0;
    if (distort_theta_derivative(t) <= 0)
      throw Error("", "fov_deg",
                  "a field of view over which the distortion polynomial is increasing (it stops at " +
                      std::to_string(t * 360.0 / std::numbers::pi) + " degrees)",
                  std::to_string(fov_deg));
  }
  max_theta_d_ = distort_theta(max_theta_);
}

double Fisheye::distort_theta(double t) const {
  const double t2 = t * t;
  return t * (1 + t2 * (k_[0] + t2 * (k_[1] + t2 * (k_[2] + t2 * k_[3]))));
}

double Fisheye::distort_theta_derivative(double t) const {
  const double t2 = t * t;
  return 1 + t2 * (3 * k_[0] + t2 * (5 * k_[1] + t2 * (7 * k_[2] + t2 * 9 * k_[3])));
}

std::optional<double> Fisheye::undistort_theta(double theta_d) const {
  if (theta_d < 0 || theta_d > max_theta_d_ * (1 + 1e-12)) return std::nullopt;
  double t = std::min(theta_d, max_theta_);
  for (int i = 0; i < 50; ++i) {
    const double step = (distort_theta(t) - theta_d) / distort_theta_derivative(t);
    t = std::clamp(t - step, 0.0, max_theta_);
    if (std::abs(step) < 1e-15) break;
  }
  return t;
}

Projection Fisheye::project(const Eigen::Vector3d& p, Eigen::Matrix<double, 2, 3>* jacobian) const {
  Projection out;
  const double x = p.x(), y = p.y(), z = p.z();
  const double r2 = x * x + y * y;
  const double r = std::sqrt(r2);
  const double rho2 = r2 + z * z;
  if (rho2 <= 0) return out;
  const double theta = std::atan2(r, z);
  out.valid = theta <= max_theta_;
  if (r < 1e-12 * std::abs(z)) {
    // On the axis theta_d / r -> 1 / z.
    out.pixel = {cx_ + fx_ * x / z, cy_ + fy_ * y / z};
    if (jacobian) *jacobian << fx_ / z, 0, -fx_ * x / (z * z), 0, fy_ / z, -fy_ * y / (z * z);
    return out;
  }
  const double theta_d = distort_theta(theta);
  const double s = theta_d / r;
  out.pixel = {cx_ + fx_ * s * x, cy_ + fy_ * s * y};
  if (jacobian) {
    // s = theta_d(theta(x, y, z)) / r; d theta = (z (x dx + y dy) / r - r dz) / rho^2.
    const double fp = distort_theta_derivative(theta);
    const double dtheta_dx = z * x / (r * rho2), dtheta_dy = z * y / (r * rho2);
    const double dtheta_dz = -r / rho2;
    const double ds_dx = (fp * dtheta_dx * r - theta_d * x / r) / r2;
    const double ds_dy = (fp * dtheta_dy * r - theta_d * y / r) / r2;
    const double ds_dz = fp * dtheta_dz / r;
    *jacobian << fx_ * (s + x * ds_dx), fx_ * x * ds_dy, fx_ * x * ds_dz,  //
        fy_ * y * ds_dx, fy_ * (s + y * ds_dy), fy_ * y * ds_dz;
  }
  return out;
}

Unprojection Fisheye::unproject(const Eigen::Vector2d& px) const {
  Unprojection out;
  const double mx = (px.x() - cx_) / fx_, my = (px.y() - cy_) / fy_;
  const double theta_d = std::sqrt(mx * mx + my * my);
  const auto theta = undistort_theta(theta_d);
  if (!theta) return out;
  out.valid = true;
  if (theta_d < 1e-15) {
    out.ray = Eigen::Vector3d(mx, my, 1.0).normalized();
    return out;
  }
  const double sr = std::sin(*theta) / theta_d;
  out.ray = {mx * sr, my * sr, std::cos(*theta)};
  return out;
}

Fisheye Fisheye::scaled(double scale) const {
  // Pixel centres at integer coordinates: u' + 0.5 = scale (u + 0.5).
  return Fisheye(int(std::lround(width_ * scale)), int(std::lround(height_ * scale)), fx_ * scale,
                 fy_ * scale, (cx_ + 0.5) * scale - 0.5, (cy_ + 0.5) * scale - 0.5, k_, fov_deg_);
}

}  // namespace omni
