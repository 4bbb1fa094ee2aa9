#include "omni/classify/geometry_features.hpp"

#include <algorithm>

namespace omni {

const std::vector<std::string>& geometry_feature_names() {
  static const std::vector<std::string> names = {"height_m", "distance_m"};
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

void geometry_features(const std::vector<std::string>& names, double height_m, double distance_m,
                       float* out) {
  for (std::size_t i = 0; i < names.size(); ++i)
    out[i] = float(names[i] == "height_m" ? height_m : distance_m);
}

void geometry_features(const std::vector<std::string>& names, const Cuboid& cuboid, float* out) {
  geometry_features(names, cuboid.size.z(), cuboid.center.head<2>().norm(), out);
}

}  // namespace omni
