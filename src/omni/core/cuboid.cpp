#include "omni/core/cuboid.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include "omni/core/polygon.hpp"

namespace omni {

std::string_view class_name(ObjectClass c) {
  switch (c) {
    case ObjectClass::kPedestrian: return "pedestrian";
    case ObjectClass::kAgv: return "agv";
    case ObjectClass::kLargeObstacle: return "large_obstacle";
    case ObjectClass::kSmallObstacle: return "small_obstacle";
    case ObjectClass::kStructure: return "structure";
  }
  return "unknown";
}

std::optional<ObjectClass> class_from_name(std::string_view name) {
  for (auto c : {ObjectClass::kPedestrian, ObjectClass::kAgv, ObjectClass::kLargeObstacle,
                 ObjectClass::kSmallObstacle, ObjectClass::kStructure})
    if (class_name(c) == name) return c;
  return std::nullopt;
}

std::array<Eigen::Vector2d, 4> Cuboid::footprint() const {
  const Eigen::Vector2d c = center.head<2>();
  const Eigen::Vector2d ax(std::cos(yaw), std::sin(yaw)), ay(-std::sin(yaw), std::cos(yaw));
  const Eigen::Vector2d hx = ax * (size.x() / 2), hy = ay * (size.y() / 2);
  return {c - hx - hy, c + hx - hy, c + hx + hy, c - hx + hy};
}

std::array<Eigen::Vector3d, 8> Cuboid::corners() const {
  std::array<Eigen::Vector3d, 8> out;
  const auto fp = footprint();
  for (int i = 0; i < 4; ++i) {
    out[i] = {fp[i].x(), fp[i].y(), center.z() - size.z() / 2};
    out[i + 4] = {fp[i].x(), fp[i].y(), center.z() + size.z() / 2};
  }
  return out;
}

namespace {

// (x, y) in the footprint's own axes: along the yaw direction, then across it.
Eigen::Vector2d to_footprint_axes(const Cuboid& c, const Eigen::Vector2d& xy) {
  const Eigen::Vector2d d = xy - c.center.head<2>();
  return {d.x() * std::cos(c.yaw) + d.y() * std::sin(c.yaw),
          -d.x() * std::sin(c.yaw) + d.y() * std::cos(c.yaw)};
}

}  // namespace

bool Cuboid::footprint_contains(const Eigen::Vector2d& xy) const {
  const Eigen::Vector2d l = to_footprint_axes(*this, xy);
  return std::abs(l.x()) <= size.x() / 2 && std::abs(l.y()) <= size.y() / 2;
}

double Cuboid::footprint_distance(const Eigen::Vector2d& xy) const {
  const Eigen::Vector2d l = to_footprint_axes(*this, xy);
  return std::hypot(std::max(0.0, std::abs(l.x()) - size.x() / 2),
                    std::max(0.0, std::abs(l.y()) - size.y() / 2));
}

namespace {

using Polygon = std::vector<Eigen::Vector2d>;

double cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }

// Sutherland-Hodgman: the part of subject inside the convex, counter-clockwise clip polygon.
Polygon clip(const Polygon& subject, const std::array<Eigen::Vector2d, 4>& clip_poly) {
  Polygon out = subject;
  for (int i = 0; i < 4 && !out.empty(); ++i) {
    const Eigen::Vector2d a = clip_poly[i], b = clip_poly[(i + 1) % 4];
    Polygon in = std::move(out);
    out.clear();
    for (std::size_t j = 0; j < in.size(); ++j) {
      const Eigen::Vector2d p = in[j], q = in[(j + 1) % in.size()];
      const double sp = cross(b - a, p - a), sq = cross(b - a, q - a);
      if (sp >= 0) out.push_back(p);
      if ((sp >= 0) != (sq >= 0)) out.push_back(p + (q - p) * (sp / (sp - sq)));
    }
  }
  return out;
}

}  // namespace

double iou_3d(const Cuboid& a, const Cuboid& b) {
  const double za0 = a.center.z() - a.size.z() / 2, za1 = a.center.z() + a.size.z() / 2;
  const double zb0 = b.center.z() - b.size.z() / 2, zb1 = b.center.z() + b.size.z() / 2;
  const double dz = std::min(za1, zb1) - std::max(za0, zb0);
  if (dz <= 0) return 0.0;
  const auto fa = a.footprint();
  const double inter = polygon_area(clip(Polygon(fa.begin(), fa.end()), b.footprint())) * dz;
  const double uni = a.volume() + b.volume() - inter;
  return uni > 0 ? inter / uni : 0.0;
}

}  // namespace omni
