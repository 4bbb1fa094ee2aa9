#include "omni/detect/dem_clusters.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace omni {
namespace {

// A person (tops at 1.7 m) standing against a rack face (tops at 3.5 m): touching obstacle cells.
// Sets the cells of [x0, x1) x [y0, y1) (bounds on the 0.1 m cell edges) to obstacles of height h.
void paint(Dem& dem, double x0, double x1, double y0, double y1, float h) {
  const double cs = dem.cell_size();
  const int nx = int(std::lround((x1 - x0) / cs)), ny = int(std::lround((y1 - y0) / cs));
  int col = 0, row = 0;
  for (int i = 0; i < nx; ++i)
    for (int j = 0; j < ny; ++j)
      if (dem.cell_of(x0 + (i + 0.5) * cs, y0 + (j + 0.5) * cs, col, row)) {
        dem.set_state(dem.index(col, row), CellState::kObstacle);
        dem.set_height(dem.index(col, row), h);
      }
}

// Every cluster's cells carry its label, and no other cell does.
void expect_consistent_labels(const DemClusters& out) {
  std::size_t labelled = 0;
  for (const auto l : out.label) labelled += l >= 0;
  std::size_t cells = 0;
  for (std::size_t k = 0; k < out.clusters.size(); ++k) {
    const DemCluster& c = out.clusters[k];
    cells += c.num_cells();
    for (int i = c.begin; i < c.end; ++i) ASSERT_EQ(out.label[out.cells[i]], int(k));
  }
  EXPECT_EQ(labelled, cells);
}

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
  const Cuboid& person =
      out.clusters[0].max_height_m < 2 ? out.clusters[0].cuboid : out.clusters[1].cuboid;
  EXPECT_NEAR(person.center.x(), 4.55, 0.1);
  EXPECT_NEAR(person.center.y(), 1.75, 0.1);
  EXPECT_LT(person.size.x(), 0.7);

  o.max_height_step_m = 0.0;  // without the criterion they are one cluster
  cluster_dem(dem, o, out);
  EXPECT_EQ(out.clusters.size(), 1u);
}

// Two people walking side by side, shoulders touching: heads (1.75 m) and shoulders (1.5 m) with a
// lower dip (arms, 1.3 m) between them, all obstacle cells connected with small height steps.
Dem two_people_side_by_side() {
  Dem dem(DemOptions{});
  for (const double y : {1.0, 1.6}) {
    paint(dem, 3.0, 3.4, y, y + 0.5, 1.5f);         // shoulders
    paint(dem, 3.1, 3.3, y + 0.1, y + 0.4, 1.75f);  // head
  }
  paint(dem, 3.0, 3.4, 1.5, 1.6, 1.3f);  // the arms between them
  return dem;
}

TEST(DemClusters, SummitSplitSeparatesPeopleWalkingSideBySide) {
  const Dem dem = two_people_side_by_side();
  DemClusterOptions o;
  DemClusters out;
  cluster_dem(dem, o, out);
  ASSERT_EQ(out.clusters.size(), 2u);
  expect_consistent_labels(out);
  std::vector<double> ys{out.clusters[0].cuboid.center.y(), out.clusters[1].cuboid.center.y()};
  std::sort(ys.begin(), ys.end());
  EXPECT_NEAR(ys[0], 1.25, 0.1);
  EXPECT_NEAR(ys[1], 1.85, 0.1);
  for (const auto& c : out.clusters) EXPECT_NEAR(c.max_height_m, 1.75, 1e-6);

  o.split_prominence_m = 0.0;  // without the split: one cluster
  cluster_dem(dem, o, out);
  EXPECT_EQ(out.clusters.size(), 1u);
  o.split_head_prominence_m = 0.0;  // heads take split_prominence_m too
  o.split_prominence_m = 0.4;       // a dip of 0.45 m below the heads is still a split at 0.4 m...
  cluster_dem(dem, o, out);
  EXPECT_EQ(out.clusters.size(), 2u);
  o.split_prominence_m = 0.6;  // ... but not at 0.6 m
  cluster_dem(dem, o, out);
  EXPECT_EQ(out.clusters.size(), 1u);
  o.split_head_prominence_m = 0.4;  // summits in the pedestrian band are heads: 0.4 m for them
  cluster_dem(dem, o, out);
  EXPECT_EQ(out.clusters.size(), 2u);
  o.person_min_height_m = 1.8;  // 1.75 m tops are below the band: no heads, 0.6 m again
  o.person_max_height_m = 2.1;
  cluster_dem(dem, o, out);
  EXPECT_EQ(out.clusters.size(), 1u);
}

TEST(DemClusters, HeadsSplitAtTheShoulders) {
  // Two people whose shoulders touch: the bridge between the heads is at shoulder height, 0.15 m
  // below the heads' third-highest cells.
  Dem dem(DemOptions{});
  paint(dem, 2.0, 2.4, 1.0, 1.5, 1.55f);  // person A's shoulders
  paint(dem, 2.1, 2.3, 1.1, 1.4, 1.75f);  // ... and head
  paint(dem, 2.0, 2.4, 1.5, 2.0, 1.55f);  // person B's shoulders, touching A's
  paint(dem, 2.1, 2.3, 1.6, 1.9, 1.7f);   // ... and head
  DemClusterOptions o;
  o.split_head_prominence_m = 0.25;
  DemClusters out;
  cluster_dem(dem, o, out);
  EXPECT_EQ(out.clusters.size(), 1u);
  o.split_head_prominence_m = 0.1;
  cluster_dem(dem, o, out);
  ASSERT_EQ(out.clusters.size(), 2u);
  expect_consistent_labels(out);
  for (const auto& c : out.clusters) EXPECT_EQ(c.num_cells(), 20);
}

TEST(DemClusters, SummitSplitCutsASmearBetweenAPersonAndARack) {
  // Range noise smears cells of intermediate height between a person and a rack face: the height
  // steps are all small, so only the dip below the head separates them.
  Dem dem(DemOptions{});
  paint(dem, 3.0, 6.0, 2.0, 2.5, 3.5f);  // the rack face
  for (int k = 0; k < 6; ++k)            // a smear ramping down from the rack to 1.7 m
    paint(dem, 4.3, 4.8, 1.9 - 0.1 * k, 2.0 - 0.1 * k, 3.2f - 0.3f * float(k));
  paint(dem, 4.3, 4.8, 1.0, 1.4, 1.5f);  // the person's shoulders
  paint(dem, 4.4, 4.7, 1.1, 1.3, 1.8f);  // and head
  DemClusterOptions o;
  o.max_height_step_m = 0.0;  // the steps are small anyway: the split alone must do it
  DemClusters out;
  cluster_dem(dem, o, out);
  ASSERT_EQ(out.clusters.size(), 2u);
  expect_consistent_labels(out);
  const DemCluster& person = out.clusters[0].max_height_m < 2 ? out.clusters[0] : out.clusters[1];
  EXPECT_NEAR(person.max_height_m, 1.8, 1e-6);
  EXPECT_NEAR(person.cuboid.center.x(), 4.55, 0.1);
  EXPECT_LT(person.cuboid.center.y(), 1.5);
}

TEST(DemClusters, SummitSplitKeepsOneObjectWithNoisySpikesWhole) {
  // A pallet with a few one-cell mismatches sticking up: the spikes are summits, but too small
  // to stand alone, so they rejoin the pallet.
  Dem dem(DemOptions{});
  paint(dem, 2.0, 3.2, 1.0, 1.8, 1.0f);
  paint(dem, 2.2, 2.3, 1.2, 1.3, 1.6f);
  paint(dem, 2.9, 3.0, 1.5, 1.6, 1.7f);
  DemClusterOptions o;
  o.max_height_step_m = 0.0;  // the step criterion would cut the spikes off on its own
  DemClusters out;
  cluster_dem(dem, o, out);
  ASSERT_EQ(out.clusters.size(), 1u);
  expect_consistent_labels(out);
  EXPECT_EQ(out.clusters[0].num_cells(), 12 * 8);
}

TEST(DemClusters, ASliverAlongARackFaceJoinsTheRack) {
  // Smear along a rack face, a cell or two deep and lower than the rack's top by more than the
  // height step: without the sliver rule it is a cluster of its own beside the rack.
  Dem dem(DemOptions{});
  paint(dem, 3.0, 6.0, 2.0, 3.0, 3.5f);  // the rack
  paint(dem, 3.5, 5.0, 1.8, 2.0, 2.2f);  // the sliver, 1.5 m x 0.2 m
  paint(dem, 4.0, 4.5, 1.2, 1.7, 1.7f);  // a person 0.1 m in front of the sliver
  DemClusterOptions o;
  o.sliver_contact_fraction = 0.0;
  o.piece_size_fraction = 0.0;  // the sliver rises above the pedestrian band: a piece too
  DemClusters out;
  cluster_dem(dem, o, out);
  EXPECT_EQ(out.clusters.size(), 3u);
  o.sliver_contact_fraction = 0.5;  // one of its two rows touches the rack
  cluster_dem(dem, o, out);
  ASSERT_EQ(out.clusters.size(), 2u);
  expect_consistent_labels(out);
  const DemCluster& rack =
      out.clusters[0].num_cells() > out.clusters[1].num_cells() ? out.clusters[0] : out.clusters[1];
  const DemCluster& person = &rack == &out.clusters[0] ? out.clusters[1] : out.clusters[0];
  EXPECT_EQ(rack.num_cells(), 300 + 30);
  EXPECT_EQ(person.num_cells(), 25);
  EXPECT_NEAR(person.cuboid.center.y(), 1.45, 0.05);
}

// The cluster holding the cell at (x, y), or nullptr.
const DemCluster* cluster_at(const Dem& dem, const DemClusters& out, double x, double y) {
  int col, row;
  if (!dem.cell_of(x, y, col, row)) return nullptr;
  const std::int32_t l = out.label[dem.index(col, row)];
  return l < 0 ? nullptr : &out.clusters[l];
}

TEST(DemClusters, PiecesOutsideThePedestrianBandJoinTheirObject) {
  // Each piece is cut off from its object by the height step and touches it along one side, too
  // little for the sliver rule.
  Dem dem(DemOptions{});
  paint(dem, 2.0, 2.5, 1.0, 1.5, 1.8f);   // a person, 25 cells
  paint(dem, 2.5, 2.8, 1.1, 1.4, 0.5f);   // the leg stepping out in front, 9 cells
  paint(dem, 5.0, 6.5, -1.0, 0.0, 1.3f);  // a forklift's body and load, 150 cells
  paint(dem, 6.5, 6.8, -1.0, 0.0, 2.4f);  // its mast, 30 cells
  paint(dem, 2.0, 6.0, 3.0, 3.8, 3.5f);   // a rack, 320 cells
  paint(dem, 3.0, 3.4, 2.6, 3.0, 0.4f);   // a carton at the rack's foot, 16 cells
  paint(dem, 4.5, 5.0, 2.5, 3.0, 1.7f);   // a person beside the rack, 25 cells
  DemClusterOptions o;
  o.piece_size_fraction = 0.0;
  DemClusters out;
  cluster_dem(dem, o, out);
  EXPECT_EQ(out.clusters.size(), 7u);
  o = {};
  cluster_dem(dem, o, out);
  expect_consistent_labels(out);
  ASSERT_EQ(out.clusters.size(), 5u);
  const DemCluster* person = cluster_at(dem, out, 2.25, 1.25);
  ASSERT_NE(person, nullptr);
  EXPECT_EQ(person, cluster_at(dem, out, 2.65, 1.25));
  EXPECT_EQ(person->num_cells(), 25 + 9);
  const DemCluster* forklift = cluster_at(dem, out, 5.5, -0.5);
  ASSERT_NE(forklift, nullptr);
  EXPECT_EQ(forklift, cluster_at(dem, out, 6.6, -0.5));
  EXPECT_NEAR(forklift->max_height_m, 2.4, 1e-6);
  // The carton below the band stays itself: a rack is no host for low pieces; the person beside
  // the rack is inside the band and stays too.
  const DemCluster* rack = cluster_at(dem, out, 4.0, 3.4);
  const DemCluster* carton = cluster_at(dem, out, 3.2, 2.8);
  const DemCluster* neighbour = cluster_at(dem, out, 4.75, 2.75);
  ASSERT_TRUE(rack && carton && neighbour);
  EXPECT_NE(carton, rack);
  EXPECT_NE(neighbour, rack);
  EXPECT_EQ(carton->num_cells(), 16);
  EXPECT_EQ(neighbour->num_cells(), 25);
}

TEST(DemClusters, AForkliftsGuardAndMastJoinAcrossTheCellsTheyHide) {
  // Seen from the cameras, a forklift coming head on: its load and lift (top 2.4 m, the mast's
  // crossbar) are parted from the overhead guard (2.2 m) by chassis cells the crossbar hides.
  Dem dem(DemOptions{});
  paint(dem, 4.0, 5.2, -1.0, -0.2, 1.3f);  // the load, 96 cells
  paint(dem, 5.2, 5.4, -1.0, -0.2, 2.4f);  // the mast, 16 cells
  paint(dem, 5.6, 6.7, -1.1, 0.0, 2.2f);  // the guard, 121 cells, 2 hidden cells away
  paint(dem, 2.0, 6.0, 3.0, 3.8, 3.5f);    // a rack, 320 cells
  paint(dem, 3.0, 3.6, 2.2, 2.8, 2.3f);    // a tall stack 2 cells from the rack, 36 cells
  DemClusterOptions o;
  o.high_piece_gap_cells = 0;  // touching only
  DemClusters out;
  cluster_dem(dem, o, out);
  EXPECT_NE(cluster_at(dem, out, 4.5, -0.5), cluster_at(dem, out, 6.0, -0.5));
  EXPECT_NE(cluster_at(dem, out, 3.3, 2.5), cluster_at(dem, out, 4.0, 3.4));
  o = {};
  ASSERT_EQ(o.high_piece_gap_cells, 2);  // the default
  cluster_dem(dem, o, out);
  expect_consistent_labels(out);
  // The price of the gap: a tall stack 2 cells from a rack joins the rack.
  EXPECT_EQ(cluster_at(dem, out, 3.3, 2.5), cluster_at(dem, out, 4.0, 3.4));
  const DemCluster* forklift = cluster_at(dem, out, 4.5, -0.5);
  ASSERT_NE(forklift, nullptr);
  // The mast joins the load it touches (at least its size); the guard, bigger than the load and
  // mast together, only with a host down to a fraction of its size.
  EXPECT_EQ(forklift, cluster_at(dem, out, 5.3, -0.5));
  EXPECT_NE(forklift, cluster_at(dem, out, 6.0, -0.5));
  o.high_piece_host_fraction = 0.5;
  cluster_dem(dem, o, out);
  forklift = cluster_at(dem, out, 4.5, -0.5);
  ASSERT_NE(forklift, nullptr);
  EXPECT_EQ(forklift, cluster_at(dem, out, 6.0, -0.5));
  EXPECT_EQ(forklift->num_cells(), 96 + 16 + 121);
}

TEST(DemClusters, ABoxsEdgesJoinAcrossItsUnseenTop) {
  // A 0.8 m box whose textureless top gave no matches: its near part and a sliver of its far edge
  // (0.7 m) are two unknown cells apart.
  auto scene = [](float far_top) {
    Dem dem(DemOptions{});
    paint(dem, 4.0, 4.6, 1.0, 1.7, 0.8f);      // near part, 42 cells
    paint(dem, 4.8, 5.1, 1.2, 1.5, far_top);   // far edge, 9 cells
    return dem;
  };
  DemClusterOptions o;
  ASSERT_EQ(o.low_piece_gap_cells, 2);  // the default
  DemClusters out;
  Dem dem = scene(0.7f);
  cluster_dem(dem, o, out);
  expect_consistent_labels(out);
  ASSERT_EQ(out.clusters.size(), 1u);
  EXPECT_EQ(out.clusters[0].num_cells(), 42 + 9);
  o.low_piece_gap_cells = 0;
  cluster_dem(dem, o, out);
  EXPECT_EQ(out.clusters.size(), 2u);
  o = {};
  // Floor seen between them: two objects.
  int col = 0, row = 0;
  for (double x = 4.65; x < 4.8; x += 0.1)
    for (double y = 0.85; y < 1.8; y += 0.1)
      if (dem.cell_of(x, y, col, row)) dem.set_state(dem.index(col, row), CellState::kGround);
  cluster_dem(dem, o, out);
  EXPECT_EQ(out.clusters.size(), 2u);
  // Tops further apart than the height step: a carton before a pallet, two objects.
  dem = scene(0.4f);
  cluster_dem(dem, o, out);
  EXPECT_EQ(out.clusters.size(), 2u);
  // A person's top (inside the pedestrian band) is never such a piece or host.
  dem = scene(1.7f);
  cluster_dem(dem, o, out);
  EXPECT_EQ(out.clusters.size(), 2u);
}

TEST(DemClusters, ClustersThatNeverRiseAboveTheSightLineOverNearerTopsAreDropped) {
  Dem dem(DemOptions{});
  paint(dem, 3.0, 3.5, 0.0, 0.5, 1.8f);  // a person, nothing nearer
  paint(dem, 4.0, 4.3, 0.0, 0.3, 1.5f);  // smear behind them, on the line over the head
  paint(dem, 6.0, 6.5, 0.0, 0.5, 1.7f);  // a person further back, head clearly above it
  auto set_slack = [&](double x0, double x1, double y0, double y1, float slack) {
    int col = 0, row = 0;
    for (double x = x0 + 0.05; x < x1; x += 0.1)
      for (double y = y0 + 0.05; y < y1; y += 0.1)
        if (dem.cell_of(x, y, col, row)) dem.set_occlusion_slack(dem.index(col, row), slack);
  };
  set_slack(3.0, 3.5, 0.0, 0.5, std::numeric_limits<float>::infinity());
  set_slack(4.0, 4.3, 0.0, 0.3, 0.1f);
  set_slack(6.0, 6.5, 0.0, 0.5, -0.2f);
  set_slack(6.2, 6.3, 0.2, 0.3, 0.6f);  // one cell of the far person's head is enough
  DemClusterOptions o;
  ASSERT_TRUE(o.drop_hidden);
  ASSERT_EQ(o.hidden_rise_m, 0.3);
  DemClusters out;
  cluster_dem(dem, o, out);
  expect_consistent_labels(out);
  EXPECT_EQ(out.clusters.size(), 2u);
  EXPECT_NE(cluster_at(dem, out, 3.25, 0.25), nullptr);
  EXPECT_EQ(cluster_at(dem, out, 4.15, 0.15), nullptr);
  EXPECT_NE(cluster_at(dem, out, 6.25, 0.25), nullptr);
  // A lower bar keeps the smear; so does switching the rule off; a cluster without slack (the
  // occlusion check off) is kept.
  o.hidden_rise_m = 0.05;
  cluster_dem(dem, o, out);
  EXPECT_EQ(out.clusters.size(), 3u);
  o = {};
  o.drop_hidden = false;
  cluster_dem(dem, o, out);
  EXPECT_EQ(out.clusters.size(), 3u);
  set_slack(4.0, 4.3, 0.0, 0.3, std::numeric_limits<float>::quiet_NaN());
  cluster_dem(dem, DemClusterOptions{}, out);
  EXPECT_EQ(out.clusters.size(), 3u);
}

TEST(DemClusters, SmallClustersThatRiseClearOfTheMarginAreKept) {
  Dem dem(DemOptions{});
  paint(dem, 3.0, 3.2, 0.0, 0.2, 1.7f);    // a far person's head: 4 cells
  paint(dem, 5.0, 5.2, 1.0, 1.2, 0.18f);   // range noise just over the margin: 4 cells
  paint(dem, 7.0, 7.1, -1.0, -0.8, 1.7f);  // 2 cells: too few even so
  int col, row;
  ASSERT_TRUE(dem.cell_of(5.05, 1.05, col, row));
  const double margin = dem.obstacle_margin(dem.index(col, row));
  ASSERT_GT(0.18, margin);
  ASSERT_LT(0.18, 2 * margin);
  ASSERT_GT(1.7, 2 * margin);
  DemClusterOptions o;
  o.small_min_cells = 3;
  o.small_min_margins = 2.0;
  DemClusters out;
  cluster_dem(dem, o, out);
  expect_consistent_labels(out);
  ASSERT_EQ(out.clusters.size(), 1u);
  EXPECT_NE(cluster_at(dem, out, 3.1, 0.1), nullptr);
  // Off, all three are below min_cells (8) and dropped.
  o.small_min_cells = 0;
  cluster_dem(dem, o, out);
  EXPECT_TRUE(out.clusters.empty());
}

TEST(DemClusters, TheContextMarginIsClusteredApartAndNotReported) {
  // A person just inside the area's border (y < 4 m at x ~ 0) against a rack face just beyond it,
  // in the context margin, with no height step or dip between them.
  Dem dem(DemOptions{});
  paint(dem, 0.0, 0.5, 3.5, 4.0, 1.7f);   // the person, inside the area
  paint(dem, -1.0, 1.5, 4.0, 4.6, 1.9f);  // the rack face, in the margin
  int col, row;
  ASSERT_TRUE(dem.cell_of(0.25, 4.3, col, row));
  ASSERT_TRUE(dem.classified(dem.index(col, row)));
  ASSERT_FALSE(dem.in_aoi(dem.index(col, row)));
  DemClusters out;
  cluster_dem(dem, DemClusterOptions{}, out);
  ASSERT_EQ(out.clusters.size(), 1u);  // the person; the rack has no cell in the area
  expect_consistent_labels(out);
  EXPECT_EQ(out.clusters[0].num_cells(), 25);
  EXPECT_NEAR(out.clusters[0].cuboid.center.y(), 3.75, 0.05);
}

TEST(DemClusters, PlateauSplitPartsAPersonFromTheLowerBoxTheyStandAgainst) {
  // A box stack (tops at 0.9 m) and a person touching its side; the person's side facing it
  // steps down to it in steps of 0.2 m (arms, shoulders), under the height step, and the box's
  // flat top has no prominence over that saddle: without the plateau split one cluster.
  Dem dem(DemOptions{});
  paint(dem, 3.9, 4.3, 1.0, 1.6, 0.9f);  // the box, 4 x 6 cells
  const float person[] = {1.1f, 1.3f, 1.5f, 1.8f, 1.8f, 1.6f, 1.4f};  // per column, towards +x
  for (int k = 0; k < 7; ++k) paint(dem, 4.3 + 0.1 * k, 4.4 + 0.1 * k, 1.0, 1.6, person[k]);
  DemClusterOptions o;
  o.plateau_drop_m = 0.0;
  DemClusters out;
  cluster_dem(dem, o, out);
  ASSERT_EQ(out.clusters.size(), 1u);

  o = {};
  cluster_dem(dem, o, out);
  ASSERT_EQ(out.clusters.size(), 2u);  // the box (at most the person's size) does not rejoin
  expect_consistent_labels(out);
  const bool first_is_person = out.clusters[0].max_height_m > 1.5f;
  const DemCluster& p = out.clusters[first_is_person ? 0 : 1];
  const DemCluster& box = out.clusters[first_is_person ? 1 : 0];
  EXPECT_NEAR(p.max_height_m, 1.8, 1e-6);
  EXPECT_EQ(p.num_cells(), 6 * 6);  // the columns from 1.3 m up
  EXPECT_NEAR(p.cuboid.center.x(), 4.7, 0.06);
  EXPECT_NEAR(p.cuboid.center.y(), 1.3, 0.06);
  EXPECT_NEAR(box.max_height_m, 1.1, 1e-6);  // the box and the person's lowest column
  EXPECT_EQ(box.num_cells(), 5 * 6);

  o.plateau_summit_in_band = true;  // 1.8 m lies in the pedestrian band: still split
  cluster_dem(dem, o, out);
  EXPECT_EQ(out.clusters.size(), 2u);
  o.person_max_height_m = 1.7;  // now it does not
  cluster_dem(dem, o, out);
  EXPECT_EQ(out.clusters.size(), 1u);
  o = {};
  o.plateau_min_cells = 31;  // the plateau (30 cells within 0.1 m of 1.0 m) is too small
  cluster_dem(dem, o, out);
  EXPECT_EQ(out.clusters.size(), 1u);
  o = {};
  o.plateau_max_piece_cells = 35;  // the person's 36 cells are too many
  cluster_dem(dem, o, out);
  EXPECT_EQ(out.clusters.size(), 1u);
  o.plateau_max_piece_cells = 36;
  cluster_dem(dem, o, out);
  EXPECT_EQ(out.clusters.size(), 2u);
  o = {};
  o.plateau_drop_m = 0.95;  // the person rises 0.9 m above the box's level (0.9 m) only
  cluster_dem(dem, o, out);
  EXPECT_EQ(out.clusters.size(), 1u);
}

TEST(DemClusters, OptionsAreChecked) {
  DemClusterOptions o;
  o.split_prominence_m = -0.1;
  EXPECT_THROW(o.check(), std::exception);
  o = {};
  o.split_min_cells = 0;
  EXPECT_THROW(o.check(), std::exception);
  o = {};
  o.split_summit_cells = 9;
  EXPECT_THROW(o.check(), std::exception);
  o = {};
  o.sliver_contact_fraction = 1.5;
  EXPECT_THROW(o.check(), std::exception);
  o = {};
  o.piece_size_fraction = -0.5;
  EXPECT_THROW(o.check(), std::exception);
  o = {};
  o.person_min_height_m = -1;
  EXPECT_THROW(o.check(), std::exception);
  o = {};
  o.person_max_height_m = 1.0;  // below the band's bottom
  EXPECT_THROW(o.check(), std::exception);
  o = {};
  o.high_piece_host_fraction = 1.5;
  EXPECT_THROW(o.check(), std::exception);
  o = {};
  o.high_piece_gap_cells = 6;
  EXPECT_THROW(o.check(), std::exception);
  o = {};
  o.small_min_cells = o.min_cells + 1;
  EXPECT_THROW(o.check(), std::exception);
  o = {};
  o.small_min_margins = 0.5;
  EXPECT_THROW(o.check(), std::exception);
  o = {};
  o.low_piece_gap_cells = -1;
  EXPECT_THROW(o.check(), std::exception);
  o = {};
  o.hidden_rise_m = -0.1;
  EXPECT_THROW(o.check(), std::exception);
  o = {};
  o.plateau_drop_m = -0.1;
  EXPECT_THROW(o.check(), std::exception);
  o = {};
  o.plateau_tolerance_m = 0;
  EXPECT_THROW(o.check(), std::exception);
  o = {};
  o.plateau_min_cells = 0;
  EXPECT_THROW(o.check(), std::exception);
  o = {};
  o.plateau_max_piece_cells = -1;
  EXPECT_THROW(o.check(), std::exception);
}

}  // namespace
}  // namespace omni
