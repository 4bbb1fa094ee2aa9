#include "omni/sim/world.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "omni/core/error.hpp"
#include "omni/core/thread_pool.hpp"
#include "omni/sim/random.hpp"

namespace omni::sim {

namespace {

constexpr double kPi = std::numbers::pi;
constexpr float kPiF = std::numbers::pi_v<float>;

V3 v3(const Eigen::Vector3d& v) { return {float(v.x()), float(v.y()), float(v.z())}; }
Eigen::Vector3d ev(V3 v) { return {v.x, v.y, v.z}; }

// Collects an object's primitives in its own frame (x forward, z up, origin on the ground), then
// places them in the world and reports the tight cuboid around them.
class Parts {
 public:
  Parts(std::uint32_t object, std::uint32_t seed) : object_(object), seed_(seed) {}
  Primitive& add(Primitive p, std::uint16_t material) {
    p.material = material;
    p.object = object_;
    p.seed = seed_ + std::uint32_t(prims_.size()) * 7u;
    prims_.push_back(p);
    return prims_.back();
  }
  Primitive& box(V3 c, V3 half, std::uint16_t m, float yaw = 0) {
    return add(make_box(c, half, local_from_world_yaw(yaw)), m);
  }
  std::size_t size() const { return prims_.size(); }

  // Places the parts with the object frame at (x, y, z) rotated by object_from_world; appends them
  // to out and returns the world cuboid (yaw = the object's heading).
  Cuboid place(V3 t, const M3& object_from_world, float yaw, std::vector<Primitive>& out) const {
    Aabb box;
    for (const Primitive& p : prims_) box.grow(bounds(p));
    for (Primitive p : prims_) {
      p.center = mul_t(object_from_world, p.center) + t;
      p.rot = mul(p.rot, object_from_world);
      out.push_back(p);
    }
    Cuboid c;
    const V3 center_local = box.center();
    c.center = ev(mul_t(object_from_world, center_local) + t);
    c.size = ev(box.hi - box.lo);
    c.yaw = yaw;
    return c;
  }
  Cuboid place(V3 t, float yaw, std::vector<Primitive>& out) const {
    return place(t, local_from_world_yaw(yaw), yaw, out);
  }

 private:
  std::uint32_t object_, seed_;
  std::vector<Primitive> prims_;
};

ObjectClass obstacle_class(double height) {
  return height < kLargeObstacleHeightM ? ObjectClass::kSmallObstacle : ObjectClass::kLargeObstacle;
}

V3 lane_color(const std::string& c) {
  if (c == "white") return {0.8f, 0.8f, 0.78f};
  if (c == "red") return {0.5f, 0.06f, 0.05f};
  if (c == "green") return {0.08f, 0.35f, 0.1f};
  if (c == "black") return {0.03f, 0.03f, 0.03f};
  return {0.8f, 0.62f, 0.05f};
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Paths.

Path::Path(const std::vector<Point2>& wps, double speed, double start_s, bool loop, double yaw_deg,
           bool reverse_back)
    : speed_(speed),
      start_(start_s),
      yaw_(yaw_deg * kPi / 180),
      loop_(loop),
      reverse_back_(reverse_back) {
  for (const Point2& w : wps) {
    const Eigen::Vector2d p(w[0], w[1]);
    if (!pts_.empty() && (p - pts_.back()).norm() < 1e-9) continue;
    pts_.push_back(p);
  }
  if (pts_.empty()) pts_.push_back(Eigen::Vector2d::Zero());
  cum_.push_back(0);
  for (std::size_t i = 1; i < pts_.size(); ++i)
    cum_.push_back(cum_.back() + (pts_[i] - pts_[i - 1]).norm());
  length_ = cum_.back();
  if (pts_.size() >= 2 && wps.size() >= 2) {
    const Eigen::Vector2d d = pts_[1] - pts_[0];
    yaw_ = std::atan2(d.y(), d.x());
  }
}

Eigen::Vector2d Path::point_at(double s) const {
  if (pts_.size() == 1) return pts_[0];
  s = std::clamp(s, 0.0, length_);
  const auto it = std::upper_bound(cum_.begin(), cum_.end(), s);
  const std::size_t i =
      std::min<std::size_t>(std::max<std::ptrdiff_t>(1, it - cum_.begin()), pts_.size() - 1);
  const double seg = cum_[i] - cum_[i - 1];
  const double f = seg > 0 ? (s - cum_[i - 1]) / seg : 0;
  return pts_[i - 1] + f * (pts_[i] - pts_[i - 1]);
}

Path::State Path::at(double t) const {
  State st;
  if (pts_.size() == 1 || length_ <= 0 || speed_ <= 0) {
    st.position = pts_[0];
    st.heading = yaw_;
    return st;
  }
  const double travelled = std::max(0.0, t - start_) * speed_;
  st.distance = travelled;
  double s = travelled;
  bool back = false;
  bool moving = t >= start_;
  if (loop_) {
    s = std::fmod(travelled, 2 * length_);
    if (s > length_) {
      s = 2 * length_ - s;
      back = true;
    }
  } else if (s >= length_) {
    s = length_;
    moving = false;
  }
  st.position = point_at(s);
  // Heading from a short chord: turns are smooth at waypoints.
  constexpr double kChord = 0.4;
  const Eigen::Vector2d d = point_at(s + kChord) - point_at(s - kChord);
  double heading = d.norm() > 1e-9 ? std::atan2(d.y(), d.x()) : yaw_;
  if (back && !reverse_back_) heading += kPi;
  if (loop_ && !reverse_back_ && travelled > length_) {
    // People turn round over the first metre after an end instead of flipping at once.
    const double since =
        back ? std::fmod(travelled, 2 * length_) - length_ : std::fmod(travelled, 2 * length_);
    constexpr double kTurn = 1.0;
    if (since < kTurn) {
      const double f = since / kTurn;
      heading += kPi * (1.0 - f * f * (3 - 2 * f));
    }
  }
  st.heading = heading;
  st.speed = moving ? speed_ : 0;
  return st;
}

// ---------------------------------------------------------------------------------------------
// Actors.

struct World::Pedestrian {
  Path path;
  double height = 1.75, build = 1.0;
  std::uint16_t id = 0;
  std::uint32_t object = 0, seed = 0;
  std::uint16_t shirt = 0, sleeves = 0, trousers = 0, head = 0, shoes = 0, helmet = 0, hands = 0,
                box = 0;
  bool has_helmet = false, carry = false;
  double phase0 = 0;
};

struct World::Agv {
  Path path;
  std::string type;
  bool load = true;
  std::uint16_t id = 0;
  std::uint32_t object = 0, seed = 0;
  std::uint16_t body = 0, stripes = 0, dark = 0, mesh = 0, metal = 0, beacon = 0, load_mat = 0,
                wood = 0, rubber = 0;
};

namespace {

// The articulated body at gait phase `phase` with amplitude `gait` (0 standing, 1 walking).
void build_pedestrian(const World::Pedestrian& p, double phase, double gait, Parts& parts) {
  const float h = float(p.height), s = float(p.height / 1.75), w = float(p.build) * s;
  const float g = float(gait);
  // Legs: hip flexion swings +-A; the knee bends mostly while the leg swings forward.
  const float thigh = 0.245f * h, shank = 0.245f * h, ankle_h = 0.045f * h;
  const float hip_z0 = 0.53f * h;
  struct Leg {
    V3 hip, knee, ankle;
  } legs[2];
  float lowest = 1e9f;
  for (int side = 0; side < 2; ++side) {
    const float ph = float(phase) + (side ? kPiF : 0.0f);
    const float a = 0.42f * g * std::sin(ph);
    const float swing = std::max(0.0f, std::cos(ph));
    const float knee = g * (0.12f + 1.05f * swing * swing);
    const float y = (side ? -1.0f : 1.0f) * 0.095f * w;
    Leg& l = legs[side];
    l.hip = {0, y, hip_z0};
    l.knee = l.hip + V3{std::sin(a), 0, -std::cos(a)} * thigh;
    l.ankle = l.knee + V3{std::sin(a - knee), 0, -std::cos(a - knee)} * shank;
    lowest = std::min(lowest, l.ankle.z);
  }
  // The stance foot stays on the ground: the whole body bobs.
  const float lift = ankle_h - lowest;
  const V3 up{0, 0, lift};
  for (Leg& l : legs) {
    l.hip = l.hip + up;
    l.knee = l.knee + up;
    l.ankle = l.ankle + up;
    parts.add(make_capsule(l.hip, l.knee, 0.068f * w), p.trousers);
    parts.add(make_capsule(l.knee, l.ankle, 0.05f * w), p.trousers);
    // Foot: a box from the heel forward, flat on the ground when planted.
    const V3 foot_c = l.ankle + V3{0.065f * s, 0, -ankle_h * 0.55f};
    parts.box(foot_c, {0.125f * s, 0.05f * w, 0.04f * s}, p.shoes);
  }
  const float lean = 0.04f * g;  // forward lean while walking
  // Pelvis and torso.
  parts.add(make_ellipsoid(V3{0.0f, 0, 0.545f * h} + up, {0.11f * w, 0.165f * w, 0.085f * h}),
            p.trousers);
  const V3 torso_c = V3{lean * 0.3f, 0, 0.69f * h} + up;
  parts.add(make_ellipsoid(torso_c, {0.115f * w, 0.19f * w, 0.155f * h},
                           local_from_world_z_axis(normalize(V3{lean, 0, 1}))),
            p.shirt);
  // Shoulders: a bar across gives the broad top silhouette people have from above.
  const float sh_z = 0.815f * h, sh_y = 0.185f * w;
  const V3 shl = V3{lean * 0.5f, sh_y, sh_z} + up, shr = V3{lean * 0.5f, -sh_y, sh_z} + up;
  parts.add(make_capsule(shl - V3{0, 0.02f, 0.01f}, shr + V3{0, 0.02f, -0.01f}, 0.062f * w),
            p.shirt);
  // Neck, head, helmet.
  parts.add(make_capsule(V3{lean, 0, 0.82f * h} + up, V3{lean, 0, 0.875f * h} + up, 0.05f * s),
            p.hands);
  const V3 head_c = V3{lean + 0.01f * s, 0, 0.933f * h} + up;
  parts.add(make_ellipsoid(head_c, {0.1f * s, 0.078f * s, 0.115f * s}), p.head);
  if (p.has_helmet)
    parts.add(
        make_ellipsoid(head_c + V3{-0.005f, 0, 0.045f * s}, {0.135f * s, 0.115f * s, 0.085f * s}),
        p.helmet);
  // Arms swing against the legs; carrying bends them forward round the box.
  for (int side = 0; side < 2; ++side) {
    const float sign = side ? -1.0f : 1.0f;
    const float ph = float(phase) + (side ? 0.0f : kPiF);  // opposite to the same-side leg
    float a = 0.38f * g * std::sin(ph), elbow = 0.25f + 0.35f * g * (0.5f + 0.5f * std::sin(ph));
    float out = 0.1f;
    if (p.carry) {
      a = 0.45f;
      elbow = 1.2f;
      out = 0.02f;
    }
    const V3 sh = side ? shr : shl;
    const V3 e = sh + normalize(V3{std::sin(a), sign * out, -std::cos(a)}) * (0.175f * h);
    const V3 wr = e + normalize(V3{std::sin(a + elbow), sign * out * 0.5f, -std::cos(a + elbow)}) *
                          (0.155f * h);
    parts.add(make_capsule(sh, e, 0.045f * w), p.sleeves);
    parts.add(make_capsule(e, wr, 0.038f * w), p.sleeves == p.shirt ? p.sleeves : p.hands);
    parts.add(make_sphere(wr + normalize(wr - e) * 0.04f, 0.045f * s), p.hands);
  }
  if (p.carry) parts.box(V3{0.32f * s, 0, 0.62f * h} + up, {0.17f, 0.2f, 0.14f}, p.box);
}

void build_agv(const World::Agv& a, Parts& parts) {
  if (a.type == "forklift") {
    parts.box({-0.1f, 0, 0.6f}, {0.85f, 0.55f, 0.45f}, a.body);      // chassis
    parts.box({-0.95f, 0, 0.55f}, {0.2f, 0.56f, 0.42f}, a.stripes);  // counterweight
    parts.box({-0.35f, 0, 1.15f}, {0.25f, 0.3f, 0.12f}, a.dark);     // seat
    for (float x : {-0.55f, 0.4f})
      for (float y : {-0.5f, 0.5f}) parts.box({x, y, 1.55f}, {0.03f, 0.03f, 0.52f}, a.dark);
    parts.box({-0.07f, 0, 2.1f}, {0.52f, 0.53f, 0.03f}, a.mesh);  // overhead guard
    for (float y : {-0.33f, 0.33f})
      parts.box({0.82f, y, 1.25f}, {0.05f, 0.05f, 1.2f}, a.metal);  // mast
    parts.box({0.82f, 0, 2.4f}, {0.05f, 0.38f, 0.05f}, a.metal);
    parts.box({0.9f, 0, 0.45f}, {0.03f, 0.4f, 0.3f}, a.metal);  // carriage
    for (float y : {-0.3f, 0.3f})
      parts.box({1.5f, y, 0.2f}, {0.58f, 0.06f, 0.025f}, a.dark);  // forks
    for (float x : {-0.7f, 0.55f})
      for (float y : {-0.48f, 0.48f})
        parts.add(make_cylinder({x, y, 0.25f}, 0.25f, 0.1f, local_from_world_z_axis({0, 1, 0})),
                  a.rubber);
    parts.add(make_cylinder({-0.55f, 0.4f, 2.18f}, 0.06f, 0.05f), a.beacon);
    if (a.load) {
      parts.box({1.5f, 0, 0.3f}, {0.6f, 0.4f, 0.075f}, a.wood);
      parts.box({1.5f, 0, 0.83f}, {0.58f, 0.39f, 0.45f}, a.load_mat);
    }
  } else if (a.type == "pallet_agv") {
    parts.box({-0.45f, 0, 0.5f}, {0.5f, 0.45f, 0.42f}, a.body);          // drive unit
    parts.box({-0.45f, 0, 0.95f}, {0.38f, 0.3f, 0.03f}, a.stripes);      // top panel
    parts.add(make_cylinder({-0.75f, 0, 1.05f}, 0.07f, 0.07f), a.dark);  // lidar
    parts.add(make_cylinder({-0.2f, 0.3f, 1.0f}, 0.04f, 0.06f), a.beacon);
    parts.box({0.08f, 0, 0.7f}, {0.04f, 0.4f, 0.6f}, a.metal);  // backrest
    for (float y : {-0.28f, 0.28f}) parts.box({0.7f, y, 0.07f}, {0.6f, 0.09f, 0.04f}, a.dark);
    if (a.load) {
      parts.box({0.7f, 0, 0.19f}, {0.6f, 0.4f, 0.075f}, a.wood);
      parts.box({0.7f, 0, 0.7f}, {0.58f, 0.39f, 0.42f}, a.load_mat);
    }
  } else {  // tugger with a cart
    parts.box({0.6f, 0, 0.6f}, {0.55f, 0.45f, 0.5f}, a.body);
    parts.box({0.6f, 0, 1.12f}, {0.35f, 0.3f, 0.02f}, a.stripes);
    parts.add(make_cylinder({0.9f, 0, 1.2f}, 0.06f, 0.06f), a.dark);
    parts.box({-0.15f, 0, 0.3f}, {0.2f, 0.04f, 0.03f}, a.metal);  // drawbar
    parts.box({-1.2f, 0, 0.4f}, {0.85f, 0.45f, 0.04f}, a.metal);  // cart deck
    for (float x : {-2.0f, -0.4f})
      for (float y : {-0.42f, 0.42f}) parts.box({x, y, 0.75f}, {0.025f, 0.025f, 0.35f}, a.metal);
    for (float x : {-1.8f, -0.6f})
      for (float y : {-0.4f, 0.4f})
        parts.add(make_cylinder({x, y, 0.15f}, 0.15f, 0.05f, local_from_world_z_axis({0, 1, 0})),
                  a.rubber);
    if (a.load) parts.box({-1.2f, 0, 0.75f}, {0.7f, 0.38f, 0.31f}, a.load_mat);
  }
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// The world.

World::~World() = default;

std::uint16_t World::material(Pattern p, V3 a, V3 b, float scale, float noise) {
  materials_.push_back({p, a, b, scale, noise});
  OMNI_CHECK(materials_.size() < 65535) << "too many materials";
  return std::uint16_t(materials_.size() - 1);
}

World::World(const Scenario& scenario, const Rig& rig) : scenario_(scenario), rig_(rig) {
  const Scenario& s = scenario_;
  const std::uint32_t seed = std::uint32_t(mix64(std::uint64_t(s.seed)));
  floor_ = FloorTexture(seed);
  floor_.brightness = float(s.floor.brightness);
  floor_.texture = float(s.floor.texture);
  floor_.joint_spacing = float(s.floor.joint_spacing);
  for (const LaneSpec& l : s.floor.lanes)
    floor_.add_lane({float(l.from[0]), float(l.from[1]), float(l.to[0]), float(l.to[1]),
                     float(l.width / 2), lane_color(l.color), l.dashed});
  lamp_dx_ = float(s.lighting.spacing[0]);
  lamp_dy_ = float(s.lighting.spacing[1]);
  lamp_nx_ = std::max(1, int(std::floor(s.floor.size[0] / lamp_dx_)));
  lamp_ny_ = std::max(1, int(std::floor(s.floor.size[1] / lamp_dy_)));
  lamp_origin_ = {-0.5f * float(lamp_nx_ - 1) * lamp_dx_ + float(s.lighting.offset[0]),
                  -0.5f * float(lamp_ny_ - 1) * lamp_dy_ + float(s.lighting.offset[1]),
                  float(s.lighting.height)};
  ceiling_height_ = float(s.structure.ceiling_height);
  lamp_lanes_ = {{lamp_origin_.x, lamp_origin_.y, 0, 0},
                 {lamp_dx_, lamp_dy_, 1, 1},
                 {std::max(0, lamp_nx_ - 2), std::max(0, lamp_ny_ - 2), 0, 0},
                 {lamp_nx_ > 1 ? 0 : -1, lamp_ny_ > 1 ? 0 : -1, 0, 0}};
  ego_material_ = material(Pattern::kMesh, {0.55f, 0.45f, 0.05f}, {0.05f, 0.05f, 0.05f}, 0.15f);
  board_material_ = material(Pattern::kChecker, {0.85f, 0.85f, 0.85f}, {0.03f, 0.03f, 0.03f},
                             float(s.board.square_m), 0.0f);
  materials_[board_material_].u0 = 0.5f * float(s.board.cols + 1);
  materials_[board_material_].v0 = 0.5f * float(s.board.rows + 1);
  ceiling_material_ = material(Pattern::kCeiling, {0.5f, 0.5f, 0.52f}, {0.2f, 0.2f, 0.22f}, 3.0f);
  build_static();
  if (s.lighting.shadows) bake_floor_shadows();
  // Static geometry never moves: its tree is built once, only the moving things' every frame.
  auto static_bvh = std::make_shared<Bvh>();
  static_bvh->build(std::move(static_prims_));
  static_prims_.clear();
  static_bvh_ = std::move(static_bvh);

  Random rng(mix64(std::uint64_t(s.seed) * 31 + 7));
  auto pick = [&](std::initializer_list<V3> options) {
    const int i = rng.integer(0, int(options.size()) - 1);
    return *(options.begin() + i);
  };
  // Pedestrians (groups expand into side-by-side walkers).
  for (const PedestrianSpec& spec : s.pedestrians) {
    for (int member = 0; member < spec.group; ++member) {
      Pedestrian p;
      std::vector<Point2> wps = spec.waypoints;
      if (spec.group > 1 && wps.size() >= 2) {
        // Offset the path sideways; members also walk a little staggered.
        const double off = (member - 0.5 * (spec.group - 1)) * 0.7;
        for (std::size_t i = 0; i < wps.size(); ++i) {
          const std::size_t a = i == 0 ? 0 : i - 1, b = i == 0 ? 1 : i;
          Eigen::Vector2d d(wps[b][0] - wps[a][0], wps[b][1] - wps[a][1]);
          d.normalize();
          wps[i][0] += -d.y() * off;
          wps[i][1] += d.x() * off;
        }
      } else if (spec.group > 1) {
        wps[0][0] += (member - 0.5 * (spec.group - 1)) * 0.7;  // standing together
      }
      const double start = spec.start_s + (member % 2) * 0.25;
      p.path = Path(wps, spec.speed * (1.0 + 0.02 * member), start, spec.loop,
                    spec.yaw_deg + member * 40.0, false);
      p.height = spec.height > 0 ? spec.height : std::clamp(1.72 + 0.09 * rng.normal(), 1.5, 1.95);
      p.build = spec.build > 0 ? spec.build : std::clamp(1.0 + 0.09 * rng.normal(), 0.8, 1.25);
      p.seed = std::uint32_t(rng.bits());
      p.phase0 = rng.uniform(0, 2 * kPi);
      std::string clothing = spec.clothing;
      if (clothing == "random") {
        const double r = rng.uniform();
        clothing = r < 0.4 ? "vest" : r < 0.6 ? "dark" : r < 0.8 ? "light" : "patterned";
      }
      const V3 top = clothing == "dark"    ? pick({{0.04f, 0.04f, 0.05f},
                                                   {0.05f, 0.07f, 0.16f},
                                                   {0.12f, 0.04f, 0.04f},
                                                   {0.06f, 0.12f, 0.06f}})
                     : clothing == "light" ? pick({{0.7f, 0.7f, 0.68f},
                                                   {0.55f, 0.6f, 0.7f},
                                                   {0.65f, 0.5f, 0.3f},
                                                   {0.5f, 0.12f, 0.1f}})
                                           : pick({{0.1f, 0.2f, 0.5f},
                                                   {0.3f, 0.3f, 0.32f},
                                                   {0.45f, 0.08f, 0.08f},
                                                   {0.06f, 0.06f, 0.07f}});
      if (clothing == "vest") {
        p.shirt = material(Pattern::kVest, pick({{0.75f, 0.85f, 0.08f}, {0.9f, 0.35f, 0.04f}}),
                           {0.75f, 0.75f, 0.75f}, 1.0f, 0.06f);
        p.sleeves = material(Pattern::kPlain, top, {}, 1.0f, 0.1f);
      } else if (clothing == "patterned") {
        p.shirt = material(rng.chance(0.5) ? Pattern::kStripes : Pattern::kPlaid, top,
                           pick({{0.75f, 0.75f, 0.72f}, {0.05f, 0.05f, 0.05f}, {0.6f, 0.5f, 0.1f}}),
                           float(rng.uniform(0.04, 0.09)), 0.08f);
        p.sleeves = p.shirt;
      } else {
        p.shirt = material(Pattern::kPlain, top, {}, 1.0f, 0.12f);
        p.sleeves = rng.chance(0.3) ? p.shirt : p.shirt;
      }
      p.trousers = material(Pattern::kPlain,
                            pick({{0.05f, 0.07f, 0.14f},
                                  {0.03f, 0.03f, 0.03f},
                                  {0.3f, 0.26f, 0.17f},
                                  {0.16f, 0.16f, 0.17f}}),
                            {}, 1.0f, 0.12f);
      const float skin = float(rng.uniform(0.15, 0.55));
      const V3 skin_c{skin, skin * 0.72f, skin * 0.58f};
      p.hands = material(Pattern::kPlain, skin_c, {}, 1.0f, 0.05f);
      p.head = material(Pattern::kHead, skin_c,
                        pick({{0.02f, 0.02f, 0.02f},
                              {0.07f, 0.04f, 0.02f},
                              {0.35f, 0.28f, 0.12f},
                              {0.35f, 0.35f, 0.35f}}),
                        1.0f, 0.1f);
      p.shoes = material(Pattern::kPlain, pick({{0.03f, 0.03f, 0.03f}, {0.2f, 0.15f, 0.1f}}), {},
                         1.0f, 0.05f);
      p.has_helmet = spec.helmet == "yes" ||
                     (spec.helmet == "random" && rng.chance(clothing == "vest" ? 0.6 : 0.15));
      p.helmet = material(Pattern::kPlain,
                          pick({{0.85f, 0.85f, 0.85f},
                                {0.85f, 0.7f, 0.05f},
                                {0.9f, 0.35f, 0.05f},
                                {0.1f, 0.2f, 0.6f}}),
                          {}, 1.0f, 0.03f);
      p.carry = spec.carry == "box";
      p.box = material(Pattern::kCardboard, {0.45f, 0.32f, 0.18f});
      p.id = next_id_++;
      peds_.push_back(std::move(p));
    }
  }
  for (const AgvSpec& spec : s.agvs) {
    Agv a;
    a.path = Path(spec.waypoints, spec.speed, spec.start_s, spec.loop, spec.yaw_deg, true);
    a.type = spec.type;
    a.load = spec.load;
    a.seed = std::uint32_t(rng.bits());
    const V3 paint = pick(
        {{0.8f, 0.6f, 0.04f}, {0.85f, 0.35f, 0.04f}, {0.15f, 0.3f, 0.6f}, {0.6f, 0.08f, 0.05f}});
    a.body = material(Pattern::kMetal, paint, {}, 1.0f, 0.08f);
    a.stripes =
        material(Pattern::kHazard, {0.8f, 0.65f, 0.04f}, {0.03f, 0.03f, 0.03f}, 0.08f, 0.05f);
    a.dark = material(Pattern::kPlain, {0.06f, 0.06f, 0.06f}, {}, 1.0f, 0.15f);
    a.mesh = material(Pattern::kMesh, {0.08f, 0.08f, 0.08f}, paint * 0.8f, 0.12f);
    a.metal = material(Pattern::kMetal, {0.25f, 0.25f, 0.26f}, {}, 1.0f, 0.1f);
    a.beacon = material(Pattern::kPlain, {0.9f, 0.45f, 0.05f}, {}, 1.0f, 0.02f);
    a.load_mat = rng.chance(0.5)
                     ? material(Pattern::kWrap, {0.45f, 0.33f, 0.2f}, {0.25f, 0.2f, 0.12f}, 0.4f)
                     : material(Pattern::kCardboard, {0.48f, 0.34f, 0.19f});
    a.wood = material(Pattern::kWood, {0.5f, 0.4f, 0.26f}, {0.05f, 0.04f, 0.03f});
    a.rubber = material(Pattern::kPlain, {0.03f, 0.03f, 0.03f}, {}, 1.0f, 0.1f);
    a.id = next_id_++;
    agvs_.push_back(std::move(a));
  }
  ego_path_ = Path(s.ego.waypoints, s.ego.speed, 0, s.ego.loop, s.ego.yaw_deg, true);
  ego_heading_offset_ = s.ego.reverse && s.ego.waypoints.size() >= 2 ? kPi : 0.0;
  if (s.board.enabled) make_board_poses(rig);
}

void World::build_static() {
  const Scenario& s = scenario_;
  const float hx = float(s.floor.size[0] / 2), hy = float(s.floor.size[1] / 2);
  auto add_object = [&](ObjectClass cls, const std::string& kind) {
    SceneObject o;
    o.id = next_id_++;
    o.cls = cls;
    o.kind = kind;
    static_objects_.push_back(o);
    return std::uint32_t(static_objects_.size() - 1);
  };
  const std::uint32_t base_seed = std::uint32_t(mix64(std::uint64_t(s.seed) + 99));
  if (s.structure.walls) {
    const std::uint16_t wall =
        material(Pattern::kWall, {0.55f, 0.55f, 0.55f}, {0.6f, 0.5f, 0.08f}, 1.2f);
    const float h = float(s.structure.wall_height), t = 0.15f;
    const V3 boxes[4][2] = {{{0, hy + t, h / 2}, {hx + 2 * t, t, h / 2}},
                            {{0, -hy - t, h / 2}, {hx + 2 * t, t, h / 2}},
                            {{hx + t, 0, h / 2}, {t, hy, h / 2}},
                            {{-hx - t, 0, h / 2}, {t, hy, h / 2}}};
    for (int i = 0; i < 4; ++i) {
      const std::uint32_t obj = add_object(ObjectClass::kStructure, "wall");
      // Walls along y use a frame turned by 90 degrees so the panel pattern runs along them.
      const bool along_y = i >= 2;
      Parts parts(obj, base_seed + obj);
      parts.box({0, 0, boxes[i][0].z},
                along_y ? V3{boxes[i][1].y, boxes[i][1].x, boxes[i][1].z} : boxes[i][1], wall);
      static_objects_[obj].cuboid =
          parts.place({boxes[i][0].x, boxes[i][0].y, 0}, along_y ? kPiF / 2 : 0.0f, static_prims_);
    }
  }
  const std::uint16_t concrete = material(Pattern::kPlain, {0.5f, 0.5f, 0.5f}, {}, 1.0f, 0.15f);
  const std::uint16_t hazard =
      material(Pattern::kHazard, {0.8f, 0.62f, 0.04f}, {0.03f, 0.03f, 0.03f}, 0.1f);
  for (const PillarSpec& p : s.pillars) {
    const std::uint32_t obj = add_object(ObjectClass::kStructure, "pillar");
    Parts parts(obj, base_seed + obj);
    const float hs = float(p.size / 2), top = float(s.structure.ceiling_height);
    parts.box({0, 0, 0.75f}, {hs + 0.01f, hs + 0.01f, 0.75f}, hazard);
    parts.box({0, 0, 1.5f + (top - 1.5f) / 2}, {hs, hs, (top - 1.5f) / 2}, concrete);
    static_objects_[obj].cuboid =
        parts.place({float(p.at[0]), float(p.at[1]), 0}, 0, static_prims_);
  }
  for (std::size_t i = 0; i < s.racks.size(); ++i)
    add_rack(s.racks[i], base_seed + 1000u * std::uint32_t(i));
  for (std::size_t i = 0; i < s.obstacles.size(); ++i)
    add_obstacle(s.obstacles[i], base_seed + 77777u + 613u * std::uint32_t(i));
}

void World::add_rack(const RackSpec& r, std::uint32_t seed) {
  Random rng(mix64(seed));
  SceneObject o;
  o.id = next_id_++;
  o.cls = ObjectClass::kStructure;
  o.kind = "rack";
  static_objects_.push_back(o);
  const auto obj = std::uint32_t(static_objects_.size() - 1);
  const std::uint16_t upright = material(Pattern::kUpright, {0.08f, 0.15f, 0.45f}, {}, 1.0f, 0.06f);
  const std::uint16_t beam = material(Pattern::kMetal, {0.85f, 0.32f, 0.04f}, {}, 1.0f, 0.06f);
  const std::uint16_t deck =
      material(Pattern::kMesh, {0.45f, 0.45f, 0.47f}, {0.05f, 0.05f, 0.05f}, 0.1f);
  const std::uint16_t wood = material(Pattern::kWood, {0.5f, 0.4f, 0.26f}, {0.05f, 0.04f, 0.03f});
  const std::uint16_t loads[4] = {
      material(Pattern::kCardboard, {0.47f, 0.33f, 0.18f}),
      material(Pattern::kWrap, {0.42f, 0.31f, 0.18f}, {0.2f, 0.15f, 0.1f}, 0.4f),
      material(Pattern::kWrap, {0.6f, 0.6f, 0.62f}, {0.3f, 0.3f, 0.32f}, 0.3f),
      material(Pattern::kPlain, {0.12f, 0.25f, 0.45f}, {}, 1.0f, 0.15f)};
  Parts parts(obj, seed);
  const float L = float(r.length), D = float(r.depth), H = float(r.height);
  const int bays = std::max(1, int(std::lround(r.length / r.bay_length)));
  const float bay = L / float(bays);
  const float spacing = H / float(r.levels);
  // Uprights at every bay boundary, front and back, tied by a top brace.
  for (int b = 0; b <= bays; ++b) {
    const float x = std::clamp(float(b) * bay, 0.045f, L - 0.045f);
    for (float y : {0.045f, D - 0.045f}) parts.box({x, y, H / 2}, {0.045f, 0.045f, H / 2}, upright);
    parts.box({x, D / 2, H - 0.03f}, {0.025f, D / 2 - 0.09f, 0.03f}, upright);
  }
  for (int level = 0; level < r.levels; ++level) {
    const float z = float(level) * spacing;
    for (int b = 0; b < bays; ++b) {
      const float x0 = float(b) * bay;
      if (level > 0) {
        for (float y : {0.03f, D - 0.03f})
          parts.box({x0 + bay / 2, y, z - 0.06f}, {bay / 2 - 0.045f, 0.03f, 0.06f}, beam);
        parts.box({x0 + bay / 2, D / 2, z - 0.01f}, {bay / 2 - 0.05f, D / 2 - 0.06f, 0.01f}, deck);
      }
      // Pallet slots (EUR pallets, 0.8 m wide along the beam).
      const int slots = std::max(1, int((bay - 0.1f) / 0.9f));
      const float slot_w = (bay - 0.1f) / float(slots);
      for (int k = 0; k < slots; ++k) {
        if (!rng.chance(r.fill)) continue;
        const float cx = x0 + 0.05f + (float(k) + 0.5f) * slot_w + float(rng.uniform(-0.03, 0.03));
        const float pd = std::min(1.2f, D - 0.1f) / 2;
        parts.box({cx, D / 2, z + 0.072f}, {0.4f, pd, 0.072f}, wood);
        const float max_h = spacing - 0.144f - 0.18f;
        if (max_h < 0.15f) continue;
        const float lh = float(rng.uniform(0.45, 1.0)) * max_h;
        const float shrink = float(rng.uniform(0.0, 0.05));
        parts.box({cx, D / 2, z + 0.144f + lh / 2}, {0.39f - shrink, pd - 0.01f - shrink, lh / 2},
                  loads[rng.integer(0, 3)]);
      }
    }
  }
  const float yaw = float(r.yaw_deg * kPi / 180);
  static_objects_[obj].cuboid =
      parts.place({float(r.start[0]), float(r.start[1]), 0}, yaw, static_prims_);
}

void World::add_obstacle(const ObstacleSpec& spec, std::uint32_t seed) {
  Random rng(mix64(seed));
  SceneObject o;
  o.id = next_id_++;
  o.kind = spec.type;
  static_objects_.push_back(o);
  const auto obj = std::uint32_t(static_objects_.size() - 1);
  Parts parts(obj, seed);
  const std::uint16_t wood = material(Pattern::kWood, {0.52f, 0.42f, 0.28f}, {0.05f, 0.04f, 0.03f});
  auto carton = [&] {
    const float tone = float(rng.uniform(0.8, 1.15));
    return material(Pattern::kCardboard, V3{0.47f, 0.33f, 0.18f} * tone);
  };
  auto pallet = [&](float z) {
    parts.box({0, 0, z + 0.133f}, {0.6f, 0.4f, 0.011f}, wood);
    for (float y : {-0.35f, 0.0f, 0.35f})
      parts.box({0, y, z + 0.061f}, {0.6f, 0.05f, 0.061f}, wood);
  };
  const std::string& t = spec.type;
  if (t == "pallet") {
    for (int i = 0; i < spec.stack; ++i) pallet(0.144f * float(i));
  } else if (t == "loaded_pallet") {
    pallet(0);
    const float h = float(rng.uniform(0.6, 1.5));
    if (rng.chance(0.5)) {
      parts.box({0, 0, 0.144f + h / 2}, {0.59f, 0.39f, h / 2},
                material(Pattern::kWrap, V3{0.44f, 0.32f, 0.19f} * float(rng.uniform(0.8, 1.3)),
                         {0.2f, 0.15f, 0.1f}, float(rng.uniform(0.25, 0.45))));
    } else {
      const int layers = std::max(1, int(h / 0.3f));
      for (int l = 0; l < layers; ++l)
        for (int i = 0; i < 3; ++i)
          for (int j = 0; j < 2; ++j)
            parts.box({-0.4f + 0.4f * float(i), -0.2f + 0.4f * float(j),
                       0.144f + 0.15f + 0.3f * float(l)},
                      {0.195f, 0.195f, 0.148f}, carton(), float(rng.uniform(-0.03, 0.03)));
    }
  } else if (t == "boxes") {
    float z = 0;
    for (int l = 0; l < spec.stack; ++l) {
      const float bh = float(rng.uniform(0.2, 0.4));
      for (int i = 0; i < 2; ++i)
        for (int j = 0; j < 2; ++j) {
          if (l > 0 && rng.chance(0.2)) continue;
          parts.box({-0.22f + 0.44f * float(i) + float(rng.uniform(-0.02, 0.02)),
                     -0.17f + 0.34f * float(j) + float(rng.uniform(-0.02, 0.02)), z + bh / 2},
                    {0.21f, 0.16f, bh / 2}, carton(), float(rng.uniform(-0.08, 0.08)));
        }
      z += bh;
    }
  } else if (t == "box") {
    const float l = float(rng.uniform(0.3, 0.6)), w = float(rng.uniform(0.25, 0.45)),
                h = float(rng.uniform(0.2, 0.45));
    parts.box({0, 0, h / 2}, {l / 2, w / 2, h / 2}, carton());
  } else if (t == "barrel") {
    const V3 c = rng.chance(0.5)
                     ? V3{0.08f, 0.15f, 0.45f}
                     : (rng.chance(0.5) ? V3{0.05f, 0.05f, 0.05f} : V3{0.1f, 0.3f, 0.1f});
    parts.add(make_cylinder({0, 0, 0.44f}, 0.29f, 0.44f),
              material(Pattern::kRibbed, c, {}, 1.0f, 0.1f));
  } else if (t == "cone") {
    const std::uint16_t m =
        material(Pattern::kCone, {0.85f, 0.25f, 0.03f}, {0.85f, 0.85f, 0.85f}, 1.0f, 0.04f);
    parts.box({0, 0, 0.015f}, {0.18f, 0.18f, 0.015f},
              material(Pattern::kPlain, {0.1f, 0.1f, 0.1f}, {}, 1.0f, 0.1f));
    parts.add(make_cone({0, 0, 0.24f}, 0.13f, 0.025f, 0.21f), m);
  } else if (t == "bin") {
    const std::uint16_t m =
        material(Pattern::kPlain, rng.chance(0.5) ? V3{0.05f, 0.2f, 0.08f} : V3{0.1f, 0.1f, 0.12f},
                 {}, 1.0f, 0.1f);
    parts.box({0, 0, 0.5f}, {0.36f, 0.29f, 0.5f}, m);
    parts.box({-0.02f, 0, 1.02f}, {0.4f, 0.31f, 0.025f}, m);
  } else if (t == "crate") {
    const std::uint16_t m =
        material(Pattern::kMesh, rng.chance(0.5) ? V3{0.1f, 0.25f, 0.55f} : V3{0.6f, 0.1f, 0.08f},
                 {0.04f, 0.04f, 0.04f}, 0.05f);
    for (int i = 0; i < spec.stack; ++i)
      parts.box({0, 0, 0.16f + 0.32f * float(i)}, {0.3f, 0.2f, 0.155f}, m);
  } else {  // bag
    parts.add(make_ellipsoid({0, 0, 0.1f}, {0.35f, 0.22f, 0.11f}),
              material(Pattern::kPlain, {0.55f, 0.52f, 0.45f}, {}, 1.0f, 0.2f));
  }
  const float yaw = float(spec.yaw_deg * kPi / 180);
  SceneObject& so = static_objects_[obj];
  so.cuboid = parts.place({float(spec.at[0]), float(spec.at[1]), 0}, yaw, static_prims_);
  so.cls = obstacle_class(so.cuboid.size.z());
}

void World::make_board_poses(const Rig& rig) {
  const BoardSpec& b = scenario_.board;
  Random rng(mix64(std::uint64_t(scenario_.seed) ^ 0xb0a4dull));
  const double sq = b.square_m;
  const double half_w = 0.5 * (b.cols + 3) * sq, half_h = 0.5 * (b.rows + 3) * sq;
  const Eigen::Vector3d mid = 0.5 * (rig.left().vehicle_from_camera.translation() +
                                     rig.right().vehicle_from_camera.translation());
  const EgoBody& body = rig.body();
  const double max_angle = b.max_angle_deg * kPi / 180;
  for (int tries = 0; tries < 200000 && int(board_poses_.size()) < b.poses; ++tries) {
    const double dist = rng.uniform(1.3, 2.6);
    const double alpha = rng.uniform(0, 0.9 * max_angle), azim = rng.uniform(0, 2 * kPi);
    const Eigen::Vector3d dir(std::sin(alpha) * std::cos(azim), std::sin(alpha) * std::sin(azim),
                              -std::cos(alpha));
    const Eigen::Vector3d c = mid + dist * dir;
    // Face the rig, tilted by up to 40 degrees, spun about the normal at random.
    const Eigen::Vector3d to_rig = -dir;
    Eigen::Vector3d axis = to_rig.unitOrthogonal();
    axis = Eigen::AngleAxisd(rng.uniform(0, 2 * kPi), to_rig) * axis;
    const Eigen::Vector3d normal = Eigen::AngleAxisd(rng.uniform(0, 0.7), axis) * to_rig;
    Eigen::Vector3d x = normal.unitOrthogonal();
    x = Eigen::AngleAxisd(rng.uniform(0, 2 * kPi), normal) * x;
    Eigen::Matrix3d rot;  // vehicle_from_board: columns are the board's axes
    rot.col(2) = normal;
    rot.col(0) = x;
    rot.col(1) = normal.cross(x);
    const Rigid3 vehicle_from_board(rot, c);
    bool ok = true;
    for (int i = 0; i < 4 && ok; ++i) {
      const Eigen::Vector3d corner =
          vehicle_from_board *
          Eigen::Vector3d((i & 1 ? 1 : -1) * half_w, (i & 2 ? 1 : -1) * half_h, 0);
      if (corner.z() < 0.3) ok = false;
      // Clear of the ego body (with a margin), so nothing occludes the board.
      const Eigen::Vector3d rel = corner - body.center;
      if (std::fabs(rel.x()) < body.size.x() / 2 + 0.3 &&
          std::fabs(rel.y()) < body.size.y() / 2 + 0.3 &&
          corner.z() < body.center.z() + body.size.z() / 2 + 0.3)
        ok = false;
      for (Side side : {Side::kLeft, Side::kRight}) {
        const RigCamera& cam = rig.camera(side);
        const Eigen::Vector3d pc = cam.vehicle_from_camera.inverse() * corner;
        if (std::atan2(pc.head<2>().norm(), pc.z()) > max_angle) ok = false;
        // Seen from the front, not too obliquely.
        const Eigen::Vector3d view = (cam.vehicle_from_camera.translation() - corner).normalized();
        if (view.dot(normal) < std::cos(65.0 * kPi / 180)) ok = false;
      }
    }
    if (ok) board_poses_.push_back(vehicle_from_board);
  }
  if (int(board_poses_.size()) < b.poses)
    throw Error(scenario_.source_file, "board",
                "a board that fits the cameras' view in " + std::to_string(b.poses) +
                    " poses (smaller squares?)");
}

void World::bake_floor_shadows() {
  // Static things never move, so their shadows on the floor are computed once: one shadow ray a
  // 4 cm texel, bilinear lookups give soft edges. Moving things cast theirs at render time.
  Bvh bvh;
  bvh.build(static_prims_);
  const float hx = float(scenario_.floor.size[0] / 2), hy = float(scenario_.floor.size[1] / 2);
  shadow_nx_ = int(std::ceil(2 * hx / shadow_cell_)) + 1;
  shadow_ny_ = int(std::ceil(2 * hy / shadow_cell_)) + 1;
  shadow_x0_ = -hx;
  shadow_y0_ = -hy;
  shadow_u_end_ = float(shadow_nx_ - 1);
  shadow_v_end_ = float(shadow_ny_ - 1);
  floor_shadow_.assign(std::size_t(shadow_nx_) * std::size_t(shadow_ny_), 0.0f);
  // Static primitives get one shadow value each, averaged over points just above their top:
  // the lower shelves of a rack sit in the shade of the upper ones. Rays for every pixel of every
  // rack would cost more than the rest of the frame together.
  ThreadPool::shared().parallel_for(0, static_prims_.size(), [&](std::size_t b, std::size_t e) {
    for (std::size_t k = b; k < e; ++k) {
      Primitive& prim = static_prims_[k];
      const Aabb box = bounds(prim);
      const V3 c = box.center(), ext = (box.hi - box.lo) * 0.5f;
      int shadowed = 0, n = 0;
      for (float fx : {-0.6f, 0.0f, 0.6f})
        for (float fy : {-0.6f, 0.0f, 0.6f}) {
          const V3 p{c.x + fx * ext.x, c.y + fy * ext.y, box.hi.z + 2e-3f};
          const LampLight l = lamps(p, {0, 0, 1});
          ++n;
          if (l.best > 0 && bvh.any(p, l.best_dir, 1e-4f, 1.0f)) ++shadowed;
        }
      prim.shadow = float(shadowed) / float(n);
    }
  });
  ThreadPool::shared().parallel_for(
      0, std::size_t(shadow_ny_),
      [&](std::size_t j0, std::size_t j1) {
        for (std::size_t j = j0; j < j1; ++j)
          for (int i = 0; i < shadow_nx_; ++i) {
            const V3 p{shadow_x0_ + float(i) * shadow_cell_, shadow_y0_ + float(j) * shadow_cell_,
                       0};
            const LampLight l = lamps(p, {0, 0, 1});
            if (l.best > 0 && bvh.any(p + V3{0, 0, 2e-3f}, l.best_dir, 1e-4f, 1.0f))
              floor_shadow_[j * std::size_t(shadow_nx_) + std::size_t(i)] = 1.0f;
          }
      },
      std::size_t(std::max(1, shadow_ny_ / 16)));
}

Scene::LampsInSight World::lamps_in_sight(float x0, float y0, int layers) const {
  // The segments from the cell to a lamp lie in their convex hull, which eight boxes along the way
  // cover (a box moved towards a point sweeps the box spanned by its two ends), each tested
  // against the static primitives' bounds. A centimetre of margin covers the shadow ray's offset
  // from the surface and rounding.
  constexpr float c = Scene::kMovingCell, margin = 0.01f;
  constexpr int kHullBoxes = 8;
  const V3 pad{margin, margin, margin};
  // The lamp cell of a coordinate, as World::lamps picks it.
  auto lamp_cell = [](float v, float o, float d, int n) {
    return std::clamp(int(std::floor((v - o) / d)), 0, std::max(0, n - 2));
  };
  Scene::LampsInSight sight;
  sight.i0 = lamp_cell(x0, lamp_origin_.x, lamp_dx_, lamp_nx_);
  sight.j0 = lamp_cell(y0, lamp_origin_.y, lamp_dy_, lamp_ny_);
  const int i1 = std::min(
      {sight.i0 + 3, lamp_cell(x0 + c, lamp_origin_.x, lamp_dx_, lamp_nx_) + 1, lamp_nx_ - 1});
  const int j1 = std::min(
      {sight.j0 + 3, lamp_cell(y0 + c, lamp_origin_.y, lamp_dy_, lamp_ny_) + 1, lamp_ny_ - 1});
  for (int layer = 0; layer < layers; ++layer) {
    const float z0 = float(layer) * Scene::kSightLayer;
    const Aabb from{V3{x0, y0, z0} - pad, V3{x0 + c, y0 + c, z0 + Scene::kSightLayer} + pad};
    for (int lj = sight.j0; lj <= j1; ++lj)
      for (int li = sight.i0; li <= i1; ++li) {
        const V3 lamp{lamp_origin_.x + float(li) * lamp_dx_, lamp_origin_.y + float(lj) * lamp_dy_,
                      lamp_origin_.z};
        auto swept = [&](float t) {
          return Aabb{from.lo * (1 - t) + (lamp - pad) * t, from.hi * (1 - t) + (lamp + pad) * t};
        };
        bool clear = true;
        for (int b = 0; b < kHullBoxes && clear; ++b) {
          Aabb hull = swept(float(b) / kHullBoxes);
          hull.grow(swept(float(b + 1) / kHullBoxes));
          clear = !static_bvh_->may_overlap(hull);
        }
        if (clear)
          sight.bits |= std::uint64_t(1) << (16 * layer + 4 * (lj - sight.j0) + (li - sight.i0));
      }
  }
  return sight;
}

Rigid3 World::world_from_vehicle(double t) const {
  const Path::State st = ego_path_.at(t);
  return Rigid3::from_axis_angle(Eigen::Vector3d::UnitZ(), st.heading + ego_heading_offset_,
                                 Eigen::Vector3d(st.position.x(), st.position.y(), 0));
}

Eigen::Vector2d World::ego_velocity(double t) const {
  constexpr double dt = 1e-3;
  return (ego_path_.at(t + dt).position - ego_path_.at(t - dt).position) / (2 * dt);
}

void World::build(double t, Scene& out) const {
  out.objects = static_objects_;
  std::vector<Primitive> prims;  // what moves
  out.world_from_vehicle = world_from_vehicle(t);
  constexpr double dt = 1e-3;
  for (const Pedestrian& p : peds_) {
    const Path::State st = p.path.at(t);
    SceneObject o;
    o.id = p.id;
    o.cls = ObjectClass::kPedestrian;
    o.kind = "pedestrian";
    o.velocity = (p.path.at(t + dt).position - p.path.at(t - dt).position) / (2 * dt);
    out.objects.push_back(o);
    Parts parts(std::uint32_t(out.objects.size() - 1), p.seed);
    // The gait advances with the distance walked (feet do not slide) and fades in and out.
    const double stride = 1.25 * (p.height / 1.75) * std::clamp(0.7 + 0.35 * st.speed, 0.8, 1.3);
    const double gait = std::clamp(st.speed / 1.0, 0.0, 1.0);
    build_pedestrian(p, p.phase0 + 2 * kPi * st.distance / stride, gait, parts);
    out.objects.back().cuboid =
        parts.place({float(st.position.x()), float(st.position.y()), 0}, float(st.heading), prims);
  }
  for (const Agv& a : agvs_) {
    const Path::State st = a.path.at(t);
    SceneObject o;
    o.id = a.id;
    o.cls = ObjectClass::kAgv;
    o.kind = a.type;
    o.velocity = (a.path.at(t + dt).position - a.path.at(t - dt).position) / (2 * dt);
    out.objects.push_back(o);
    Parts parts(std::uint32_t(out.objects.size() - 1), a.seed);
    build_agv(a, parts);
    out.objects.back().cuboid =
        parts.place({float(st.position.x()), float(st.position.y()), 0}, float(st.heading), prims);
  }
  const Eigen::Matrix3d wr = out.world_from_vehicle.rotation();
  auto object_from_world = [](const Eigen::Matrix3d& world_from_object) {
    M3 m;  // rows = the object's axes in the world
    m.r0 = v3(world_from_object.col(0));
    m.r1 = v3(world_from_object.col(1));
    m.r2 = v3(world_from_object.col(2));
    return m;
  };
  const double ego_yaw = std::atan2(wr(1, 0), wr(0, 0));
  // The ego body, in the vehicle frame.
  const EgoBody& body = rig_.body();
  if (body.size.minCoeff() > 0) {
    SceneObject o;
    o.id = kEgoInstance;
    o.cls = ObjectClass::kStructure;
    o.kind = "ego";
    o.ground_truth = false;
    out.objects.push_back(o);
    Parts parts(std::uint32_t(out.objects.size() - 1), 4242);
    parts.add(make_box(v3(body.center), v3(body.size / 2)), ego_material_);
    out.objects.back().cuboid = parts.place(v3(out.world_from_vehicle.translation()),
                                            object_from_world(wr), float(ego_yaw), prims);
  }
  if (!board_poses_.empty()) {
    const int frame = int(std::lround(t * scenario_.frame_rate_hz));
    const Rigid3 world_from_board =
        out.world_from_vehicle * board_poses_[std::size_t(frame) % board_poses_.size()];
    SceneObject o;
    o.id = next_id_;
    o.cls = ObjectClass::kStructure;
    o.kind = "board";
    o.ground_truth = false;
    out.objects.push_back(o);
    Parts parts(std::uint32_t(out.objects.size() - 1), 1);
    const float sq = float(scenario_.board.square_m);
    parts.add(make_box({0, 0, -0.005f}, {0.5f * float(scenario_.board.cols + 3) * sq,
                                         0.5f * float(scenario_.board.rows + 3) * sq, 0.005f}),
              board_material_);
    const Eigen::Matrix3d r = world_from_board.rotation();
    parts.place(v3(world_from_board.translation()), object_from_world(r), 0, prims);
    out.objects.back().cuboid = Cuboid{};
  }
  // Where moving things can shade: their footprints grown by how far a shadow reaches from the
  // brightest of the four lamps around a point (at most a lamp cell's diagonal away).
  {
    const float hx = float(scenario_.floor.size[0] / 2), hy = float(scenario_.floor.size[1] / 2);
    out.cells_x0 = -hx - 1;
    out.cells_y0 = -hy - 1;
    out.cells_nx = int(std::ceil(2 * hx)) + 2;
    out.cells_ny = int(std::ceil(2 * hy)) + 2;
    out.shadow_cells.assign(std::size_t(out.cells_nx) * std::size_t(out.cells_ny), 0);
    const float lamp_h = lamp_origin_.z, reach_xy = std::hypot(lamp_dx_, lamp_dy_);
    for (const Primitive& prim : prims) {
      const Aabb b = bounds(prim);
      const float top = std::min(b.hi.z, lamp_h - 0.5f);
      const float grow = reach_xy * std::max(0.0f, top) / (lamp_h - top) + 0.5f;
      const int i0 = std::max(0, int(std::floor(b.lo.x - grow - out.cells_x0)));
      const int i1 = std::min(out.cells_nx - 1, int(std::floor(b.hi.x + grow - out.cells_x0)));
      const int j0 = std::max(0, int(std::floor(b.lo.y - grow - out.cells_y0)));
      const int j1 = std::min(out.cells_ny - 1, int(std::floor(b.hi.y + grow - out.cells_y0)));
      for (int j = j0; j <= j1; ++j)
        for (int i = i0; i <= i1; ++i)
          out.shadow_cells[std::size_t(j) * std::size_t(out.cells_nx) + std::size_t(i)] = 1;
    }
  }
  {
    constexpr float c = Scene::kMovingCell, pad = Scene::kMovingPad;
    out.moving_nx = int(std::ceil(float(out.cells_nx) / c)) + 1;
    out.moving_ny = int(std::ceil(float(out.cells_ny) / c)) + 1;
    out.moving_cells.assign(std::size_t(out.moving_nx) * std::size_t(out.moving_ny), 0);
    out.moving_top = -1e30f;
    for (const Primitive& prim : prims) {
      const Aabb b = bounds(prim);
      out.moving_top = std::max(out.moving_top, b.hi.z + pad);
      auto cell = [c](float v, int n) { return std::clamp(int(std::floor(v / c)), 0, n - 1); };
      const int i0 = cell(b.lo.x - pad - out.cells_x0, out.moving_nx);
      const int i1 = cell(b.hi.x + pad - out.cells_x0, out.moving_nx);
      const int j0 = cell(b.lo.y - pad - out.cells_y0, out.moving_ny);
      const int j1 = cell(b.hi.y + pad - out.cells_y0, out.moving_ny);
      for (int j = j0; j <= j1; ++j)
        for (int i = i0; i <= i1; ++i)
          out.moving_cells[std::size_t(j) * std::size_t(out.moving_nx) + std::size_t(i)] = 1;
    }
    if (prims.empty()) out.moving_cells.clear();
  }
  // Which lamps each cell under moving things sees past the static geometry.
  out.lamps_in_sight.clear();
  if (scenario_.lighting.shadows && !out.moving_cells.empty() && static_bvh_) {
    out.lamp_x0 = lamp_origin_.x;
    out.lamp_y0 = lamp_origin_.y;
    out.lamp_dx = lamp_dx_;
    out.lamp_dy = lamp_dy_;
    out.lamps_in_sight.assign(std::size_t(out.moving_nx) * std::size_t(out.moving_ny), {});
    const int layers =
        std::clamp(int(std::ceil(out.moving_top / Scene::kSightLayer)), 0, Scene::kSightLayers);
    // On the pool, rows of cells: the frame's serial part stays small.
    ThreadPool::shared().parallel_for(
        0, std::size_t(out.moving_ny),
        [&](std::size_t j0, std::size_t j1) {
          for (std::size_t j = j0; j < j1; ++j)
            for (int i = 0; i < out.moving_nx; ++i) {
              const std::size_t k = j * std::size_t(out.moving_nx) + std::size_t(i);
              if (out.moving_cells[k])
                out.lamps_in_sight[k] =
                    lamps_in_sight(out.cells_x0 + float(i) * Scene::kMovingCell,
                                   out.cells_y0 + float(j) * Scene::kMovingCell, layers);
            }
        },
        16);
  }
  out.dynamic_bvh.build(std::move(prims));
  out.static_bvh = static_bvh_;
  const std::vector<Primitive>& fixed = static_bvh_->prims();
  const std::vector<Primitive>& moving = out.dynamic_bvh.prims();
  out.prims.clear();
  out.prims.reserve(fixed.size() + moving.size());
  out.prims.insert(out.prims.end(), fixed.begin(), fixed.end());
  out.prims.insert(out.prims.end(), moving.begin(), moving.end());
  out.prim_instance.resize(out.prims.size());
  for (std::size_t i = 0; i < out.prims.size(); ++i)
    out.prim_instance[i] = out.objects[out.prims[i].object].id;
}

}  // namespace omni::sim
