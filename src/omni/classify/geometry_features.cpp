#include "omni/classify/geometry_features.hpp"

#include <algorithm>
#include <cmath>

namespace omni {

const std::vector<std::string>& geometry_feature_names() {
  static const std::vector<std::string> names = {"height_m", "distance_m", "length_m",
                                                 "width_m"};
  return names;
}

bool valid_geometry_features(const std::vector<std::string>& names) {
  const auto& known = geometry_feature_names();
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (std::find(known.begin(), known.end(), names[i]) == known.end()) return false;
    if (std::find(names.begin(), names.begin() + std::ptrdiff_t(i), names[i]) !=
        names.begin() + std::ptrdiff_t(i))
      return false;
  }
  return true;
}

ObstacleShape obstacle_shape(const Cuboid& cuboid) {
  const double a = std::abs(cuboid.size.x()), b = std::abs(cuboid.size.y());
  return {cuboid.size.z(), cuboid.center.head<2>().norm(), std::max(a, b), std::min(a, b)};
}

void geometry_features(const std::vector<std::string>& names, const ObstacleShape& shape,
                       float* out) {
  for (std::size_t i = 0; i < names.size(); ++i) {
    const std::string& n = names[i];
    out[i] = float(n == "height_m"     ? shape.height_m
                   : n == "distance_m" ? shape.distance_m
                   : n == "length_m"   ? shape.length_m
                                       : shape.width_m);
  }
}

}  // namespace omni
