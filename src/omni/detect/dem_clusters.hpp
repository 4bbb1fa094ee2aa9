#pragma once
// Obstacle hypotheses from the classified DEM (the paper, section III.A): obstacle cells grouped
// into connected clusters on the ground plane, each with an oriented bounding box (the minimum-area
// rectangle of its cells, by rotating calipers on the convex hull of their corners) and the height
// range from the ground to the cluster's top.
#include <array>
#include <cstdint>
#include <utility>
#include <vector>

#include "omni/core/cuboid.hpp"
#include "omni/core/options.hpp"
#include "omni/dem/dem.hpp"

namespace omni {

struct DemClusterOptions {
  // Obstacle cells at most this many free cells apart (Chebyshev) are connected; 0 is plain
  // 8-connectivity. A stereo gap inside one object should not split it.
  int gap_tolerance_cells = 0;  // cells, [0, 10]
  // Neighbouring cells whose tops differ by more than this belong to different objects: a person
  // beside a rack face or a stack of boxes stays separate (0 = no height criterion).
  double max_height_step_m = 0.3;  // m, >= 0
  // A cluster with several summits is split at the saddles between them (a watershed on the
  // cells' heights): flooding from the top, two summits stay apart when the lower one rises at
  // least this much above the highest saddle joining them. People walking side by side have a dip
  // between their heads; a smear of noisy cells between a person and a rack face has one below
  // the head. A part's summit is the height of its split_summit_cells-th highest cell, so one- or
  // two-cell spikes (mismatches) on a flat top are no summits. A part with fewer than
  // split_min_cells cells rejoins the neighbour it touches most (prominence 0 = no split).
  double split_prominence_m = 0.25;  // m, >= 0
  // Summits inside the pedestrian band (below) are heads: they stand alone at this smaller
  // prominence, since two people side by side touch at the shoulders, 0.1-0.2 m under the
  // heads' third-highest cell (0 = split_prominence_m).
  double split_head_prominence_m = 0.1;  // m, >= 0
  int split_summit_cells = 3;            // cells, [1, 8]
  int split_min_cells = 6;               // cells, >= 1
  // A part (of the summit split, or a whole component) holding a broad flat plateau well under its
  // summit is a taller object standing against a lower one: a person beside a loaded pallet, a
  // box stack or a forklift's forks. The summit split cannot part them: the plateau's top touches
  // the person's side at its own height, with no prominence over the saddle, and the person's
  // edge cells step down to it in steps under max_height_step_m. The plateau's level L is the
  // middle of the 2 * plateau_tolerance_m window of heights that holds the most of the part's
  // cells lying at least plateau_drop_m under its summit; when that window holds
  // plateau_min_cells cells or more, the cells no higher than its top go to the plateau and the
  // rest stand apart: each connected piece of them with split_min_cells to plateau_max_piece_cells
  // cells (0 = no upper bound; a vehicle's raised part on its chassis is broader than a person)
  // and a summit (its split_summit_cells-th highest cell) plateau_drop_m above L, inside the
  // pedestrian band too when plateau_summit_in_band is set. Other pieces stay with the plateau,
  // which never rejoins its taller part as a piece below the band. plateau_drop_m 0 turns it off.
  double plateau_drop_m = 0.5;       // m, >= 0
  double plateau_tolerance_m = 0.1;  // m, (0, 0.5]
  int plateau_min_cells = 24;        // cells, >= 1
  int plateau_max_piece_cells = 40;  // cells, >= 0
  bool plateau_summit_in_band = false;
  // A cluster at least this fraction of whose cells touch one bigger cluster of another connected
  // component is a fringe of it (smear along a rack face or an arm, cut off by the height step)
  // and joins it. People beside a rack touch it along one side only; parts of one component that
  // the summit split made are left apart (0 = off).
  double sliver_contact_fraction = 0.5;  // [0, 1]
  // The pedestrian height band: where a person's top can be (0 = no upper bound).
  double person_min_height_m = 1.2;  // m, >= 0
  double person_max_height_m = 2.1;  // m, >= 0
  // A cluster whose top lies outside the pedestrian band and that touches a cluster at least
  // 1 / piece_size_fraction times its size is a piece of it and joins the one it touches most:
  // below the band when that one's top is inside it (a leg stepping out or a box carried by a
  // person, a forklift's forks; a carton at a rack's foot stays itself), above the band always (a
  // mast, a rack's upper shelves). A cluster inside the band may be a person and stays (0 = off).
  double piece_size_fraction = 1.0;  // [0, 1]
  // A piece above the band also joins a smaller host, down to this fraction of its size: a
  // forklift's overhead guard, cut by the height step from its load and mast, is as big as they
  // are (0 = off). And it joins a cluster above the band that it does not touch but comes within
  // high_piece_gap_cells of (cells the mast's crossbar hides part the guard from the mast; 0 =
  // touching only). The gap is on: on warehouse-busy it lifts the pedestrian precision by 1.7
  // points with stereo and 2.3 with exact depth, for 4 of 1196 people. The host fraction is off:
  // with stereo a rack fragment above the band then takes in the person it touches, and costs
  // as much recall as it gains precision (docs/dem.md).
  double high_piece_host_fraction = 0.0;  // [0, 1]
  int high_piece_gap_cells = 2;           // cells, [0, 5]
  // A cluster below the band joins another one below it, at least twice its size and with a top
  // within max_height_step_m of its own, that it comes within low_piece_gap_cells of across
  // unknown cells only: a box whose textureless top gave no matches, its near part and its far
  // edge apart. Floor seen between them says they are two objects; two pallets of a size with the
  // shadow of one between them stay two (0 = off). On warehouse-basic it lifts the pedestrian
  // precision from 0.79 to 0.93 (one box's far edge), losing no match (docs/dem.md).
  int low_piece_gap_cells = 2;  // cells, [0, 5]
  // A cluster none of whose cells rose hidden_rise_m above the line of sight over nearer obstacle
  // tops (Dem::occlusion_slack) was not seen: it is range noise smeared behind a nearer object,
  // along the rays over its top (a person's head, a box's far edge), and is dropped. Its cells stay
  // obstacles for the virtual scan. Cells with no slack (filled holes) do not count; a cluster
  // with none is kept. On warehouse-busy: pedestrian precision 0.808 -> 0.824, one small
  // obstacle lost in one frame (docs/dem.md).
  bool drop_hidden = true;
  double hidden_rise_m = 0.3;  // m, >= 0
  int min_cells = 8;                 // cells, >= 1: smaller clusters are noise
  // ... unless they stand out of it: a cluster of at least small_min_cells cells whose top rises
  // small_min_margins times its cells' obstacle margin (the largest; Dem::obstacle_margin) above
  // the ground is kept. A cone's tip, a far or slim person: only their upper part clears the
  // margin, a few cells. Range noise that crosses the margin crosses it barely (0 = off).
  int small_min_cells = 3;           // cells, [0, min_cells]
  double small_min_margins = 2.0;    // >= 1
  double min_height_m = 0.0;         // m, >= 0: clusters whose top is lower are dropped
  // The cells' rectangle overshoots the object: a cell is an obstacle as soon as a part of it
  // holds enough of the object's points (and its visible side faces), about half a cell per side
  // on average. Each side moves in by this much (the footprint never shrinks below one cell).
  double footprint_inset_m = 0.05;  // m, [0, 1]
  template <class V>
  void visit(V& v) {
    v("gap_tolerance_cells", gap_tolerance_cells, "cells, [0, 10], 0 = 8-connectivity");
    v("max_height_step_m", max_height_step_m, "m, >= 0, 0 = no height criterion");
    v("split_prominence_m", split_prominence_m, "m, >= 0, summit split, 0 = off");
    v("split_head_prominence_m", split_head_prominence_m,
      "m, >= 0, for summits in the person band");
    v("split_summit_cells", split_summit_cells,
      "cells, [1, 8], a summit's height is its n-th cell's");
    v("split_min_cells", split_min_cells, "cells, >= 1, smaller split parts rejoin");
    v("plateau_drop_m", plateau_drop_m,
      "m, >= 0, a plateau this far under a part's summit is split off, 0 = off");
    v("plateau_tolerance_m", plateau_tolerance_m, "m, (0, 0.5], the plateau's half thickness");
    v("plateau_min_cells", plateau_min_cells, "cells, >= 1, the plateau's least size");
    v("plateau_max_piece_cells", plateau_max_piece_cells,
      "cells, >= 0, the taller piece's most cells, 0 = any");
    v("plateau_summit_in_band", plateau_summit_in_band,
      "split only when the taller part's summit lies in the pedestrian band");
    v("sliver_contact_fraction", sliver_contact_fraction, "[0, 1], fringe clusters join, 0 = off");
    v("person_min_height_m", person_min_height_m, "m, >= 0, the pedestrian band's bottom");
    v("person_max_height_m", person_max_height_m, "m, >= 0, its top, 0 = none");
    v("piece_size_fraction", piece_size_fraction, "[0, 1], a piece's size / its host's, 0 = off");
    v("high_piece_host_fraction", high_piece_host_fraction,
      "[0, 1], a piece above the band joins a host down to this fraction of its size, 0 = off");
    v("high_piece_gap_cells", high_piece_gap_cells,
      "cells, [0, 5], a piece above the band joins one above it this near");
    v("low_piece_gap_cells", low_piece_gap_cells,
      "cells, [0, 5], a piece below the band joins one below it across this many unknown cells");
    v("drop_hidden", drop_hidden, "drop clusters that never rise above nearer objects' sight line");
    v("hidden_rise_m", hidden_rise_m, "m, >= 0, how far above it a seen cluster's best cell rises");
    v("min_cells", min_cells, "cells, >= 1");
    v("small_min_cells", small_min_cells,
      "cells, [0, min_cells], smaller clusters kept when they rise clear of the margin, 0 = off");
    v("small_min_margins", small_min_margins,
      ">= 1, how many obstacle margins above the ground such a cluster's top rises");
    v("min_height_m", min_height_m, "m, >= 0");
    v("footprint_inset_m", footprint_inset_m, "m, [0, 1], per side");
  }
  void check() const;
  bool in_person_band(double top_m) const {
    return top_m >= person_min_height_m &&
           (person_max_height_m <= 0 || top_m <= person_max_height_m);
  }
};

struct DemCluster {
  int begin = 0, end = 0;  // its cells: DemClusters::cells[begin, end)
  float max_height_m = 0;  // robust top above the ground, m
  Cuboid cuboid;           // vehicle frame, yaw in (-pi/2, pi/2], length >= width
  // The object may go on beyond the cluster: a cell lies on the classified region's outer edge
  // (Dem::at_outer_edge), or beside an obstacle cell across the area of interest's boundary that
  // the margin's separate clustering kept out (within max_height_step_m of it). Its cuboid is
  // then the visible part's, not the object's.
  bool clipped = false;
  int num_cells() const { return end - begin; }
};

// Scratch for cells_cuboid and the summit split, reused across clusters and frames.
struct CuboidScratch {
  std::vector<int> row_lo, row_hi;
  std::vector<std::int64_t> corners, hull;
  // Summit split: union-find over a component's cells, its parts and their contacts.
  std::vector<std::int32_t> order, parent, size, local, parts, contacts;
  std::vector<std::uint64_t> sort_keys;  // summit split: the cells' flooding order
  std::vector<std::int32_t> head, next;  // summit split: each part's cells as linked lists
  // A small part's neighbours (summit split), the clusters a high piece comes near (piece merge).
  std::vector<std::pair<std::int32_t, std::int32_t>> touch;
  std::vector<std::int32_t> component;       // per cluster: its connected component (sliver merge)
  std::vector<std::int32_t> piece_contacts;  // piece merge: contacts with any cluster
  std::vector<std::array<float, 8>> summit;  // per part: its highest cells' heights, descending
  std::vector<std::int32_t> part_cells;
  std::vector<int> part_ends, part_fill;  // summit split: each part's end and write position
  std::vector<std::int32_t> dropped;  // cells of the parts too small or low to keep
  // Plateau split: the cells' heights sorted, the taller pieces' cells, the parts' ends after it
  // and per part (then per cluster) whether it is a plateau split off a taller part.
  std::vector<float> heights;
  std::vector<std::int32_t> queue, piece_of;
  std::vector<int> plateau_ends;
  std::vector<std::uint8_t> part_plateau, plateau;
};

struct DemClusters {
  std::vector<std::int32_t> label;  // per DEM cell: the cluster's index, -1 for none
  std::vector<std::int32_t> cells;  // DEM cell indices grouped by cluster
  std::vector<DemCluster> clusters;

  CuboidScratch scratch;  // reused across frames
};

// Groups the DEM's obstacle cells; reuses out's buffers.
void cluster_dem(const Dem& dem, const DemClusterOptions& options, DemClusters& out);

// The minimum-area oriented rectangle around DEM cells (cell indices), as a cuboid from the
// ground to height_m above it.
Cuboid cells_cuboid(const Dem& dem, const std::int32_t* cells, int num_cells, double height_m,
                    CuboidScratch& scratch);

}  // namespace omni
