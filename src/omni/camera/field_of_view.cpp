#include "omni/camera/field_of_view.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <numbers>
#include <vector>

namespace omni {
namespace {

constexpr double kDeg = 180.0 / std::numbers::pi;
// Fraction of the turn angle that a field of view may reach: the model stays well conditioned.
constexpr double kTurnMargin = 0.99;

double distort(const std::array<double, 4>& k, double t) {
  const double t2 = t * t;
  return t * (1 + t2 * (k[0] + t2 * (k[1] + t2 * (k[2] + t2 * k[3]))));
}
double distort_derivative(const std::array<double, 4>& k, double t) {
  const double t2 = t * t;
  return 1 + t2 * (3 * k[0] + t2 * (5 * k[1] + t2 * (7 * k[2] + t2 * 9 * k[3])));
}

// The half angle (rad) of the first zero of the derivative in (0, pi), or pi.
double turn_rad(const std::array<double, 4>& k) {
  constexpr int kSteps = 20000;
  double prev = 0;
  for (int i = 1; i <= kSteps; ++i) {
    const double t = std::numbers::pi * i / kSteps;
    if (distort_derivative(k, t) <= 0) {
      double lo = prev, hi = t;
      for (int it = 0; it < 60; ++it) {
        const double mid = 0.5 * (lo + hi);
        (distort_derivative(k, mid) > 0 ? lo : hi) = mid;
      }
      return lo;
    }
    prev = t;
  }
  return std::numbers::pi;
}

// theta for theta_d on [0, max_t], where theta_d grows with theta; max_t past the range.
double undistort(const std::array<double, 4>& k, double theta_d, double max_t) {
  if (theta_d >= distort(k, max_t)) return max_t;
  double lo = 0, hi = max_t;
  for (int it = 0; it < 80; ++it) {
    const double mid = 0.5 * (lo + hi);
    (distort(k, mid) < theta_d ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

}  // namespace

double distortion_turn_deg(const std::array<double, 4>& k) { return 2 * turn_rad(k) * kDeg; }

FieldOfViewChoice choose_field_of_view(double fx, double fy, double cx, double cy,
                                       const std::array<double, 4>& k, cv::Size frame_size,
                                       const ImageCircle& circle) {
  FieldOfViewChoice c;
  const double turn = turn_rad(k);
  c.turn_deg = 2 * turn * kDeg;
  // Fisheye takes fields of view below 360 degrees.
  const double cap = std::min(kTurnMargin * turn, 179.5 / kDeg);
  c.cap_deg = 2 * cap * kDeg;

  std::vector<cv::Point2d> rim;
  const bool use_circle = circle.found && !circle.cropped && circle.radius_px > 0;
  if (use_circle) {
    for (int i = 0; i < 720; ++i) {
      const double a = 2 * std::numbers::pi * i / 720;
      const cv::Point2d p = circle.centre + circle.radius_px * cv::Point2d(std::cos(a), std::sin(a));
      if (p.x >= 0 && p.y >= 0 && p.x <= frame_size.width - 1 && p.y <= frame_size.height - 1)
        rim.push_back(p);
    }
  }
  if (rim.empty()) {
    const double w = frame_size.width - 1, h = frame_size.height - 1;
    for (double s = 0; s <= 1.0 + 1e-9; s += 1.0 / 256) {
      for (const cv::Point2d& p : {cv::Point2d(s * w, 0), cv::Point2d(s * w, h), cv::Point2d(0, s * h),
                                   cv::Point2d(w, s * h)})
        rim.push_back(p);
    }
  }
  double reach = 0;
  for (const cv::Point2d& p : rim)
    reach = std::max(reach, undistort(k, std::hypot((p.x - cx) / fx, (p.y - cy) / fy), turn));
  c.reach_deg = 2 * reach * kDeg;
  c.rim = use_circle && !rim.empty() ? "image circle" : "image corners";
  if (reach <= cap) {
    c.fov_deg = c.reach_deg;
    c.bound = c.rim;
  } else {
    c.fov_deg = c.cap_deg;
    c.bound = "polynomial";
  }
  return c;
}

std::string FieldOfViewChoice::explain() const {
  if (bound == "polynomial")
    return fmt::format(
        "field of view {:.2f} deg: 99 % of the {:.2f} deg where the distortion polynomial stops "
        "increasing (the {} {})",
        fov_deg, turn_deg, rim,
        reach_deg >= turn_deg - 1e-6 ? std::string(rim == "image circle" ? "lies past it" : "lie past it")
                                     : fmt::format("reach {:.2f} deg", reach_deg));
  const std::string turn =
      turn_deg >= 359.99 ? std::string("the distortion polynomial increases everywhere")
                         : fmt::format("the distortion polynomial stops increasing at {:.2f} deg", turn_deg);
  return fmt::format("field of view {:.2f} deg: what the {} {}; {}", fov_deg, rim,
                     rim == "image circle" ? "reaches" : "reach", turn);
}

}  // namespace omni
