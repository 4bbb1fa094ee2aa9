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
  // kVetoed once a point lies off the ground. Cells that cannot change (known, outside the
  // classified area) start vetoed, so most weak points cost one look-up.
  const int n = dem.num_cells();
  scratch.resize(n);
  for (int i = 0; i < n; ++i)
    scratch[i] = dem.state(i) == CellState::kUnknown && dem.classified(i) && dem.stats(i).above == 0
                     ? dem.stats(i).count
                     : kVetoed;
  const Dem::CellLocator grid = dem.cell_locator();
  const GroundModel& ground = dem.ground();
  for (const CloudPoint& p : weak.points) {
    const int i = grid.cell(p.p_vehicle);
    if (i < 0 || scratch[i] == kVetoed) continue;
    const double h = p.p_vehicle.z() - ground.height_at(p.p_vehicle.x(), p.p_vehicle.y());
    scratch[i] = std::abs(h) <= dem.obstacle_margin(i) ? scratch[i] + 1 : kVetoed;
  }
  int added = 0;
  for (int i = 0; i < n; ++i)
    if (scratch[i] > 0 && scratch[i] >= dem.min_points(i) && !touches_obstacle(dem, i)) {
      dem.set_state(i, CellState::kGround);
      ++added;
    }
  return added;
}

}  // namespace omni
