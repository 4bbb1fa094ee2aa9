// Scenario files that must be clear errors (issue 14): too many people for the renderer's 16-bit
// material numbers, frame counts without bound, and YAML that would allocate without bound.
#include <gtest/gtest.h>

#include "omni/core/error.hpp"
#include "omni/sim/scenario.hpp"

namespace omni::sim {
namespace {

std::string parse_error(const std::string& yaml) {
  try {
    parse_scenario(yaml, "s.yaml");
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

// `simulate` with more than about 8,800 people failed with "internal error ...
// materials_.size() < 65535" and exit 3.
TEST(ScenarioLimits, TooManyPeopleIsAnErrorWhenRead) {
  std::string yaml = "floor: {size: [40, 30]}\npedestrians:\n";
  for (int i = 0; i < 1801; ++i) yaml += "  - {waypoints: [[0, 0]], group: 5}\n";
  const std::string e = parse_error(yaml);
  EXPECT_NE(e.find("s.yaml:3"), std::string::npos) << e;
  EXPECT_NE(e.find("at most 4000 people"), std::string::npos) << e;
  EXPECT_NE(e.find("9005"), std::string::npos) << e;
}

TEST(ScenarioLimits, FrameCountIsBounded) {
  const std::string e = parse_error("frame_rate_hz: 200\nduration_s: 36000\n");
  EXPECT_NE(e.find("at most 1000000 frames"), std::string::npos) << e;
  EXPECT_EQ(parse_error("frame_rate_hz: 10\nduration_s: 100\n"), "");
}

TEST(ScenarioLimits, AliasBombDuplicateKeysAndSecondDocumentAreErrors) {
  std::string bomb = "a0: &a0 [[0, 0], [0, 0], [0, 0], [0, 0], [0, 0], [0, 0], [0, 0]]\n";
  for (int i = 1; i < 9; ++i) {
    const std::string n = std::to_string(i), p = std::to_string(i - 1);
    bomb.append("a").append(n).append(": &a").append(n).append(" [*a").append(p);
    for (int k = 0; k < 9; ++k) bomb.append(", *a").append(p);
    bomb.append("]\n");
  }
  EXPECT_NE(parse_error(bomb).find("aliases expanded"), std::string::npos);
  EXPECT_NE(parse_error("seed: 1\nseed: 2\n").find("'seed' a second time"), std::string::npos);
  EXPECT_NE(parse_error("seed: 1\n---\nseed: 2\n").find("a single YAML document"),
            std::string::npos);
  EXPECT_NE(parse_error("name: " + std::string(50'000, '[')).find("nesting of at most"),
            std::string::npos);
}

}  // namespace
}  // namespace omni::sim
