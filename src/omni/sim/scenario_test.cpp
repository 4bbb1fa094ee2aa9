#include "omni/sim/scenario.hpp"

#include <gtest/gtest.h>

#include <algorithm>

#include "omni/core/error.hpp"

namespace omni::sim {
namespace {

// The message of the omni::Error that parsing `yaml` throws ("" when it does not throw).
std::string parse_error(const std::string& yaml) {
  try {
    parse_scenario(yaml, "bad.yaml");
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(Scenario, BuiltinScenariosLoadAndCheck) {
  const auto names = builtin_scenarios();
  for (const char* n : {"warehouse-basic", "warehouse-busy", "occlusion", "calibration-board"}) {
    EXPECT_NE(std::find(names.begin(), names.end(), n), names.end()) << n;
    const Scenario s = load_scenario(n);
    EXPECT_EQ(s.name, n);
    EXPECT_GT(s.frame_count(), 0);
  }
  EXPECT_TRUE(load_scenario("calibration-board").board.enabled);
  EXPECT_GT(load_scenario("warehouse-busy").ego.speed, 0);
  EXPECT_EQ(load_scenario("warehouse-basic").ego.speed, 0);
}

TEST(Scenario, UnknownKeyNamesTheFieldAndLine) {
  const std::string msg = parse_error("name: x\nfloor:\n  size: [10, 10]\n  colour: red\n");
  EXPECT_NE(msg.find("bad.yaml:4"), std::string::npos) << msg;
  EXPECT_NE(msg.find("floor.colour"), std::string::npos) << msg;
  EXPECT_NE(msg.find("unknown key"), std::string::npos) << msg;
}

TEST(Scenario, WrongTypeNamesTheField) {
  const std::string msg = parse_error("pedestrians:\n  - waypoints: [[0, 0]]\n    speed: fast\n");
  EXPECT_NE(msg.find("pedestrians[0].speed"), std::string::npos) << msg;
  EXPECT_NE(msg.find("a number"), std::string::npos) << msg;
  EXPECT_NE(msg.find("bad.yaml:3"), std::string::npos) << msg;
}

TEST(Scenario, WaypointOutsideTheFloorIsAnError) {
  const std::string msg = parse_error(
      "floor: {size: [20, 10]}\n"
      "pedestrians:\n"
      "  - waypoints: [[0, 0],\n"
      "                [30, 0]]\n");
  EXPECT_NE(msg.find("pedestrians[0].waypoints[1]"), std::string::npos) << msg;
  EXPECT_NE(msg.find("on the floor"), std::string::npos) << msg;
  EXPECT_NE(msg.find("bad.yaml:4"), std::string::npos) << msg;
}

TEST(Scenario, NegativeSpeedIsAnError) {
  std::string msg = parse_error("agvs:\n  - {waypoints: [[0, 0], [5, 0]], speed: -1}\n");
  EXPECT_NE(msg.find("agvs[0].speed"), std::string::npos) << msg;
  EXPECT_NE(msg.find(">= 0"), std::string::npos) << msg;
  msg = parse_error("ego: {waypoints: [[0, 0]], speed: -0.5}\n");
  EXPECT_NE(msg.find("ego.speed"), std::string::npos) << msg;
}

TEST(Scenario, OtherBadValuesNameTheirField) {
  EXPECT_NE(parse_error("obstacles:\n  - {type: piano}\n").find("obstacles[0].type"),
            std::string::npos);
  EXPECT_NE(parse_error("pedestrians:\n  - {waypoints: []}\n").find("pedestrians[0].waypoints"),
            std::string::npos);
  EXPECT_NE(parse_error("sensor: {noise_sigma: -1}\n").find("sensor.noise_sigma"),
            std::string::npos);
  EXPECT_NE(parse_error("floor: [1, 2]\n").find("floor"), std::string::npos);
  EXPECT_NE(parse_error("name: [unclosed\n").find("valid YAML"), std::string::npos);
  EXPECT_THROW(load_scenario("no-such-scenario"), Error);
}

TEST(Scenario, YamlRoundTrip) {
  const Scenario a = load_scenario("warehouse-busy");
  const std::string yaml = scenario_to_yaml(a);
  const Scenario b = parse_scenario(yaml, "dump.yaml");
  EXPECT_EQ(scenario_to_yaml(b), yaml);
  EXPECT_EQ(b.pedestrians.size(), a.pedestrians.size());
}

TEST(Scenario, RandomScenariosAreValidAndDeterministic) {
  for (std::int64_t seed : {1, 2, 3, 17, 1234}) {
    const Scenario a = random_scenario(seed), b = random_scenario(seed);
    EXPECT_EQ(scenario_to_yaml(a), scenario_to_yaml(b));
    EXPECT_NO_THROW(parse_scenario(scenario_to_yaml(a), "random.yaml")) << seed;
    EXPECT_FALSE(a.racks.empty());
  }
  EXPECT_NE(scenario_to_yaml(random_scenario(1)), scenario_to_yaml(random_scenario(2)));
}

}  // namespace
}  // namespace omni::sim
