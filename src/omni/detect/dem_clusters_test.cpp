#include "omni/detect/dem_clusters.hpp"

#include <gtest/gtest.h>

namespace omni {
namespace {

// A person (tops at 1.7 m) standing against a rack face (tops at 3.5 m): touching obstacle cells.
Dem person_beside_rack() {
  DemOptions o;
  Dem dem(o);
  int col = 0, row = 0;
  for (double x = 3.0; x < 6.0; x += o.cell_size_m)  // the rack face, 3 m long, 0.3 m deep
    for (double y = 2.0; y < 2.3; y += o.cell_size_m)
      if (dem.cell_of(x + 0.05, y + 0.05, col, row)) {
        dem.set_state(dem.index(col, row), CellState::kObstacle);
        dem.set_height(dem.index(col, row), 3.5f);
      }
  for (double x = 4.3; x < 4.8; x += o.cell_size_m)  // the person, 0.5 m wide, touching it
    for (double y = 1.5; y < 2.0; y += o.cell_size_m)
      if (dem.cell_of(x + 0.05, y + 0.05, col, row)) {
        dem.set_state(dem.index(col, row), CellState::kObstacle);
        dem.set_height(dem.index(col, row), 1.7f);
      }
  return dem;
}

TEST(DemClusters, HeightStepSeparatesAPersonFromTheRackBesideThem) {
  const Dem dem = person_beside_rack();
  DemClusterOptions o;
  o.max_height_step_m = 0.3;
  DemClusters out;
  cluster_dem(dem, o, out);
  ASSERT_EQ(out.clusters.size(), 2u);
  const Cuboid& person = out.clusters[0].max_height_m < 2 ? out.clusters[0].cuboid : out.clusters[1].cuboid;
  EXPECT_NEAR(person.center.x(), 4.55, 0.1);
  EXPECT_NEAR(person.center.y(), 1.75, 0.1);
  EXPECT_LT(person.size.x(), 0.7);

  o.max_height_step_m = 0.0;  // without the criterion they are one cluster
  cluster_dem(dem, o, out);
  EXPECT_EQ(out.clusters.size(), 1u);
}

}  // namespace
}  // namespace omni
