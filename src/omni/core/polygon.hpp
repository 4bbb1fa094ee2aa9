#pragma once
// Small geometry of closed ground-plane polygons (vertices in order, the last joined to the
// first), shared by the cuboid IoU, the tracker's near-edge motion and its footprint split.
#include <Eigen/Core>
#include <limits>
#include <vector>

namespace omni {

// The extent of a polygon's vertices along a direction: [lo, hi] of their dot products with
// it (lo = +inf, hi = -inf for no vertices).
struct Span {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();
};
Span span_along(const std::vector<Eigen::Vector2d>& polygon, const Eigen::Vector2d& axis);

// |shoelace area| of a closed polygon (m^2 for m); 0 for fewer than 3 vertices.
double polygon_area(const std::vector<Eigen::Vector2d>& polygon);

}  // namespace omni
