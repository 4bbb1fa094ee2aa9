#include "omni/detect/virtual_scan.hpp"

#include <cmath>
#include <limits>
#include <numbers>

#include "omni/detect/grid_ray.hpp"

namespace omni {

void ScanOptions::check() const {
  require(num_bearings >= 4 && num_bearings <= 36000, "num_bearings", "an integer in [4, 36000]");
  require(max_unknown_run_cells >= 0 && max_unknown_run_cells <= 100, "max_unknown_run_cells",
          "an integer in [0, 100]");
}

void virtual_scan(const Dem& dem, const ScanOptions& options, VirtualScan& out) {
  constexpr float kInf = std::numeric_limits<float>::infinity();
  constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
  const int n = options.num_bearings;
  out.bearing_step_rad = 2.0 * std::numbers::pi / n;
  out.range_m.assign(n, kNaN);
  out.free_m.assign(n, 0.0f);
  const Eigen::Vector2d origin(options.origin_m[0], options.origin_m[1]);
  for (int k = 0; k < n; ++k) {
    const double a = k * out.bearing_step_rad;
    bool entered = false;
    int unknown_run = 0;
    double run_start = 0, last_out = 0;  // m: where the unknown run began; the last cell's exit
    float result = kNaN;  // a ray that never enters the area of interest says nothing
    float free = 0.0f;
    walk_ray(dem, origin, Eigen::Vector2d(std::cos(a), std::sin(a)),
             [&](int cell, double t_in, double t_out) {
               if (!dem.in_aoi(cell)) {
                 // Cells before the area (the ego body) are skipped; leaving it ends the ray.
                 if (!entered) return true;
                 result = kInf;
                 free = static_cast<float>(unknown_run > 0 ? run_start : t_in);
                 return false;
               }
               entered = true;
               last_out = t_out;
               switch (dem.state(cell)) {
                 case CellState::kObstacle:
                   result = free = static_cast<float>(t_in);
                   return false;
                 case CellState::kGround: unknown_run = 0; return true;
                 case CellState::kUnknown:
                   if (dem.in_ego_shadow(cell)) return true;  // no evidence either way
                   if (unknown_run++ == 0) run_start = t_in;
                   if (unknown_run > options.max_unknown_run_cells) {
                     result = kNaN;
                     free = static_cast<float>(run_start);
                     return false;
                   }
                   return true;
               }
               return true;
             });
    // Walking off the grid inside the area: the grid's edge is the area's edge.
    if (entered && std::isnan(result) && unknown_run <= options.max_unknown_run_cells) {
      result = kInf;
      free = static_cast<float>(unknown_run > 0 ? run_start : last_out);
    }
    out.range_m[k] = result;
    out.free_m[k] = free;
  }
}

VirtualScan virtual_scan(const Dem& dem, const ScanOptions& options) {
  VirtualScan s;
  virtual_scan(dem, options, s);
  return s;
}

}  // namespace omni
