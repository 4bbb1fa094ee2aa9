#pragma once
// The BorderScanner (the paper, section III.C, after [9]): a scanning axis from the cameras'
// ground point sweeps radially in fixed angular steps; at each step the first cell of each DEM
// cluster the ray meets is a delimiter of that cluster, visible when no other cluster lies before
// it on the ray. A cluster's delimiters in angular order form the polyline of its visible side;
// the last cells the rays cross inside the cluster (its far side, which the cameras cannot see)
// close it into a polygon. Both are simplified by Douglas-Peucker, keeping the vertices where
// visibility changes.
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <vector>

#include "omni/core/options.hpp"
#include "omni/detect/dem_clusters.hpp"

namespace omni {

struct BorderScanOptions {
  double angle_step_deg = 0.5;          // deg, [0.01, 10]: between scanning rays
  double simplify_tolerance_m = 0.08;   // m, [0, 1]: Douglas-Peucker tolerance, 0 keeps all
  std::array<double, 2> origin_m{0.0, 0.0};  // m: the cameras' ground point (x, y)
  template <class V>
  void visit(V& v) {
    v("angle_step_deg", angle_step_deg, "deg, [0.01, 10]");
    v("simplify_tolerance_m", simplify_tolerance_m, "m, [0, 1], 0 = no simplification");
    v("origin_m", origin_m, "m, the cameras' ground point (x, y)");
  }
  void check() const;
};

// A closed polygon, counter-clockwise, in the vehicle frame's ground plane (m); visible[i] says
// whether vertex i is seen directly from the origin (1) or occluded / on the far side (0).
struct BorderPolygon {
  std::vector<Eigen::Vector2d> points;
  std::vector<std::uint8_t> visible;
};

struct BorderScan {
  std::vector<BorderPolygon> polygons;  // one a cluster, in cluster order

  struct Delimiter {
    int ray;
    Eigen::Vector2d near, far;
    std::uint8_t visible;
  };
  // Scratch reused across frames.
  std::vector<std::vector<Delimiter>> delimiters_;
  std::vector<int> seen_, hits_;
  std::vector<double> reach_;  // per ray: how far it can meet a cluster (m), -1 none
  std::vector<Delimiter> current_;
  std::vector<Eigen::Vector2d> seq_;
  std::vector<std::uint8_t> seq_visible_, keep_;
};

// Polygons for every cluster; reuses out's buffers. A cluster no ray meets (smaller than the ray
// spacing) gets its cuboid's footprint, the side facing the origin visible.
void border_scan(const Dem& dem, const DemClusters& clusters, const BorderScanOptions& options,
                 BorderScan& out);

// How far each of `rays` rays (ray k at k * 360 / rays degrees) from origin can meet a cluster:
// -1 where it meets none, else a distance (m) past which it meets none. border_scan walks each ray
// up to its reach only.
void border_ray_reach(const Dem& dem, const DemClusters& clusters, const Eigen::Vector2d& origin,
                      int rays, std::vector<double>& reach);

// Douglas-Peucker on points[begin, end] (inclusive): sets keep[i] = 1 for the vertices kept; the
// end points are always kept.
void douglas_peucker(const std::vector<Eigen::Vector2d>& points, int begin, int end,
                     double tolerance, std::vector<std::uint8_t>& keep);

}  // namespace omni
