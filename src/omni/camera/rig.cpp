#include "omni/camera/rig.hpp"

#include <cmath>
#include <numbers>
#include <sstream>
#include <opencv2/imgproc.hpp>

#include "omni/camera/batch.hpp"
#include "omni/core/error.hpp"
#include "omni/core/input_limits.hpp"

namespace omni {

Rig::Rig(RigCamera left, RigCamera right, EgoBody body)
    : left_(std::move(left)), right_(std::move(right)), body_(std::move(body)) {}

Rigid3 Rig::right_from_left() const {
  return right_.vehicle_from_camera.inverse() * left_.vehicle_from_camera;
}

double Rig::baseline() const {
  return (left_.vehicle_from_camera.translation() - right_.vehicle_from_camera.translation()).norm();
}

cv::Mat Rig::body_mask(Side side) const {
  const RigCamera& cam = camera(side);
  cv::Mat mask = cv::Mat::zeros(cam.model.height(), cam.model.width(), CV_8U);
  if (body_.size.minCoeff() <= 0) return mask;
  // Each face of the box, sampled densely (fisheye images bend straight edges), filled as the
  // convex hull of its projection: faces of a box are convex and the union covers the body.
  const Rigid3 camera_from_vehicle = cam.vehicle_from_camera.inverse();
  const Eigen::Vector3d h = body_.size / 2;
  constexpr int kSteps = 24;
  for (int axis = 0; axis < 3; ++axis) {
    for (int sign : {-1, 1}) {
      std::vector<cv::Point> pts;
      const int a = (axis + 1) % 3, b = (axis + 2) % 3;
      for (int i = 0; i <= kSteps; ++i) {
        for (int j = 0; j <= kSteps; ++j) {
          if (i != 0 && i != kSteps && j != 0 && j != kSteps) continue;  // the face's border
          Eigen::Vector3d p = body_.center;
          p[axis] += sign * h[axis];
          p[a] += h[a] * (2.0 * i / kSteps - 1);
          p[b] += h[b] * (2.0 * j / kSteps - 1);
          const Projection pr = cam.model.project(camera_from_vehicle * p);
          if (pr.valid) pts.emplace_back(int(std::lround(pr.pixel.x())), int(std::lround(pr.pixel.y())));
        }
      }
      if (pts.size() < 3) continue;
      std::vector<cv::Point> hull;
      cv::convexHull(pts, hull);
      cv::fillConvexPoly(mask, hull, 255);
    }
  }
  return mask;
}

cv::Mat Rig::valid_mask(Side side) const {
  const RigCamera& cam = camera(side);
  cv::Mat valid(cam.model.height(), cam.model.width(), CV_8U);
  for (int y = 0; y < valid.rows; ++y)
    for (int x = 0; x < valid.cols; ++x)
      valid.at<unsigned char>(y, x) = cam.model.unproject({double(x), double(y)}).valid ? 255 : 0;
  valid.setTo(0, body_mask(side));
  return valid;
}

namespace {
std::string num(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}
}  // namespace

void check_rig_camera(const RigCamera& cam) {
  const Fisheye& m = cam.model;
  const int side = std::max(m.width(), m.height());
  if (m.width() < 1 || m.height() < 1 || side > limits::kMaxImageSide)
    throw Error("", "image_size",
                "width and height in [1, " + std::to_string(limits::kMaxImageSide) + "] px",
                std::to_string(m.width()) + "x" + std::to_string(m.height()));
  for (const auto& [name, f] : {std::pair{"fx", m.fx()}, std::pair{"fy", m.fy()}})
    if (!(std::isfinite(f) && f >= 0.01 * side && f <= 100.0 * side))
      throw Error("", name,
                  "a focal length in [0.01, 100] times the longer image side (" +
                      num(0.01 * side) + " to " + num(100.0 * side) + " px)",
                  num(f));
  if (!(std::isfinite(m.cx()) && m.cx() >= -0.5 && m.cx() <= m.width() - 0.5))
    throw Error("", "cx", "a principal point inside the image, -0.5 to " + num(m.width() - 0.5),
                num(m.cx()));
  if (!(std::isfinite(m.cy()) && m.cy() >= -0.5 && m.cy() <= m.height() - 0.5))
    throw Error("", "cy", "a principal point inside the image, -0.5 to " + num(m.height() - 0.5),
                num(m.cy()));
  for (double k : m.k())
    if (!(std::isfinite(k) && std::abs(k) <= 10.0))
      throw Error("", "distortion", "4 finite coefficients within [-10, 10]", num(k));
  const Eigen::Matrix4d t = cam.vehicle_from_camera.matrix();
  if (!t.allFinite())
    throw Error("", "vehicle_from_camera", "a finite rigid transform", "NaN or infinity");
  if (cam.vehicle_from_camera.translation().norm() > 100.0)
    throw Error("", "vehicle_from_camera", "a camera within 100 m of the vehicle origin",
                num(cam.vehicle_from_camera.translation().norm()) + " m");
}

void check_rig(const Rig& rig) {
  for (int i = 0; i < 2; ++i) {
    try {
      check_rig_camera(rig.camera(Side(i)));
    } catch (const Error& e) {
      throw Error("", "cameras[" + std::to_string(i) + "]." + e.field(), e.expected(), e.got());
    }
  }
  const EgoBody& b = rig.body();
  if (!b.center.allFinite() || b.center.norm() > 100.0)
    throw Error("", "ego_body.center", "a finite point within 100 m of the vehicle origin");
  if (!b.size.allFinite() || b.size.minCoeff() < 0 || b.size.maxCoeff() > 100.0)
    throw Error("", "ego_body.size", "sizes in [0, 100] m");
  if (!(rig.baseline() > 1e-6))
    throw Error("", "cameras", "two cameras at distinct positions",
                "a baseline of " + num(rig.baseline()) + " m");
}

Eigen::Matrix3d vehicle_from_downward_camera_rotation() {
  // Camera x (image right) = vehicle -y, camera y (image down) = vehicle -x, optical axis = -z.
  Eigen::Matrix3d r;
  r.col(0) = Eigen::Vector3d(0, -1, 0);
  r.col(1) = Eigen::Vector3d(-1, 0, 0);
  r.col(2) = Eigen::Vector3d(0, 0, -1);
  return r;
}

Rig default_forklift_rig(const DefaultRigOptions& o) {
  if (o.image_size <= 0) throw Error("", "image_size", "a positive number of pixels");
  if (!(o.baseline_m > 0)) throw Error("", "baseline_m", "a positive baseline");
  const double theta_max = o.fov_deg * std::numbers::pi / 360.0;
  const double f = 0.5 * o.image_size / theta_max;
  const double c = 0.5 * (o.image_size - 1);
  const Fisheye model(o.image_size, o.image_size, f, f, c, c, o.k, o.fov_deg);
  const Eigen::Matrix3d r = vehicle_from_downward_camera_rotation();
  RigCamera left{"left", model, Rigid3(r, {0.0, o.baseline_m / 2, o.height_m})};
  RigCamera right{"right", model, Rigid3(r, {0.0, -o.baseline_m / 2, o.height_m})};
  return Rig(left, right, EgoBody{});
}

}  // namespace omni
