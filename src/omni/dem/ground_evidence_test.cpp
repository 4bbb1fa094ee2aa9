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

// The floor 0.25 m above the vehicle frame's z = 0 (a rig mounted lower than its calibration
// says): the band about the ground is the cell threshold's margin, not the threshold itself,
// which is an absolute height. A weak point 0.3 m above this floor vetoes its cell.
TEST(GroundEvidence, TheBandFollowsTheFittedGround) {
  SyntheticScene scene;
  scene.ground = {0.0, 0.0, 0.25};
  const PointCloud all = make_synthetic_cloud(scene);
  PointCloud confident, weak;
  for (const CloudPoint& p : all.points)
    (in_patch(p, 5.0, 6.0, 1.0, 2.0) ? weak : confident).points.push_back(p);
  CloudPoint high;
  high.p_vehicle = {5.45f, 1.45f, 0.25f + 0.3f};
  weak.points.push_back(high);
  DemOptions options;
  options.ground.max_offset_m = 0.4;  // accept the raised floor
  Dem dem;
  build_dem(confident, options, dem);
  ASSERT_TRUE(dem.ground().fitted);
  ASSERT_NEAR(dem.ground().c, 0.25, 0.02);
  int col = 0, row = 0;
  ASSERT_TRUE(dem.cell_of(5.45, 1.45, col, row));
  // Read as a band about the ground, the absolute threshold would let the point pass.
  ASSERT_GT(dem.threshold(dem.index(col, row)), 0.3f);
  std::vector<std::int32_t> scratch;
  EXPECT_GT(add_ground_evidence(weak, dem, scratch), 50);
  EXPECT_EQ(state_at(dem, 5.55, 1.55), CellState::kGround);
  EXPECT_EQ(state_at(dem, 5.45, 1.45), CellState::kUnknown);  // vetoed
}

}  // namespace
}  // namespace omni
