#pragma once
// The obstacle image dataset that `omnistereo dataset obstacles` writes and
// `omnistereo train classifier` reads (docs/formats.md, "Obstacle image dataset").
#include <nlohmann/json.hpp>

#include <cstdint>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

namespace omni::cli {

// One obstacle image: a hypothesis of the pipeline (source "dem" or "window") or a ground-truth
// cuboid ("gt"), cut as the classifier cuts it, labelled from the ground truth.
struct ObstacleSample {
  std::string file;    // PNG, relative to the dataset folder
  std::string label;   // "pedestrian", "agv" or "other"
  std::string source;  // "dem", "window" or "gt"
  std::string scene;   // "random-<seed>" or a built-in scenario's name
  std::int64_t seed = 0, frame = 0;
  std::int64_t gt_id = -1;  // the GT object it was labelled from (-1: none, label "other")
  std::string gt_class;     // that object's class ("" when none)
  double gt_visible = 0;    // its visible fraction in the left camera
  double overlap = 0;       // footprint intersection / the hypothesis footprint's area
  double height_m = 0;      // the cuboid's height
  double distance_m = 0;    // its centre's ground distance from the vehicle
  // m, its footprint's longer and shorter sides; NaN in a dataset written before they were
  // recorded (its obstacles.csv has the 12 columns up to distance_m).
  double length_m = std::numeric_limits<double>::quiet_NaN();
  double width_m = std::numeric_limits<double>::quiet_NaN();
};

struct ObstacleDataset {
  std::filesystem::path dir;
  nlohmann::json meta;  // dataset.json
  std::vector<ObstacleSample> samples;
};

std::string obstacle_sample_header();
std::string obstacle_sample_line(const ObstacleSample& s);
// Reads dir/dataset.json and dir/obstacles.csv; throws omni::Error naming the file (and line)
// and the field on malformed input.
ObstacleDataset read_obstacle_dataset(const std::filesystem::path& dir);

// The class labels the classifier learns: 0 pedestrian, 1 agv, 2 other; -1 for anything else.
int obstacle_label_index(const std::string& label);
inline constexpr const char* kObstacleLabels[3] = {"pedestrian", "agv", "other"};

}  // namespace omni::cli
