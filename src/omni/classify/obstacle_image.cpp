// OpenCV does the resampling (cv::resize with area averaging, cv::warpAffine bilinear).
#include "omni/classify/obstacle_image.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>

#include "omni/classify/image_buffer.hpp"
#include "omni/core/options.hpp"

namespace omni {

void ObstacleImageOptions::check() const {
  require(size_px >= 16 && size_px <= 256, "size_px", "px in [16, 256]");
  require(margin >= 0 && margin <= 1, "margin", "a fraction in [0, 1]");
}

ObstacleImageGeometry obstacle_image_geometry(const RigCamera& camera, const Cuboid& cuboid,
                                              const ObstacleImageOptions& options) {
  ObstacleImageGeometry g;
  const Rigid3 camera_from_vehicle = camera.vehicle_from_camera.inverse();
  const auto project = [&](const Eigen::Vector3d& p_in_vehicle, Eigen::Vector2d& px) {
    const Projection pr = camera.model.project(camera_from_vehicle * p_in_vehicle);
    px = pr.pixel;
    return pr.valid && std::isfinite(px.x()) && std::isfinite(px.y());
  };
  std::array<Eigen::Vector2d, 8> corners;
  const std::array<Eigen::Vector3d, 8> c3 = cuboid.corners();
  for (int i = 0; i < 8; ++i)
    if (!project(c3[std::size_t(i)], corners[std::size_t(i)])) return g;
  // The obstacle's "up" in the image: bottom centre -> top centre. Right under the camera the two
  // coincide; then the direction away from the nadir's image serves.
  const double half_h = 0.5 * cuboid.size.z();
  Eigen::Vector2d bottom, top, nadir;
  if (!project(cuboid.center - Eigen::Vector3d(0, 0, half_h), bottom) ||
      !project(cuboid.center + Eigen::Vector3d(0, 0, half_h), top))
    return g;
  Eigen::Vector2d up = top - bottom;
  if (up.norm() < 1.0) {
    const Eigen::Vector3d cam = camera.vehicle_from_camera.translation();
    if (project(Eigen::Vector3d(cam.x(), cam.y(), 0.0), nadir)) up = bottom - nadir;
  }
  if (!(up.norm() > 1e-9)) up = Eigen::Vector2d(0, -1);
  up.normalize();
  // R maps upright-frame directions to source directions: R (0, -1) = up.
  const double dx = up.x(), dy = up.y();
  const double r00 = -dy, r01 = -dx, r10 = dx, r11 = -dy;
  double qx0 = std::numeric_limits<double>::infinity(), qy0 = qx0, qx1 = -qx0, qy1 = -qx0;
  for (const Eigen::Vector2d& p : corners) {
    const double qx = r00 * p.x() + r10 * p.y(), qy = r01 * p.x() + r11 * p.y();  // R^T p
    qx0 = std::min(qx0, qx), qx1 = std::max(qx1, qx);
    qy0 = std::min(qy0, qy), qy1 = std::max(qy1, qy);
  }
  double w = std::max(qx1 - qx0, 1.0), h = std::max(qy1 - qy0, 1.0);
  qx0 -= options.margin * w, qy0 -= options.margin * h;
  w *= 1 + 2 * options.margin, h *= 1 + 2 * options.margin;
  const double scale = options.size_px / std::max(w, h);
  g.size = cv::Size(std::clamp(int(std::lround(w * scale)), 1, options.size_px),
                    std::clamp(int(std::lround(h * scale)), 1, options.size_px));
  // Output pixel (x, y) is the upright point q0 + ((x, y) + 0.5) / scale, at R q in the source.
  const double s = 1.0 / scale;
  const double ox = qx0 + 0.5 * s, oy = qy0 + 0.5 * s;
  g.source_from_output = cv::Matx23d(r00 * s, r01 * s, r00 * ox + r01 * oy,  //
                                     r10 * s, r11 * s, r10 * ox + r11 * oy);
  g.scale = scale;
  g.up_angle_rad = std::atan2(dx, -dy);
  double sx0 = std::numeric_limits<double>::infinity(), sy0 = sx0, sx1 = -sx0, sy1 = -sx0;
  for (const double x : {-0.5, g.size.width - 0.5})
    for (const double y : {-0.5, g.size.height - 0.5}) {
      const cv::Vec3d xy1(x, y, 1.0);
      const cv::Vec2d p = g.source_from_output * xy1;
      sx0 = std::min(sx0, p[0]), sx1 = std::max(sx1, p[0]);
      sy0 = std::min(sy0, p[1]), sy1 = std::max(sy1, p[1]);
    }
  g.source_box = cv::Rect2d(sx0, sy0, sx1 - sx0, sy1 - sy0);
  g.valid = true;
  return g;
}

bool cut_obstacle_image(const cv::Mat& image, const ObstacleImageGeometry& geometry, cv::Mat& out,
                        cv::Mat* scratch) {
  if (!geometry.valid || image.empty()) return false;
  cv::Matx23d m = geometry.source_from_output;
  const cv::Mat* src = &image;
  cv::Mat local;
  cv::Mat& shrunk = scratch ? *scratch : local;
  if (geometry.scale < 0.5) {
    // Bilinear sampling would alias: area-average the source box down to the output's scale
    // first (1 px of margin for the bilinear taps), then warp at about 1:1.
    const cv::Rect bounds(0, 0, image.cols, image.rows);
    const cv::Rect box = cv::Rect(int(std::floor(geometry.source_box.x)) - 1,
                                  int(std::floor(geometry.source_box.y)) - 1,
                                  int(std::ceil(geometry.source_box.width)) + 3,
                                  int(std::ceil(geometry.source_box.height)) + 3) &
                         bounds;
    if (box.width >= 2 && box.height >= 2) {
      const int sw = std::max(1, int(std::lround(box.width * geometry.scale)));
      const int sh = std::max(1, int(std::lround(box.height * geometry.scale)));
      cv::Mat view = scratch ? image_view(shrunk, cv::Size(sw, sh), CV_8UC1) : shrunk;
      cv::resize(image(box), view, cv::Size(sw, sh), 0, 0, cv::INTER_AREA);
      const double fx = double(sw) / box.width, fy = double(sh) / box.height;
      // shrunk = ((p - box.tl) + 0.5) * f - 0.5, applied after source_from_output.
      for (int c = 0; c < 3; ++c) {
        m(0, c) *= fx;
        m(1, c) *= fy;
      }
      m(0, 2) += (0.5 - box.x) * fx - 0.5;
      m(1, 2) += (0.5 - box.y) * fy - 0.5;
      local = view;
      src = &local;
    }
  }
  out.create(geometry.size, CV_8UC1);
  cv::warpAffine(*src, out, cv::Mat(m), geometry.size, cv::INTER_LINEAR | cv::WARP_INVERSE_MAP,
                 cv::BORDER_REPLICATE);
  return true;
}

}  // namespace omni
