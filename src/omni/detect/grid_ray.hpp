#pragma once
// Exact traversal of the DEM cells a ground-plane ray crosses (Amanatides & Woo), nearest first:
// the BorderScanner and the virtual scan walk the grid with it. Header-only so the per-cell
// callback inlines.
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>

#include "omni/dem/dem.hpp"

namespace omni {

// walk_ray's body (below); kBounded: it also stops past max_t_m.
template <bool kBounded, class Visit>
void walk_ray_impl(const Dem& dem, const Eigen::Vector2d& origin, const Eigen::Vector2d& dir,
                   Visit&& visit, double max_t_m) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  const double cs = dem.cell_size();
  const int cols = dem.cols(), rows = dem.rows();
  const double gx = (origin.x() - dem.origin().x()) / cs, gy = (origin.y() - dem.origin().y()) / cs;
  const double dx = dir.x(), dy = dir.y();
  // Clip to the grid box [0, cols] x [0, rows] (grid units).
  double t0 = 0.0, t1 = kInf;
  auto slab = [&](double p, double d, double hi) {
    if (std::abs(d) < 1e-15) return p >= 0.0 && p <= hi;
    double a = (0.0 - p) / d, b = (hi - p) / d;
    if (a > b) std::swap(a, b);
    t0 = std::max(t0, a);
    t1 = std::min(t1, b);
    return t0 <= t1;
  };
  if (!slab(gx, dx, cols) || !slab(gy, dy, rows)) return;
  double t = t0;
  int cx = std::clamp(static_cast<int>(std::floor(gx + t * dx)), 0, cols - 1);
  int cy = std::clamp(static_cast<int>(std::floor(gy + t * dy)), 0, rows - 1);
  const int sx = dx > 0 ? 1 : -1, sy = dy > 0 ? 1 : -1, step_y = sy * cols;
  const double ddx = std::abs(dx) > 1e-15 ? 1.0 / std::abs(dx) : kInf;
  const double ddy = std::abs(dy) > 1e-15 ? 1.0 / std::abs(dy) : kInf;
  double tx = std::abs(dx) > 1e-15 ? ((cx + (dx > 0 ? 1 : 0)) - gx) / dx : kInf;
  double ty = std::abs(dy) > 1e-15 ? ((cy + (dy > 0 ? 1 : 0)) - gy) / dy : kInf;
  // The cell index follows the steps (no multiply a cell); one unsigned test is both bounds.
  int cell = cy * cols + cx;
  const double max_t = max_t_m / cs;  // grid units, like t
  while (true) {
    if constexpr (kBounded) {
      if (t > max_t) return;
    }
    const double t_exit = std::min(tx, ty);
    if (!visit(cell, t * cs, std::max(t, t_exit) * cs)) return;
    t = std::max(t, t_exit);
    if (tx < ty) {
      cx += sx;
      cell += sx;
      tx += ddx;
      if (static_cast<unsigned>(cx) >= static_cast<unsigned>(cols)) return;
    } else {
      cy += sy;
      cell += step_y;
      ty += ddy;
      if (static_cast<unsigned>(cy) >= static_cast<unsigned>(rows)) return;
    }
  }
}

// Calls visit(cell_index, t_enter_m, t_exit_m) for each cell the ray origin + t * dir (dir a unit
// vector, t >= 0) crosses, in order, until visit returns false, the ray leaves the grid or it
// enters a cell beyond max_t_m (about: rounding either way). A ray that starts outside the grid
// begins where it enters it.
template <class Visit>
void walk_ray(const Dem& dem, const Eigen::Vector2d& origin, const Eigen::Vector2d& dir,
              Visit&& visit) {
  walk_ray_impl<false>(dem, origin, dir, visit, 0.0);
}

// The same, up to the first cell entered beyond max_t_m: the same cells and distances as the
// unbounded walk up to there.
template <class Visit>
void walk_ray(const Dem& dem, const Eigen::Vector2d& origin, const Eigen::Vector2d& dir,
              Visit&& visit, double max_t_m) {
  walk_ray_impl<true>(dem, origin, dir, visit, max_t_m);
}

}  // namespace omni
