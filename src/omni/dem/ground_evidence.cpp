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
  // The cell lookup of Dem::cell_of in float, with the ground plane: this loop sees every weak
  // point of the frame (often a third of the cloud).
  const GroundModel& ground = dem.ground();
  const float inv_cell = float(1.0 / dem.cell_size());
  const float ox = float(dem.origin().x()), oy = float(dem.origin().y());
  const float ga = float(ground.a), gb = float(ground.b), gc = float(ground.c);
  const int cols = dem.cols(), rows = dem.rows();
  for (const CloudPoint& p : weak.points) {
    const float x = p.p_vehicle.x(), y = p.p_vehicle.y();
    const float fx = (x - ox) * inv_cell, fy = (y - oy) * inv_cell;
    if (!(fx >= 0 && fx < cols && fy >= 0 && fy < rows)) continue;
    const int i = int(fy) * cols + int(fx);
    if (scratch[i] == kVetoed || dem.state(i) != CellState::kUnknown || !dem.classified(i))
      continue;
    const float h = p.p_vehicle.z() - (ga * x + gb * y + gc);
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
