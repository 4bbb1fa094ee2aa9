#pragma once
// The virtual 360-degree laser scan that an AGV's navigation and safety layer consumes: for each
// bearing, the distance from the cameras' ground point to the nearest DEM obstacle cell, +inf when
// the area of interest is observed free up to its boundary along that bearing, NaN when the ray
// meets unobserved cells first (unknown cells in the floor the ego body hides do not count).

#include <array>
#include <vector>

#include "omni/core/options.hpp"
#include "omni/dem/dem.hpp"

namespace omni {

struct ScanOptions {
  int num_bearings = 360;               // [4, 36000]: bearing k = k * 360 deg / num_bearings
  // Runs of unknown cells up to this long between observed cells do not make the bearing
  // unknown (stereo leaves single empty cells far away, where pixel rays are a cell apart).
  int max_unknown_run_cells = 5;        // cells, [0, 100]
  std::array<double, 2> origin_m{0.0, 0.0};  // m: the cameras' ground point (x, y)
  template <class V>
  void visit(V& v) {
    v("num_bearings", num_bearings, "[4, 36000], bearing k = k * 360 deg / num_bearings");
    v("max_unknown_run_cells", max_unknown_run_cells, "cells, [0, 100]");
    v("origin_m", origin_m, "m, the cameras' ground point (x, y)");
  }
  void check() const;
};

struct VirtualScan {
  // m, per bearing (0 = +x, counter-clockwise about +z): finite = nearest obstacle,
  // +inf = free up to the area's boundary, NaN = unknown.
  std::vector<float> range_m;
  // m, per bearing: how far the floor is known free along it. An obstacle's range for a finite
  // range_m; for +inf, where the ray leaves the area of interest (the ellipse: 11 m ahead, 4 m
  // sideways by default), so +inf never means free beyond it; for NaN, where the first unknown
  // cell of the run that made it unknown begins (0 when the ray never entered the area).
  std::vector<float> free_m;
  double bearing_step_rad = 0.0;
  double bearing_rad(int k) const { return k * bearing_step_rad; }
};

// Reuses out's buffers.
void virtual_scan(const Dem& dem, const ScanOptions& options, VirtualScan& out);
VirtualScan virtual_scan(const Dem& dem, const ScanOptions& options);

// On disk a scan is a line of scan.jsonl (io/results.hpp ScanFrame; the pipeline converts).

}  // namespace omni
