#include "omni/dem/ground_evidence.hpp"

#include <algorithm>
#include <cmath>

namespace omni {
namespace {

// Beside an obstacle a weak match is as likely the object's edge as the floor (and between a
// rack's uprights the floor is no free space).
bool touches_obstacle(const Dem& dem, int i) {
  const int c = dem.col_of(i), r = dem.row_of(i);
  for (int rr = std::max(0, r - 1); rr <= std::min(dem.rows() - 1, r + 1); ++rr)
    for (int cc = std::max(0, c - 1); cc <= std::min(dem.cols() - 1, c + 1); ++cc)
      if (dem.state(dem.index(cc, rr)) == CellState::kObstacle) return true;
  return false;
}

}  // namespace

int add_ground_evidence(const PointCloud& weak, Dem& dem, std::vector<std::int32_t>& scratch) {
  constexpr std::int32_t kVetoed = -1;
  // Per cell: its ground points (the confident ones binned already, then the weak ones), or
  // kVetoed once a point lies off the ground.
  scratch.resize(dem.num_cells());
  for (int i = 0; i < dem.num_cells(); ++i)
    scratch[i] = dem.stats(i).above > 0 ? kVetoed : dem.stats(i).count;
  const GroundModel& ground = dem.ground();
  int col = 0, row = 0;
  for (const CloudPoint& p : weak.points) {
    const double x = p.p_vehicle.x(), y = p.p_vehicle.y();
    if (!dem.cell_of(x, y, col, row)) continue;
    const int i = dem.index(col, row);
    if (scratch[i] == kVetoed || dem.state(i) != CellState::kUnknown || !dem.classified(i))
      continue;
    const double h = p.p_vehicle.z() - ground.height_at(x, y);
    scratch[i] = std::abs(h) <= dem.threshold(i) ? scratch[i] + 1 : kVetoed;
  }
  int added = 0;
  for (int i = 0; i < dem.num_cells(); ++i)
    if (dem.state(i) == CellState::kUnknown && dem.classified(i) && scratch[i] > 0 &&
        scratch[i] >= dem.min_points(i) && !touches_obstacle(dem, i)) {
      dem.set_state(i, CellState::kGround);
      ++added;
    }
  return added;
}

}  // namespace omni
