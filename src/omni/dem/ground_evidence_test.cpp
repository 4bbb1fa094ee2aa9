#include "omni/dem/ground_evidence.hpp"

#include <gtest/gtest.h>

#include "omni/dem/synthetic_cloud.hpp"

namespace omni {
namespace {

bool in_patch(const CloudPoint& p, double x0, double x1, double y0, double y1) {
  return p.p_vehicle.x() >= x0 && p.p_vehicle.x() < x1 && p.p_vehicle.y() >= y0 &&
         p.p_vehicle.y() < y1;
}

CellState state_at(const Dem& dem, double x, double y) {
  int col = 0, row = 0;
  EXPECT_TRUE(dem.cell_of(x, y, col, row));
  return dem.state(dem.index(col, row));
}

// The floor with a box; the points of two floor patches and of the floor beside the box are
// taken out of the confident cloud and given as weak evidence.
TEST(GroundEvidence, WeakFloorPointsMarkUnknownFloorButNeverAnObstacle) {
  SyntheticScene scene;
  Cuboid box;
  box.center = {3.0, -2.0, 0.5};
  box.size = {0.6, 0.6, 1.0};
  scene.boxes = {box};
  const PointCloud all = make_synthetic_cloud(scene);
  PointCloud confident, weak;
  for (const CloudPoint& p : all.points) {
    const bool patch = in_patch(p, 5.0, 6.0, 1.0, 2.0) || in_patch(p, -6.0, -5.0, -2.0, -1.0) ||
                       in_patch(p, 2.3, 2.7, -2.3, -1.7);  // the floor before the box
    (patch ? weak : confident).points.push_back(p);
  }
  // A weak point off the ground in the second patch: a mismatch that vetoes its cell.
  CloudPoint high;
  high.p_vehicle = {-5.45f, -1.45f, 0.8f};
  weak.points.push_back(high);

  Dem dem;
  build_dem(confident, DemOptions{}, dem);
  ASSERT_EQ(state_at(dem, 5.55, 1.55), CellState::kUnknown);
  ASSERT_EQ(state_at(dem, 3.0, -2.0), CellState::kObstacle);
  const int unknown = dem.count(CellState::kUnknown);
  std::vector<std::int32_t> scratch;
  const int added = add_ground_evidence(weak, dem, scratch);
  EXPECT_GT(added, 150);
  EXPECT_EQ(dem.count(CellState::kUnknown), unknown - added);
  EXPECT_EQ(state_at(dem, 5.55, 1.55), CellState::kGround);
  EXPECT_EQ(state_at(dem, -5.55, -1.55), CellState::kGround);
  EXPECT_EQ(state_at(dem, -5.45, -1.45), CellState::kUnknown);  // vetoed
  EXPECT_EQ(state_at(dem, 3.0, -2.0), CellState::kObstacle);
  EXPECT_EQ(state_at(dem, 2.65, -2.0), CellState::kUnknown);  // touches the box's cells
  EXPECT_EQ(state_at(dem, 2.35, -2.0), CellState::kGround);
}

}  // namespace
}  // namespace omni
