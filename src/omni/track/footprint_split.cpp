#include "omni/track/footprint_split.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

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

double polygon_area(const std::vector<Eigen::Vector2d>& p) {
  double a = 0;
  for (std::size_t k = 0; k < p.size(); ++k) {
    const Eigen::Vector2d& x = p[k];
    const Eigen::Vector2d& y = p[(k + 1) % p.size()];
    a += x.x() * y.y() - y.x() * x.y();
  }
  return 0.5 * std::abs(a);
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
  const Eigen::Vector2d ax(std::cos(yaw), std::sin(yaw)), ay(-std::sin(yaw), std::cos(yaw));
  double lo[2] = {std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()};
  double hi[2] = {-lo[0], -lo[1]};
  for (const Eigen::Vector2d& p : polygon) {
    const double a = p.dot(ax), b = p.dot(ay);
    lo[0] = std::min(lo[0], a), hi[0] = std::max(hi[0], a);
    lo[1] = std::min(lo[1], b), hi[1] = std::max(hi[1], b);
  }
  if (polygon.empty()) {
    centre.setZero();
    size.setZero();
    return;
  }
  centre = ax * (0.5 * (lo[0] + hi[0])) + ay * (0.5 * (lo[1] + hi[1]));
  size = Eigen::Vector2d(hi[0] - lo[0], hi[1] - lo[1]);
}

}  // namespace omni
