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

// The names a model's layout may list, in the order written: "height_m" (the cuboid's height,
// m) and "distance_m" (its centre's ground distance from the vehicle origin, m).
const std::vector<std::string>& geometry_feature_names();
// True when every name is one of geometry_feature_names(), none twice.
bool valid_geometry_features(const std::vector<std::string>& names);
// One float per name, in order, for the cuboid (vehicle frame). names must be valid.
void geometry_features(const std::vector<std::string>& names, const Cuboid& cuboid, float* out);
// The same from the values a dataset records (obstacle_dataset's height_m and distance_m).
void geometry_features(const std::vector<std::string>& names, double height_m, double distance_m,
                       float* out);

}  // namespace omni
