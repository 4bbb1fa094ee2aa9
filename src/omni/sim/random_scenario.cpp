// The random scene generators (docs/scenarios.md, "Random scenes"). Each version stays as it
// was released, so that a seed and a version name one scene: figures and trained models made on
// generator 1's seeds stay reproducible.
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "omni/core/error.hpp"
#include "omni/sim/random.hpp"
#include "omni/sim/scenario.hpp"
#include "omni/sim/world.hpp"

namespace omni::sim {

namespace {

struct Rect {  // axis-aligned footprint, for keeping random things apart
  double x0, y0, x1, y1;
  bool overlaps(const Rect& o, double margin) const {
    return x0 - margin < o.x1 && o.x0 < x1 + margin && y0 - margin < o.y1 && o.y0 < y1 + margin;
  }
};


// Generator 1: rack rows, traffic spread over the whole floor.
Scenario random_scenario_v1(std::int64_t seed) {
  Random rng(mix64(std::uint64_t(seed) ^ 0x5ce4a110ull));
  Scenario s;
  s.name = random_scenario_name(seed, 1);
  s.description =
      "A generated warehouse (omnistereo simulate --random --seed " + std::to_string(seed) + ")";
  s.seed = seed;
  const double fx = std::round(rng.uniform(36, 60)), fy = std::round(rng.uniform(28, 44));
  s.floor.size = {fx, fy};
  s.floor.brightness = rng.uniform(0.38, 0.62);
  s.floor.texture = rng.uniform(0.6, 1.6);
  s.floor.joint_spacing = rng.chance(0.7) ? std::round(rng.uniform(4, 8)) : 0;
  s.structure.wall_height = rng.uniform(7, 10);
  s.structure.ceiling_height = s.structure.wall_height + rng.uniform(0, 2);
  s.lighting.height = std::min(s.structure.ceiling_height, rng.uniform(6.5, 9));
  s.lighting.spacing = {std::round(rng.uniform(4, 8)), std::round(rng.uniform(4, 8))};
  s.lighting.ambient = rng.uniform(0.2, 0.45);
  s.lighting.intensity = rng.uniform(0.8, 1.3);
  s.sensor.exposure = rng.uniform(0.85, 1.2);
  s.sensor.noise_sigma = rng.uniform(0.8, 3.0);
  s.sensor.exposure_variation = rng.uniform(0, 0.15);
  s.sensor.right_gain = rng.uniform(0.95, 1.06);

  std::vector<Rect> taken;
  // Rack rows along x in the y > ymid band, with aisles between; a cross aisle keeps traffic.
  const double hx = fx / 2, hy = fy / 2;
  const double aisle = rng.uniform(3.0, 4.2), depth = rng.uniform(0.9, 1.2);
  const bool back_to_back = rng.chance(0.6);
  const double block = back_to_back ? 2 * depth : depth;
  const double rack_len = std::floor((hx - 3.0) / 2.7) * 2.7;
  double y = hy - 1.5 - block;
  const double y_stop = -hy * rng.uniform(0.0, 0.5);
  const double rack_h = rng.uniform(3.0, std::min(5.5, s.structure.ceiling_height - 1.5));
  const int levels = std::clamp(int(rack_h / 1.3) + 1, 2, 5);
  while (y > y_stop) {
    for (double x0 : {-hx + 1.5, 1.5}) {
      const double len = std::min(rack_len, hx - 1.5 - x0 - 0.1);
      if (len < 2.7) continue;
      for (int k = 0; k < (back_to_back ? 2 : 1); ++k) {
        RackSpec r;
        r.start = {x0, y + k * depth};
        r.length = len;
        r.depth = depth;
        r.height = rack_h;
        r.levels = levels;
        r.fill = rng.uniform(0.4, 0.95);
        s.racks.push_back(r);
      }
      taken.push_back({x0, y, x0 + len, y + block});
    }
    y -= block + aisle;
  }
  const double open_y1 = y + block + aisle;  // the open area lies below the last rack row
  // Pillars along the walls.
  const double pillar_step = std::round(rng.uniform(8, 14));
  for (double x = -hx + pillar_step / 2; x < hx; x += pillar_step) {
    for (double py : {-hy + 0.6, hy - 0.6}) {
      s.pillars.push_back({{x, py}, rng.uniform(0.35, 0.6)});
      taken.push_back({x - 0.4, py - 0.4, x + 0.4, py + 0.4});
    }
  }
  // Lanes: the aisle edges of the main cross aisle and the open area's border.
  s.floor.lanes.push_back(
      {{-hx + 1, open_y1 - 0.3}, {hx - 1, open_y1 - 0.3}, 0.12, "yellow", false});
  s.floor.lanes.push_back({{-0.6, -hy + 1}, {-0.6, hy - 1}, 0.1, "yellow", false});
  s.floor.lanes.push_back({{0.6, -hy + 1}, {0.6, hy - 1}, 0.1, "yellow", false});
  if (rng.chance(0.6))
    s.floor.lanes.push_back({{-hx + 1, -hy + 2.5}, {hx - 1, -hy + 2.5}, 0.1, "white", true});

  // Free-space sampling: a point at least `r` from every footprint taken.
  auto free_point = [&](double r, double x_lo, double x_hi, double y_lo, double y_hi, Point2& out) {
    for (int tries = 0; tries < 200; ++tries) {
      const Point2 p{rng.uniform(x_lo, x_hi), rng.uniform(y_lo, y_hi)};
      const Rect me{p[0] - r, p[1] - r, p[0] + r, p[1] + r};
      bool ok = on_floor(s.floor, p, r + 0.5);
      for (const Rect& t : taken) ok = ok && !me.overlaps(t, 0.1);
      if (ok) {
        out = p;
        return true;
      }
    }
    return false;
  };

  // The ego vehicle: standing or driving along the open area, away from the walls.
  const bool moving = rng.chance(0.6);
  const double ego_y = rng.uniform(-hy + 4, std::max(-hy + 4.5, open_y1 - 3.5));
  if (moving) {
    s.ego.waypoints = {{-hx + 6, ego_y}, {hx - 6, ego_y}};
    s.ego.speed = rng.uniform(0.5, 2.0);
  } else {
    s.ego.waypoints = {{rng.uniform(-hx / 2, hx / 2), ego_y}};
    s.ego.yaw_deg = rng.uniform(-180, 180);
  }
  const std::size_t ego_lane = taken.size();
  taken.push_back({-hx, ego_y - 1.6, hx, ego_y + 1.6});  // keep the ego's lane clear

  const char* kinds[] = {"pallet", "loaded_pallet", "boxes", "box", "barrel",
                         "cone",   "bin",           "crate", "bag"};
  const int n_obstacles = rng.integer(6, 24);
  for (int i = 0; i < n_obstacles; ++i) {
    Point2 p;
    if (!free_point(0.8, -hx, hx, -hy, hy, p)) continue;
    ObstacleSpec o;
    o.type = kinds[rng.integer(0, 8)];
    o.at = p;
    o.yaw_deg = rng.chance(0.5) ? 90.0 * rng.integer(0, 3) : rng.uniform(-180, 180);
    o.stack = (o.type == "boxes" || o.type == "pallet") ? rng.integer(1, 4) : 1;
    s.obstacles.push_back(o);
    taken.push_back({p[0] - 0.8, p[1] - 0.8, p[0] + 0.8, p[1] + 0.8});
  }
  taken.erase(taken.begin() + std::ptrdiff_t(ego_lane));  // people may cross the ego's lane
  std::vector<Rect> static_taken = taken;
  const int n_people = rng.integer(3, 18);
  for (int i = 0; i < n_people; ++i) {
    PedestrianSpec p;
    Point2 a, b;
    if (!free_point(0.5, -hx, hx, -hy, hy, a)) continue;
    if (rng.chance(0.25)) {
      p.waypoints = {a};
      p.speed = 0;
      p.yaw_deg = rng.uniform(-180, 180);
    } else {
      // Walk along x or y from a, as far as the free space allows.
      const bool along_x = rng.chance(0.5);
      const double len = rng.uniform(4, 14) * (rng.chance(0.5) ? 1 : -1);
      b = a;
      b[along_x ? 0 : 1] += len;
      b[0] = std::clamp(b[0], -hx + 1, hx - 1);
      b[1] = std::clamp(b[1], -hy + 1, hy - 1);
      bool clear = true;
      for (double f = 0; f <= 1.0; f += 0.05) {
        const Point2 q{a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1])};
        const Rect me{q[0] - 0.5, q[1] - 0.5, q[0] + 0.5, q[1] + 0.5};
        for (const Rect& t : static_taken) clear = clear && !me.overlaps(t, 0.05);
      }
      if (!clear) b = a;
      p.waypoints = {a, b};
      if (b == a)
        p.speed = 0;
      else
        p.speed = rng.uniform(0.7, 1.7);
      p.start_s = rng.uniform(0, 3);
      p.group = rng.chance(0.15) ? rng.integer(2, 3) : 1;
      if (p.group > 1 && p.speed > 0) {
        // Group members walk side by side: the path must leave room on both sides.
        bool room = true;
        for (const Point2& w : p.waypoints) room = room && on_floor(s.floor, w, 2.0);
        if (!room) p.group = 1;
      }
    }
    p.carry = rng.chance(0.15) ? "box" : "none";
    s.pedestrians.push_back(p);
  }
  const int n_agvs = rng.integer(0, 4);
  const char* agv_types[] = {"forklift", "pallet_agv", "tugger"};
  for (int i = 0; i < n_agvs; ++i) {
    AgvSpec a;
    a.type = agv_types[rng.integer(0, 2)];
    const double ay = rng.uniform(-hy + 3, std::max(-hy + 3.5, open_y1 - 2));
    const double x0 = rng.uniform(-hx + 4, 0), x1 = rng.uniform(2, hx - 4);
    a.waypoints = rng.chance(0.5) ? std::vector<Point2>{{x0, ay}, {x1, ay}}
                                  : std::vector<Point2>{{x1, ay}, {x0, ay}};
    a.speed = rng.chance(0.2) ? 0 : rng.uniform(0.6, 2.0);
    if (a.speed == 0) a.waypoints.resize(1);
    a.yaw_deg = rng.uniform(-180, 180);
    a.load = rng.chance(0.6);
    a.start_s = rng.uniform(0, 2);
    s.agvs.push_back(a);
  }
  s.check();
  return s;
}


// Generator 2 ------------------------------------------------------------------------------------
// The scene is laid out around the ego's first kLayoutS seconds (`bench scenes` renders 60 frames
// at 10 Hz), inside the area the pipeline reports on (11 m ahead and behind, 4 m to the sides).
constexpr double kLayoutS = 6.0;
constexpr double kPersonRadius = 0.25;  // m, a person's footprint for spacing

// A rack block's long face: free floor lies on side `side` (+1: y > y, -1: y < y).
struct RackFace {
  double x0, x1, y;
  int side;
};

class Generator2 {
 public:
  explicit Generator2(std::int64_t seed)
      : seed_(seed), rng_(mix64(std::uint64_t(seed) ^ 0x9e2a11e5c0ffeeull)) {}

  Scenario make() {
    s_.name = random_scenario_name(seed_, 2);
    s_.description = "A generated warehouse (omnistereo simulate --random --generator 2 --seed " +
                     std::to_string(seed_) + ")";
    s_.seed = seed_;
    hall_and_sensor();
    racks();
    ego();
    pickers();
    near_vehicle();
    beside_parked();
    groups();
    walkers();
    obstacles();
    moving_agvs();
    s_.check();
    return std::move(s_);
  }

 private:
  struct EgoAt {
    Eigen::Vector2d p, dir;  // position, unit direction of the vehicle's x axis (travel or facing)
  };

  void hall_and_sensor() {
    const double fx = std::round(rng_.uniform(30, 56)), fy = std::round(rng_.uniform(26, 44));
    s_.floor.size = {fx, fy};
    hx_ = fx / 2;
    hy_ = fy / 2;
    // Floors: a quarter dark, a quarter bright; textures: 30 % low (sealed or new concrete), 20 %
    // high (worn, stained).
    const double b = rng_.uniform();
    s_.floor.brightness = b < 0.25   ? rng_.uniform(0.18, 0.32)
                          : b < 0.75 ? rng_.uniform(0.38, 0.62)
                                     : rng_.uniform(0.68, 0.85);
    const double t = rng_.uniform();
    s_.floor.texture = t < 0.3   ? rng_.uniform(0.15, 0.45)
                       : t < 0.8 ? rng_.uniform(0.6, 1.6)
                                 : rng_.uniform(1.8, 2.8);
    s_.floor.joint_spacing = rng_.chance(0.7) ? std::round(rng_.uniform(4, 8)) : 0;
    s_.structure.wall_height = rng_.uniform(7, 10);
    s_.structure.ceiling_height = s_.structure.wall_height + rng_.uniform(0, 2);
    s_.lighting.height = std::min(s_.structure.ceiling_height, rng_.uniform(6.5, 9));
    s_.lighting.spacing = {std::round(rng_.uniform(4, 8)), std::round(rng_.uniform(4, 8))};
    s_.lighting.ambient = rng_.uniform(0.2, 0.45);
    s_.lighting.intensity = rng_.uniform(0.8, 1.3);
    s_.sensor.exposure = rng_.uniform(0.85, 1.2);
    // A quarter of the sensors are noisy (cheap cameras, high gain).
    s_.sensor.noise_sigma = rng_.chance(0.75) ? rng_.uniform(0.8, 3.0) : rng_.uniform(3.0, 6.0);
    s_.sensor.shot_noise = rng_.uniform(0.4, 1.2);
    s_.sensor.blur_sigma_px = rng_.chance(0.2) ? rng_.uniform(0.3, 0.9) : 0.0;
    s_.sensor.exposure_variation = rng_.uniform(0, 0.15);
    s_.sensor.right_gain = rng_.uniform(0.95, 1.06);
  }

  // Rack rows along x in the upper part of the hall, aisles between them, the open area below.
  void racks() {
    const double aisle = rng_.chance(0.5) ? rng_.uniform(2.4, 3.0) : rng_.uniform(3.0, 4.5);
    const double depth = rng_.uniform(0.9, 1.2);
    const bool back_to_back = rng_.chance(0.6);
    const double block = back_to_back ? 2 * depth : depth;
    const double rack_len = std::floor((hx_ - 3.0) / 2.7) * 2.7;
    const double rack_h = rng_.uniform(3.0, std::min(5.5, s_.structure.ceiling_height - 1.5));
    const int levels = std::clamp(int(rack_h / 1.3) + 1, 2, 5);
    // The open area keeps at least 9 m of the hall's depth.
    const double y_stop = std::max(-hy_ + 9.0, -hy_ * rng_.uniform(0.0, 0.4));
    double y = hy_ - 1.5 - block;
    bool first = true;
    while (y > y_stop) {
      for (double x0 : {-hx_ + 1.5, 1.5}) {
        const double len = std::min(rack_len, hx_ - 1.5 - x0 - 0.1);
        if (len < 2.7) continue;
        for (int k = 0; k < (back_to_back ? 2 : 1); ++k) {
          RackSpec r;
          r.start = {x0, y + k * depth};
          r.length = len;
          r.depth = depth;
          r.height = rack_h;
          r.levels = levels;
          r.fill = rng_.uniform(0.4, 0.95);
          s_.racks.push_back(r);
        }
        taken_.push_back({x0, y, x0 + len, y + block});
        faces_.push_back({x0, x0 + len, y, -1});
        if (!first) faces_.push_back({x0, x0 + len, y + block, +1});
      }
      if (!first) aisle_y_.push_back(y + block + aisle / 2);
      first = false;
      y -= block + aisle;
    }
    open_y1_ = y + block + aisle;  // the open area lies below the lowest rack block
    const double pillar_step = std::round(rng_.uniform(8, 14));
    for (double x = -hx_ + pillar_step / 2; x < hx_; x += pillar_step) {
      for (double py : {-hy_ + 0.6, hy_ - 0.6}) {
        s_.pillars.push_back({{x, py}, rng_.uniform(0.35, 0.6)});
        taken_.push_back({x - 0.4, py - 0.4, x + 0.4, py + 0.4});
      }
    }
    s_.floor.lanes.push_back(
        {{-hx_ + 1, open_y1_ - 0.3}, {hx_ - 1, open_y1_ - 0.3}, 0.12, "yellow", false});
    if (rng_.chance(0.6))
      s_.floor.lanes.push_back({{-hx_ + 1, -hy_ + 2.5}, {hx_ - 1, -hy_ + 2.5}, 0.1, "white", true});
  }

  // The ego: in an aisle (45 %) or in the open area. In an aisle it stands (25 %), drives forwards
  // (45 %) or reverses (30 %); in the open it stands (25 %), drives forwards (30 %), reverses
  // (20 %) or turns a corner (25 %).
  void ego() {
    EgoSpec& e = s_.ego;
    const bool in_aisle = !aisle_y_.empty() && rng_.chance(0.45);
    const double xr = hx_ - 4.0;  // the ego's path stays this far in from the side walls
    if (in_aisle) {
      const double y = aisle_y_[std::size_t(rng_.integer(0, int(aisle_y_.size()) - 1))];
      const double m = rng_.uniform();
      if (m < 0.25) {
        e.waypoints = {{rng_.uniform(-xr, xr), y}};
        e.yaw_deg = rng_.chance(0.5) ? 0 : 180;
      } else {
        e.reverse = m >= 0.7;
        e.speed = e.reverse ? rng_.uniform(0.4, 1.2) : rng_.uniform(0.5, 1.8);
        const double len = std::min(2 * xr, std::max(8.0, e.speed * kLayoutS + 3));
        const double x0 = rng_.uniform(-xr, xr - len);
        e.waypoints = {{x0, y}, {x0 + len, y}};
        if (rng_.chance(0.5)) std::swap(e.waypoints[0], e.waypoints[1]);
      }
    } else {
      const double y_lo = -hy_ + 4.0, y_hi = std::max(y_lo, open_y1_ - 2.2);
      const double y = rng_.uniform(y_lo, y_hi);
      const double m = rng_.uniform();
      if (m < 0.25) {
        e.waypoints = {{rng_.uniform(-xr, xr), y}};
        e.yaw_deg = rng_.uniform(-180, 180);
      } else {
        e.reverse = m >= 0.55 && m < 0.75;
        e.speed = e.reverse ? rng_.uniform(0.4, 1.2) : rng_.uniform(0.5, 1.8);
        const double sign = rng_.chance(0.5) ? 1 : -1;
        if (m >= 0.75) {
          // Turning: along x for 1-3 s, then a right angle towards the side with room.
          const double l1 = e.speed * rng_.uniform(1, 3);
          const double x0 = std::clamp(rng_.uniform(-xr, xr), -xr + l1, xr - l1);
          const Point2 p0{x0 - sign * l1, y}, p1{x0, y};
          const double down = (y - (-hy_ + 2.0)), up = (open_y1_ - 1.5) - y;
          const double dir = down >= up ? -1 : 1;
          const double l2 = std::max(1.0, std::min(8.0, std::max(down, up)));
          e.waypoints = {p0, p1, {x0, y + dir * l2}};
        } else {
          const double len = std::min(2 * xr, std::max(8.0, e.speed * kLayoutS + 3));
          const double x0 = rng_.uniform(-xr, xr - len);
          e.waypoints = {{x0, y}, {x0 + len, y}};
          if (sign < 0) std::swap(e.waypoints[0], e.waypoints[1]);
        }
      }
    }
    const Path path(e.waypoints, e.speed, 0, e.loop, e.yaw_deg, true);
    for (double t = 0; t <= kLayoutS + 1e-9; t += 0.25) {
      const Path::State st = path.at(t);
      ego_.push_back({st.position, {std::cos(st.heading), std::sin(st.heading)}});
    }
  }

  // Distance (m) from p to the ego body's edge, over the clip, the body as a capsule of the
  // rig's default box (x in [-1.6, 0.8] m, half-width 0.6 m).
  double ego_clearance(const Eigen::Vector2d& p) const {
    double best = 1e9;
    for (const EgoAt& e : ego_) {
      const Eigen::Vector2d a = e.p - 1.6 * e.dir, b = e.p + 0.8 * e.dir;
      const double f = std::clamp((p - a).dot(b - a) / (b - a).squaredNorm(), 0.0, 1.0);
      best = std::min(best, (p - (a + f * (b - a))).norm() - 0.6);
    }
    return best;
  }

  // A point near the ego at some time of the clip: `ahead` m along its x axis and `side` m to its
  // left.
  Eigen::Vector2d near_ego(double ahead, double side, double t_frac) const {
    const EgoAt& e = ego_[std::min(ego_.size() - 1, std::size_t(t_frac * double(ego_.size())))];
    const Eigen::Vector2d left(-e.dir.y(), e.dir.x());
    return e.p + ahead * e.dir + side * left;
  }

  // Whether a footprint of radius r at p is on the floor and clear of everything static.
  bool free_at(const Eigen::Vector2d& p, double r, double margin = 0.1) const {
    if (!on_floor(s_.floor, {p.x(), p.y()}, r + 0.5)) return false;
    const Rect me{p.x() - r, p.y() - r, p.x() + r, p.y() + r};
    for (const Rect& t : taken_)
      if (me.overlaps(t, margin)) return false;
    return true;
  }
  void take(const Eigen::Vector2d& p, double r) {
    taken_.push_back({p.x() - r, p.y() - r, p.x() + r, p.y() + r});
  }

  PedestrianSpec standing(const Eigen::Vector2d& p, double yaw_deg) const {
    PedestrianSpec ped;
    ped.waypoints = {{p.x(), p.y()}};
    ped.speed = 0;
    ped.yaw_deg = yaw_deg;
    return ped;
  }
  void add_person(PedestrianSpec ped) {
    ped.carry = rng_.chance(0.12) ? "box" : "none";
    if (ped.speed == 0) take({ped.waypoints[0][0], ped.waypoints[0][1]}, kPersonRadius);
    s_.pedestrians.push_back(std::move(ped));
  }
  // Whether a walk from a to b stays clear of everything static.
  bool clear_walk(const Eigen::Vector2d& a, const Eigen::Vector2d& b) const {
    for (double f = 0; f <= 1.0 + 1e-9; f += 0.05)
      if (!free_at(a + f * (b - a), kPersonRadius, 0.05)) return false;
    return true;
  }

  // Order pickers at the rack faces near the ego: 0.3-0.8 m from the face, standing at it
  // (facing it) or walking along it, clear of the ego's path by at least 0.3 m.
  void pickers() {
    std::vector<const RackFace*> near;
    for (const RackFace& f : faces_)
      for (const EgoAt& e : ego_)
        if (std::fabs(f.y - e.p.y()) < 5.0 && e.p.x() > f.x0 - 9 && e.p.x() < f.x1 + 9) {
          near.push_back(&f);
          break;
        }
    if (near.empty() || rng_.chance(0.15)) return;
    const int n = rng_.integer(1, 4);
    for (int i = 0, tries = 0; i < n && tries < 60; ++tries) {
      const RackFace& f = *near[std::size_t(rng_.integer(0, int(near.size()) - 1))];
      const double d = rng_.uniform(0.3, 0.8);
      const Eigen::Vector2d ex = near_ego(rng_.uniform(-8, 8), 0, rng_.uniform());
      const double x = std::clamp(ex.x(), f.x0 + 0.5, f.x1 - 0.5);
      const Eigen::Vector2d p(x, f.y + f.side * d);
      if (ego_clearance(p) < 0.3 + kPersonRadius || !free_at(p, kPersonRadius, 0.0)) continue;
      const double facing = f.side > 0 ? -90 : 90;  // towards the face
      if (rng_.chance(0.6)) {
        add_person(standing(p, facing + rng_.uniform(-25, 25)));
      } else {
        const Eigen::Vector2d b(std::clamp(x + rng_.uniform(2, 6) * (rng_.chance(0.5) ? 1 : -1),
                                           f.x0 + 0.5, f.x1 - 0.5),
                                p.y());
        if ((b - p).norm() < 1.0 || !clear_walk(p, b) ||
            ego_clearance(0.5 * (p + b)) < 0.3 + kPersonRadius ||
            ego_clearance(b) < 0.3 + kPersonRadius)
          continue;
        PedestrianSpec ped;
        ped.waypoints = {{p.x(), p.y()}, {b.x(), b.y()}};
        ped.speed = rng_.uniform(0.4, 1.1);
        ped.start_s = rng_.uniform(0, 2);
        add_person(ped);
      }
      ++i;
    }
  }

  // People standing 0.3-1.5 m from the vehicle's body, at some moment of the clip: beside it
  // when it drives, anywhere round it when it stands.
  void near_vehicle() {
    if (!rng_.chance(0.6)) return;
    const bool moving = s_.ego.waypoints.size() >= 2;
    const int n = rng_.integer(1, 3);
    for (int i = 0, tries = 0; i < n && tries < 40; ++tries) {
      const double d = rng_.uniform(0.3, 1.5) + kPersonRadius;
      const double side = rng_.chance(0.5) ? 1 : -1;
      Eigen::Vector2d p;
      if (!moving && rng_.chance(0.4))  // in front of or behind the standing vehicle
        p = near_ego(rng_.chance(0.5) ? 0.8 + d : -1.6 - d, rng_.uniform(-0.6, 0.6), 0);
      else
        p = near_ego(rng_.uniform(-1.6, 0.8), side * (0.6 + d), rng_.uniform());
      if (ego_clearance(p) < 0.3 + kPersonRadius - 1e-6 || !free_at(p, kPersonRadius, 0.05))
        continue;
      add_person(standing(p, rng_.uniform(-180, 180)));
      ++i;
    }
  }

  // A parked vehicle with a person beside it, and loaded pallets with a person at them.
  void beside_parked() {
    const char* types[] = {"forklift", "pallet_agv", "tugger"};
    if (rng_.chance(0.5)) {
      for (int tries = 0; tries < 30; ++tries) {
        const double side = rng_.chance(0.5) ? 1 : -1;
        const Eigen::Vector2d c = near_ego(rng_.uniform(-8, 8), side * rng_.uniform(2.4, 3.8),
                                           rng_.uniform());
        if (ego_clearance(c) < 1.6 || !free_at(c, 1.6)) continue;
        const EgoAt& e = ego_[0];
        const double yaw = std::atan2(e.dir.y(), e.dir.x()) + (rng_.chance(0.5) ? 0 : std::numbers::pi);
        AgvSpec a;
        a.type = types[rng_.integer(0, 2)];
        a.waypoints = {{c.x(), c.y()}};
        a.speed = 0;
        a.yaw_deg = yaw * 180 / std::numbers::pi;
        a.load = rng_.chance(0.6);
        take(c, 1.6);
        s_.agvs.push_back(a);
        // The person 0.3-1.0 m from the vehicle's side (its half-width is about 0.6 m).
        const Eigen::Vector2d left(-std::sin(yaw), std::cos(yaw)), fwd(std::cos(yaw), std::sin(yaw));
        const double d = 0.6 + kPersonRadius + rng_.uniform(0.3, 1.0);
        const Eigen::Vector2d p =
            c + (rng_.chance(0.5) ? 1 : -1) * d * left + rng_.uniform(-1.0, 1.0) * fwd;
        if (ego_clearance(p) >= 0.3 + kPersonRadius && on_floor(s_.floor, {p.x(), p.y()}, 1.0))
          add_person(standing(p, rng_.uniform(-180, 180)));
        break;
      }
    }
    const int pallets = rng_.chance(0.6) ? rng_.integer(1, 2) : 0;
    for (int i = 0, tries = 0; i < pallets && tries < 30; ++tries) {
      const Eigen::Vector2d c =
          near_ego(rng_.uniform(-8, 8), rng_.uniform(-3.8, 3.8), rng_.uniform());
      if (ego_clearance(c) < 1.0 || !free_at(c, 0.8)) continue;
      ObstacleSpec o;
      o.type = "loaded_pallet";
      o.at = {c.x(), c.y()};
      o.yaw_deg = 90.0 * rng_.integer(0, 3);
      s_.obstacles.push_back(o);
      take(c, 0.75);
      const double a = rng_.uniform(0, 2 * std::numbers::pi);
      const Eigen::Vector2d p =
          c + (0.6 + kPersonRadius + rng_.uniform(0.3, 0.8)) * Eigen::Vector2d(std::cos(a), std::sin(a));
      if (ego_clearance(p) >= 0.3 + kPersonRadius && free_at(p, kPersonRadius, 0.0))
        add_person(standing(p, rng_.uniform(-180, 180)));
      ++i;
    }
  }

  // Groups of 2-4 people near the ego, standing together or walking side by side.
  void groups() {
    const int n = rng_.chance(0.5) ? rng_.integer(1, 2) : 0;
    for (int i = 0, tries = 0; i < n && tries < 30; ++tries) {
      const Eigen::Vector2d a = near_ego(rng_.uniform(-9, 9), rng_.uniform(-3.5, 3.5), rng_.uniform());
      PedestrianSpec ped;
      ped.group = rng_.integer(2, 4);
      const double half = 0.35 * (ped.group - 1) + kPersonRadius;
      if (!free_at(a, half + 0.3) || ego_clearance(a) < half + 0.5) continue;
      if (rng_.chance(0.5)) {
        ped.waypoints = {{a.x(), a.y()}};
        ped.speed = 0;
        ped.yaw_deg = rng_.uniform(-180, 180);
      } else {
        const bool along_x = rng_.chance(0.5);
        Eigen::Vector2d b = a;
        b[along_x ? 0 : 1] += rng_.uniform(4, 10) * (rng_.chance(0.5) ? 1 : -1);
        if (!on_floor(s_.floor, {b.x(), b.y()}, 2.5) || !on_floor(s_.floor, {a.x(), a.y()}, 2.5))
          continue;
        bool clear = true;
        for (double f = 0; f <= 1.0 + 1e-9; f += 0.05) clear = clear && free_at(a + f * (b - a), half, 0.05);
        if (!clear) continue;
        ped.waypoints = {{a.x(), a.y()}, {b.x(), b.y()}};
        ped.speed = rng_.uniform(0.6, 1.4);
        ped.start_s = rng_.uniform(0, 2);
      }
      add_person(ped);
      ++i;
    }
  }

  // People walking near the ego (they may cross its path), a few standing.
  void walkers() {
    const int n = rng_.integer(1, 8);
    for (int i = 0, tries = 0; i < n && tries < 60; ++tries) {
      const Eigen::Vector2d a = near_ego(rng_.uniform(-10, 10), rng_.uniform(-4, 4), rng_.uniform());
      if (!free_at(a, kPersonRadius + 0.2)) continue;
      if (rng_.chance(0.2)) {
        if (ego_clearance(a) < 0.3 + kPersonRadius) continue;
        add_person(standing(a, rng_.uniform(-180, 180)));
      } else {
        const bool along_x = rng_.chance(0.5);
        Eigen::Vector2d b = a;
        b[along_x ? 0 : 1] += rng_.uniform(3, 12) * (rng_.chance(0.5) ? 1 : -1);
        b.x() = std::clamp(b.x(), -hx_ + 1, hx_ - 1);
        b.y() = std::clamp(b.y(), -hy_ + 1, hy_ - 1);
        if ((b - a).norm() < 1.0 || !clear_walk(a, b)) continue;
        PedestrianSpec ped;
        ped.waypoints = {{a.x(), a.y()}, {b.x(), b.y()}};
        ped.speed = rng_.uniform(0.6, 1.7);
        ped.start_s = rng_.uniform(0, 3);
        add_person(ped);
      }
      ++i;
    }
  }

  // Small obstacles of every kind on the floor near the ego (clear of its path), large ones
  // near it and anywhere in the hall.
  void obstacles() {
    struct Kind {
      const char* type;
      int stack_lo, stack_hi;
    };
    const Kind small[] = {{"cone", 1, 1}, {"box", 1, 1},   {"bag", 1, 1},
                          {"pallet", 1, 2}, {"crate", 1, 1}, {"boxes", 1, 1}};
    const Kind large[] = {{"loaded_pallet", 1, 1}, {"boxes", 2, 4}, {"barrel", 1, 1},
                          {"bin", 1, 1},           {"pallet", 4, 6}, {"crate", 2, 3}};
    auto place = [&](const Kind& k, bool near) {
      for (int tries = 0; tries < 30; ++tries) {
        const Eigen::Vector2d c =
            near ? near_ego(rng_.uniform(-9, 9), rng_.uniform(-4, 4), rng_.uniform())
                 : Eigen::Vector2d(rng_.uniform(-hx_, hx_), rng_.uniform(-hy_, hy_));
        if (ego_clearance(c) < 0.9 || !free_at(c, 0.6, 0.3)) continue;
        ObstacleSpec o;
        o.type = k.type;
        o.at = {c.x(), c.y()};
        o.yaw_deg = rng_.chance(0.5) ? 90.0 * rng_.integer(0, 3) : rng_.uniform(-180, 180);
        o.stack = rng_.integer(k.stack_lo, k.stack_hi);
        s_.obstacles.push_back(o);
        take(c, 0.6);
        return;
      }
    };
    const int n_small = rng_.integer(3, 10), n_large = rng_.integer(2, 10);
    for (int i = 0; i < n_small; ++i) place(small[rng_.integer(0, 5)], true);
    for (int i = 0; i < n_large; ++i) place(large[rng_.integer(0, 5)], rng_.chance(0.5));
  }

  // Vehicles driving along x in the open area, some near the ego's lane.
  void moving_agvs() {
    const char* types[] = {"forklift", "pallet_agv", "tugger"};
    const int n = rng_.integer(0, 3);
    for (int i = 0; i < n; ++i) {
      AgvSpec a;
      a.type = types[rng_.integer(0, 2)];
      const double ey = ego_[0].p.y();
      double ay = rng_.chance(0.6) ? ey + (rng_.chance(0.5) ? 1 : -1) * rng_.uniform(2.6, 4.0)
                                   : rng_.uniform(-hy_ + 3, open_y1_ - 2);
      ay = std::clamp(ay, -hy_ + 3, std::max(-hy_ + 3, open_y1_ - 2));
      const double x0 = rng_.uniform(-hx_ + 4, 0), x1 = rng_.uniform(2, hx_ - 4);
      a.waypoints = rng_.chance(0.5) ? std::vector<Point2>{{x0, ay}, {x1, ay}}
                                     : std::vector<Point2>{{x1, ay}, {x0, ay}};
      a.speed = rng_.uniform(0.6, 2.0);
      a.load = rng_.chance(0.6);
      a.start_s = rng_.uniform(0, 2);
      s_.agvs.push_back(a);
    }
  }

  std::int64_t seed_;
  Random rng_;
  Scenario s_;
  double hx_ = 0, hy_ = 0, open_y1_ = 0;
  std::vector<Rect> taken_;  // static footprints: racks, pillars, obstacles, parked, standing
  std::vector<RackFace> faces_;
  std::vector<double> aisle_y_;  // the aisles' centre lines (y, m)
  std::vector<EgoAt> ego_;  // the ego every 0.25 s of the clip
};

}  // namespace

std::string random_scenario_name(std::int64_t seed, int generator) {
  return (generator == 1 ? std::string("random") : "random" + std::to_string(generator)) + "-" +
         std::to_string(seed);
}

bool is_random_scenario_name(const std::string& name, std::int64_t seed) {
  for (int g = 1; g <= kRandomGeneratorLatest; ++g)
    if (name == random_scenario_name(seed, g)) return true;
  return false;
}

Scenario random_scenario(std::int64_t seed, int generator) {
  switch (generator) {
    case 1:
      return random_scenario_v1(seed);
    case 2:
      return Generator2(seed).make();
    default:
      throw Error("", "generator", "a random scene generator version, 1 or 2",
                  std::to_string(generator));
  }
}

}  // namespace omni::sim
