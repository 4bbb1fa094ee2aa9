#include "omni/detect/border_scanner.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "omni/detect/grid_ray.hpp"

namespace omni {

void BorderScanOptions::check() const {
  require(angle_step_deg >= 0.01 && angle_step_deg <= 10, "angle_step_deg",
          "degrees in [0.01, 10]");
  require(simplify_tolerance_m >= 0 && simplify_tolerance_m <= 1, "simplify_tolerance_m",
          "metres in [0, 1]");
}

namespace {

double segment_distance(const Eigen::Vector2d& p, const Eigen::Vector2d& a,
                        const Eigen::Vector2d& b) {
  const Eigen::Vector2d ab = b - a;
  const double len2 = ab.squaredNorm();
  if (len2 <= 0) return (p - a).norm();
  const double t = std::clamp((p - a).dot(ab) / len2, 0.0, 1.0);
  return (p - (a + t * ab)).norm();
}

void footprint_polygon(const Cuboid& cuboid, const Eigen::Vector2d& origin, BorderPolygon& poly) {
  const auto fp = cuboid.footprint();  // counter-clockwise
  poly.points.assign(fp.begin(), fp.end());
  poly.visible.assign(4, 0);
  for (int i = 0; i < 4; ++i) {
    const Eigen::Vector2d a = fp[i], b = fp[(i + 1) % 4];
    const Eigen::Vector2d outward(b.y() - a.y(), a.x() - b.x());  // right of a->b: outside (CCW)
    if (outward.dot(origin - 0.5 * (a + b)) > 0) poly.visible[i] = poly.visible[(i + 1) % 4] = 1;
  }
}

}  // namespace

// A cluster lies inside a circle about its cells, which a ray from the origin meets only inside
// the circle's angular cone and nearer than the circle's far side. The bounds are loose (a ray on
// each side and a cell beyond the circle cover rounding). (Cones of each cell are tighter, but
// their arc tangents cost more than the walks they save.)
void border_ray_reach(const Dem& dem, const DemClusters& clusters, const Eigen::Vector2d& origin,
               int rays, std::vector<double>& reach) {
  reach.assign(rays, -1.0);
  const double step = 2.0 * std::numbers::pi / rays, half_diagonal = dem.cell_size() * 0.7072;
  for (const DemCluster& cl : clusters.clusters) {
    Eigen::Vector2d centre = Eigen::Vector2d::Zero();
    for (int i = cl.begin; i < cl.end; ++i) centre += dem.cell_center(clusters.cells[i]);
    centre /= std::max(1, cl.num_cells());
    double radius2 = 0.0;
    for (int i = cl.begin; i < cl.end; ++i)
      radius2 = std::max(radius2, (dem.cell_center(clusters.cells[i]) - centre).squaredNorm());
    const double radius = std::sqrt(radius2) + half_diagonal + dem.cell_size();
    const Eigen::Vector2d rel = centre - origin;
    const double dist = rel.norm(), far = dist + radius;
    int first = 0, last = rays - 1;  // the origin inside the circle: every ray
    if (dist > radius) {
      const double mid = std::atan2(rel.y(), rel.x()), half = std::asin(radius / dist);
      first = static_cast<int>(std::floor((mid - half) / step)) - 1;
      last = static_cast<int>(std::ceil((mid + half) / step)) + 1;
    }
    for (int r = first; r <= last && r < first + rays; ++r) {
      double& bound = reach[((r % rays) + rays) % rays];
      bound = std::max(bound, far);
    }
  }
}

void douglas_peucker(const std::vector<Eigen::Vector2d>& points, int begin, int end,
                     double tolerance, std::vector<std::uint8_t>& keep) {
  keep[begin] = keep[end] = 1;
  if (end - begin < 2) return;
  double worst = -1.0;
  int worst_i = begin;
  for (int i = begin + 1; i < end; ++i) {
    const double d = segment_distance(points[i], points[begin], points[end]);
    if (d > worst) {
      worst = d;
      worst_i = i;
    }
  }
  if (worst <= tolerance) return;
  douglas_peucker(points, begin, worst_i, tolerance, keep);
  douglas_peucker(points, worst_i, end, tolerance, keep);
}

void border_scan(const Dem& dem, const DemClusters& clusters, const BorderScanOptions& options,
                 BorderScan& out) {
  const int nc = static_cast<int>(clusters.clusters.size());
  out.polygons.resize(nc);
  if (nc == 0) return;
  const int rays = std::max(1, static_cast<int>(std::lround(360.0 / options.angle_step_deg)));
  const double step = 2.0 * std::numbers::pi / rays;
  const Eigen::Vector2d origin(options.origin_m[0], options.origin_m[1]);
  if (static_cast<int>(out.delimiters_.size()) < nc) out.delimiters_.resize(nc);
  for (int k = 0; k < nc; ++k) out.delimiters_[k].clear();
  out.seen_.assign(nc, -1);
  out.current_.resize(nc);

  // Each ray is walked exactly as without bounds up to its reach, so the delimiters do not change.
  border_ray_reach(dem, clusters, origin, rays, out.reach_);
  const std::int32_t* label = clusters.label.data();  // not reloaded each cell
  for (int ray = 0; ray < rays; ++ray) {
    const double reach = out.reach_[ray];
    if (reach < 0) continue;  // no cluster in this direction
    const double a = ray * step;
    const Eigen::Vector2d dir(std::cos(a), std::sin(a));
    out.hits_.clear();
    walk_ray(dem, origin, dir, [&](int cell, double t_in, double t_out) {
      const int k = label[cell];
      if (k < 0) return true;
      BorderScan::Delimiter& d = out.current_[k];
      if (out.seen_[k] != ray) {
        out.seen_[k] = ray;
        d.ray = ray;
        d.near = origin + t_in * dir;
        d.visible = out.hits_.empty();
        out.hits_.push_back(k);
      }
      d.far = origin + t_out * dir;
      return true;
    }, reach);  // no cluster cell farther on
    for (const int k : out.hits_) out.delimiters_[k].push_back(out.current_[k]);
  }

  for (int k = 0; k < nc; ++k) {
    BorderPolygon& poly = out.polygons[k];
    const std::vector<BorderScan::Delimiter>& dl = out.delimiters_[k];
    const int m = static_cast<int>(dl.size());
    if (m < 2) {
      footprint_polygon(clusters.clusters[k].cuboid, origin, poly);
      continue;
    }
    // Start after the widest angular gap so that a cluster behind the vehicle (across the
    // +-180 deg seam) stays in one piece.
    int start = 0, widest = -1;
    for (int i = 0; i < m; ++i) {
      const int next = dl[(i + 1) % m].ray;
      const int gap = (next - dl[i].ray + rays) % rays;
      if (gap > widest) {
        widest = gap;
        start = (i + 1) % m;
      }
    }
    // Near side in angular order, then the far side back.
    out.seq_.clear();
    out.seq_visible_.clear();
    for (int i = 0; i < m; ++i) {
      const auto& d = dl[(start + i) % m];
      out.seq_.push_back(d.near);
      out.seq_visible_.push_back(d.visible);
    }
    for (int i = m - 1; i >= 0; --i) {
      out.seq_.push_back(dl[(start + i) % m].far);
      out.seq_visible_.push_back(0);
    }
    const int n = static_cast<int>(out.seq_.size());
    // Vertices where visibility changes and the two ends of each side are kept; Douglas-Peucker
    // simplifies in between.
    out.keep_.assign(n, 0);
    int seg = 0;
    for (int i = 1; i < n; ++i) {
      const bool boundary = i == n - 1 || i == m - 1 || i == m ||
                            out.seq_visible_[i] != out.seq_visible_[i - 1] ||
                            out.seq_visible_[i] != out.seq_visible_[i + 1];
      if (!boundary) continue;
      douglas_peucker(out.seq_, seg, i, options.simplify_tolerance_m, out.keep_);
      seg = i;
    }
    poly.points.clear();
    poly.visible.clear();
    for (int i = 0; i < n; ++i) {
      if (!out.keep_[i]) continue;
      // Consecutive duplicates (a one-ray-wide part) add nothing.
      if (!poly.points.empty() && (poly.points.back() - out.seq_[i]).squaredNorm() < 1e-12) {
        poly.visible.back() = std::max(poly.visible.back(), out.seq_visible_[i]);
        continue;
      }
      poly.points.push_back(out.seq_[i]);
      poly.visible.push_back(out.seq_visible_[i]);
    }
    double area2 = 0.0;
    for (std::size_t i = 0; i < poly.points.size(); ++i) {
      const Eigen::Vector2d& p = poly.points[i];
      const Eigen::Vector2d& q = poly.points[(i + 1) % poly.points.size()];
      area2 += p.x() * q.y() - p.y() * q.x();
    }
    if (area2 < 0) {
      std::reverse(poly.points.begin(), poly.points.end());
      std::reverse(poly.visible.begin(), poly.visible.end());
    }
  }
}

}  // namespace omni
