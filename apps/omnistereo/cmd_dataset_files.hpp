#pragma once
// The pedestrian window dataset that `omnistereo dataset pedestrians` writes and
// `omnistereo train detector` reads (docs/formats.md, "Pedestrian window dataset"), and the
// scene split between training and evaluation (docs/detector.md).
#include <nlohmann/json.hpp>

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "omni/sim/scenario.hpp"

namespace omni::cli {

// Training scenes are `--random` seeds in [kTrainSeedMin, kTrainSeedMax]; the built-in scenarios
// and the held-out seeds are never trained on (evaluation only).
inline constexpr std::int64_t kTrainSeedMin = 1000, kTrainSeedMax = 1999;
const std::vector<std::int64_t>& held_out_seeds();  // 7, 13, 21, 42, 77, 500..509
bool is_training_seed(std::int64_t seed);
// A --seeds value: "1000:1040" (1040 excluded), "7,13,21", a mix "1000:1010,1500", or "none".
// Throws UsageError(field "--seeds") on anything else: the text is a flag's.
std::vector<std::int64_t> parse_seed_list(const std::string& text);
// A dataset command's scene selection, checked: the --seeds list (parse_seed_list), with at
// least one seed or --scenario, and unless allow_held_out only training seeds and no built-in
// scenario. Throws UsageError naming --seeds or --scenario (bad usage, exit 2).
std::vector<std::int64_t> checked_dataset_seeds(const std::string& seeds,
                                                const std::vector<std::string>& scenarios,
                                                bool allow_held_out);
// The scenes to render: the random scenes of `seeds` (generator version `generator`), then the
// scenarios by name or file; at render_size px when > 0, without GT depth images.
std::vector<sim::Scenario> dataset_scenes(const std::vector<std::int64_t>& seeds,
                                          const std::vector<std::string>& scenarios,
                                          int generator, int render_size);

// One window sample: a crop_px x crop_px gray PNG whose central window_px x window_px square is
// the window; (u, v) its centre in the image_px x image_px frame (pixel centres at integers).
struct DatasetSample {
  std::string file;  // relative to the dataset folder
  bool positive = false;
  std::string scene;  // "random-<seed>" or a built-in scenario's name
  std::int64_t seed = 0, frame = 0, object_id = -1;
  double u = 0, v = 0;
  double angle_deg = 0;  // rotation applied about the window centre (positives' copies)
  double visible = 0;    // the pedestrian's visible fraction in the left camera (positives)
  double distance_m = 0;  // horizontal distance from the vehicle (positives)
};

struct DatasetPedestrian {
  std::int64_t id = 0;
  double u = 0, v = 0;  // image_px frame
  double visible = 0, distance_m = 0;
};

// A whole image_px x image_px left frame, for mining hard negatives away from its pedestrians.
struct DatasetFrame {
  std::string file;
  std::string mask;  // image_px PNG: 255 where a pixel is usable (image circle, off the body)
  std::string scene;
  std::int64_t seed = 0, frame = 0;
  std::vector<DatasetPedestrian> pedestrians;  // every GT pedestrian projected into the frame
};

struct PedestrianDataset {
  std::filesystem::path dir;
  nlohmann::json meta;  // dataset.json
  int image_px = 512, window_px = 80, crop_px = 128;
  std::vector<DatasetSample> samples;
  std::vector<DatasetFrame> frames;
};

// Reads dir/dataset.json, dir/samples.csv and dir/frames.jsonl; throws omni::Error naming the
// file (and line) and the field on malformed input.
PedestrianDataset read_pedestrian_dataset(const std::filesystem::path& dir);

// samples.csv's header and one line.
std::string dataset_sample_header();
std::string dataset_sample_line(const DatasetSample& s);
nlohmann::json to_json(const DatasetFrame& f);

// Intersection over union of two axis-aligned square windows of side `side` centred at a and b.
double window_iou(double au, double av, double bu, double bv, double side);

}  // namespace omni::cli
