#include "omni/io/results.hpp"

#include <gtest/gtest.h>
#include <sys/resource.h>

#include <csignal>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <limits>

#include "omni/core/error.hpp"
#include "omni/core/testing.hpp"

namespace omni {
namespace {

namespace fs = std::filesystem;


fs::path temp_file(const std::string& name) {
  static const fs::path dir = testing::fresh_temp_dir("io_results");
  const fs::path p = dir / name;
  fs::remove(p);
  return p;
}

Obstacle make_obstacle(std::int64_t id, ObjectClass cls, const std::string& source) {
  Obstacle o;
  o.id = id;
  o.cls = cls;
  o.scores = {{"pedestrian", 0.75}, {"agv", 0.125}};
  o.source = source;
  o.cuboid.center = {3.25, -1.5, 0.9};
  o.cuboid.size = {0.5, 0.5, 1.8};
  o.cuboid.yaw = 0.3;
  o.polygon = {{3.0, -1.75}, {3.5, -1.75}, {3.5, -1.25}};
  o.polygon_visible = {1, 0, 1};
  o.velocity = {0.8, -0.1};
  o.track_age = 12;
  return o;
}

void expect_same(const Obstacle& a, const Obstacle& b) {
  EXPECT_EQ(a.id, b.id);
  EXPECT_EQ(a.cls, b.cls);
  EXPECT_EQ(a.scores, b.scores);
  EXPECT_EQ(a.source, b.source);
  EXPECT_EQ(a.cuboid.center, b.cuboid.center);
  EXPECT_EQ(a.cuboid.size, b.cuboid.size);
  EXPECT_EQ(a.cuboid.yaw, b.cuboid.yaw);
  EXPECT_EQ(a.polygon, b.polygon);
  EXPECT_EQ(a.polygon_visible, b.polygon_visible);
  EXPECT_EQ(a.velocity, b.velocity);
  EXPECT_EQ(a.track_age, b.track_age);
}

TEST(Results, ObstaclesRoundTripExactly) {
  const fs::path path = temp_file("roundtrip.jsonl");
  std::vector<ResultFrame> frames(3);
  for (int i = 0; i < 3; ++i) {
    frames[i].frame = i;
    frames[i].timestamp_ns = 100'000'000LL * i + 7;
    frames[i].obstacles = {make_obstacle(1, ObjectClass::kPedestrian, "both")};
    frames[i].hypotheses["dem"] = {make_obstacle(2, ObjectClass::kLargeObstacle, "dem"),
                                   make_obstacle(3, ObjectClass::kSmallObstacle, "dem")};
    frames[i].hypotheses["window"] = {};
  }
  frames[1].obstacles.clear();  // a frame without obstacles is still a line
  {
    ObstaclesWriter w(path);
    for (const ResultFrame& f : frames) w.write(f);
  }
  const std::vector<ResultFrame> back = read_obstacles(path.string());
  ASSERT_EQ(back.size(), 3u);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(back[i].frame, frames[i].frame);
    EXPECT_EQ(back[i].timestamp_ns, frames[i].timestamp_ns);
    ASSERT_EQ(back[i].obstacles.size(), frames[i].obstacles.size());
    for (std::size_t k = 0; k < back[i].obstacles.size(); ++k)
      expect_same(back[i].obstacles[k], frames[i].obstacles[k]);
    ASSERT_EQ(back[i].hypotheses.size(), 2u);
    ASSERT_EQ(back[i].hypotheses.at("dem").size(), 2u);
    expect_same(back[i].hypotheses.at("dem")[1], frames[i].hypotheses.at("dem")[1]);
    EXPECT_TRUE(back[i].hypotheses.at("window").empty());
  }
}

TEST(Results, ClippedAndSplitAreWrittenOnlyWhenSetAndRoundTrip) {
  Obstacle o = make_obstacle(2, ObjectClass::kLargeObstacle, "dem");
  EXPECT_FALSE(to_json(o).contains("clipped"));
  EXPECT_FALSE(obstacle_from_json(to_json(o), "x.jsonl:1", "obstacles[0]").clipped);
  o.clipped = true;
  nlohmann::json j = to_json(o);
  EXPECT_EQ(j["clipped"], true);
  EXPECT_TRUE(obstacle_from_json(j, "x.jsonl:1", "obstacles[0]").clipped);
  EXPECT_FALSE(j.contains("split"));
  o.split = true;
  j = to_json(o);
  EXPECT_EQ(j["split"], true);
  EXPECT_TRUE(obstacle_from_json(j, "x.jsonl:1", "obstacles[0]").split);
  j["split"] = 1;
  try {
    obstacle_from_json(j, "x.jsonl:1", "obstacles[0]");
    FAIL() << "a non-boolean split was accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.field(), "obstacles[0].split");
  }
  j["split"] = true;
  nlohmann::json bad = j;
  bad["clipped"] = 1;
  try {
    obstacle_from_json(bad, "x.jsonl:1", "obstacles[0]");
    FAIL() << "a non-boolean clipped was accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.field(), "obstacles[0].clipped");
  }
}

TEST(Results, WindowFieldsRoundTripAndAreOptional) {
  Obstacle o = make_obstacle(4, ObjectClass::kPedestrian, "window");
  o.window = WindowBox{100.5, 200.25, 260.5, 360.25, 1.375};
  o.ground_fallback = true;
  const nlohmann::json j = to_json(o);
  EXPECT_EQ(j["window"]["box"], nlohmann::json::array({100.5, 200.25, 260.5, 360.25}));
  EXPECT_EQ(j["window"]["score"], 1.375);
  EXPECT_EQ(j["ground_fallback"], true);
  const Obstacle back = obstacle_from_json(j, "x.jsonl:1", "obstacles[0]");
  expect_same(back, o);
  ASSERT_TRUE(back.window.has_value());
  EXPECT_EQ(back.window->x0, 100.5);
  EXPECT_EQ(back.window->y1, 360.25);
  EXPECT_EQ(back.window->score, 1.375);
  EXPECT_TRUE(back.ground_fallback);
  // A DEM obstacle writes neither field and reads back without a window.
  const nlohmann::json d = to_json(make_obstacle(5, ObjectClass::kAgv, "dem"));
  EXPECT_FALSE(d.contains("window"));
  EXPECT_FALSE(d.contains("ground_fallback"));
  EXPECT_FALSE(obstacle_from_json(d, "x.jsonl:1", "obstacles[0]").window.has_value());
  // A malformed box names the field.
  nlohmann::json bad = j;
  bad["window"]["box"] = {1, 2, 3};
  try {
    obstacle_from_json(bad, "x.jsonl:1", "obstacles[0]");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.field(), "obstacles[0].window.box");
  }
}

TEST(Results, WriterFlushesEveryLineAndAppends) {
  const fs::path path = temp_file("flush.jsonl");
  ObstaclesWriter w(path);
  ResultFrame f;
  f.frame = 4;
  w.write(f);
  // Still open: the line must already be on disk (a crash later loses nothing before it).
  EXPECT_EQ(read_obstacles(path.string()).size(), 1u);
  {
    ObstaclesWriter again(path, /*append=*/true);
    f.frame = 5;
    again.write(f);
  }
  const auto back = read_obstacles(path.string());
  ASSERT_EQ(back.size(), 2u);
  EXPECT_EQ(back[1].frame, 5);
}

TEST(Results, MinimalObstacleFillsDefaults) {
  const fs::path path = temp_file("minimal.jsonl");
  std::ofstream(path) << R"({"frame": 0, "timestamp_ns": 0, "obstacles": [], "hypotheses": )"
                      << R"({"dem": [{"id": 0, "class": "large_obstacle", "cuboid": )"
                      << R"({"center": [1, 2, 0.5], "size": [1, 1, 1], "yaw": 0}}]}})"
                      << "\n";
  const auto back = read_obstacles(path.string());
  ASSERT_EQ(back.size(), 1u);
  const Obstacle& o = back[0].hypotheses.at("dem").at(0);
  EXPECT_EQ(o.source, "dem");  // the list it came from
  EXPECT_TRUE(o.polygon.empty());
  EXPECT_EQ(o.track_age, 0);
}

TEST(Results, CorruptLineNamesFileLineAndField) {
  const fs::path path = temp_file("corrupt.jsonl");
  {
    ObstaclesWriter w(path);
    ResultFrame f;
    f.obstacles = {make_obstacle(1, ObjectClass::kAgv, "dem")};
    w.write(f);
  }
  std::ofstream(path, std::ios::app)
      << R"({"frame": 1, "timestamp_ns": 5, "obstacles": [{"id": 1, "class": "tree", )"
      << R"("cuboid": {"center": [0, 0, 0], "size": [1, 1, 1], "yaw": 0}}]})"
      << "\n"
      << R"({"frame": 2, "timestamp_ns": 5, "obst)"
      << "\n";
  try {
    read_obstacles(path.string());
    FAIL() << "no error";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("corrupt.jsonl:2"), std::string::npos) << what;
    EXPECT_NE(what.find("obstacles[0].class"), std::string::npos) << what;
  }
  std::vector<std::string> bad;
  const auto good = read_obstacles(path.string(), &bad);
  EXPECT_EQ(good.size(), 1u);
  ASSERT_EQ(bad.size(), 2u);
  EXPECT_NE(bad[1].find("corrupt.jsonl:3"), std::string::npos) << bad[1];
  EXPECT_THROW(read_obstacles((path.string() + ".missing")), Error);
}

TEST(Results, NaNScoresAndVelocityReadBack) {
  Obstacle o = make_obstacle(1, ObjectClass::kAgv, "dem");
  o.scores["agv"] = std::numeric_limits<double>::quiet_NaN();
  o.velocity = {std::numeric_limits<double>::quiet_NaN(), 0};
  const Obstacle back =
      obstacle_from_json(nlohmann::json::parse(to_json(o).dump()), "f:1", "obstacles[0]");
  EXPECT_TRUE(std::isnan(back.scores.at("agv")));
  EXPECT_TRUE(std::isnan(back.velocity.x()));
  EXPECT_EQ(back.velocity.y(), 0);
}

TEST(Results, TrackingFieldsRoundTrip) {
  Obstacle o = make_obstacle(41, ObjectClass::kPedestrian, "dem");
  o.velocity = {1.25, -0.5};
  o.speed = std::hypot(1.25, -0.5);
  o.heading = std::atan2(-0.5, 1.25);
  o.track_state = "coasting";
  o.motion_source = "icp";
  const nlohmann::json j = nlohmann::json::parse(to_json(o).dump());
  EXPECT_EQ(j.at("track_state"), "coasting");
  EXPECT_EQ(j.at("motion"), "icp");
  const Obstacle back = obstacle_from_json(j, "f:1", "obstacles[0]");
  expect_same(o, back);
  EXPECT_EQ(back.speed, o.speed);
  EXPECT_EQ(back.heading, o.heading);
  EXPECT_EQ(back.track_state, "coasting");
  EXPECT_EQ(back.motion_source, "icp");
  // A new track has no velocity yet: NaN is written as null and reads back as NaN.
  o.velocity.setConstant(std::numeric_limits<double>::quiet_NaN());
  o.speed = o.heading = std::numeric_limits<double>::quiet_NaN();
  o.track_state = "tentative";
  o.motion_source = "none";
  const Obstacle fresh =
      obstacle_from_json(nlohmann::json::parse(to_json(o).dump()), "f:1", "obstacles[0]");
  EXPECT_TRUE(std::isnan(fresh.speed) && std::isnan(fresh.heading) && std::isnan(fresh.velocity.x()));
  EXPECT_EQ(fresh.track_state, "tentative");
  // An untracked hypothesis carries no tracking fields.
  const nlohmann::json h = to_json(make_obstacle(2, ObjectClass::kAgv, "dem"));
  EXPECT_FALSE(h.contains("track_state") || h.contains("speed") || h.contains("motion"));
  nlohmann::json bad = j;
  bad["track_state"] = 3;
  try {
    obstacle_from_json(bad, "f:7", "obstacles[2]");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("obstacles[2].track_state"), std::string::npos) << e.what();
  }
}

TEST(Results, ClassVoteFieldsRoundTripAndAreOptional) {
  Obstacle o = make_obstacle(7, ObjectClass::kPedestrian, "both");
  o.track_state = "confirmed";
  o.frame_class = ObjectClass::kAgv;
  o.class_history = {ObjectClass::kPedestrian, ObjectClass::kAgv, ObjectClass::kSmallObstacle};
  const nlohmann::json j = nlohmann::json::parse(to_json(o).dump());
  EXPECT_EQ(j.at("class"), "pedestrian");
  EXPECT_EQ(j.at("frame_class"), "agv");
  EXPECT_EQ(j.at("class_history"), nlohmann::json({"pedestrian", "agv", "small_obstacle"}));
  const Obstacle back = obstacle_from_json(j, "f:1", "obstacles[0]");
  EXPECT_EQ(back.frame_class, o.frame_class);
  EXPECT_EQ(back.class_history, o.class_history);
  EXPECT_EQ(single_frame_class(back), ObjectClass::kAgv);
  // A hypothesis has neither: its class is its single-frame class.
  const nlohmann::json h = to_json(make_obstacle(2, ObjectClass::kAgv, "dem"));
  EXPECT_FALSE(h.contains("frame_class") || h.contains("class_history"));
  EXPECT_EQ(single_frame_class(obstacle_from_json(h, "f:1", "x")), ObjectClass::kAgv);
  nlohmann::json bad = j;
  bad["class_history"][1] = "forklift";
  try {
    obstacle_from_json(bad, "f:3", "obstacles[1]");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("obstacles[1].class_history[1]"), std::string::npos)
        << e.what();
  }
}

TEST(Results, PolygonVisibleMustMatchPolygon) {
  Obstacle o = make_obstacle(1, ObjectClass::kAgv, "dem");
  nlohmann::json j = to_json(o);
  j["polygon_visible"] = {1, 1};
  try {
    obstacle_from_json(j, "f:1", "obstacles[0]");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.field(), "obstacles[0].polygon_visible");
  }
}

TEST(Results, ScanRoundTripsInfAndNaN) {
  const fs::path path = temp_file("scan.jsonl");
  ScanFrame s;
  s.frame = 9;
  s.timestamp_ns = 123;
  s.bearing_step_deg = 90;
  s.origin = {0.25, 0};
  s.ranges = {1.5f, std::numeric_limits<float>::infinity(), std::numeric_limits<float>::quiet_NaN(),
              0.1f};
  s.free_m = {1.5f, 4.05f, 2.25f, 0.1f};
  const std::string line = to_json(s).dump();
  EXPECT_NE(line.find("\"inf\""), std::string::npos) << line;
  EXPECT_NE(line.find("null"), std::string::npos) << line;
  {
    ScanWriter w(path);
    w.write(s);
    w.write(s);
  }
  const auto back = read_scan(path.string());
  ASSERT_EQ(back.size(), 2u);
  EXPECT_EQ(back[1].frame, 9);
  EXPECT_EQ(back[1].bearing_step_deg, 90);
  EXPECT_EQ(back[1].origin, s.origin);
  ASSERT_EQ(back[1].ranges.size(), 4u);
  EXPECT_EQ(back[1].ranges[0], 1.5f);
  EXPECT_TRUE(std::isinf(back[1].ranges[1]) && back[1].ranges[1] > 0);
  EXPECT_TRUE(std::isnan(back[1].ranges[2]));
  EXPECT_EQ(back[1].ranges[3], 0.1f);  // float -> JSON -> float is exact
  EXPECT_EQ(back[1].free_m, s.free_m);
}

TEST(Results, ScanBadRangeNamesIndex) {
  try {
    scan_frame_from_json(nlohmann::json::parse(
                             R"({"frame": 0, "timestamp_ns": 0, "bearing_step_deg": 1,
                                 "ranges": [1, "far"]})"),
                         "scan.jsonl:4");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.file(), "scan.jsonl:4");
    EXPECT_EQ(e.field(), "ranges[1]");
  }
}

TEST(Results, ScanFreeRangesMatchTheBearings) {
  const auto field_of = [](const char* text) {
    try {
      scan_frame_from_json(nlohmann::json::parse(text), "scan.jsonl:1");
    } catch (const Error& e) {
      return e.field();
    }
    return std::string("no error");
  };
  const char* ok = R"({"frame": 0, "timestamp_ns": 0, "bearing_step_deg": 180, "ranges": [1, "inf"]})";
  EXPECT_EQ(field_of(ok), "no error");  // free_m is optional
  EXPECT_EQ(field_of(R"({"frame": 0, "timestamp_ns": 0, "bearing_step_deg": 180, "ranges": [1, "inf"],
                         "free_m": [1]})"), "free_m");
  EXPECT_EQ(field_of(R"({"frame": 0, "timestamp_ns": 0, "bearing_step_deg": 180, "ranges": [1, "inf"],
                         "free_m": [1, -4]})"), "free_m[1]");
}

TEST(Results, TimingRoundTrips) {
  const fs::path path = temp_file("timing.json");
  RunTiming t;
  t.frames = 200;
  t.fps = 12.5;
  t.stages["dem"] = {1.25, 2.5, 4.0};
  t.stages["stereo"] = {30, 40, 50};
  write_timing(path.string(), t);
  const RunTiming back = read_timing(path.string());
  EXPECT_EQ(back.frames, 200);
  EXPECT_EQ(back.fps, 12.5);
  ASSERT_EQ(back.stages.size(), 2u);
  EXPECT_EQ(back.stages.at("dem").p95_ms, 2.5);
  std::ofstream(path) << R"({"frames": 1, "fps": 2, "stages": {"dem": {"median_ms": 1}}})";
  try {
    read_timing(path.string());
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.field(), "stages.dem.p95_ms");
  }
}

// A JsonlWriter whose file cannot grow: every write is an error naming the file.
TEST(Results, JsonlWriterOnAFullDeviceThrows) {
  JsonlWriter w("/dev/full");
  try {
    w.write({{"frame", 0}});
    FAIL() << "no error";
  } catch (const WriteError& e) {
    EXPECT_NE(std::string(e.what()).find("/dev/full"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("No space left"), std::string::npos) << e.what();
  }
  EXPECT_THROW(w.write({{"frame", 1}}), WriteError);
}

// A write that fails half-way (here: past the process's file size limit, as a disk filling up)
// leaves the file ending with its last whole line, and no later line follows the gap.
TEST(Results, JsonlWriterNeverLeavesAHalfLine) {
  const fs::path path = temp_file("limited.jsonl");
  JsonlWriter w(path);
  const nlohmann::json line = {{"frame", 0}, {"pad", std::string(100, 'x')}};
  const std::size_t line_bytes = line.dump().size() + 1;
  rlimit saved{};
  getrlimit(RLIMIT_FSIZE, &saved);
  const auto old_handler = std::signal(SIGXFSZ, SIG_IGN);
  rlimit lim = saved;
  lim.rlim_cur = rlim_t(2 * line_bytes + line_bytes / 2);  // room for two lines and a half
  setrlimit(RLIMIT_FSIZE, &lim);
  int written = 0;
  bool failed = false;
  for (int i = 0; i < 5; ++i) {
    try {
      w.write(line);
      ++written;
    } catch (const WriteError& e) {
      failed = true;
      EXPECT_NE(std::string(e.what()).find("limited.jsonl"), std::string::npos) << e.what();
    }
  }
  setrlimit(RLIMIT_FSIZE, &saved);
  std::signal(SIGXFSZ, old_handler);
  EXPECT_TRUE(failed);
  EXPECT_EQ(written, 2);
  EXPECT_EQ(w.lines(), 2);
  EXPECT_EQ(fs::file_size(path), 2 * line_bytes);
  std::ifstream in(path);
  for (std::string l; std::getline(in, l);) EXPECT_TRUE(nlohmann::json::accept(l)) << l;
}

TEST(Results, JsonlWriterNeverWritesThroughASymlink) {
  const fs::path outside = temp_file("outside.txt");
  std::ofstream(outside) << "keep\n";
  const fs::path link = temp_file("linked.jsonl");
  fs::create_symlink(outside, link);
  EXPECT_THROW(JsonlWriter(link, true), WriteError);  // appending through a link: refused
  {
    JsonlWriter w(link);  // truncating: the link is replaced by the file
    w.write({{"frame", 0}});
  }
  EXPECT_FALSE(fs::is_symlink(link));
  std::ifstream in(outside);
  std::string content;
  std::getline(in, content);
  EXPECT_EQ(content, "keep");
}

// Invalid UTF-8 (from a bad input line quoted in a message) is written as U+FFFD, not an error.
TEST(Results, JsonlWriterReplacesInvalidUtf8) {
  const fs::path path = temp_file("utf8.jsonl");
  {
    JsonlWriter w(path);
    EXPECT_NO_THROW(w.write({{"bad", std::string("\xff")}}));
  }
  std::ifstream in(path);
  std::string l;
  std::getline(in, l);
  EXPECT_EQ(nlohmann::json::parse(l)["bad"], "\xEF\xBF\xBD");
}

}  // namespace
}  // namespace omni
