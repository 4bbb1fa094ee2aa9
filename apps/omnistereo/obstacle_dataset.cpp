// The obstacle image dataset files (obstacle_dataset.hpp).
#include "obstacle_dataset.hpp"

#include <fmt/format.h>

#include <sstream>

#include "omni/core/error.hpp"
#include "omni/core/input_limits.hpp"

namespace omni::cli {
namespace fs = std::filesystem;

namespace {
// The header of the datasets written before the footprint's sides were recorded.
const std::string kHeader12 =
    "file,label,source,scene,seed,frame,gt_id,gt_class,gt_visible,overlap,height_m,distance_m";
}  // namespace

std::string obstacle_sample_header() { return kHeader12 + ",length_m,width_m"; }

std::string obstacle_sample_line(const ObstacleSample& s) {
  return fmt::format("{},{},{},{},{},{},{},{},{:.4f},{:.4f},{:.3f},{:.3f},{:.3f},{:.3f}", s.file,
                     s.label, s.source, s.scene, s.seed, s.frame, s.gt_id, s.gt_class,
                     s.gt_visible, s.overlap, s.height_m, s.distance_m, s.length_m, s.width_m);
}

int obstacle_label_index(const std::string& label) {
  for (int k = 0; k < 3; ++k)
    if (label == kObstacleLabels[k]) return k;
  return -1;
}

ObstacleDataset read_obstacle_dataset(const fs::path& dir) {
  ObstacleDataset d;
  d.dir = dir;
  const fs::path meta = dir / "dataset.json";
  const std::string text =
      read_text_file(meta, "an obstacle dataset's dataset.json", limits::kMaxSmallJsonBytes);
  try {
    d.meta = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    throw Error(meta.string(), "", "a JSON document",
                "a parse error at byte " + std::to_string(e.byte));
  }
  if (!d.meta.is_object() || d.meta.value("format", "") != "omnistereo-obstacle-dataset")
    throw Error(meta.string(), "format", "\"omnistereo-obstacle-dataset\"");
  if (d.meta.value("format_version", 0) != 1) throw Error(meta.string(), "format_version", "1");
  const fs::path csv = dir / "obstacles.csv";
  LineReader lines(csv, "an obstacle dataset's obstacles.csv");
  std::string line;
  if (!lines.next(line) || (line != obstacle_sample_header() && line != kHeader12))
    throw Error(csv.string(), "line 1", "the header " + obstacle_sample_header());
  const std::size_t columns = line == kHeader12 ? 12 : 14;
  while (lines.next(line)) {
    if (line.empty()) continue;
    const std::string where = csv.string() + ":" + std::to_string(lines.line_number());
    std::vector<std::string> f;
    std::stringstream ss(line);
    for (std::string part; std::getline(ss, part, ',');) f.push_back(part);
    if (line.back() == ',') f.emplace_back();
    if (f.size() != columns)
      throw Error(where, "", std::to_string(columns) + " comma-separated fields",
                  std::to_string(f.size()));
    ObstacleSample s;
    try {
      s.file = f[0];
      s.label = f[1];
      s.source = f[2];
      s.scene = f[3];
      s.seed = std::stoll(f[4]);
      s.frame = std::stoll(f[5]);
      s.gt_id = std::stoll(f[6]);
      s.gt_class = f[7];
      s.gt_visible = std::stod(f[8]);
      s.overlap = std::stod(f[9]);
      s.height_m = std::stod(f[10]);
      s.distance_m = std::stod(f[11]);
      if (columns == 14) {
        s.length_m = std::stod(f[12]);
        s.width_m = std::stod(f[13]);
      }
    } catch (const std::logic_error&) {
      throw Error(where, "", "numbers in the numeric fields", quote_for_message(line));
    }
    if (obstacle_label_index(s.label) < 0)
      throw Error(where, "label", "pedestrian, agv or other", quote_for_message(s.label));
    if (s.file.empty() || s.file.find("..") != std::string::npos || s.file.front() == '/')
      throw Error(where, "file", "a relative path inside the dataset", quote_for_message(s.file));
    d.samples.push_back(std::move(s));
  }
  return d;
}

}  // namespace omni::cli
