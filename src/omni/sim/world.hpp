#pragma once
// The warehouse built from a scenario: static structure (walls, pillars, racks with loads),
// obstacles, articulated pedestrians, AGVs, the ego vehicle's body and the calibration board, as
// analytic primitives in the world frame at a given time, with each object's ground truth.
#include <Eigen/Core>
#include <immintrin.h>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "omni/camera/rig.hpp"
#include "omni/core/cuboid.hpp"
#include "omni/core/rigid3.hpp"
#include "omni/sim/bvh.hpp"
#include "omni/sim/scenario.hpp"
#include "omni/sim/texture.hpp"

namespace omni::sim {

// Instance ids: 0 = floor, ceiling and outside the field of view; objects 1..65534; the ego body:
inline constexpr std::uint16_t kEgoInstance = 65535;

struct SceneObject {
  std::uint16_t id = 0;  // instance id
  ObjectClass cls = ObjectClass::kStructure;
  std::string kind;                                    // "pedestrian", "rack", "pallet", ...
  Cuboid cuboid;                                       // world frame (centre z half-way up)
  Eigen::Vector2d velocity = Eigen::Vector2d::Zero();  // m/s, world frame
  bool ground_truth = true;  // listed in gt/objects.jsonl (not the ego body)
};

struct Scene {
  std::vector<SceneObject> objects;  // Primitive::object indexes this
  // Every primitive: the static ones in static_bvh's order, then the moving ones in
  // dynamic_bvh's order. Hit::prim from closest() indexes this.
  std::vector<Primitive> prims;
  std::vector<std::uint16_t> prim_instance;  // the instance id of each primitive's object
  std::shared_ptr<const Bvh> static_bvh;  // built once by the World: structure and obstacles
  Bvh dynamic_bvh;  // what moves (people, AGVs, ego, board), rebuilt each frame
  Rigid3 world_from_vehicle;

  // Closest hit with t in (tmin, tmax) in both trees.
  Hit closest(V3 origin, V3 dir, float tmin, float tmax) const {
    Hit hit = static_bvh ? static_bvh->closest(origin, dir, tmin, tmax) : Hit{};
    const float best = hit.prim >= 0 ? hit.t : tmax;
    const Hit moving = dynamic_bvh.closest(origin, dir, tmin, best);
    if (moving.prim >= 0) return {moving.t, moving.prim + std::int32_t(static_count())};
    return {best, hit.prim};
  }
  // Whether anything is hit with t in (tmin, tmax).
  bool any(V3 origin, V3 dir, float tmin, float tmax) const {
    return (static_bvh && static_bvh->any(origin, dir, tmin, tmax)) ||
           dynamic_bvh.any(origin, dir, tmin, tmax);
  }
  std::size_t static_count() const { return static_bvh ? static_bvh->prims().size() : 0; }

  // 1 m cells of the floor where something that moves can cast a shadow: elsewhere the shadow
  // ray against dynamic_bvh is skipped.
  std::vector<std::uint8_t> shadow_cells;
  float cells_x0 = 0, cells_y0 = 0;
  int cells_nx = 0, cells_ny = 0;
  bool may_be_shadowed(float x, float y) const {
    const int i = int(std::floor(x - cells_x0)), j = int(std::floor(y - cells_y0));
    if (i < 0 || j < 0 || i >= cells_nx || j >= cells_ny) return true;
    return shadow_cells[std::size_t(j) * std::size_t(cells_nx) + std::size_t(i)] != 0;
  }
  // 0.5 m cells under what moves (their bounds grown by 2 cm) and the highest top among them.
  // A shadow ray whose segment stays off those cells below that top cannot meet anything that
  // moves: the test below skips the ray then (exact: every hit lies inside a primitive's bounds).
  std::vector<std::uint8_t> moving_cells;
  float moving_top = 0;
  int moving_nx = 0, moving_ny = 0;
  static constexpr float kMovingCell = 0.5f, kMovingPad = 0.02f;
  // Whether the segment o + t d, t in [0, 1], may meet a moving primitive.
  bool segment_may_meet_moving(V3 o, V3 d) const {
    if (moving_cells.empty()) return true;
    float t1 = 1;
    if (d.z > 0) {
      if (o.z > moving_top) return false;
      t1 = std::min(1.0f, (moving_top - o.z) / d.z);
    }
    const float ex = o.x + d.x * t1, ey = o.y + d.y * t1;
    const float inv = 1.0f / kMovingCell;
    const float fx0 = (std::min(o.x, ex) - kMovingPad - cells_x0) * inv;
    const float fx1 = (std::max(o.x, ex) + kMovingPad - cells_x0) * inv;
    const float fy0 = (std::min(o.y, ey) - kMovingPad - cells_y0) * inv;
    const float fy1 = (std::max(o.y, ey) + kMovingPad - cells_y0) * inv;
    if (!(fx0 >= 0 && fy0 >= 0 && fx1 < float(moving_nx) && fy1 < float(moving_ny))) return true;
    const int i0 = int(fx0), i1 = int(fx1), j0 = int(fy0), j1 = int(fy1);
    for (int j = j0; j <= j1; ++j) {
      const std::uint8_t* row = moving_cells.data() + std::size_t(j) * std::size_t(moving_nx);
      for (int i = i0; i <= i1; ++i)
        if (row[i]) return true;
    }
    return false;
  }
  // Per moving cell and 1 m layer above the floor, filled under what moves: the lamps (4 x 4 from
  // lamp (i0, j0) of the lamp grid) that no static bounds stand in front of, seen from anywhere in
  // the cell (bit 16 layer + 4 (j - j0) + (i - i0)). A point that moves, lit by such a lamp, needs
  // no shadow ray against the static tree.
  struct LampsInSight {
    std::int32_t i0 = 0, j0 = 0;
    std::uint64_t bits = 0;
  };
  static constexpr int kSightLayers = 4;
  static constexpr float kSightLayer = 1.0f;  // m
  std::vector<LampsInSight> lamps_in_sight;   // moving_nx * moving_ny
  float lamp_x0 = 0, lamp_y0 = 0, lamp_dx = 1, lamp_dy = 1;
  // Whether the segment o + t d, t in [0, 1], from a point that moves to its lamp (o + d, within a
  // few millimetres) may meet static geometry.
  bool static_may_shadow(V3 o, V3 d) const {
    if (lamps_in_sight.empty()) return true;
    const float fx = (o.x - cells_x0) / kMovingCell, fy = (o.y - cells_y0) / kMovingCell;
    const float fz = o.z / kSightLayer;
    if (!(fx >= 0 && fy >= 0 && fz >= 0 && fx < float(moving_nx) && fy < float(moving_ny) &&
          fz < float(kSightLayers)))
      return true;
    const LampsInSight& cell =
        lamps_in_sight[std::size_t(int(fy)) * std::size_t(moving_nx) + std::size_t(int(fx))];
    // The lamp's indices (o + d lies within millimetres of it: any rounding to nearest will do).
    const int li = int(std::floor((o.x + d.x - lamp_x0) / lamp_dx + 0.5f)) - cell.i0;
    const int lj = int(std::floor((o.y + d.y - lamp_y0) / lamp_dy + 0.5f)) - cell.j0;
    if (li < 0 || lj < 0 || li > 3 || lj > 3) return true;
    return !(cell.bits >> (16 * int(fz) + 4 * lj + li) & 1u);
  }
};

// Light reaching a point from the lamps around it; `best` is the brightest lamp's part of `total`
// and best_dir the (unnormalised) vector to it, for the shadow ray.
struct LampLight {
  float total = 0, best = 0;
  V3 best_dir{0, 0, 1};
};

// A path along waypoints walked at constant speed, back and forth when looping.
class Path {
 public:
  Path() = default;
  // reverse_back: vehicles reverse on the way back (heading kept); people turn around.
  Path(const std::vector<Point2>& waypoints, double speed, double start_s, bool loop,
       double yaw_deg, bool reverse_back);
  struct State {
    Eigen::Vector2d position = Eigen::Vector2d::Zero();
    double heading = 0;   // rad
    double speed = 0;     // m/s, current
    double distance = 0;  // m travelled so far (drives the gait)
  };
  State at(double t) const;
  double length() const { return length_; }

 private:
  Eigen::Vector2d point_at(double s) const;
  std::vector<Eigen::Vector2d> pts_;
  std::vector<double> cum_;
  double length_ = 0, speed_ = 0, start_ = 0, yaw_ = 0;
  bool loop_ = true, reverse_back_ = false;
};

struct Lamp {
  V3 position;
};

class World {
 public:
  World(const Scenario& scenario, const Rig& rig);
  ~World();
  World(const World&) = delete;
  World& operator=(const World&) = delete;

  // Builds the scene at time t (s).
  void build(double t, Scene& out) const;
  Rigid3 world_from_vehicle(double t) const;
  Eigen::Vector2d ego_velocity(double t) const;  // world frame

  const std::vector<Material>& materials() const { return materials_; }
  const FloorTexture& floor() const { return floor_; }
  const Scenario& scenario() const { return scenario_; }
  // Lamps on a regular grid: origin, spacing and count.
  V3 lamp_origin() const { return lamp_origin_; }
  float lamp_spacing_x() const { return lamp_dx_; }
  float lamp_spacing_y() const { return lamp_dy_; }
  int lamp_nx() const { return lamp_nx_; }
  int lamp_ny() const { return lamp_ny_; }
  float ceiling_height() const { return ceiling_height_; }
  std::uint16_t ceiling_material() const { return ceiling_material_; }
  // Inline: every shaded point asks.
  LampLight lamps(V3 p, V3 n) const;
  // Static geometry's shadow on the floor from each point's brightest lamp, [0, 1] (baked once).
  // Inline: every ray that meets the floor asks.
  float floor_shadow(float x, float y) const;

  // The board's pose for a frame (vehicle frame), when the scenario has a board.
  const std::vector<Rigid3>& board_poses() const { return board_poses_; }

  struct Pedestrian;
  struct Agv;

 private:
  std::uint16_t material(Pattern p, V3 a, V3 b = {0.1f, 0.1f, 0.1f}, float scale = 1.0f,
                         float noise = 0.08f);
  void build_static();
  void add_rack(const RackSpec& r, std::uint32_t seed);
  void add_obstacle(const ObstacleSpec& o, std::uint32_t seed);
  void make_board_poses(const Rig& rig);
  void bake_floor_shadows();
  // Scene::lamps_in_sight of the moving cell from (x0, y0), its lowest `layers` layers.
  Scene::LampsInSight lamps_in_sight(float x0, float y0, int layers) const;

  Scenario scenario_;
  Rig rig_;
  std::vector<Material> materials_;
  FloorTexture floor_;
  std::vector<Primitive> static_prims_;        // while the world is built
  std::shared_ptr<const Bvh> static_bvh_;      // then these, in a tree built once
  std::vector<float> floor_shadow_;  // row-major grid over the floor
  float shadow_x0_ = 0, shadow_y0_ = 0, shadow_cell_ = 0.04f;
  int shadow_nx_ = 0, shadow_ny_ = 0;
  float shadow_u_end_ = 0, shadow_v_end_ = 0;  // the last texel's coordinates, nx - 1 and ny - 1
  std::vector<SceneObject> static_objects_;
  std::vector<Pedestrian> peds_;
  std::vector<Agv> agvs_;
  Path ego_path_;
  double ego_heading_offset_ = 0;  // rad: pi when the ego drives backwards (EgoSpec::reverse)
  std::vector<Rigid3> board_poses_;
  std::uint16_t ego_material_ = 0, board_material_ = 0, ceiling_material_ = 0;
  std::uint16_t next_id_ = 1;
  V3 lamp_origin_;
  float lamp_dx_ = 6, lamp_dy_ = 6;
  int lamp_nx_ = 1, lamp_ny_ = 1;
  // The lamp grid as lamps() loads it, x and y in lanes 0 and 1: origin, spacing, the last cell
  // index and whether the row or column is single (all bits set).
  struct LampLanes {
    alignas(16) float origin[4], spacing[4];
    alignas(16) std::int32_t last_cell[4], single[4];
  };
  LampLanes lamp_lanes_{};
  float ceiling_height_ = 0;  // the scenario's, in float once (every ray asks)
};

inline float World::floor_shadow(float x, float y) const {
  if (floor_shadow_.empty()) return 0;
  const float u = (x - shadow_x0_) / shadow_cell_, v = (y - shadow_y0_) / shadow_cell_;
  if (!(u >= 0 && v >= 0 && u < shadow_u_end_ && v < shadow_v_end_)) return 0;
  const int i = int(u), j = int(v);
  const float fu = u - float(i), fv = v - float(j);
  const float* row =
      floor_shadow_.data() + std::size_t(j) * std::size_t(shadow_nx_) + std::size_t(i);
  const float* next = row + shadow_nx_;
  return (row[0] * (1 - fu) + row[1] * fu) * (1 - fv) + (next[0] * (1 - fu) + next[1] * fu) * fv;
}

inline LampLight World::lamps(V3 p, V3 n) const {
  // The 2x2 lamps around the point, all four at once (SSE): this runs for every shaded ray.
  LampLight out;
  const V3 o = lamp_origin_;
  // The lamp cell of x and y in one pass (lanes 0 and 1; the same operations as one at a time):
  // i0 = clamp(floor((p.x - o.x) / dx), 0, nx - 2), x0 = o.x + i0 dx - p.x, x1 = x0 + dx.
  const LampLanes& g = lamp_lanes_;
  const __m128 pxy = _mm_setr_ps(p.x, p.y, 0, 0), oxy = _mm_load_ps(g.origin);
  const __m128 dxy = _mm_load_ps(g.spacing);
  const __m128i cell = _mm_min_epi32(
      _mm_max_epi32(_mm_cvttps_epi32(_mm_floor_ps(_mm_div_ps(_mm_sub_ps(pxy, oxy), dxy))),
                    _mm_setzero_si128()),
      _mm_load_si128(reinterpret_cast<const __m128i*>(g.last_cell)));
  const __m128 lo = _mm_sub_ps(_mm_add_ps(oxy, _mm_mul_ps(_mm_cvtepi32_ps(cell), dxy)), pxy);
  // A single row or column of lamps has no second one: it is put far away.
  const __m128 hi = _mm_blendv_ps(_mm_add_ps(lo, dxy), _mm_set1_ps(1e6f),
                                  _mm_load_ps(reinterpret_cast<const float*>(g.single)));
  // (x0, x1, x0, x1) and (y0, y0, y1, y1).
  const __m128 vx =
      _mm_shuffle_ps(_mm_unpacklo_ps(lo, hi), _mm_unpacklo_ps(lo, hi), _MM_SHUFFLE(1, 0, 1, 0));
  const __m128 vy = _mm_shuffle_ps(lo, hi, _MM_SHUFFLE(1, 1, 1, 1));
  const __m128 vz = _mm_set1_ps(o.z - p.z);
  const __m128 d2 =
      _mm_add_ps(_mm_add_ps(_mm_mul_ps(vx, vx), _mm_mul_ps(vy, vy)), _mm_mul_ps(vz, vz));
  const __m128 inv = _mm_div_ps(_mm_set1_ps(1.0f), _mm_sqrt_ps(_mm_max_ps(d2, _mm_set1_ps(1e-6f))));
  const __m128 cos_n = _mm_mul_ps(
      _mm_add_ps(_mm_add_ps(_mm_mul_ps(vx, _mm_set1_ps(n.x)), _mm_mul_ps(vy, _mm_set1_ps(n.y))),
                 _mm_mul_ps(vz, _mm_set1_ps(n.z))),
      inv);
  const __m128 down = _mm_mul_ps(vz, inv);  // the lamp's emission falls off away from straight down
  const __m128 inv2 = _mm_mul_ps(inv, inv);
  __m128 c = _mm_mul_ps(_mm_mul_ps(cos_n, _mm_mul_ps(down, down)),
                        _mm_mul_ps(inv2, _mm_set1_ps(o.z * o.z)));
  const __m128 ok =
      _mm_and_ps(_mm_cmpgt_ps(cos_n, _mm_setzero_ps()), _mm_cmpgt_ps(down, _mm_setzero_ps()));
  c = _mm_and_ps(c, ok);
  // The sum lamp after lamp, and the first of the brightest (no branches on which it is).
  out.total = _mm_cvtss_f32(_mm_add_ss(
      _mm_add_ss(_mm_add_ss(c, _mm_shuffle_ps(c, c, _MM_SHUFFLE(1, 1, 1, 1))), _mm_movehl_ps(c, c)),
      _mm_shuffle_ps(c, c, _MM_SHUFFLE(3, 3, 3, 3))));
  const __m128 m1 = _mm_max_ps(c, _mm_shuffle_ps(c, c, _MM_SHUFFLE(2, 3, 0, 1)));
  const __m128 m = _mm_max_ps(m1, _mm_shuffle_ps(m1, m1, _MM_SHUFFLE(1, 0, 3, 2)));
  const float best = _mm_cvtss_f32(m);
  if (best > 0) {
    const int k = __builtin_ctz(unsigned(_mm_movemask_ps(_mm_cmpeq_ps(c, m))));
    out.best = best;
    // Lamp k's vector: x from lane k of vx, y from lane k of vy.
    alignas(16) float bx[4], by[4];
    _mm_store_ps(bx, vx);
    _mm_store_ps(by, vy);
    out.best_dir = {bx[k], by[k], o.z - p.z};
  }
  return out;
}

}  // namespace omni::sim
