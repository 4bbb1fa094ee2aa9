// The pedestrian window dataset files (cmd_dataset_files.hpp).
#include "cmd_dataset_files.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>

#include "command.hpp"
#include "omni/core/error.hpp"

namespace omni::cli {
namespace fs = std::filesystem;

const std::vector<std::int64_t>& held_out_seeds() {
  static const std::vector<std::int64_t> seeds = [] {
    std::vector<std::int64_t> s = {7, 13, 21, 42, 77};
    for (std::int64_t k = 500; k <= 509; ++k) s.push_back(k);
    return s;
  }();
  return seeds;
}

std::vector<std::int64_t> parse_seed_list(const std::string& text) {
  std::vector<std::int64_t> out;
  if (text == "none") return out;
  std::stringstream ss(text);
  for (std::string part; std::getline(ss, part, ',');) {
    const auto colon = part.find(':');
    try {
      std::size_t used = 0;
      if (colon == std::string::npos) {
        out.push_back(std::stoll(part, &used));
        if (used != part.size()) throw std::invalid_argument(part);
      } else {
        std::size_t u2 = 0;
        const std::int64_t a = std::stoll(part.substr(0, colon), &used);
        const std::int64_t b = std::stoll(part.substr(colon + 1), &u2);
        if (used != colon || u2 != part.size() - colon - 1 || b <= a || b - a > 100000)
          throw std::invalid_argument(part);
        for (std::int64_t s = a; s < b; ++s) out.push_back(s);
      }
    } catch (const std::logic_error&) {
      throw UsageError("", "--seeds", "seeds and ranges A:B (B excluded), comma-separated",
                  "'" + part + "'");
    }
  }
  return out;
}

bool is_training_seed(std::int64_t seed) {
  return seed >= kTrainSeedMin && seed <= kTrainSeedMax;
}

std::vector<std::int64_t> checked_dataset_seeds(const std::string& seeds_text,
                                                const std::vector<std::string>& scenarios,
                                                bool allow_held_out) {
  std::vector<std::int64_t> seeds = parse_seed_list(seeds_text);
  if (seeds.empty() && scenarios.empty())
    throw UsageError("", "--seeds", "at least one seed or --scenario");
  if (!allow_held_out) {
    for (std::int64_t s : seeds)
      if (!is_training_seed(s))
        throw UsageError("", "--seeds",
                    fmt::format("training seeds in [{}, {}] (or --allow-held-out)", kTrainSeedMin,
                                kTrainSeedMax),
                    std::to_string(s));
    if (!scenarios.empty())
      throw UsageError("", "--scenario", "no built-in scenario in a training set (or --allow-held-out)",
                  scenarios.front());
  }
  return seeds;
}

std::vector<sim::Scenario> dataset_scenes(const std::vector<std::int64_t>& seeds,
                                          const std::vector<std::string>& scenarios,
                                          int generator, int render_size) {
  std::vector<sim::Scenario> scenes;
  for (std::int64_t s : seeds) scenes.push_back(sim::random_scenario(s, generator));
  for (const std::string& n : scenarios) scenes.push_back(sim::load_scenario(n));
  for (sim::Scenario& s : scenes) {
    if (render_size > 0) s.rig.image_size = render_size;
    s.ground_truth.depth = false;
  }
  return scenes;
}

double window_iou(double au, double av, double bu, double bv, double side) {
  const double ox = std::max(0.0, side - std::fabs(au - bu));
  const double oy = std::max(0.0, side - std::fabs(av - bv));
  const double inter = ox * oy;
  return inter / (2.0 * side * side - inter);
}

std::string dataset_sample_header() {
  return "file,label,scene,seed,frame,object_id,u,v,angle_deg,visible,distance_m";
}

std::string dataset_sample_line(const DatasetSample& s) {
  return fmt::format("{},{},{},{},{},{},{:.3f},{:.3f},{:g},{:.3f},{:.3f}", s.file,
                     s.positive ? 1 : 0, s.scene, s.seed, s.frame, s.object_id, s.u, s.v,
                     s.angle_deg, s.visible, s.distance_m);
}

nlohmann::json to_json(const DatasetFrame& f) {
  nlohmann::json peds = nlohmann::json::array();
  for (const DatasetPedestrian& p : f.pedestrians)
    peds.push_back({{"id", p.id},
                    {"center", {std::round(p.u * 1000) / 1000, std::round(p.v * 1000) / 1000}},
                    {"visible", std::round(p.visible * 1000) / 1000},
                    {"distance_m", std::round(p.distance_m * 1000) / 1000}});
  return {{"file", f.file}, {"mask", f.mask}, {"scene", f.scene}, {"seed", f.seed}, {"frame", f.frame},
          {"pedestrians", std::move(peds)}};
}

namespace {

template <class T>
T parse_number(const std::string& cell, const std::string& where, const char* field) {
  T v{};
  const char* end = cell.data() + cell.size();
  const auto r = std::from_chars(cell.data(), end, v);
  if (r.ec != std::errc() || r.ptr != end)
    throw Error(where, field, "a number", "'" + cell + "'");
  if constexpr (std::is_floating_point_v<T>)
    if (!std::isfinite(v)) throw Error(where, field, "a finite number", "'" + cell + "'");
  return v;
}

// A file named in the dataset: relative, inside the folder.
std::string checked_file(const std::string& file, const std::string& where) {
  const fs::path p(file);
  if (file.empty() || p.is_absolute() ||
      std::any_of(p.begin(), p.end(), [](const fs::path& c) { return c == ".."; }))
    throw Error(where, "file", "a path relative to the dataset folder", "'" + file + "'");
  return file;
}

}  // namespace

PedestrianDataset read_pedestrian_dataset(const fs::path& dir) {
  PedestrianDataset d;
  d.dir = dir;
  const fs::path meta = dir / "dataset.json";
  {
    std::ifstream in(meta);
    if (!in) throw Error(meta.string(), "", "a dataset.json (omnistereo dataset pedestrians)", "no such file");
    try {
      d.meta = nlohmann::json::parse(in);
    } catch (const nlohmann::json::parse_error& e) {
      throw Error(meta.string(), "", "a JSON document", e.what());
    }
    if (!d.meta.is_object() || d.meta.value("format", "") != "omnistereo-pedestrian-dataset")
      throw Error(meta.string(), "format", "\"omnistereo-pedestrian-dataset\"");
    if (d.meta.value("format_version", 0) != 1)
      throw Error(meta.string(), "format_version", "1");
    for (auto [key, out] : {std::pair{"image_px", &d.image_px}, std::pair{"window_px", &d.window_px},
                            std::pair{"crop_px", &d.crop_px}}) {
      const auto it = d.meta.find(key);
      if (it == d.meta.end() || !it->is_number_integer() || it->get<int>() < 8 ||
          it->get<int>() > 4096)
        throw Error(meta.string(), key, "an integer in [8, 4096]");
      *out = it->get<int>();
    }
    if (d.crop_px < d.window_px || d.window_px > d.image_px)
      throw Error(meta.string(), "crop_px", "window_px <= crop_px and window_px <= image_px");
  }
  const fs::path csv = dir / "samples.csv";
  {
    std::ifstream in(csv);
    if (!in) throw Error(csv.string(), "", "a samples.csv file", "no such file");
    std::string line;
    int lineno = 0;
    while (std::getline(in, line)) {
      ++lineno;
      const std::string where = csv.string() + ":" + std::to_string(lineno);
      if (lineno == 1) {
        if (line != dataset_sample_header())
          throw Error(where, "header", "'" + dataset_sample_header() + "'", "'" + line + "'");
        continue;
      }
      if (line.empty()) continue;
      std::vector<std::string> c;
      std::stringstream ss(line);
      for (std::string cell; std::getline(ss, cell, ',');) c.push_back(cell);
      if (c.size() != 11) throw Error(where, "", "11 comma-separated fields", std::to_string(c.size()));
      DatasetSample s;
      s.file = checked_file(c[0], where);
      if (c[1] != "0" && c[1] != "1") throw Error(where, "label", "0 or 1", "'" + c[1] + "'");
      s.positive = c[1] == "1";
      s.scene = c[2];
      s.seed = parse_number<std::int64_t>(c[3], where, "seed");
      s.frame = parse_number<std::int64_t>(c[4], where, "frame");
      s.object_id = parse_number<std::int64_t>(c[5], where, "object_id");
      s.u = parse_number<double>(c[6], where, "u");
      s.v = parse_number<double>(c[7], where, "v");
      s.angle_deg = parse_number<double>(c[8], where, "angle_deg");
      s.visible = parse_number<double>(c[9], where, "visible");
      s.distance_m = parse_number<double>(c[10], where, "distance_m");
      d.samples.push_back(std::move(s));
    }
    if (lineno == 0) throw Error(csv.string(), "header", "'" + dataset_sample_header() + "'", "an empty file");
  }
  const fs::path jl = dir / "frames.jsonl";
  {
    std::ifstream in(jl);
    if (!in) throw Error(jl.string(), "", "a frames.jsonl file", "no such file");
    std::string line;
    int lineno = 0;
    while (std::getline(in, line)) {
      ++lineno;
      if (line.empty()) continue;
      const std::string where = jl.string() + ":" + std::to_string(lineno);
      try {
        const nlohmann::json j = nlohmann::json::parse(line);
        DatasetFrame f;
        f.file = checked_file(j.at("file").get<std::string>(), where);
        f.mask = checked_file(j.at("mask").get<std::string>(), where);
        f.scene = j.at("scene").get<std::string>();
        f.seed = j.at("seed").get<std::int64_t>();
        f.frame = j.at("frame").get<std::int64_t>();
        for (const auto& p : j.at("pedestrians")) {
          DatasetPedestrian q;
          q.id = p.at("id").get<std::int64_t>();
          q.u = p.at("center").at(0).get<double>();
          q.v = p.at("center").at(1).get<double>();
          q.visible = p.at("visible").get<double>();
          q.distance_m = p.at("distance_m").get<double>();
          f.pedestrians.push_back(q);
        }
        d.frames.push_back(std::move(f));
      } catch (const nlohmann::json::exception& e) {
        throw Error(where, "", "a frame record {\"file\", \"mask\", \"scene\", \"seed\", \"frame\", \"pedestrians\"}",
                    e.what());
      }
    }
  }
  return d;
}

}  // namespace omni::cli
