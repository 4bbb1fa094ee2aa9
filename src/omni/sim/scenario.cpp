#include "omni/sim/scenario.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "omni/camera/rig_io.hpp"
#include "omni/core/error.hpp"
#include "omni/core/input_limits.hpp"
#include "omni/core/shipped_files.hpp"
#include "omni/core/yaml_input.hpp"
#include "omni/sim/random.hpp"

namespace omni::sim {

namespace fs = std::filesystem;

namespace {

std::string num(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

// Errors raised by check() carry what was found inside `expected`, because the field path is
// re-prefixed (and the line added) on the way up and omni::Error keeps only `expected`.
[[noreturn]] void fail(const std::string& field, const std::string& expected,
                       const std::string& got = "") {
  throw Error("", field, got.empty() ? expected : expected + ", got " + got);
}
void need(bool ok, const std::string& field, const std::string& expected, double got) {
  if (!ok) fail(field, expected, num(got));
}
void need_range(double v, double lo, double hi, const std::string& field, const std::string& unit) {
  if (!(v >= lo && v <= hi) || !std::isfinite(v))
    fail(field, "a value in [" + num(lo) + ", " + num(hi) + "]" + unit, num(v));
}
void need_one_of(const std::string& v, std::initializer_list<const char*> options,
                 const std::string& field) {
  std::string list;
  for (const char* o : options) {
    if (v == o) return;
    list += (list.empty() ? "" : " | ") + std::string(o);
  }
  fail(field, "one of " + list, "'" + v + "'");
}

template <class T>
void check_each(const std::vector<T>& items, const std::string& name) {
  for (std::size_t i = 0; i < items.size(); ++i) {
    try {
      items[i].check();
    } catch (const Error& e) {
      throw Error("", name + "[" + std::to_string(i) + "]." + e.field(), e.expected());
    }
  }
}
template <class T>
void check_one(const T& item, const std::string& name) {
  try {
    item.check();
  } catch (const Error& e) {
    throw Error("", name + "." + e.field(), e.expected());
  }
}

void check_waypoints(const std::vector<Point2>& wps, const std::string& field, bool need_one) {
  if (need_one && wps.empty()) fail(field, "at least one waypoint [x, y]", "an empty list");
  for (std::size_t i = 0; i < wps.size(); ++i)
    for (int k = 0; k < 2; ++k)
      if (!std::isfinite(wps[i][k]))
        fail(field + "[" + std::to_string(i) + "]", "finite coordinates", num(wps[i][k]));
}

void check_on_floor(const FloorSpec& f, const std::vector<Point2>& wps, const std::string& field,
                    double margin) {
  for (std::size_t i = 0; i < wps.size(); ++i) {
    if (!on_floor(f, wps[i], margin)) {
      fail(field + "[" + std::to_string(i) + "]",
           "a point on the floor, |x| <= " + num(f.size[0] / 2 - margin) +
               " and |y| <= " + num(f.size[1] / 2 - margin),
           "[" + num(wps[i][0]) + ", " + num(wps[i][1]) + "]");
    }
  }
}

// The YAML node a dotted field path ("pedestrians[2].waypoints[1]") names, or the deepest
// existing ancestor, for the line number of an error.
YAML::Node node_at(const YAML::Node& root, const std::string& path) {
  YAML::Node cur = root;
  std::size_t i = 0;
  while (i < path.size()) {
    if (path[i] == '.') {
      ++i;
      continue;
    }
    YAML::Node next;
    if (path[i] == '[') {
      const std::size_t close = path.find(']', i);
      if (close == std::string::npos) break;
      const std::size_t idx = std::stoul(path.substr(i + 1, close - i - 1));
      if (!cur.IsSequence() || idx >= cur.size()) break;
      next = cur[idx];
      i = close + 1;
    } else {
      std::size_t end = path.find_first_of(".[", i);
      if (end == std::string::npos) end = path.size();
      const std::string key = path.substr(i, end - i);
      if (!cur.IsMap() || !cur[key]) break;
      next = cur[key];
      i = end;
    }
    cur.reset(next);
  }
  return cur;
}

}  // namespace

void LaneSpec::check() const {
  need_range(width, 0.01, 1.0, "width", " m");
  need_one_of(color, {"yellow", "white", "red", "green", "black"}, "color");
}

void FloorSpec::check() const {
  need_range(size[0], 4, 500, "size[0]", " m");
  need_range(size[1], 4, 500, "size[1]", " m");
  need_range(brightness, 0.02, 0.98, "brightness", "");
  need_range(texture, 0, 3, "texture", "");
  need_range(joint_spacing, 0, 100, "joint_spacing", " m");
  check_each(lanes, "lanes");
  for (std::size_t i = 0; i < lanes.size(); ++i)
    check_on_floor(*this, {lanes[i].from, lanes[i].to}, "lanes[" + std::to_string(i) + "].ends", 0);
}

void StructureSpec::check() const {
  need_range(wall_height, 0.5, 50, "wall_height", " m");
  need_range(ceiling_height, 2, 60, "ceiling_height", " m");
}

void PillarSpec::check() const { need_range(size, 0.05, 2, "size", " m"); }

void RackSpec::check() const {
  need_range(length, 0.5, 500, "length", " m");
  need_range(depth, 0.3, 3, "depth", " m");
  need_range(height, 0.5, 30, "height", " m");
  need_range(levels, 1, 8, "levels", "");
  need_range(bay_length, 0.5, 6, "bay_length", " m");
  need_range(fill, 0, 1, "fill", "");
  need(std::isfinite(yaw_deg), "yaw_deg", "a finite angle", yaw_deg);
}

void ObstacleSpec::check() const {
  need_one_of(type,
              {"pallet", "loaded_pallet", "boxes", "box", "barrel", "cone", "bin", "crate", "bag"},
              "type");
  need_range(stack, 1, 6, "stack", "");
  need(std::isfinite(yaw_deg), "yaw_deg", "a finite angle", yaw_deg);
}

void PedestrianSpec::check() const {
  check_waypoints(waypoints, "waypoints", true);
  need(speed >= 0, "speed", "a speed >= 0 m/s", speed);
  need_range(speed, 0, 3, "speed", " m/s");
  need(start_s >= 0, "start_s", "a time >= 0 s", start_s);
  if (height != 0) need_range(height, 1.5, 1.95, "height", " m (or 0 = random)");
  if (build != 0) need_range(build, 0.8, 1.25, "build", " (or 0 = random)");
  need_one_of(clothing, {"random", "vest", "dark", "light", "patterned"}, "clothing");
  need_one_of(helmet, {"random", "yes", "no"}, "helmet");
  need_one_of(carry, {"none", "box"}, "carry");
  need_range(group, 1, 5, "group", "");
}

void AgvSpec::check() const {
  need_one_of(type, {"forklift", "pallet_agv", "tugger"}, "type");
  check_waypoints(waypoints, "waypoints", true);
  need(speed >= 0, "speed", "a speed >= 0 m/s", speed);
  need_range(speed, 0, 4, "speed", " m/s");
  need(start_s >= 0, "start_s", "a time >= 0 s", start_s);
}

void EgoSpec::check() const {
  check_waypoints(waypoints, "waypoints", true);
  need(speed >= 0, "speed", "a speed >= 0 m/s", speed);
  need_range(speed, 0, 4, "speed", " m/s");
}

void RigSpec::check() const {
  need_range(image_size, 32, 4096, "image_size", " px");
  need_range(fov_deg, 60, 200, "fov_deg", " deg");
  need_range(height_m, 1, 20, "height_m", " m");
  need_range(baseline_m, 0.01, 5, "baseline_m", " m");
}

void SensorSpec::check() const {
  need_range(noise_sigma, 0, 30, "noise_sigma", " gray levels");
  need_range(shot_noise, 0, 30, "shot_noise", " gray levels");
  need(exposure > 0 && exposure <= 10, "exposure", "a value in (0, 10]", exposure);
  need_range(exposure_variation, 0, 0.9, "exposure_variation", "");
  need(exposure_period_s > 0, "exposure_period_s", "a period > 0 s", exposure_period_s);
  need_range(right_gain, 0.5, 2, "right_gain", "");
  need_range(vignetting, 0, 0.95, "vignetting", "");
  need_range(blur_sigma_px, 0, 5, "blur_sigma_px", " px");
}

void LightingSpec::check() const {
  need_range(ambient, 0, 5, "ambient", "");
  need_range(spacing[0], 1, 50, "spacing[0]", " m");
  need_range(spacing[1], 1, 50, "spacing[1]", " m");
  need_range(height, 1, 60, "height", " m");
  need_range(intensity, 0, 10, "intensity", "");
}

void BoardSpec::check() const {
  need_range(cols, 3, 30, "cols", "");
  need_range(rows, 3, 30, "rows", "");
  need(square_m > 0.01 && square_m <= 0.5, "square_m", "a size in (0.01, 0.5] m", square_m);
  need_range(poses, 1, 500, "poses", "");
  need_range(max_angle_deg, 10, 90, "max_angle_deg", " deg");
}

void GtSpec::check() const { need_range(max_range_m, 1, 500, "max_range_m", " m"); }

void Scenario::check() const {
  need(frame_rate_hz > 0 && frame_rate_hz <= 200, "frame_rate_hz", "a rate in (0, 200] Hz",
       frame_rate_hz);
  need(duration_s > 0 && duration_s <= 36000, "duration_s", "a duration in (0, 36000] s",
       duration_s);
  need(duration_s * frame_rate_hz <= double(limits::kMaxFrames), "duration_s",
       "at most " + std::to_string(limits::kMaxFrames) + " frames (duration_s x frame_rate_hz)",
       duration_s);
  // The renderer numbers materials in 16 bits; these bounds keep the worst case (8 materials a
  // person, 12 an AGV, 8 a rack, 32 an obstacle) below 65535.
  std::int64_t people = 0;
  for (const PedestrianSpec& p : pedestrians) people += std::max(0, p.group);
  need(people <= kMaxScenarioPeople, "pedestrians",
       "at most " + std::to_string(kMaxScenarioPeople) + " people (groups counted in full)",
       double(people));
  need(agvs.size() <= kMaxScenarioAgvs, "agvs",
       "at most " + std::to_string(kMaxScenarioAgvs) + " AGVs", double(agvs.size()));
  need(racks.size() <= kMaxScenarioRacks, "racks",
       "at most " + std::to_string(kMaxScenarioRacks) + " racks", double(racks.size()));
  need(obstacles.size() <= kMaxScenarioObstacles, "obstacles",
       "at most " + std::to_string(kMaxScenarioObstacles) + " obstacles",
       double(obstacles.size()));
  need(pillars.size() <= kMaxScenarioPillars, "pillars",
       "at most " + std::to_string(kMaxScenarioPillars) + " pillars", double(pillars.size()));
  check_one(floor, "floor");
  check_one(structure, "structure");
  check_each(pillars, "pillars");
  check_each(racks, "racks");
  check_each(obstacles, "obstacles");
  check_each(pedestrians, "pedestrians");
  check_each(agvs, "agvs");
  check_one(ego, "ego");
  check_one(rig, "rig");
  check_one(sensor, "sensor");
  check_one(lighting, "lighting");
  check_one(board, "board");
  check_one(ground_truth, "ground_truth");

  // Everything that moves or stands must be on the floor.
  for (std::size_t i = 0; i < pedestrians.size(); ++i)
    check_on_floor(floor, pedestrians[i].waypoints,
                   "pedestrians[" + std::to_string(i) + "].waypoints", 0.3);
  for (std::size_t i = 0; i < agvs.size(); ++i)
    check_on_floor(floor, agvs[i].waypoints, "agvs[" + std::to_string(i) + "].waypoints", 1.0);
  check_on_floor(floor, ego.waypoints, "ego.waypoints", 1.0);
  for (std::size_t i = 0; i < obstacles.size(); ++i)
    check_on_floor(floor, {obstacles[i].at}, "obstacles[" + std::to_string(i) + "].at", 0.3);
  for (std::size_t i = 0; i < pillars.size(); ++i)
    check_on_floor(floor, {pillars[i].at}, "pillars[" + std::to_string(i) + "].at", 0);
  for (std::size_t i = 0; i < racks.size(); ++i) {
    const RackSpec& r = racks[i];
    const double a = r.yaw_deg * std::numbers::pi / 180;
    const Point2 end{r.start[0] + r.length * std::cos(a), r.start[1] + r.length * std::sin(a)};
    check_on_floor(floor, {r.start, end}, "racks[" + std::to_string(i) + "].start", 0);
    if (r.height >= structure.ceiling_height)
      fail("racks[" + std::to_string(i) + "].height", "a height below the ceiling", num(r.height));
  }
  const double cam_h = rig.file.empty() ? rig.height_m : 4.5;
  need(structure.ceiling_height > cam_h + 0.5, "structure.ceiling_height",
       "a ceiling at least 0.5 m above the cameras", structure.ceiling_height);
  need(lighting.height < structure.ceiling_height + 1e-9 && lighting.height > cam_h,
       "lighting.height", "lamps above the cameras and not above the ceiling", lighting.height);
}

int Scenario::frame_count() const {
  return std::max(1, int(std::lround(duration_s * frame_rate_hz)));
}

Scenario parse_scenario(const std::string& text, const std::string& file) {
  // Bounded: nesting, node count (aliases expanded), duplicate keys, a single document.
  const YAML::Node root = parse_yaml(text, file);
  Scenario s;
  if (!root.IsNull()) {
    if (!root.IsMap()) throw Error(file, "", "a YAML mapping of scenario keys", "something else");
    // Types and unknown keys (errors carry the line); ranges and geometry are checked below.
    omni::detail::Loader loader(root, file, "");
    loader.read(root, "", s);
  }
  s.source_file = file;
  try {
    s.check();
  } catch (const Error& e) {
    throw Error(omni::detail::where(file, node_at(root, e.field())), e.field(), e.expected());
  }
  return s;
}

std::string scenario_dir() {
  if (const char* env = std::getenv("OMNI_SCENARIO_DIR"); env && *env) return env;
  const fs::path shipped = find_shipped("scenarios");
  return shipped.empty() ? "scenarios" : shipped.string();
}

std::vector<std::string> builtin_scenarios() {
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(scenario_dir(), ec))
    if (e.path().extension() == ".yaml") names.push_back(e.path().stem().string());
  std::sort(names.begin(), names.end());
  return names;
}

Scenario load_scenario(const std::string& name_or_file) {
  fs::path path = name_or_file;
  if (!fs::is_regular_file(path)) {
    const fs::path builtin = fs::path(scenario_dir()) / (name_or_file + ".yaml");
    if (name_or_file.find('/') != std::string::npos || !fs::is_regular_file(builtin)) {
      std::string list;
      for (const auto& n : builtin_scenarios()) list += (list.empty() ? "" : ", ") + n;
      throw Error(
          name_or_file, "--scenario",
          "a scenario file or a built-in name (" + (list.empty() ? "none found" : list) + ")",
          "no such file or scenario");
    }
    path = builtin;
  }
  return parse_scenario(read_text_file(path, "a scenario YAML file", limits::kMaxConfigBytes),
                        path.string());
}

std::string scenario_to_yaml(Scenario s) { return dump_options(s); }

Rig scenario_rig(const Scenario& s) {
  if (s.rig.file.empty()) {
    DefaultRigOptions o;
    o.image_size = s.rig.image_size;
    o.fov_deg = s.rig.fov_deg;
    o.height_m = s.rig.height_m;
    o.baseline_m = s.rig.baseline_m;
    return default_forklift_rig(o);
  }
  fs::path p = s.rig.file;
  if (p.is_relative() && !s.source_file.empty()) p = fs::path(s.source_file).parent_path() / p;
  Rig rig = read_rig(p.string());
  if (rig.left().model.width() == s.rig.image_size) return rig;
  const double scale = double(s.rig.image_size) / rig.left().model.width();
  RigCamera l = rig.left(), r = rig.right();
  l.model = l.model.scaled(scale);
  r.model = r.model.scaled(scale);
  return Rig(l, r, rig.body());
}

// ---------------------------------------------------------------------------------------------
// Random warehouses.

bool on_floor(const FloorSpec& f, const Point2& p, double margin) {
  return std::fabs(p[0]) <= f.size[0] / 2 - margin && std::fabs(p[1]) <= f.size[1] / 2 - margin;
}

}  // namespace omni::sim
