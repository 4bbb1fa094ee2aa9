#include "omni/track/edge_motion.hpp"

#include <algorithm>
#include <cmath>

#include "omni/core/polygon.hpp"

namespace omni {

void EdgeMotionOptions::check() const {
  require(min_length_m >= 0, "min_length_m", "a length >= 0 (m)");
  require(margin_m >= 0, "margin_m", "a distance >= 0 (m)");
  require(velocity_sigma_mps > 0, "velocity_sigma_mps", "a positive speed (m/s)");
}

EdgeMotion edge_motion(const std::vector<Eigen::Vector2d>& previous,
                       const std::vector<Eigen::Vector2d>& current, double yaw,
                       const Eigen::Vector2d& sensor, double margin_m, bool midpoint_fallback) {
  EdgeMotion m;
  if (previous.empty() || current.empty() || !std::isfinite(yaw)) return m;
  m.axis[0] = Eigen::Vector2d(std::cos(yaw), std::sin(yaw));
  m.axis[1] = Eigen::Vector2d(-m.axis[0].y(), m.axis[0].x());
  for (int k = 0; k < 2; ++k) {
    const Span p = span_along(previous, m.axis[k]), q = span_along(current, m.axis[k]);
    const double s = sensor.dot(m.axis[k]);
    if (!std::isfinite(p.lo + p.hi + q.lo + q.hi + s)) continue;
    if (s < std::min(p.lo, q.lo) - margin_m) {
      m.motion[k] = q.lo - p.lo;  // the sensor before both: the low ends face it
      m.measured[k] = m.from_edge[k] = true;
    } else if (s > std::max(p.hi, q.hi) + margin_m) {
      m.motion[k] = q.hi - p.hi;
      m.measured[k] = m.from_edge[k] = true;
    } else if (midpoint_fallback) {
      m.motion[k] = 0.5 * ((q.lo + q.hi) - (p.lo + p.hi));
      m.measured[k] = true;
    }
  }
  return m;
}

}  // namespace omni
