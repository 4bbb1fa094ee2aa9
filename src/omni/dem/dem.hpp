#pragma once
// Digital elevation map (DEM): a 2.5D grid of height statistics in the vehicle frame over the
// area of interest, a ground model fitted robustly each frame, and each cell classified as
// ground, obstacle or unknown (the paper's classified elevation map, section II).
//
// Grid layout: cell (col, row) covers x in [origin.x + col * cell, origin.x + (col + 1) * cell)
// and y in [origin.y + row * cell, ...); index = row * cols + col, so x is contiguous in memory.
// Row = y (left), col = x (forward): a top view with +x up is the grid flipped both ways.
//
// Thresholds depend on the cell's distance R from the cameras (not from the origin): stereo depth
// error grows about quadratically with range, and the point density falls with it, so both the
// obstacle height threshold and the minimum point count are functions of R.
#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "omni/core/options.hpp"
#include "omni/stereo/point_cloud.hpp"

namespace omni {

class Rig;

// Robust per-frame ground fit: RANSAC over the low-spread observed cells near the seed plane,
// refined by iteratively reweighted least squares (Tukey weights). The seed is the rig's
// mounting: in the vehicle frame the ground is z = 0.
struct GroundOptions {
  std::array<double, 3> seed_plane{0.0, 0.0, 0.0};  // (a, b, c): z = a x + b y + c, the prior
  double seed_band_m = 0.3;      // m, > 0: candidate cells lie within this of the seed plane at
                                 // the origin; the band widens by tan(max_tilt_deg) per metre
  double max_tilt_deg = 4.0;     // deg, [0, 30]: steeper fits are rejected (seed plane kept)
  double max_offset_m = 0.3;     // m, > 0: fits whose height under the rig differs more from the
                                 // seed's are rejected
  double max_cell_spread_m = 0.08;  // m, > 0: candidates' height std, on top of the noise sigma
  double inlier_m = 0.05;        // m, > 0: RANSAC inlier band, on top of the cell's noise sigma
  int ransac_iterations = 60;    // [1, 10000]
  int max_samples = 1500;        // [10, 1e6]: candidates that score a RANSAC hypothesis (stride)
  int irls_iterations = 3;       // [0, 20]
  int min_cells = 30;            // [3, 1e6]: fewer candidates keep the seed plane
  int seed = 1;                  // RANSAC random seed, >= 0
  template <class V>
  void visit(V& v) {
    v("seed_plane", seed_plane, "(a, b, c) of z = a x + b y + c, the mounting prior");
    v("seed_band_m", seed_band_m, "m, > 0, widens by tan(max_tilt_deg) per metre");
    v("max_tilt_deg", max_tilt_deg, "deg, [0, 30]");
    v("max_offset_m", max_offset_m, "m, > 0");
    v("max_cell_spread_m", max_cell_spread_m, "m, > 0, plus the noise sigma");
    v("inlier_m", inlier_m, "m, > 0, plus the noise sigma");
    v("ransac_iterations", ransac_iterations, "[1, 10000]");
    v("max_samples", max_samples, "[10, 1000000]");
    v("irls_iterations", irls_iterations, "[0, 20]");
    v("min_cells", min_cells, "[3, 1000000]");
    v("seed", seed, ">= 0");
  }
  void check() const;
};

struct DemOptions {
  double cell_size_m = 0.1;                       // m, [0.02, 1]
  std::array<double, 2> aoi_radii_m{11.0, 4.0};   // m, > 0: area-of-interest ellipse along x, y
  // Cells up to this far outside the area of interest are classified too, as context: an object
  // straddling the border (a rack face, a person walking in) is clustered whole, so its cuboid is
  // the object's and not the sliver inside. Only the area of interest is reported (cell states,
  // the scan) and hypotheses need a cell inside it.
  double context_margin_m = 1.0;                   // m, [0, 5]
  // The forklift's own body (x_min, x_max, y_min, y_max), m: not part of the area of interest
  // (the stereo masks it out, so it would read as unknown). All zero: no exclusion.
  std::array<double, 4> ego_box_m{-1.6, 0.8, -0.6, 0.6};
  // The floor the body hides from the cameras (same form): its cells stay in the area (a person
  // standing there is seen) but are expected to be unknown; the virtual scan does not count them
  // as unknown. All zero: none. dem_options_for_rig sets both boxes from the rig.
  // These two boxes and camera_height_m are set from the rig, not visited as options.
  std::array<double, 4> ego_shadow_m{0.0, 0.0, 0.0, 0.0};
  double camera_height_m = 4.5;   // m, > 0: cameras above the ground at (0, 0): the range model
  double min_z_m = -1.0;          // m: points lower than this above the seed plane are ignored
  double max_z_m = 3.5;           // m, > min_z_m: points higher are ignored (mast, ceiling)
  // Stereo range noise along the viewing ray grows quadratically with the range R from the
  // cameras: base + quad * R^2. Its vertical part, which is what a height threshold sees, is that
  // times cos(angle from the nadir) = camera_height / R.
  double noise_base_m = 0.02;         // m, >= 0
  double noise_quad_per_m = 0.001;    // 1/m, >= 0
  // The model is a floor: each frame the noise is also measured, per ring of noise_ring_m in R,
  // as the median over the ring's cells of the points' RMS height about the fitted ground, and
  // the larger of the two is used.
  bool measure_noise = true;
  double noise_ring_m = 0.5;          // m, [0.1, 5]
  // Where floor-like cells (their mean height within noise_max_mean_m of the fitted ground) are
  // fewer than noise_min_floor_fraction of a ring's cells, only they measure its noise. In a
  // narrow aisle the racks fill most of each ring, and their spread taken for noise would raise
  // the thresholds above the people in the aisle. Elsewhere the median over all the ring's
  // cells stands (noise_max_mean_m 0 = always all cells).
  double noise_max_mean_m = 0.3;          // m, >= 0
  double noise_min_floor_fraction = 0.5;  // [0, 1]
  // Range noise does not fall with range: each ring's measured noise is at least the nearer
  // rings' (a ring with too few floor-like cells, most of it racks, then takes its nearer
  // neighbour's instead of the model's).
  bool noise_nondecreasing = true;
  // A point is an obstacle point when it lies higher above the ground than
  // max(obstacle_height_m, obstacle_sigmas * sigma(R)).
  double obstacle_height_m = 0.15;    // m, > 0
  double obstacle_sigmas = 4.0;       // >= 0
  // A second, cell-level test that averages the noise down (far away one point's noise can be
  // as large as a pallet): a cell whose mean height without its highest point (one mismatch)
  // lies more than obstacle_height_m + mean_sigmas * sigma(R) / sqrt(n - 1) above the ground,
  // with n >= max(3, min_points(R)), is an obstacle too (0 disables).
  double mean_sigmas = 3.0;           // >= 0
  // A third test for objects lower than one point's noise (a pallet on the floor is 0.14 m): a
  // cell whose own mean height without its highest point lies more than pool_height_m above the
  // ground is an obstacle when the points of the observed non-obstacle cells within
  // pool_radius_cells of it (a square), pooled, do too by pool_sigmas * sigma(R) / sqrt(N), N
  // their number. The pool averages the noise down over the object's top; floor cells beside it
  // dilute it, so an object's edge cells may fail while its middle passes. The pool must hold no
  // obstacle cell: beside a person or a rack face the smear's raised points would pass and join
  // them to their neighbours, so only low objects standing apart are found (radius 0 = off).
  int pool_radius_cells = 3;    // cells, [0, 5]
  double pool_height_m = 0.10;  // m, > 0
  double pool_sigmas = 8.0;     // >= 0
  // A cell is observed (ground unless obstacle) with at least
  // max(min_points_floor, min_points_ref * (ref_range_m / R)^density_exponent) points.
  double min_points_ref = 6.0;        // points, > 0
  double ref_range_m = 5.0;           // m, > 0
  double density_exponent = 2.0;      // [0, 4]
  int min_points_floor = 2;           // points, >= 1
  // A cell is an obstacle with at least max(1, obstacle_min_points * (ref_range_m / R)^
  // density_exponent) obstacle points (fewer far away, where cells get few points) that are at
  // least obstacle_min_fraction of its points (a few outliers do not make a ground cell an
  // obstacle). Single-point far cells are then vetted by min_obstacle_neighbors.
  double obstacle_min_points = 2.0;   // points at ref_range_m, >= 1
  double obstacle_min_fraction = 0.3; // (0, 1]
  // Obstacle cells with fewer obstacle 8-neighbours are noise and revert (0 keeps all).
  int min_obstacle_neighbors = 1;     // [0, 8]
  // Unknown cells with at least this many obstacle 8-neighbours become obstacles: far away the
  // pixel rays are about a cell apart and leave empty cells inside objects (0 disables).
  int fill_min_neighbors = 5;         // [0, 8]
  // Unknown cells with at least this many ground and no obstacle 8-neighbours become ground: far
  // away many cells get no point although the floor around them is observed (0 disables).
  int ground_fill_min_neighbors = 4;  // [0, 8]
  // Opening: obstacle cells that are not within one cell of a "core" cell (an obstacle cell
  // with at least this many obstacle 8-neighbours) revert. It cuts the one- and two-cell wide
  // bridges and fringes that range noise smears between nearby objects and keeps blobs (0 = off).
  int open_min_neighbors = 6;         // [0, 8]
  // ... applied only where one point's noise (Dem::sigma) exceeds this: near the rig, where the
  // cloud is clean, small objects (a few cells, no core) are kept.
  double open_min_sigma_m = 0.1;      // m, >= 0
  // Visibility: every point was seen along a clear line from the cameras, so an obstacle cell
  // whose top lies below the line of sight over a nearer obstacle cell (seen from the cameras'
  // ground point at camera_height_m, in angular bins of occlusion_step_deg) by more than
  // occlusion_margin_m cannot have been observed: it is range noise smeared behind a wall or a
  // rack, and becomes unknown.
  bool occlusion_check = true;
  double occlusion_margin_m = 0.3;    // m, >= 0
  double occlusion_step_deg = 0.25;   // deg, [0.05, 5]
  // The cloud is binned in up to this many fixed parts in parallel on ThreadPool::shared()
  // (results do not depend on the pool's size; 1 = on the calling thread only). 1 by default:
  // on the shared 2-core development machine 2 parts were slower in real time (busy cores).
  int bin_parts = 1;                  // [1, 16]
  GroundOptions ground;

  template <class V>
  void visit(V& v) {
    v("cell_size_m", cell_size_m, "m, [0.02, 1]");
    v("aoi_radii_m", aoi_radii_m, "m, > 0, area-of-interest ellipse semi-axes along x and y");
    v("context_margin_m", context_margin_m, "m, [0, 5], classified band outside the area");
    // ego_box_m, ego_shadow_m and camera_height_m are not options: they describe the rig, so
    // rig.yaml (the cameras' vehicle_from_camera, the ego body) sets them, through
    // dem_options_for_rig. A key in a config file would be silently overridden.
    v("min_z_m", min_z_m, "m, above the seed plane");
    v("max_z_m", max_z_m, "m, > min_z_m");
    v("noise_base_m", noise_base_m, "m, >= 0, range noise base + quad R^2 along the ray");
    v("noise_quad_per_m", noise_quad_per_m, "1/m, >= 0");
    v("measure_noise", measure_noise, "also measure the noise per range ring each frame");
    v("noise_ring_m", noise_ring_m, "m, [0.1, 5], range ring width for measure_noise");
    v("noise_max_mean_m", noise_max_mean_m,
      "m, >= 0, cells whose mean lies this near the ground are floor-like, 0 = all cells measure");
    v("noise_min_floor_fraction", noise_min_floor_fraction,
      "[0, 1], with fewer floor-like cells in a ring, only they measure its noise");
    v("noise_nondecreasing", noise_nondecreasing,
      "each ring's measured noise is at least the nearer rings'");
    v("obstacle_height_m", obstacle_height_m, "m, > 0");
    v("obstacle_sigmas", obstacle_sigmas, ">= 0, threshold max(height, sigmas * sigma(R))");
    v("mean_sigmas", mean_sigmas, ">= 0, cell-mean test (0 disables)");
    v("pool_radius_cells", pool_radius_cells, "cells, [0, 5], pooled low-obstacle test, 0 = off");
    v("pool_height_m", pool_height_m, "m, > 0, least height of the pooled test");
    v("pool_sigmas", pool_sigmas, ">= 0, noise margin of the pooled mean");
    v("min_points_ref", min_points_ref, "points at ref_range_m, > 0");
    v("ref_range_m", ref_range_m, "m, > 0");
    v("density_exponent", density_exponent, "[0, 4]");
    v("min_points_floor", min_points_floor, "points, >= 1");
    v("obstacle_min_points", obstacle_min_points, "points at ref_range_m, >= 1");
    v("obstacle_min_fraction", obstacle_min_fraction, "(0, 1]");
    v("min_obstacle_neighbors", min_obstacle_neighbors, "[0, 8], 0 keeps isolated cells");
    v("fill_min_neighbors", fill_min_neighbors, "[0, 8], 0 disables filling");
    v("ground_fill_min_neighbors", ground_fill_min_neighbors, "[0, 8], 0 disables");
    v("open_min_neighbors", open_min_neighbors, "[0, 8], 0 disables the opening");
    v("open_min_sigma_m", open_min_sigma_m, "m, >= 0, open only where sigma(R) is larger");
    v("occlusion_check", occlusion_check, "obstacle cells hidden behind nearer ones become unknown");
    v("occlusion_margin_m", occlusion_margin_m, "m, >= 0, how far below the line of sight");
    v("occlusion_step_deg", occlusion_step_deg, "deg, [0.05, 5], angular bins of the check");
    v("bin_parts", bin_parts, "[1, 16], parallel binning parts (1 = calling thread only)");
    v("ground", ground);
  }
  void check() const;

  // One point's height noise (m) and the obstacle height threshold (m) at range R (m).
  double sigma_at(double range_m) const;
  double obstacle_threshold_at(double range_m) const;
  // Points an observed cell needs at range R (m), and obstacle points an obstacle cell needs.
  double min_points_at(double range_m) const;
  double obstacle_points_at(double range_m) const;
};

// Options adapted to a rig: camera height from its mounting; the ego box from its body and the
// ego shadow from the floor the body hides from the cameras (its top seen from each camera).
DemOptions dem_options_for_rig(const Rig& rig, DemOptions base = {});

enum class CellState : std::uint8_t { kUnknown = 0, kGround = 1, kObstacle = 2 };

struct CellStats {
  std::int32_t count = 0;  // points in the cell
  std::int32_t above = 0;  // obstacle points (above the cell's threshold)
  float min_z = 0.0f;      // m, vehicle frame (0 when count is 0)
  float max_z = 0.0f;      // m
  float max2_z = 0.0f;     // m, second highest point (a robust maximum); max_z when count < 2
  float sum_z = 0.0f;      // m
  float sum_zz = 0.0f;     // m^2
  float mean_z() const { return count ? sum_z / count : 0.0f; }
  float spread_m() const;  // height standard deviation
};

// z = a x + b y + c in the vehicle frame.
struct GroundModel {
  double a = 0.0, b = 0.0, c = 0.0;
  bool fitted = false;  // false: too few candidates or a rejected fit; the seed plane is used
  int inliers = 0;      // candidate cells that support the plane
  double rms_m = 0.0;   // inliers' residual RMS
  double height_at(double x, double y) const { return a * x + b * y + c; }
  Eigen::Vector3d normal() const { return Eigen::Vector3d(-a, -b, 1.0).normalized(); }
  double tilt_deg() const;
};

class Dem {
 public:
  Dem() = default;
  explicit Dem(const DemOptions& options) { reset(options); }

  // Sets the geometry (reused when unchanged) and makes every cell unknown and empty. build_dem
  // calls it; other producers and tests may call it and then set_state().
  void reset(const DemOptions& options);

  const DemOptions& options() const { return options_; }
  double cell_size() const { return options_.cell_size_m; }
  Eigen::Vector2d origin() const { return {origin_x_, origin_y_}; }  // corner of cell (0, 0), m
  int cols() const { return cols_; }  // along x
  int rows() const { return rows_; }  // along y
  int num_cells() const { return cols_ * rows_; }
  int index(int col, int row) const { return row * cols_ + col; }
  int col_of(int index) const { return index % cols_; }
  int row_of(int index) const { return index / cols_; }
  // The cell containing (x, y); false outside the grid.
  bool cell_of(double x, double y, int& col, int& row) const;
  // The float grid arithmetic build_dem bins cloud points with (its locator's SIMD paths do the
  // same operations): a point's cell, or -1 off the grid. Made once, used for many points.
  struct CellLocator {
    float ox, oy, inv_cell, fcols, frows;  // grid corner (m), 1 / cell size, grid size (cells)
    std::int32_t cols;
    int cell(const Eigen::Vector3f& p) const {
      const float fx = (p.x() - ox) * inv_cell, fy = (p.y() - oy) * inv_cell;
      if (!(fx >= 0.0f && fx < fcols && fy >= 0.0f && fy < frows)) return -1;  // NaN fails too
      return static_cast<std::int32_t>(fy) * cols + static_cast<std::int32_t>(fx);
    }
  };
  CellLocator cell_locator() const {
    return {static_cast<float>(origin_x_), static_cast<float>(origin_y_),
            static_cast<float>(1.0 / options_.cell_size_m), static_cast<float>(cols_),
            static_cast<float>(rows_), cols_};
  }
  Eigen::Vector2d cell_center(int col, int row) const {
    return {origin_x_ + (col + 0.5) * cell_size(), origin_y_ + (row + 0.5) * cell_size()};
  }
  Eigen::Vector2d cell_center(int index) const { return cell_center(col_of(index), row_of(index)); }

  // Per cell, by index. Classified cells are the area of interest plus the context margin.
  bool in_aoi(int index) const { return aoi_[index] != 0; }
  bool classified(int index) const { return classified_[index] != 0; }
  bool in_ego_shadow(int index) const { return shadow_[index] != 0; }
  // A classified cell on the classified region's outer edge: one of its 8 neighbours lies
  // outside the grown ellipse (area of interest plus context margin) or off the grid. An object
  // with such a cell may reach beyond what the DEM sees: its cluster is cut there. The ego box's
  // edge does not count (nothing stands inside the vehicle).
  bool at_outer_edge(int index) const { return edge_[index] != 0; }
  CellState state(int index) const { return state_[index]; }
  const CellStats& stats(int index) const { return stats_[index]; }
  // Robust top of the cell above the ground, m (0 when empty).
  float height(int index) const { return height_[index]; }
  // How far an obstacle cell's top rose above the line of sight from the cameras over the nearer
  // obstacle tops (m, in the best of its bearing bins; +inf with nothing nearer), as the occlusion
  // check saw it; NaN for cells it did not see as obstacles (filled holes, other states, check
  // off). Range noise smeared behind an object lies on that line; a seen object rises above it.
  float occlusion_slack(int index) const { return slack_[index]; }
  // Distance from the cameras, m, and the cell's obstacle-point threshold, m: an absolute
  // height in the vehicle frame (the ground under the cell plus the margin above it).
  float range(int index) const { return range_[index]; }
  float threshold(int index) const { return threshold_[index]; }
  float min_points(int index) const { return min_points_[index]; }
  // One point's height noise used this frame (model, or measured when larger), m.
  float sigma(int index) const { return frame_sigma_[index]; }
  // How far above the ground a point must lie to be an obstacle point, m: threshold() less the
  // ground under the cell.
  double obstacle_margin(int index) const {
    return std::max(options_.obstacle_height_m, options_.obstacle_sigmas * frame_sigma_[index]);
  }
  // The measured noise per range ring (ring k covers R in [camera_height + k * ring, ...)), m;
  // 0 where a ring had too few observed cells. Empty unless measure_noise.
  const std::vector<float>& measured_sigma() const { return ring_sigma_; }
  float obstacle_points(int index) const { return obstacle_points_[index]; }

  // Whole-grid views (row-major, num_cells() long) for viz and eval.
  const std::vector<std::uint8_t>& aoi_mask() const { return aoi_; }  // 1 inside the area
  const std::vector<CellState>& states() const { return state_; }
  std::span<const CellStats> all_stats() const { return {stats_.data(), stats_.size() - 1}; }
  const std::vector<float>& heights() const { return height_; }

  const GroundModel& ground() const { return ground_; }
  int count(CellState s) const;  // cells in the area of interest with that state

  void set_state(int index, CellState s) { state_[index] = s; }
  void set_height(int index, float h) { height_[index] = h; }
  void set_occlusion_slack(int index, float s) { slack_[index] = s; }
  void set_ground(const GroundModel& g) { ground_ = g; }

  // One point of the cloud as build_dem bins it: its cell (num_cells() when it falls off the
  // grid or outside the height band) and its height.
  struct Binned {
    std::int32_t cell;
    float z;
  };

 private:
  friend void build_dem(const PointCloud& cloud, const DemOptions& options, Dem& out);

  struct Candidate {
    float x, y, z, tol, inv_2tol;
  };
  // The strided subset of the candidates that scores RANSAC hypotheses, as columns in double (the
  // precision of the scoring) so that the count vectorises.
  struct ScoringSet {
    std::vector<double> x, y, z, tol;
    void assign(const std::vector<Candidate>& candidates, std::size_t stride);
    // Inliers of z = a x + b y + c when more than `beat`, else some count not above it.
    int inliers(double a, double b, double c, int beat) const;
  };

  bool same_geometry(const DemOptions& o) const;
  // After the binning: ground, noise, thresholds, obstacle points (pass 2), classification.
  void finish(const Binned* binned, std::size_t num_binned);
  void finish_avx2(const Binned* binned, std::size_t num_binned);  // the same, built for AVX2
  void fit_ground();
  void ground_heights();  // ground_z_ from ground_
  void measure_noise();
  void classify();
  void pooled_low_obstacles();
  void remove_occluded();
  // counts[i]: how many of cell i's 8 neighbours on the grid have mask 1 (mask: 0 or 1 a cell),
  // or have the state.
  void count_neighbors(const std::vector<std::uint8_t>& mask, std::vector<std::uint8_t>& counts);
  void count_neighbors(CellState state, std::vector<std::uint8_t>& counts);

  DemOptions options_;
  bool configured_ = false;
  double origin_x_ = 0.0, origin_y_ = 0.0;
  int cols_ = 0, rows_ = 0;
  std::vector<std::uint8_t> aoi_, shadow_, edge_;
  std::vector<std::uint8_t> classified_;  // num_cells() + 1: the last, "off the grid", is 0
  std::vector<float> range_, dist_, sigma_, min_points_, obstacle_points_, height_;
  std::vector<float> threshold_;
  // Pass 2's thresholds: threshold_ in classified cells, +inf in the others and in the last entry
  // (num_cells() + 1 of them: points off the grid).
  std::vector<float> point_threshold_;
  std::vector<std::int32_t> unclassified_;  // the cells outside area and margin
  std::vector<float> frame_sigma_, ring_sigma_;
  std::vector<std::int32_t> ring_;  // per cell: its range ring
  std::vector<std::vector<float>> ring_rms_, ring_floor_rms_;  // per ring: all, floor-like cells
  std::vector<CellState> state_;
  std::vector<CellStats> stats_;  // num_cells() + 1: the last takes the points off the grid
  // Obstacle points per cell (and off the grid, never counted), apart so pass 2 stays in cache.
  std::vector<std::int32_t> above_;
  GroundModel ground_;
  std::vector<double> ground_z_;  // per cell: the fitted ground under its centre, m
  // Scratch reused across frames.
  std::vector<Binned> binned_;
  std::vector<std::vector<CellStats>> part_stats_;
  std::vector<Candidate> candidates_;
  ScoringSet scoring_;
  std::vector<std::int32_t> revert_;
  // Per cell: its neighbours one cell nearer and farther along the ray from the cameras' ground
  // point (the ray tails), the cell itself where that falls off the grid.
  std::vector<std::uint8_t> core_, mask_, row_sums_, obstacle_count_, ground_count_, core_count_;
  // Occlusion check: classified cells by distance from the cameras' ground point, each with its
  // first angular bin and bin count (bins may run past the end: index modulo bins), the horizon.
  struct PolarCell {
    std::int32_t cell, bin, bins;
  };
  std::vector<PolarCell> polar_;
  std::vector<float> horizon_;
  std::vector<float> slack_;  // occlusion_slack per cell
  // Pooled test: integral images of heights, point counts and obstacle cells.
  std::vector<double> pool_h_, pool_n_, pool_obstacles_;
};

// The instruction set of the binning's point loops and of the ground fit's scoring: the widest
// the CPU has (kBest), or one named (AVX2 falls back to SSE4.1 where the CPU lacks it). All give
// the same results; tests compare them. Process-wide; not to be changed while build_dem runs.
enum class DemSimd { kBest, kScalar, kSse41, kAvx2 };
void set_dem_simd(DemSimd simd);

// Bins the cloud into the grid, fits the ground, classifies the cells and removes isolated
// obstacle cells. Reuses out's buffers: no allocation once their sizes have settled. With
// bin_parts > 1 it uses ThreadPool::shared(), so do not call it from inside a task of that pool.
void build_dem(const PointCloud& cloud, const DemOptions& options, Dem& out);

}  // namespace omni
