#pragma once
// The simulator's scenario: a warehouse (floor, walls, pillars, racks, static obstacles), its
// traffic (pedestrians, AGVs), the ego vehicle's path, the rig, the sensor and the lighting.
// Loaded from YAML (docs/scenarios.md) with unknown keys rejected and every error naming the file,
// line and field; built-in scenarios live in scenarios/NAME.yaml.
//
// World frame: x, y on the floor (the floor is centred on the origin), z up, metres.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "omni/camera/rig.hpp"
#include "omni/core/options.hpp"

namespace omni::sim {

using Point2 = std::array<double, 2>;

struct LaneSpec {
  Point2 from{0, 0}, to{10, 0};  // m, world
  double width = 0.12;           // m, (0, 1]
  std::string color = "yellow";  // yellow | white | red | green | black
  bool dashed = false;
  template <class V>
  void visit(V& v) {
    v("from", from, "m, world [x, y]");
    v("to", to, "m, world [x, y]");
    v("width", width, "m, (0, 1]");
    v("color", color, "yellow | white | red | green | black");
    v("dashed", dashed, "dashed line");
  }
  void check() const;
};

struct FloorSpec {
  Point2 size{40, 30};       // m, x and y extent, centred on the origin
  double brightness = 0.5;   // mean albedo of the concrete, (0, 1)
  double texture = 1.0;      // contrast of the concrete's noise and stains, [0, 3]
  double joint_spacing = 6;  // m, expansion joints (0 = none)
  std::vector<LaneSpec> lanes;
  template <class V>
  void visit(V& v) {
    v("size", size, "m, [x, y] extent centred on the origin");
    v("brightness", brightness, "mean concrete albedo, (0, 1)");
    v("texture", texture, "noise and stain contrast, [0, 3]");
    v("joint_spacing", joint_spacing, "m, expansion joints, 0 = none");
    v("lanes", lanes, "painted lines");
  }
  void check() const;
};

struct StructureSpec {
  bool walls = true;            // walls along the floor's edges
  double wall_height = 8.0;     // m
  double ceiling_height = 9.0;  // m, above the floor (must be above the cameras)
  template <class V>
  void visit(V& v) {
    v("walls", walls, "walls along the floor's edges");
    v("wall_height", wall_height, "m");
    v("ceiling_height", ceiling_height, "m, above the cameras");
  }
  void check() const;
};

struct PillarSpec {
  Point2 at{0, 0};    // m, world
  double size = 0.4;  // m, square section
  template <class V>
  void visit(V& v) {
    v("at", at, "m, world [x, y]");
    v("size", size, "m, square section (0, 2]");
  }
  void check() const;
};

struct RackSpec {
  Point2 start{0, 0};       // m, world: one end of the rack's front-left corner line
  double length = 13.5;     // m, along yaw
  double yaw_deg = 0;       // direction of the rack's length
  double depth = 1.1;       // m
  double height = 4.0;      // m, top beam
  int levels = 4;           // load levels, the floor included
  double bay_length = 2.7;  // m between uprights
  double fill = 0.75;       // fraction of pallet slots with a load, [0, 1]
  template <class V>
  void visit(V& v) {
    v("start", start, "m, world [x, y] of one end");
    v("length", length, "m");
    v("yaw_deg", yaw_deg, "deg, direction of the length");
    v("depth", depth, "m");
    v("height", height, "m, (0.5, ceiling)");
    v("levels", levels, "load levels, [1, 8]");
    v("bay_length", bay_length, "m between uprights");
    v("fill", fill, "fraction of slots loaded, [0, 1]");
  }
  void check() const;
};

struct ObstacleSpec {
  // pallet | loaded_pallet | boxes | box | barrel | cone | bin | crate | bag
  std::string type = "pallet";
  Point2 at{0, 0};  // m, world
  double yaw_deg = 0;
  int stack = 1;  // boxes: layers; pallet: pallets stacked
  template <class V>
  void visit(V& v) {
    v("type", type, "pallet | loaded_pallet | boxes | box | barrel | cone | bin | crate | bag");
    v("at", at, "m, world [x, y]");
    v("yaw_deg", yaw_deg, "deg");
    v("stack", stack, "layers, [1, 6]");
  }
  void check() const;
};

struct PedestrianSpec {
  std::vector<Point2> waypoints;    // m, world; one point = standing
  double speed = 1.3;               // m/s, [0, 3]
  double start_s = 0;               // s, walking starts (stands at the first waypoint before)
  bool loop = true;                 // back and forth along the waypoints, else stop at the end
  double yaw_deg = 0;               // heading while standing
  double height = 0;                // m, [1.5, 1.95]; 0 = random
  double build = 0;                 // width factor, [0.8, 1.25]; 0 = random
  std::string clothing = "random";  // random | vest | dark | light | patterned
  std::string helmet = "random";    // random | yes | no
  std::string carry = "none";       // none | box
  int group = 1;                    // people walking side by side along the same path, [1, 5]
  template <class V>
  void visit(V& v) {
    v("waypoints", waypoints, "m, world [[x, y], ...]; one point = standing");
    v("speed", speed, "m/s, [0, 3]");
    v("start_s", start_s, "s, when walking starts");
    v("loop", loop, "walk back and forth, else stop at the end");
    v("yaw_deg", yaw_deg, "deg, heading while standing");
    v("height", height, "m, [1.5, 1.95], 0 = random");
    v("build", build, "width factor [0.8, 1.25], 0 = random");
    v("clothing", clothing, "random | vest | dark | light | patterned");
    v("helmet", helmet, "random | yes | no");
    v("carry", carry, "none | box");
    v("group", group, "people side by side, [1, 5]");
  }
  void check() const;
};

struct AgvSpec {
  std::string type = "forklift";  // forklift | pallet_agv | tugger
  std::vector<Point2> waypoints;  // m, world; one point = parked
  double speed = 1.2;             // m/s, [0, 4]
  double start_s = 0;
  bool loop = true;
  double yaw_deg = 0;  // heading while parked
  bool load = true;    // carries a loaded pallet
  template <class V>
  void visit(V& v) {
    v("type", type, "forklift | pallet_agv | tugger");
    v("waypoints", waypoints, "m, world [[x, y], ...]; one point = parked");
    v("speed", speed, "m/s, [0, 4]");
    v("start_s", start_s, "s, when driving starts");
    v("loop", loop, "drive back and forth, else stop at the end");
    v("yaw_deg", yaw_deg, "deg, heading while parked");
    v("load", load, "carries a loaded pallet");
  }
  void check() const;
};

struct EgoSpec {
  std::vector<Point2> waypoints{{0, 0}};  // m, world; one point = standing
  double speed = 0;                       // m/s, [0, 4]
  double yaw_deg = 0;                     // heading while standing
  bool loop = true;
  bool reverse = false;  // drive backwards: the vehicle faces against its path (forks first)
  template <class V>
  void visit(V& v) {
    v("waypoints", waypoints, "m, world [[x, y], ...]; one point = standing");
    v("speed", speed, "m/s, [0, 4]");
    v("yaw_deg", yaw_deg, "deg, heading while standing");
    v("loop", loop, "drive back and forth, else stop at the end");
    v("reverse", reverse, "drive backwards, facing against the path");
  }
  void check() const;
};

struct RigSpec {
  std::string file;          // rig.yaml (relative to the scenario file); empty = the default rig
  int image_size = 1024;     // px, default rig (a rig file's images are rescaled to this width)
  double fov_deg = 190;      // default rig
  double height_m = 4.5;     // default rig
  double baseline_m = 0.30;  // default rig
  template <class V>
  void visit(V& v) {
    v("file", file, "rig.yaml relative to the scenario; empty = default rig");
    v("image_size", image_size, "px, [32, 4096]");
    v("fov_deg", fov_deg, "deg, default rig");
    v("height_m", height_m, "m, default rig");
    v("baseline_m", baseline_m, "m, default rig");
  }
  void check() const;
};

struct SensorSpec {
  double noise_sigma = 1.5;          // gray levels (of 255), read noise, [0, 30]
  double shot_noise = 0.6;           // gray levels at mid-gray, grows with sqrt(signal), [0, 30]
  double exposure = 1.0;             // scale of the light reaching the sensor, (0, 10]
  double exposure_variation = 0.08;  // relative auto-exposure swing, [0, 0.9]
  double exposure_period_s = 7;      // s, period of the swing
  double right_gain = 1.03;          // right camera's gain relative to the left, [0.5, 2]
  double vignetting = 0.35;          // fraction of light lost at the image border, [0, 0.95]
  double blur_sigma_px = 0.0;        // Gaussian optical blur, px, [0, 5]
  bool antialias = true;             // supersample pixels on edges
  bool color = false;                // write BGR images instead of 8-bit gray
  template <class V>
  void visit(V& v) {
    v("noise_sigma", noise_sigma, "gray levels, [0, 30]");
    v("shot_noise", shot_noise, "gray levels at mid-gray, [0, 30]");
    v("exposure", exposure, "light scale, (0, 10]");
    v("exposure_variation", exposure_variation, "relative swing, [0, 0.9]");
    v("exposure_period_s", exposure_period_s, "s, > 0");
    v("right_gain", right_gain, "right/left gain, [0.5, 2]");
    v("vignetting", vignetting, "light lost at the border, [0, 0.95]");
    v("blur_sigma_px", blur_sigma_px, "px, [0, 5]");
    v("antialias", antialias, "supersample edge pixels");
    v("color", color, "BGR images instead of gray");
  }
  void check() const;
};

struct LightingSpec {
  double ambient = 0.3;    // uniform light, relative to one lamp under it
  Point2 spacing{6, 6};    // m, ceiling lamp grid
  double height = 8.0;     // m, lamps (must be above the cameras)
  double intensity = 1.0;  // lamp brightness
  Point2 offset{0, 0};     // m, shift of the lamp grid (centred on the floor by default)
  bool shadows = true;
  template <class V>
  void visit(V& v) {
    v("ambient", ambient, "uniform light, [0, 5]");
    v("spacing", spacing, "m, lamp grid [x, y], [1, 50]");
    v("offset", offset, "m, shift of the lamp grid [x, y]");
    v("height", height, "m, lamps, above the cameras");
    v("intensity", intensity, "lamp brightness, [0, 10]");
    v("shadows", shadows, "cast shadows from the nearest lamp");
  }
  void check() const;
};

// A chessboard moved in front of the rig, one pose a frame (for `omnistereo calibrate`).
struct BoardSpec {
  bool enabled = false;
  int cols = 9;               // inner corners along the board's width (OpenCV patternSize.width)
  int rows = 6;               // inner corners along its height
  double square_m = 0.12;     // m
  int poses = 24;             // distinct poses, cycled when there are more frames
  double max_angle_deg = 65;  // every corner within this angle of each camera's axis
  template <class V>
  void visit(V& v) {
    v("enabled", enabled, "render the board");
    v("cols", cols, "inner corners across, [3, 30]");
    v("rows", rows, "inner corners down, [3, 30]");
    v("square_m", square_m, "m, (0.01, 0.5]");
    v("poses", poses, "distinct poses, [1, 500]");
    v("max_angle_deg", max_angle_deg, "deg off each camera's axis, [10, 90]");
  }
  void check() const;
};

struct GtSpec {
  bool depth = true;        // gt/depth_{left,right}/NNNNNN.tiff
  bool instance = true;     // gt/instance_{left,right}/NNNNNN.png
  double max_range_m = 25;  // objects listed up to this horizontal distance from the vehicle
  template <class V>
  void visit(V& v) {
    v("depth", depth, "write float depth images");
    v("instance", instance, "write 16-bit instance images");
    v("max_range_m", max_range_m, "m, objects listed within this distance");
  }
  void check() const;
};

// What one scenario may hold (docs/reliability.md): the renderer numbers materials in 16 bits.
inline constexpr int kMaxScenarioPeople = 4000;  // pedestrians, groups counted in full
inline constexpr std::size_t kMaxScenarioAgvs = 500;
inline constexpr std::size_t kMaxScenarioRacks = 500;
inline constexpr std::size_t kMaxScenarioObstacles = 500;
inline constexpr std::size_t kMaxScenarioPillars = 5000;

struct Scenario {
  std::string name = "unnamed";
  std::string description;
  std::int64_t seed = 1;  // every random choice (textures, clothing, noise)
  double frame_rate_hz = 10;
  double duration_s = 10;  // frames = duration x rate unless --frames
  FloorSpec floor;
  StructureSpec structure;
  std::vector<PillarSpec> pillars;
  std::vector<RackSpec> racks;
  std::vector<ObstacleSpec> obstacles;
  std::vector<PedestrianSpec> pedestrians;
  std::vector<AgvSpec> agvs;
  EgoSpec ego;
  RigSpec rig;
  SensorSpec sensor;
  LightingSpec lighting;
  BoardSpec board;
  GtSpec ground_truth;

  std::string source_file;  // where it was loaded from (not a YAML key)

  template <class V>
  void visit(V& v) {
    v("name", name);
    v("description", description);
    v("seed", seed, "random choices");
    v("frame_rate_hz", frame_rate_hz, "Hz, (0, 200]");
    v("duration_s", duration_s, "s, > 0");
    v("floor", floor);
    v("structure", structure);
    v("pillars", pillars);
    v("racks", racks);
    v("obstacles", obstacles);
    v("pedestrians", pedestrians);
    v("agvs", agvs);
    v("ego", ego);
    v("rig", rig);
    v("sensor", sensor);
    v("lighting", lighting);
    v("board", board);
    v("ground_truth", ground_truth);
  }
  void check() const;

  int frame_count() const;
};

// Parses and validates YAML text; `file` names the source in errors ("file:line: 'field': ...").
Scenario parse_scenario(const std::string& yaml_text, const std::string& file);
// Loads a file, or a built-in scenario by name (scenarios/NAME.yaml).
Scenario load_scenario(const std::string& name_or_file);
// The names of the built-in scenarios.
std::vector<std::string> builtin_scenarios();
// The folder holding the built-in scenarios: $OMNI_SCENARIO_DIR, else the shipped scenarios/
// (core/shipped_files.hpp: an install's share/omnistereo, the source tree).
std::string scenario_dir();
// The versions of the random scene generator (docs/scenarios.md, "Random scenes"). A seed and a
// generator version name one scene for good: a new generator gets a new version, the old ones
// stay. 1: halls with rack rows, traffic spread over the whole floor (sessions 1-8, the shipped
// detector's training scenes). 2: the situations a forklift meets each shift, set around the
// ego's path: narrow and wide aisles, the ego in an aisle or in the open, driving forwards,
// reversing or turning, order pickers at rack faces, people close to the vehicle and beside
// parked vehicles and pallets, groups, small obstacles on open floor, dark/bright floors, low
// and high texture, noisy sensors.
inline constexpr int kRandomGeneratorLatest = 2;
// A new plausible warehouse with traffic, every choice from the seed; throws omni::Error for a
// generator version that does not exist.
Scenario random_scenario(std::int64_t seed, int generator = kRandomGeneratorLatest);
// The name random_scenario gives a seed's scene: "random-N" (generator 1), "random<G>-N" after.
std::string random_scenario_name(std::int64_t seed, int generator = kRandomGeneratorLatest);
// Whether `name` is the name of the random scene of `seed`, from any generator version.
bool is_random_scenario_name(const std::string& name, std::int64_t seed);
// Whether p lies on the floor, `margin` inside its edges.
bool on_floor(const FloorSpec& f, const Point2& p, double margin);
// The scenario as YAML (loads back to the same scenario).
std::string scenario_to_yaml(Scenario s);
// The rig the scenario renders with.
Rig scenario_rig(const Scenario& s);

}  // namespace omni::sim
