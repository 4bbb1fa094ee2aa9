#pragma once
// Weak ground evidence. The pipeline keeps only confident stereo matches for the DEM, because on
// depth edges the uncertain ones put "flying" points beside and above objects. Far away, where
// the floor's texture is weak, most matches are uncertain too, and dropping them leaves free
// floor unknown. An uncertain match can still say "floor": a wrong disparity rarely lands a point
// exactly on the ground plane. So after build_dem, an unknown cell whose weak points all lie on
// the ground (within the cell's obstacle threshold, above or below) and number, with its own
// confident points, at least the cell's min_points becomes ground; one point off the ground
// vetoes it. Obstacle evidence
// stays with the confident points alone.
#include <cstdint>
#include <vector>

#include "omni/dem/dem.hpp"
#include "omni/stereo/point_cloud.hpp"

namespace omni {

// Returns how many cells became ground. scratch is reused across frames.
int add_ground_evidence(const PointCloud& weak, Dem& dem, std::vector<std::int32_t>& scratch);

}  // namespace omni
