#include "omni/track/footprint_split.hpp"

#include <cmath>

#include "omni/core/polygon.hpp"

namespace omni {

namespace {

// Clips a closed polygon to the half-plane (x - q) . u <= 0 (Sutherland-Hodgman, one edge).
// Vertices made on the cut get visibility 0.
void clip_half_plane(const std::vector<Eigen::Vector2d>& in,
                     const std::vector<std::uint8_t>& in_visible, const Eigen::Vector2d& q,
                     const Eigen::Vector2d& u, std::vector<Eigen::Vector2d>& out,
                     std::vector<std::uint8_t>& out_visible) {
  out.clear();
  out_visible.clear();
  const std::size_t n = in.size();
  for (std::size_t k = 0; k < n; ++k) {
    const Eigen::Vector2d& a = in[k];
    const Eigen::Vector2d& b = in[(k + 1) % n];
    const double da = (a - q).dot(u), db = (b - q).dot(u);
    if (da <= 0) {
      out.push_back(a);
      out_visible.push_back(in_visible[k]);
    }
    if ((da < 0 && db > 0) || (da > 0 && db < 0)) {
      out.push_back(a + (b - a) * (da / (da - db)));
      out_visible.push_back(0);
    }
  }
}

}  // namespace

double half_extent_along(const Eigen::Vector2d& size, double yaw, const Eigen::Vector2d& u) {
  const double c = std::cos(yaw), s = std::sin(yaw);
  return 0.5 *
         (size.x() * std::abs(c * u.x() + s * u.y()) + size.y() * std::abs(-s * u.x() + c * u.y()));
}

void split_footprint(const std::vector<Eigen::Vector2d>& contour,
                     const std::vector<std::uint8_t>& visible, const std::vector<SplitSeed>& seeds,
                     std::vector<FootprintPiece>& pieces) {
  pieces.resize(seeds.size());
  std::vector<Eigen::Vector2d> scratch;
  std::vector<std::uint8_t> scratch_visible;
  for (std::size_t i = 0; i < seeds.size(); ++i) {
    FootprintPiece& piece = pieces[i];
    piece.polygon = contour;
    piece.visible.resize(contour.size());
    for (std::size_t k = 0; k < contour.size(); ++k)
      piece.visible[k] = k < visible.size() ? visible[k] : 1;
    for (std::size_t j = 0; j < seeds.size() && piece.polygon.size() >= 3; ++j) {
      if (j == i) continue;
      const Eigen::Vector2d d = seeds[j].centre - seeds[i].centre;
      const double length = d.norm();
      if (!(length > 1e-3)) continue;
      const Eigen::Vector2d u = d / length;
      const double ri = half_extent_along(seeds[i].size, seeds[i].yaw, u);
      const double rj = half_extent_along(seeds[j].size, seeds[j].yaw, u);
      const double share = ri + rj > 0 ? ri / (ri + rj) : 0.5;
      clip_half_plane(piece.polygon, piece.visible, seeds[i].centre + u * (share * length), u,
                      scratch, scratch_visible);
      piece.polygon.swap(scratch);
      piece.visible.swap(scratch_visible);
    }
    if (piece.polygon.size() < 3) {
      piece.polygon.clear();
      piece.visible.clear();
    }
    piece.area_m2 = polygon_area(piece.polygon);
  }
}

void piece_bounds(const std::vector<Eigen::Vector2d>& polygon, double yaw, Eigen::Vector2d& centre,
                  Eigen::Vector2d& size) {
  if (polygon.empty()) {
    centre.setZero();
    size.setZero();
    return;
  }
  const Eigen::Vector2d ax(std::cos(yaw), std::sin(yaw)), ay(-std::sin(yaw), std::cos(yaw));
  const Span u = span_along(polygon, ax), v = span_along(polygon, ay);
  centre = ax * (0.5 * (u.lo + u.hi)) + ay * (0.5 * (v.lo + v.hi));
  size = Eigen::Vector2d(u.hi - u.lo, v.hi - v.lo);
}

}  // namespace omni
