#include "omni/core/polygon.hpp"

#include <algorithm>
#include <cmath>

namespace omni {

Span span_along(const std::vector<Eigen::Vector2d>& polygon, const Eigen::Vector2d& axis) {
  Span s;
  for (const Eigen::Vector2d& p : polygon) {
    const double t = p.dot(axis);
    s.lo = std::min(s.lo, t);
    s.hi = std::max(s.hi, t);
  }
  return s;
}

double polygon_area(const std::vector<Eigen::Vector2d>& p) {
  double a = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Eigen::Vector2d& u = p[i];
    const Eigen::Vector2d& v = p[(i + 1) % p.size()];
    a += u.x() * v.y() - u.y() * v.x();
  }
  return std::abs(a) / 2;
}

}  // namespace omni
