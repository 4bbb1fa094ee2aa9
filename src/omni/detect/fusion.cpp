#include "omni/detect/fusion.hpp"

// Merged shapes with OpenCV (minAreaRect, convexHull, intersectConvexConvex); the rest is
// bookkeeping over a few dozen obstacles a frame.
#include <algorithm>
#include <cmath>
#include <numbers>
#include <opencv2/imgproc.hpp>

namespace omni {

void FusionOptions::AgvPieces::check() const {
  require(margin_m >= 0 && margin_m <= 2, "margin_m", "a distance in [0, 2] m");
  require(max_length_m > 0, "max_length_m", "a positive length (m)");
}
void FusionOptions::TrackPieces::check() const {
  require(margin_m >= 0 && margin_m <= 2, "margin_m", "a distance in [0, 2] m");
  require(min_length_m >= 0, "min_length_m", "a length >= 0 (m)");
  require(max_length_m > 0, "max_length_m", "a positive length (m)");
  for (const std::string& c : classes) {
    const auto k = class_from_name(c);
    require(k && *k != ObjectClass::kPedestrian && *k != ObjectClass::kStructure, "classes",
            "agv, large_obstacle or small_obstacle, got '" + c + "'");
  }
}
void FusionOptions::Iou::check() const {
  require(min_iou > 0 && min_iou < 1, "min_iou", "a ratio in (0, 1)");
  require(max_centre_m >= 0, "max_centre_m", "a distance >= 0 (m)");
}

void FusionOptions::People::check() const {
  require(max_centre_m > 0 && max_centre_m <= 1, "max_centre_m", "a distance in (0, 1] m");
}

double class_probability(const Obstacle& o) {
  const auto score = [&](const char* name) {
    const auto it = o.scores.find(name);
    return it == o.scores.end() || std::isnan(it->second) ? -1.0 : it->second;
  };
  const double ped = score("pedestrian"), agv = score("agv");
  switch (o.cls) {
    case ObjectClass::kPedestrian: return std::max(ped, 0.0);
    case ObjectClass::kAgv: return std::max(agv, 0.0);
    default:
      if (ped < 0 && agv < 0) return 0.0;
      return 1.0 - std::max({ped, agv, 0.0});
  }
}

namespace {

std::vector<cv::Point2f> footprint_points(const Cuboid& c) {
  std::vector<cv::Point2f> p;
  for (const Eigen::Vector2d& q : c.footprint()) p.emplace_back(float(q.x()), float(q.y()));
  return p;
}

// Ground-plane gap between two footprints (m), 0 where they overlap.
double footprint_gap(const Cuboid& a, const Cuboid& b) {
  const std::vector<cv::Point2f> pa = footprint_points(a), pb = footprint_points(b);
  std::vector<cv::Point2f> inter;
  if (cv::intersectConvexConvex(pa, pb, inter, true) > 0) return 0.0;
  double gap = std::numeric_limits<double>::infinity();
  for (const Eigen::Vector2d& q : a.footprint()) gap = std::min(gap, b.footprint_distance(q));
  for (const Eigen::Vector2d& q : b.footprint()) gap = std::min(gap, a.footprint_distance(q));
  return gap;
}

// The cuboid around a set of ground points from `bottom` to `top` (m): yaw in (-pi/2, pi/2],
// length >= width, as the DEM's cuboids.
Cuboid rect_cuboid(const std::vector<cv::Point2f>& pts, double bottom, double top) {
  const cv::RotatedRect r = cv::minAreaRect(pts);
  double yaw = r.angle * std::numbers::pi / 180.0;
  double length = r.size.width, width = r.size.height;
  if (width > length) {
    std::swap(length, width);
    yaw += std::numbers::pi / 2;
  }
  while (yaw > std::numbers::pi / 2) yaw -= std::numbers::pi;
  while (yaw <= -std::numbers::pi / 2) yaw += std::numbers::pi;
  Cuboid c;
  c.center = {r.center.x, r.center.y, 0.5 * (bottom + top)};
  c.size = {std::max(length, 0.0), std::max(width, 0.0), std::max(top - bottom, 0.0)};
  c.yaw = yaw;
  return c;
}

double bottom_of(const Cuboid& c) { return c.center.z() - 0.5 * c.size.z(); }
double top_of(const Cuboid& c) { return c.center.z() + 0.5 * c.size.z(); }

bool is_pedestrian(const Obstacle& o) { return o.cls == ObjectClass::kPedestrian; }

// A cuboid the geometry can take (a NaN or absurd one from a broken input merges with nothing).
bool usable(const Cuboid& c) {
  return c.center.allFinite() && c.size.allFinite() && std::isfinite(c.yaw) &&
         c.center.cwiseAbs().maxCoeff() < 1e4 && c.size.maxCoeff() < 1e3 && c.size.minCoeff() >= 0;
}

}  // namespace

Fusion::Fusion(const FusionOptions& options) : options_(options) {
  check_options(options_);
  for (const std::string& c : options_.track_pieces.classes)
    owner_classes_.push_back(*class_from_name(c));
}

void Fusion::merge_group(const std::vector<int>& members, int owner, Obstacle& out) const {
  std::vector<cv::Point2f> pts;
  std::vector<std::uint8_t> vis;
  double bottom = std::numeric_limits<double>::infinity(), top = -bottom;
  for (int m : members) {
    const Obstacle& p = pieces_[m];
    for (const cv::Point2f& q : footprint_points(p.cuboid)) {
      pts.push_back(q);
      vis.push_back(1);
    }
    for (std::size_t k = 0; k < p.polygon.size(); ++k) {
      pts.emplace_back(float(p.polygon[k].x()), float(p.polygon[k].y()));
      vis.push_back(k < p.polygon_visible.size() ? p.polygon_visible[k] : 1);
    }
    bottom = std::min(bottom, bottom_of(p.cuboid));
    top = std::max(top, top_of(p.cuboid));
  }
  out = pieces_[owner];
  for (int m : members) out.clipped = out.clipped || pieces_[m].clipped;
  out.cuboid = rect_cuboid(pts, bottom, top);
  std::vector<int> hull;
  cv::convexHull(pts, hull, false, false);  // counter-clockwise in x-right, y-up axes
  out.polygon.clear();
  out.polygon_visible.clear();
  for (int h : hull) {
    out.polygon.emplace_back(pts[h].x, pts[h].y);
    out.polygon_visible.push_back(vis[h]);
  }
  if (out.cls == ObjectClass::kLargeObstacle || out.cls == ObjectClass::kSmallObstacle)
    out.cls = out.cuboid.size.z() > kLargeObstacleHeightM ? ObjectClass::kLargeObstacle
                                                         : ObjectClass::kSmallObstacle;
}

FusionStats Fusion::fuse(const std::vector<Obstacle>& dem, const std::vector<Obstacle>& window,
                         const std::vector<TrackFootprint>& tracks, std::vector<Obstacle>& out) {
  FusionStats stats;
  pieces_ = dem;
  const int n = int(pieces_.size());
  group_.assign(n, -1);  // -1: a piece of its own (or an owner); else absorbed

  // Step 1: a classified AGV absorbs the pieces near its footprint, most probable AGV first,
  // growing as it goes (a piece near an absorbed one joins too), up to max_length_m.
  if (options_.agv_pieces.enabled) {
    order_.clear();
    for (int i = 0; i < n; ++i)
      if (pieces_[i].cls == ObjectClass::kAgv && usable(pieces_[i].cuboid)) order_.push_back(i);
    std::stable_sort(order_.begin(), order_.end(), [&](int a, int b) {
      return class_probability(pieces_[a]) > class_probability(pieces_[b]);
    });
    for (int a : order_) {
      if (group_[a] >= 0) continue;
      members_.assign(1, a);
      Obstacle merged = pieces_[a];
      for (bool grew = true; grew;) {
        grew = false;
        for (int b = 0; b < n; ++b) {
          if (b == a || group_[b] >= 0 || is_pedestrian(pieces_[b]) || !usable(pieces_[b].cuboid) ||
              std::find(members_.begin(), members_.end(), b) != members_.end())
            continue;
          if (footprint_gap(merged.cuboid, pieces_[b].cuboid) > options_.agv_pieces.margin_m)
            continue;
          members_.push_back(b);
          Obstacle trial;
          merge_group(members_, a, trial);
          if (trial.cuboid.size.x() > options_.agv_pieces.max_length_m) {
            members_.pop_back();
            continue;
          }
          merged = std::move(trial);
          grew = true;
        }
      }
      if (members_.size() < 2) continue;
      for (std::size_t k = 1; k < members_.size(); ++k) group_[members_[k]] = a;
      stats.agv_absorbed += int(members_.size()) - 1;
      pieces_[a] = std::move(merged);
    }
  }

  // Step 2: a long track footprint owns the pieces whose centres lie in it.
  if (options_.track_pieces.enabled) {
    for (const TrackFootprint& t : tracks) {
      if (t.cls == ObjectClass::kPedestrian ||
          t.cuboid.size.x() < options_.track_pieces.min_length_m || !usable(t.cuboid) ||
          std::find(owner_classes_.begin(), owner_classes_.end(), t.cls) == owner_classes_.end())
        continue;
      members_.clear();
      for (int i = 0; i < n; ++i)
        if (group_[i] < 0 && !is_pedestrian(pieces_[i]) && usable(pieces_[i].cuboid) &&
            t.cuboid.footprint_distance(pieces_[i].cuboid.center.head<2>()) <=
                options_.track_pieces.margin_m)
          members_.push_back(i);
      if (members_.size() < 2) continue;
      // The owner: the most probable piece, the largest footprint among equals.
      const int owner = *std::max_element(members_.begin(), members_.end(), [&](int a, int b) {
        const double pa = class_probability(pieces_[a]), pb = class_probability(pieces_[b]);
        if (pa != pb) return pa < pb;
        return pieces_[a].cuboid.size.x() * pieces_[a].cuboid.size.y() <
               pieces_[b].cuboid.size.x() * pieces_[b].cuboid.size.y();
      });
      Obstacle merged;
      merge_group(members_, owner, merged);
      if (merged.cuboid.size.x() > options_.track_pieces.max_length_m) continue;
      for (int m : members_)
        if (m != owner) group_[m] = owner;
      stats.track_absorbed += int(members_.size()) - 1;
      pieces_[owner] = std::move(merged);
    }
  }

  // The DEM's obstacles after the merges, in their order.
  out.clear();
  for (int i = 0; i < n; ++i)
    if (group_[i] < 0) out.push_back(std::move(pieces_[i]));
  const int num_dem = int(out.size());

  // Step 3: DEM-window pairs by decreasing 3D IoU, one to one.
  window_taken_.assign(window.size(), 0);
  if (options_.iou.enabled && !window.empty() && num_dem > 0) {
    struct Pair {
      double iou, dist;
      int d, w;
    };
    std::vector<Pair> pairs;
    for (int d = 0; d < num_dem; ++d)
      for (int w = 0; w < int(window.size()); ++w) {
        if (!usable(out[d].cuboid) || !usable(window[w].cuboid)) continue;
        const double v = iou_3d(out[d].cuboid, window[w].cuboid);
        const double dist =
            (out[d].cuboid.center.head<2>() - window[w].cuboid.center.head<2>()).norm();
        if (v > options_.iou.min_iou || dist <= options_.iou.max_centre_m)
          pairs.push_back({v > options_.iou.min_iou ? v : 0.0, dist, d, w});
      }
    std::stable_sort(pairs.begin(), pairs.end(), [](const Pair& a, const Pair& b) {
      return a.iou != b.iou ? a.iou > b.iou : a.dist < b.dist;
    });
    std::vector<char> dem_taken(num_dem, 0);
    for (const Pair& p : pairs) {
      if (dem_taken[p.d] || window_taken_[p.w]) continue;
      dem_taken[p.d] = 1;
      window_taken_[p.w] = 1;
      ++stats.iou_fused;
      // The more probable one is kept; the DEM's on a tie (its contour is measured).
      // A window that replaces a clipped DEM piece keeps its own (whole-person) cuboid.
      if (class_probability(window[p.w]) > class_probability(out[p.d])) out[p.d] = window[p.w];
      out[p.d].source = "both";
    }
  }
  for (std::size_t w = 0; w < window.size(); ++w) {
    if (window_taken_[w]) continue;
    if (options_.iou.unpaired_window_pedestrians_only && window[w].cls != ObjectClass::kPedestrian)
      continue;
    if (options_.iou.unpaired_window_needs_stereo && window[w].ground_fallback) continue;
    out.push_back(window[w]);
  }

  // Step 4: pedestrians closer than two people can stand are one person; the most probable of a
  // cluster of them is kept (taken in decreasing probability, each dropping its near ones).
  if (options_.people.enabled) {
    order_.clear();
    for (int i = 0; i < int(out.size()); ++i)
      if (is_pedestrian(out[i]) && usable(out[i].cuboid)) order_.push_back(i);
    std::stable_sort(order_.begin(), order_.end(), [&](int a, int b) {
      return class_probability(out[a]) > class_probability(out[b]);
    });
    dropped_.assign(out.size(), 0);
    for (std::size_t k = 0; k < order_.size(); ++k) {
      const int a = order_[k];
      if (dropped_[a]) continue;
      for (std::size_t l = k + 1; l < order_.size(); ++l) {
        const int b = order_[l];
        if (dropped_[b] || (out[a].cuboid.center.head<2>() - out[b].cuboid.center.head<2>()).norm() >
                              options_.people.max_centre_m)
          continue;
        dropped_[b] = 1;
        ++stats.people_merged;
        if (out[b].source != out[a].source) out[a].source = "both";
      }
    }
    if (stats.people_merged > 0) {
      std::size_t j = 0;
      for (std::size_t i = 0; i < out.size(); ++i)
        if (!dropped_[i]) {
          if (j != i) out[j] = std::move(out[i]);
          ++j;
        }
      out.resize(j);
    }
  }
  for (std::size_t i = 0; i < out.size(); ++i) out[i].id = std::int64_t(i);
  return stats;
}

}  // namespace omni
