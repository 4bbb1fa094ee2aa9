#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "omni/core/error.hpp"
#include "omni/sim/scenario.hpp"
#include "omni/sim/world.hpp"

namespace omni::sim {
namespace {

// The situations generator 2 promises (docs/scenarios.md, "Random scenes"), counted over seeds.
struct Coverage {
  int narrow_aisles = 0, ego_in_aisle = 0, standing = 0, forwards = 0, reversing = 0, turning = 0;
  int pickers = 0, near_vehicle = 0, groups = 0, small_obstacles = 0, dark = 0, bright = 0;
  int low_texture = 0, high_texture = 0, noisy = 0;
};

double distance_to_rack_face(const Scenario& s, const Point2& p) {
  double best = 1e9;
  for (const RackSpec& r : s.racks) {
    if (p[0] < r.start[0] || p[0] > r.start[0] + r.length) continue;
    for (double y : {r.start[1], r.start[1] + r.depth}) best = std::min(best, std::fabs(p[1] - y));
  }
  return best;
}

TEST(RandomScenario, GeneratorTwoCoversTheWarehouseSituations) {
  Coverage c;
  const int n = 60;
  const Rig rig = default_forklift_rig();
  for (int seed = 1; seed <= n; ++seed) {
    const Scenario s = random_scenario(seed, 2);
    ASSERT_NO_THROW(s.check()) << seed;
    // Aisle widths: the gaps between consecutive rack blocks' faces.
    std::vector<double> ys;
    for (const RackSpec& r : s.racks) ys.push_back(r.start[1]);
    std::sort(ys.begin(), ys.end());
    const double depth = s.racks.front().depth;
    bool narrow = false;
    for (std::size_t i = 1; i < ys.size(); ++i) {
      const double gap = ys[i] - ys[i - 1] - depth;
      if (gap > 0.5 && gap < 3.0) narrow = true;
    }
    c.narrow_aisles += narrow;
    const EgoSpec& e = s.ego;
    c.ego_in_aisle += e.waypoints[0][1] > ys.front();
    c.standing += e.waypoints.size() == 1;
    c.turning += e.waypoints.size() == 3;
    c.reversing += e.waypoints.size() == 2 && e.reverse;
    c.forwards += e.waypoints.size() == 2 && !e.reverse;
    // Standing people: at a rack face, or close to the ego's body at the start.
    const Path path(e.waypoints, e.speed, 0, e.loop, e.yaw_deg, true);
    const Path::State st = path.at(0.0);
    const double yaw = st.heading + (e.reverse ? 3.141592653589793 : 0.0);
    const Rigid3 wv = Rigid3::from_axis_angle(Eigen::Vector3d::UnitZ(), yaw,
                                              Eigen::Vector3d(st.position.x(), st.position.y(), 0));
    const Eigen::Vector3d body = rig.body().center;
    bool picker = false, near = false, group = false;
    for (const PedestrianSpec& p : s.pedestrians) {
      group = group || p.group > 1;
      const double d = distance_to_rack_face(s, p.waypoints[0]);
      picker = picker || (d >= 0.3 - 1e-9 && d <= 0.8 + 1e-9);
      if (p.waypoints.size() != 1) continue;
      const Eigen::Vector3d v =
          wv.inverse() * Eigen::Vector3d(p.waypoints[0][0], p.waypoints[0][1], 0);
      const double dx = std::max(0.0, std::fabs(v.x() - body.x()) - rig.body().size.x() / 2);
      const double dy = std::max(0.0, std::fabs(v.y() - body.y()) - rig.body().size.y() / 2);
      near = near || std::hypot(dx, dy) < 1.5 + 0.25;
    }
    c.pickers += picker;
    c.near_vehicle += near;
    c.groups += group;
    c.small_obstacles += std::any_of(s.obstacles.begin(), s.obstacles.end(), [](const auto& o) {
      return o.type == "cone" || o.type == "bag" || o.type == "box";
    });
    c.dark += s.floor.brightness < 0.35;
    c.bright += s.floor.brightness > 0.65;
    c.low_texture += s.floor.texture < 0.5;
    c.high_texture += s.floor.texture > 1.7;
    c.noisy += s.sensor.noise_sigma > 3.0;
  }
  // Each situation in a fair share of the scenes (the distributions are in docs/scenarios.md).
  for (int k : {c.narrow_aisles, c.ego_in_aisle, c.standing, c.forwards, c.pickers, c.near_vehicle,
                c.small_obstacles})
    EXPECT_GE(k, n / 4);
  std::printf("narrow %d in-aisle %d stand %d fwd %d rev %d turn %d pickers %d near %d groups %d "
              "small %d dark %d bright %d low %d high %d noisy %d of %d\n", c.narrow_aisles,
              c.ego_in_aisle, c.standing, c.forwards, c.reversing, c.turning, c.pickers,
              c.near_vehicle, c.groups, c.small_obstacles, c.dark, c.bright, c.low_texture,
              c.high_texture, c.noisy, n);
  for (int k : {c.reversing, c.turning, c.groups, c.dark, c.bright, c.low_texture, c.high_texture,
                c.noisy})
    EXPECT_GE(k, n / 12);
  EXPECT_LT(c.ego_in_aisle, n);  // in the open too
}

TEST(RandomScenario, VersionsAreSeparateAndDeterministic) {
  for (std::int64_t seed : {5, 500, 1000}) {
    EXPECT_EQ(scenario_to_yaml(random_scenario(seed, 2)), scenario_to_yaml(random_scenario(seed)));
    EXPECT_NE(scenario_to_yaml(random_scenario(seed, 1)), scenario_to_yaml(random_scenario(seed, 2)));
    EXPECT_EQ(scenario_to_yaml(random_scenario(seed, 1)), scenario_to_yaml(random_scenario(seed, 1)));
    EXPECT_NO_THROW(parse_scenario(scenario_to_yaml(random_scenario(seed, 2)), "r.yaml"));
  }
  EXPECT_THROW(random_scenario(1, 0), Error);
  EXPECT_THROW(random_scenario(1, kRandomGeneratorLatest + 1), Error);
}

TEST(RandomScenario, GeneratorOneScenesAreUnchanged) {
  // Seed 7 of generator 1 is a held-out scene of the shipped detector (docs/detector.md): its
  // scene must never change. A few of its values, as released.
  const Scenario s = random_scenario(7, 1);
  EXPECT_EQ(s.name, "random-7");
  EXPECT_EQ(s.floor.size[0], 57);
  EXPECT_EQ(s.floor.size[1], 31);
  EXPECT_DOUBLE_EQ(s.floor.brightness, 0.5163430285217124);
  EXPECT_EQ(s.racks.size(), 16u);
  EXPECT_EQ(s.obstacles.size(), 13u);
  EXPECT_EQ(s.agvs.size(), 3u);
  ASSERT_EQ(s.pedestrians.size(), 14u);
  EXPECT_DOUBLE_EQ(s.pedestrians[0].waypoints[0][0], 3.028889649846942);
  EXPECT_DOUBLE_EQ(s.pedestrians[0].waypoints[0][1], -6.329496897180981);
}

TEST(World, AReversingEgoFacesAgainstItsPath) {
  Scenario s;
  s.ego.waypoints = {{-5, 0}, {5, 0}};
  s.ego.speed = 1.0;
  for (bool reverse : {false, true}) {
    s.ego.reverse = reverse;
    const World world(s, default_forklift_rig());
    const Eigen::Vector2d v = world.ego_velocity(1.0);
    const Eigen::Vector3d forward = world.world_from_vehicle(1.0).rotation() * Eigen::Vector3d::UnitX();
    EXPECT_NEAR(v.norm(), 1.0, 1e-6);
    EXPECT_NEAR(forward.head<2>().dot(v), reverse ? -1.0 : 1.0, 1e-6) << reverse;
  }
}

}  // namespace
}  // namespace omni::sim
