#include "omni/detect/window_to_3d.hpp"

#include <algorithm>
#include <cmath>

#include "omni/boost/model.hpp"
#include "omni/core/thread_pool.hpp"

namespace omni {

void WindowTo3dOptions::check() const {
  require(center_px >= 1 && center_px <= 80, "center_px", "px in [1, 80]");
  require(min_points >= 1, "min_points", "an integer >= 1");
  require(feet_fraction >= 0 && feet_fraction <= 1, "feet_fraction", "a fraction in [0, 1]");
  require(behind_m >= 0 && behind_m <= 1, "behind_m", "m in [0, 1]");
  for (double s : size_m) require(s > 0 && std::isfinite(s), "size_m", "3 sizes > 0, m");
  require(min_height_m >= 0 && min_height_m <= 3, "min_height_m", "m in [0, 3]");
  require(max_height_m > min_height_m && std::isfinite(max_height_m), "max_height_m",
          "m, finite and > min_height_m");
}

WindowTo3d::WindowTo3d(const RigCamera& camera, const WindowTo3dOptions& options)
    : camera_(camera),
      camera_from_vehicle_(camera.vehicle_from_camera.inverse()),
      options_(options) {
  check_options(options_);
}

bool WindowTo3d::ground_point(const Eigen::Vector2d& pixel, Eigen::Vector3d& out) const {
  const Unprojection u = camera_.model.unproject(pixel);
  if (!u.valid) return false;
  const Eigen::Vector3d o = camera_.vehicle_from_camera * Eigen::Vector3d::Zero();
  const Eigen::Vector3d d = camera_.vehicle_from_camera.rotation() * u.ray;
  if (d.z() > -1e-6 || o.z() <= 0) return false;
  out = o + d * (-o.z() / d.z());
  out.z() = 0;
  return true;
}

namespace {

float median_of(std::vector<float>& v) {
  const std::size_t m = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(m), v.end());
  float hi = v[m];
  if (v.size() % 2 == 0) {
    const float lo = *std::max_element(v.begin(), v.begin() + std::ptrdiff_t(m));
    return 0.5f * (lo + hi);
  }
  return hi;
}

// Bins per axis of the direction grid: 2 / 256 of a unit ray's component, about 0.45 deg near
// the optical axis, where a default hit's centre region spans about 4 deg.
constexpr int kDirBins = 256;

// The bin along one axis of a unit ray's component u in [-1, 1]: clamped, then truncated (the
// value is >= 0 there, so truncation is floor). Float for the cloud, double for a hit's cone.
template <class T>
inline int axis_bin(T u) {
  return int(std::clamp((u + T(1)) * T(0.5 * kDirBins), T(0), T(kDirBins - 1)));
}

// The bin of a camera-frame point's direction (row-major: y bin, then x bin).
inline std::int32_t direction_bin(const Eigen::Vector3f& q) {
  const float n2 = q.squaredNorm();
  // The camera's centre has no direction, a non-finite point none either: bin 0 (the cone test
  // or the projection rejects them).
  if (!(n2 > 0) || !std::isfinite(n2)) return 0;
  const float inv = 1.0f / std::sqrt(n2);
  return std::int32_t(axis_bin(q.y() * inv) * kDirBins + axis_bin(q.x() * inv));
}

}  // namespace

void WindowTo3d::lift(const std::vector<WindowHit>& hits, const PointCloud& cloud,
                      std::vector<Obstacle>& out, std::int64_t first_id, ThreadPool* pool) {
  if (hits.empty()) return;
  const bool parallel = pool && pool->size() > 1;
  // The cloud in the camera frame, once a frame (only when there is something to lift).
  cam_points_.resize(cloud.size());
  const Eigen::Matrix3f R = camera_from_vehicle_.rotation().cast<float>();
  const Eigen::Vector3f t = camera_from_vehicle_.translation().cast<float>();
  dir_bin_.resize(cloud.size());
  const auto transform = [&](std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) {
      const Eigen::Vector3f q = R * cloud.points[i].p_vehicle + t;
      cam_points_[i] = q;
      dir_bin_[i] = direction_bin(q);
    }
  };
  if (parallel && cloud.size() > 4096)
    pool->parallel_for(0, cloud.size(), transform);
  else
    transform(0, cloud.size());
  // Counting sort of the points by bin (in point order within a bin).
  dir_start_.assign(std::size_t(kDirBins) * kDirBins + 1, 0);
  for (const std::int32_t b : dir_bin_) ++dir_start_[std::size_t(b) + 1];
  for (std::size_t b = 1; b < dir_start_.size(); ++b) dir_start_[b] += dir_start_[b - 1];
  dir_index_.resize(cloud.size());
  dir_fill_.assign(dir_start_.begin(), dir_start_.end() - 1);
  for (std::size_t i = 0; i < dir_bin_.size(); ++i)
    dir_index_[std::size_t(dir_fill_[std::size_t(dir_bin_[i])]++)] = std::int32_t(i);
  // Each hit on its own (over the pool), into its slot; then the placed ones in hit order, so
  // the output does not depend on the threads.
  slots_.resize(hits.size());
  placed_.assign(hits.size(), 0);
  const auto place = [&](std::size_t b, std::size_t e) {
    thread_local std::vector<float> xs, ys, zs;
    for (std::size_t k = b; k < e; ++k) placed_[k] = lift_one(hits[k], cloud, xs, ys, zs, slots_[k]);
  };
  if (parallel && hits.size() > 1)
    pool->parallel_for(0, hits.size(), place, hits.size());
  else
    place(0, hits.size());
  std::int64_t id = first_id;
  for (std::size_t k = 0; k < hits.size(); ++k)
    if (placed_[k]) {
      slots_[k].id = id++;
      out.push_back(std::move(slots_[k]));
    }
}

bool WindowTo3d::lift_one(const WindowHit& h, const PointCloud& cloud, std::vector<float>& xs,
                          std::vector<float>& ys, std::vector<float>& zs, Obstacle& o) const {
  const Fisheye& model = camera_.model;
  const Eigen::Vector2d centre(model.cx(), model.cy());
  const ScoredBox& b = h.box;
  const Eigen::Vector2d c(b.cx(), b.cy());
  const double half_x = 0.5 * (b.x1 - b.x0) * options_.center_px / h.window_px;
  const double half_y = 0.5 * (b.y1 - b.y0) * options_.center_px / h.window_px;
  // A cone around the centre ray holding the centre region (its corners' rays), to project
  // only the points that may fall in it.
  const Unprojection uc = model.unproject(c);
  double cos_max = 1.0;
  bool cone_ok = uc.valid;
  for (int k = 0; k < 4 && cone_ok; ++k) {
    const Unprojection u =
        model.unproject({c.x() + (k & 1 ? half_x : -half_x), c.y() + (k & 2 ? half_y : -half_y)});
    cone_ok = u.valid;
    if (u.valid) cos_max = std::min(cos_max, uc.ray.dot(u.ray));
  }
  xs.clear();
  ys.clear();
  zs.clear();
  if (cone_ok) {
    const Eigen::Vector3f axis = uc.ray.cast<float>();
    const float cos2 = float(cos_max * cos_max) * 0.999f;
    // The cone's rays differ from the axis by at most the chord of its half-angle, so do their
    // unit x and y components: only the bins of that square can hold its points (a margin of
    // one bin for the float rounding of the binning).
    const double chord = std::sqrt(std::max(0.0, 2.0 - 2.0 * std::sqrt(double(cos2))));
    const bool narrow = cos_max > 0;  // else the cone is a hemisphere or more: every bin
    const int bx0 = narrow ? std::max(0, axis_bin(uc.ray.x() - chord) - 1) : 0;
    const int bx1 = narrow ? std::min(kDirBins - 1, axis_bin(uc.ray.x() + chord) + 1) : kDirBins - 1;
    const int by0 = narrow ? std::max(0, axis_bin(uc.ray.y() - chord) - 1) : 0;
    const int by1 = narrow ? std::min(kDirBins - 1, axis_bin(uc.ray.y() + chord) + 1) : kDirBins - 1;
    for (int by = by0; by <= by1; ++by) {
      const std::size_t row = std::size_t(by) * kDirBins;
      for (std::int32_t k = dir_start_[row + std::size_t(bx0)];
           k < dir_start_[row + std::size_t(bx1) + 1]; ++k) {
        const std::size_t i = std::size_t(dir_index_[std::size_t(k)]);
        const Eigen::Vector3f& q = cam_points_[i];
        const float d = axis.dot(q);
        if (d <= 0 || d * d < cos2 * q.squaredNorm()) continue;
        const Projection p = model.project(q.cast<double>());
        if (!p.valid || std::abs(p.pixel.x() - c.x()) > half_x ||
            std::abs(p.pixel.y() - c.y()) > half_y)
          continue;
        const Eigen::Vector3f& v = cloud.points[i].p_vehicle;
        xs.push_back(v.x());
        ys.push_back(v.y());
        zs.push_back(v.z());
      }
    }
  }
  Eigen::Vector3d ground;
  bool fallback = false;
  const Eigen::Vector2d cam = (camera_.vehicle_from_camera * Eigen::Vector3d::Zero()).head<2>();
  if (int(xs.size()) >= options_.min_points) {
    // Not a standing person: the floor or a low object's top, a shelf above head height.
    const float z = median_of(zs);
    if (options_.person_check && (z < options_.min_height_m || z > options_.max_height_m))
      return false;
    Eigen::Vector2d xy(median_of(xs), median_of(ys));
    const Eigen::Vector2d away = xy - cam;
    if (away.norm() > 1e-6) xy += options_.behind_m * away.normalized();
    ground = {xy.x(), xy.y(), 0.0};
  } else {
    // From the window centre toward the image centre, feet_fraction of the way to the
    // window's edge along that line (not past the image centre).
    const Eigen::Vector2d to_centre = centre - c;
    Eigen::Vector2d feet = c;
    const double dist = to_centre.norm();
    if (dist > 1e-9) {
      const Eigen::Vector2d u = to_centre / dist;
      const double hx = 0.5 * (b.x1 - b.x0), hy = 0.5 * (b.y1 - b.y0);
      const double edge = std::min(std::abs(u.x()) > 1e-12 ? hx / std::abs(u.x()) : 1e300,
                                   std::abs(u.y()) > 1e-12 ? hy / std::abs(u.y()) : 1e300);
      feet = c + std::min(dist, options_.feet_fraction * edge) * u;
    }
    if (!ground_point(feet, ground)) return false;
    fallback = true;
  }
  o = Obstacle{};
  o.cls = ObjectClass::kPedestrian;
  o.source = "window";
  o.scores["pedestrian"] = BoostModel::probability(float(b.score));
  o.cuboid.size = {options_.size_m[0], options_.size_m[1], options_.size_m[2]};
  o.cuboid.center = {ground.x(), ground.y(), 0.5 * options_.size_m[2]};
  // Facing the camera (the box is square by default, so this only orients the footprint).
  o.cuboid.yaw = std::atan2(ground.y() - cam.y(), ground.x() - cam.x());
  for (const Eigen::Vector2d& p : o.cuboid.footprint()) o.polygon.push_back(p);
  o.polygon_visible.assign(o.polygon.size(), 1);
  o.window = WindowBox{b.x0, b.y0, b.x1, b.y1, b.score};
  o.ground_fallback = fallback;
  return true;
}

}  // namespace omni
