#include "omni/detect/dem_clusters.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace omni {

namespace {

// Lattice points (cell corners) packed into one integer so sorting and hull stay integer-exact.
constexpr std::int64_t kPack = 1 << 20;
std::int64_t pack(std::int64_t x, std::int64_t y) { return x * kPack + y; }
std::int64_t px(std::int64_t p) { return p / kPack; }
std::int64_t py(std::int64_t p) { return p % kPack; }
std::int64_t cross(std::int64_t o, std::int64_t a, std::int64_t b) {
  return (px(a) - px(o)) * (py(b) - py(o)) - (py(a) - py(o)) * (px(b) - px(o));
}

// Andrew's monotone chain: counter-clockwise hull of sorted, unique points.
void convex_hull(const std::vector<std::int64_t>& pts, std::vector<std::int64_t>& hull) {
  hull.resize(2 * pts.size() + 1);
  std::size_t k = 0;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    while (k >= 2 && cross(hull[k - 2], hull[k - 1], pts[i]) <= 0) --k;
    hull[k++] = pts[i];
  }
  for (std::size_t i = pts.size() - 1, lower = k + 1; i-- > 0;) {
    while (k >= lower && cross(hull[k - 2], hull[k - 1], pts[i]) <= 0) --k;
    hull[k++] = pts[i];
  }
  hull.resize(k > 1 ? k - 1 : k);
}

}  // namespace

void DemClusterOptions::check() const {
  require(gap_tolerance_cells >= 0 && gap_tolerance_cells <= 10, "gap_tolerance_cells",
          "an integer in [0, 10]");
  require(min_cells >= 1, "min_cells", "an integer >= 1");
  require(max_height_step_m >= 0, "max_height_step_m", "a non-negative height step (m)");
  require(min_height_m >= 0, "min_height_m", "a non-negative height (m)");
  require(footprint_inset_m >= 0 && footprint_inset_m <= 1, "footprint_inset_m",
          "metres in [0, 1]");
}

Cuboid cells_cuboid(const Dem& dem, const std::int32_t* cells, int num_cells, double height_m,
                    CuboidScratch& scratch) {
  // Only each row's outermost cells can put corners on the hull.
  scratch.row_lo.assign(dem.rows(), dem.cols());
  scratch.row_hi.assign(dem.rows(), -1);
  for (int k = 0; k < num_cells; ++k) {
    const int c = dem.col_of(cells[k]), r = dem.row_of(cells[k]);
    scratch.row_lo[r] = std::min(scratch.row_lo[r], c);
    scratch.row_hi[r] = std::max(scratch.row_hi[r], c);
  }
  std::vector<std::int64_t>& corners = scratch.corners;
  std::vector<std::int64_t>& hull = scratch.hull;
  corners.clear();
  for (int r = 0; r < dem.rows(); ++r) {
    if (scratch.row_hi[r] < 0) continue;
    const std::int64_t lo = scratch.row_lo[r], hi = scratch.row_hi[r] + 1;
    corners.push_back(pack(lo, r));
    corners.push_back(pack(lo, r + 1));
    corners.push_back(pack(hi, r));
    corners.push_back(pack(hi, r + 1));
  }
  std::sort(corners.begin(), corners.end());
  corners.erase(std::unique(corners.begin(), corners.end()), corners.end());
  convex_hull(corners, hull);

  // Rotating calipers: the minimum-area rectangle has a side on a hull edge.
  const std::size_t h = hull.size();
  double best_area = std::numeric_limits<double>::infinity();
  double best_ux = 1, best_uy = 0, bu0 = 0, bu1 = 0, bv0 = 0, bv1 = 0;
  for (std::size_t i = 0; i < h; ++i) {
    const std::int64_t a = hull[i], b = hull[(i + 1) % h];
    double ux = double(px(b) - px(a)), uy = double(py(b) - py(a));
    const double len = std::hypot(ux, uy);
    if (len == 0) continue;
    ux /= len;
    uy /= len;
    double u0 = 1e300, u1 = -1e300, v0 = 1e300, v1 = -1e300;
    for (std::size_t j = 0; j < h; ++j) {
      const double x = double(px(hull[j])), y = double(py(hull[j]));
      const double u = x * ux + y * uy, v = -x * uy + y * ux;
      u0 = std::min(u0, u);
      u1 = std::max(u1, u);
      v0 = std::min(v0, v);
      v1 = std::max(v1, v);
    }
    const double area = (u1 - u0) * (v1 - v0);
    if (area < best_area - 1e-9) {
      best_area = area;
      best_ux = ux;
      best_uy = uy;
      bu0 = u0, bu1 = u1, bv0 = v0, bv1 = v1;
    }
  }
  const double cs = dem.cell_size();
  const double uc = (bu0 + bu1) / 2, vc = (bv0 + bv1) / 2;
  const double cx = uc * best_ux - vc * best_uy, cy = uc * best_uy + vc * best_ux;
  double length = (bu1 - bu0) * cs, width = (bv1 - bv0) * cs;
  double yaw = std::atan2(best_uy, best_ux);
  if (width > length) {
    std::swap(length, width);
    yaw += std::numbers::pi / 2;
  }
  while (yaw > std::numbers::pi / 2 + 1e-12) yaw -= std::numbers::pi;
  while (yaw <= -std::numbers::pi / 2 + 1e-12) yaw += std::numbers::pi;

  Cuboid out;
  const Eigen::Vector2d o = dem.origin();
  const double x = o.x() + cx * cs, y = o.y() + cy * cs;
  const double ground = dem.ground().height_at(x, y);
  out.center = {x, y, ground + height_m / 2};
  out.size = {length, width, height_m};
  out.yaw = yaw;
  return out;
}

void cluster_dem(const Dem& dem, const DemClusterOptions& options, DemClusters& out) {
  const int n = dem.num_cells(), cols = dem.cols(), rows = dem.rows();
  out.label.assign(n, -1);
  out.cells.clear();
  out.clusters.clear();
  const int reach = options.gap_tolerance_cells + 1;
  const float max_step = static_cast<float>(options.max_height_step_m);
  constexpr std::int32_t kDropped = -2;
  for (int seed = 0; seed < n; ++seed) {
    if (dem.state(seed) != CellState::kObstacle || out.label[seed] != -1) continue;
    // Breadth-first search; out.cells doubles as the queue.
    const std::int32_t id = static_cast<std::int32_t>(out.clusters.size());
    const int begin = static_cast<int>(out.cells.size());
    out.cells.push_back(seed);
    out.label[seed] = id;
    float top = 0.0f;
    for (std::size_t q = begin; q < out.cells.size(); ++q) {
      const int cell = out.cells[q];
      top = std::max(top, dem.height(cell));
      const int c = cell % cols, r = cell / cols;
      const int r0 = std::max(0, r - reach), r1 = std::min(rows - 1, r + reach);
      const int c0 = std::max(0, c - reach), c1 = std::min(cols - 1, c + reach);
      for (int rr = r0; rr <= r1; ++rr) {
        for (int cc = c0; cc <= c1; ++cc) {
          const int j = rr * cols + cc;
          if (out.label[j] != -1 || dem.state(j) != CellState::kObstacle) continue;
          if (max_step > 0 && std::abs(dem.height(j) - dem.height(cell)) > max_step) continue;
          out.label[j] = id;
          out.cells.push_back(j);
        }
      }
    }
    const int end = static_cast<int>(out.cells.size());
    if (end - begin < options.min_cells || top < options.min_height_m) {
      for (int k = begin; k < end; ++k) out.label[out.cells[k]] = kDropped;
      out.cells.resize(begin);
      continue;
    }
    DemCluster cl;
    cl.begin = begin;
    cl.end = end;
    cl.max_height_m = top;
    cl.cuboid = cells_cuboid(dem, out.cells.data() + begin, end - begin, top, out.scratch);
    const double min_side = dem.cell_size();
    for (int a = 0; a < 2; ++a) {
      double& side = cl.cuboid.size[a];
      side = std::max(std::min(side, min_side), side - 2 * options.footprint_inset_m);
    }
    out.clusters.push_back(cl);
  }
  for (auto& l : out.label)
    if (l == kDropped) l = -1;
}

}  // namespace omni
