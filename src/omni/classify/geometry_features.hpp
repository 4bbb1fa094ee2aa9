#pragma once
// Measured-shape features of an obstacle, appended to its word histograms (bow_features.hpp) when
// a classifier model is trained with them: the appearance alone confuses a 1.2 m pallet load seen
// from above with a person's head and shoulders, and a rack face with an AGV's side, where the
// cuboid's height can tell them apart; the range says which view of the object the fisheye gives
// (from above near the vehicle, from the side far away). Not in the paper, whose classifier uses
// appearance only; a model without them is the paper's (docs/classification.md).
#include <string>
#include <vector>

#include "omni/core/cuboid.hpp"

namespace omni {

// What the geometry features measure of an obstacle's cuboid (vehicle frame).
struct ObstacleShape {
  double height_m = 0;    // m, the cuboid's height
  double distance_m = 0;  // m, its centre's ground distance from the vehicle origin
  double length_m = 0;    // m, its footprint's longer side
  double width_m = 0;     // m, its footprint's shorter side
};
ObstacleShape obstacle_shape(const Cuboid& cuboid);

// The names a model's layout may list, in the order written: "height_m", "distance_m",
// "length_m", "width_m" (ObstacleShape's fields). A vehicle is long where its pieces, a pallet
// or a person are not.
const std::vector<std::string>& geometry_feature_names();
// True when every name is one of geometry_feature_names(), none twice.
bool valid_geometry_features(const std::vector<std::string>& names);
// One float per name, in order. names must be valid.
void geometry_features(const std::vector<std::string>& names, const ObstacleShape& shape,
                       float* out);
inline void geometry_features(const std::vector<std::string>& names, const Cuboid& cuboid,
                              float* out) {
  geometry_features(names, obstacle_shape(cuboid), out);
}

}  // namespace omni
