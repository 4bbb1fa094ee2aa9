// `omnistereo bench scenes`: the many-scene benchmark. Simulates (or takes from its cache) each
// scene, runs the pipeline on it and evaluates it, then prints per scene and in aggregate (mean
// and worst scene) Table II per source, recall by class, pedestrian recall near the vehicle, DEM
// cell accuracy and frames per second; writes bench.json and bench.png.
//
// Simulation and the pipeline run as this binary's own `simulate` and `run` subcommands, so the
// benchmark measures exactly what a user runs, every stage included. Sequences are cached by the
// hash of the effective scenario (`simulate --dump-config`), the frame count and the version: a
// rerun after a pipeline change only runs and evaluates again.
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fmt/format.h>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <regex>
#include <sstream>

#include "command.hpp"
#include "omni/core/error.hpp"
#include "omni/core/log.hpp"
#include "omni/core/version.hpp"
#include "omni/eval/detection.hpp"
#include "omni/io/results.hpp"
#include "omni/sim/scenario.hpp"
#include "omni/viz/plot.hpp"

namespace omni::cli {
namespace {

namespace fs = std::filesystem;

struct Args {
  std::string seeds = "500:510", scenarios, out, cache, config;
  int frames = 60;
  int generator = sim::kRandomGeneratorLatest;  // of the --seeds scenes
  bool oracle_depth = false, refresh = false;
};

struct Scene {
  std::string name;          // "seed-13", "warehouse-busy"
  std::string simulate_arg;  // "--random --seed 13", "--scenario warehouse-busy"
};

// Near the vehicle: the bins of the per-distance recall end at this distance, m (of the GT
// centre from the vehicle origin, as the evaluation measures it).
constexpr double kNearM = 3.0;
const std::vector<double> kDistanceBins = {0, 1.5, kNearM, 6, 11};
const std::vector<std::string> kSources = {"dem", "window", "fused"};
const std::vector<std::string> kClasses = {"pedestrian", "agv", "large_obstacle", "small_obstacle"};

std::string quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

std::string self_exe() {
  std::error_code ec;
  const fs::path p = fs::read_symlink("/proc/self/exe", ec);
  return ec ? std::string("omnistereo") : p.string();
}

struct Shell {
  int code = -1;
  std::string output;
};
Shell shell(const std::string& cmd) {
  Shell r;
  FILE* p = popen((cmd + " 2>&1").c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> buf;
  while (std::size_t n = std::fread(buf.data(), 1, buf.size(), p)) r.output.append(buf.data(), n);
  const int status = pclose(p);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

std::string tail(const std::string& s, std::size_t n = 1500) {
  return s.size() <= n ? s : "..." + s.substr(s.size() - n);
}

std::uint64_t fnv1a(const std::string& s) {
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char c : s) h = (h ^ c) * 1099511628211ull;
  return h;
}

std::vector<Scene> scenes_of(const Args& a) {
  std::vector<Scene> out;
  if (!a.seeds.empty()) {
    std::smatch m;
    static const std::regex range(R"((\d{1,9}):(\d{1,9}))"), list(R"(\d{1,9}(,\d{1,9})*)");
    if (std::regex_match(a.seeds, m, range)) {
      const long lo = std::stol(m[1]), hi = std::stol(m[2]);
      if (hi <= lo || hi - lo > 1000)
        throw UsageError("", "--seeds", "A:B with A < B and at most 1000 seeds", quote(a.seeds));
      for (long s = lo; s < hi; ++s) out.push_back({"seed-" + std::to_string(s), fmt::format("--random --generator {} --seed {}", a.generator, s)});
    } else if (std::regex_match(a.seeds, list)) {
      std::stringstream ss(a.seeds);
      for (std::string s; std::getline(ss, s, ',');) out.push_back({"seed-" + s, fmt::format("--random --generator {} --seed {}", a.generator, s)});
    } else {
      throw UsageError("", "--seeds", "A:B (B exclusive) or a comma-separated list of seeds", quote(a.seeds));
    }
  }
  if (!a.scenarios.empty()) {
    std::stringstream ss(a.scenarios);
    static const std::regex name(R"([A-Za-z0-9_.-]+)");
    for (std::string s; std::getline(ss, s, ',');) {
      if (!std::regex_match(s, name)) throw UsageError("", "--scenarios", "comma-separated scenario names", quote(s));
      out.push_back({s, "--scenario " + s});
    }
  }
  if (out.empty()) throw UsageError("", "--seeds/--scenarios", "at least one scene");
  return out;
}

fs::path default_cache() {
  if (const char* x = std::getenv("XDG_CACHE_HOME"); x && *x) return fs::path(x) / "omnistereo" / "scenes";
  if (const char* h = std::getenv("HOME"); h && *h) return fs::path(h) / ".cache" / "omnistereo" / "scenes";
  return fs::temp_directory_path() / "omnistereo-scenes";
}

// The scene's sequence folder in the cache, simulated first when it is not there yet.
fs::path cached_sequence(const Scene& s, const Args& a, const fs::path& cache, bool& simulated) {
  const std::string exe = quote(self_exe());
  const std::string sim_args = s.simulate_arg + " --frames " + std::to_string(a.frames);
  const Shell dump = shell(exe + " --quiet simulate " + sim_args + " --dump-config");
  if (dump.code != 0) throw Error("", s.name, "a scene simulate can render", tail(dump.output));
  const std::string key = fmt::format("{:016x}", fnv1a(std::string(kVersion) + "\n" + sim_args + "\n" + dump.output));
  const fs::path dir = cache / (s.name + "-" + key);
  simulated = false;
  if (!a.refresh && fs::exists(dir / ".complete")) return dir;
  // Rendered beside its final place and renamed, so an interrupted render is never taken.
  const fs::path tmp = cache / (s.name + "-" + key + ".tmp" + std::to_string(getpid()));
  fs::remove_all(tmp);
  fs::create_directories(cache);
  const Shell sim = shell(exe + " --quiet simulate " + sim_args + " --out " + quote(tmp.string()));
  if (sim.code != 0) {
    fs::remove_all(tmp);
    throw Error("", s.name, "a scene simulate can render", tail(sim.output));
  }
  std::ofstream(tmp / ".complete") << sim_args << "\n";
  fs::remove_all(dir);
  fs::rename(tmp, dir);
  simulated = true;
  return dir;
}

struct SceneResult {
  std::string name;
  bool ok = false;
  std::string error;
  EvalReport report;
  double fps = NAN;
  bool simulated = false;  // rendered by this run (false: taken from the cache)
  // The figures the tables, the JSON and the plot share; NaN where undefined.
  std::map<std::string, double> figures;
};

double value(const Counts& c, bool recall) { return recall ? c.recall() : c.precision(); }

// Recall of the pedestrian row over the distance bins that end at kNearM or before.
double near_recall(const RowResult& r) {
  Counts c;
  for (std::size_t i = 0; i + 1 < kDistanceBins.size() && i < r.by_distance.size(); ++i)
    if (kDistanceBins[i + 1] <= kNearM + 1e-9) c += r.by_distance[i];
  return c.recall();
}

void compute_figures(SceneResult& r) {
  auto& f = r.figures;
  for (const std::string& src : kSources) {
    const auto it = r.report.sources.find(src);
    if (it == r.report.sources.end()) continue;
    const SourceResult& s = it->second;
    f[src + ".pedestrian.recall"] = value(s.pedestrian.counts, true);
    f[src + ".pedestrian.precision"] = value(s.pedestrian.counts, false);
    f[src + ".pedestrian.recall_near"] = near_recall(s.pedestrian);
    f[src + ".all.recall"] = value(s.all.counts, true);
    f[src + ".all.precision"] = value(s.all.counts, false);
    for (const std::string& c : kClasses) {
      const auto k = s.all.by_class.find(c);
      f[src + ".recall." + c] = k == s.all.by_class.end() ? NAN : k->second.recall();
    }
  }
  f["dem_cells"] = r.report.dem_cells ? r.report.dem_cells->accuracy() : NAN;
  f["fps"] = r.fps;
}

SceneResult run_scene(const Scene& s, const Args& a, const fs::path& cache) {
  SceneResult r;
  r.name = s.name;
  try {
    bool& simulated = r.simulated;
    const fs::path seq = cached_sequence(s, a, cache, simulated);
    const fs::path out = fs::path(a.out) / "scenes" / s.name;
    std::string cmd = quote(self_exe()) + " --quiet run --input " + quote(seq.string()) + " --out " +
                      quote(out.string()) + " --force";
    if (!a.config.empty()) cmd += " --config " + quote(a.config);
    if (a.oracle_depth) cmd += " --oracle-depth";
    const Shell run = shell(cmd);
    if (run.code != 0) throw Error("", s.name, "a scene the pipeline runs on", tail(run.output));
    EvalOptions eo;
    eo.distance_bins_m = kDistanceBins;
    r.report = evaluate_files(seq.string(), (out / "obstacles.jsonl").string(), eo);
    r.fps = read_timing((out / "timing.json").string()).fps;
    r.ok = true;
    compute_figures(r);
    log::info("{}: {} ({} frames{})", s.name, "done", r.report.frames, simulated ? ", simulated" : ", cached");
  } catch (const std::exception& e) {
    r.error = e.what();
    log::warn("{}: {}", s.name, r.error);
  }
  return r;
}

std::string cell(double v, int digits = 3) {
  return std::isnan(v) ? std::string("n/a") : fmt::format("{:.{}f}", v, digits);
}

struct Column {
  std::string key, header;
  bool higher_is_better = true;
};

std::vector<Column> columns(const std::vector<SceneResult>& results) {
  std::vector<Column> c;
  auto has = [&](const std::string& key) {
    return std::any_of(results.begin(), results.end(), [&](auto& r) { return r.figures.count(key) > 0; });
  };
  for (const std::string& src : kSources) {
    if (!has(src + ".pedestrian.recall")) continue;
    c.push_back({src + ".pedestrian.recall", src + " ped R"});
    c.push_back({src + ".pedestrian.precision", src + " ped P"});
    c.push_back({src + ".pedestrian.recall_near", fmt::format("{} R<{:g}m", src, kNearM)});
    c.push_back({src + ".all.recall", src + " all R"});
    c.push_back({src + ".all.precision", src + " all P"});
    if (src == "dem")
      for (const std::string k : {"agv", "large_obstacle", "small_obstacle"})
        c.push_back({"dem.recall." + k, k == "agv" ? "dem agv R" : k == "large_obstacle" ? "dem large R" : "dem small R"});
  }
  c.push_back({"dem_cells", "cells"});
  c.push_back({"fps", "fps"});
  return c;
}

int run(const Args& a) {
  if (a.out.empty()) throw UsageError("", "--out", "a folder for the runs, bench.json and bench.png");
  if (a.frames < 1 || a.frames > 100000) throw UsageError("", "--frames", "a frame count in [1, 100000]");
  const std::vector<Scene> scenes = scenes_of(a);
  const fs::path cache = a.cache.empty() ? default_cache() : fs::path(a.cache);
  fs::create_directories(a.out);
  std::vector<SceneResult> results;
  for (const Scene& s : scenes) results.push_back(run_scene(s, a, cache));

  std::vector<SceneResult> ok;
  for (const auto& r : results)
    if (r.ok) ok.push_back(r);
  const std::vector<Column> cols = columns(ok);
  // Mean over the scenes where a figure is defined, and the worst scene.
  std::map<std::string, double> mean, worst;
  std::map<std::string, std::string> worst_scene;
  for (const Column& c : cols) {
    double sum = 0;
    int n = 0;
    for (const auto& r : ok) {
      const auto it = r.figures.find(c.key);
      if (it == r.figures.end() || std::isnan(it->second)) continue;
      sum += it->second;
      ++n;
      if (!worst.count(c.key) || (c.higher_is_better ? it->second < worst[c.key] : it->second > worst[c.key])) {
        worst[c.key] = it->second;
        worst_scene[c.key] = r.name;
      }
    }
    mean[c.key] = n ? sum / n : NAN;
    if (!worst.count(c.key)) worst[c.key] = NAN;
  }

  // The table.
  std::string header = fmt::format("{:<22}", "scene");
  for (const Column& c : cols) header += fmt::format(" {:>11}", c.header);
  std::cout << fmt::format("bench scenes: {} scenes of {} frames ({}), cache {}\n", scenes.size(), a.frames,
                           a.oracle_depth ? "oracle depth" : "stereo", cache.string())
            << header << "\n";
  for (const auto& r : results) {
    std::string line = fmt::format("{:<22}", r.name);
    if (!r.ok) {
      std::cout << line << " failed: " << r.error.substr(0, 200) << "\n";
      continue;
    }
    for (const Column& c : cols) {
      const auto it = r.figures.find(c.key);
      line += fmt::format(" {:>11}", cell(it == r.figures.end() ? NAN : it->second, c.key == "fps" ? 1 : 3));
    }
    std::cout << line << "\n";
  }
  std::string mline = fmt::format("{:<22}", "mean"), wline = fmt::format("{:<22}", "worst");
  for (const Column& c : cols) {
    mline += fmt::format(" {:>11}", cell(mean[c.key], c.key == "fps" ? 1 : 3));
    wline += fmt::format(" {:>11}", cell(worst[c.key], c.key == "fps" ? 1 : 3));
  }
  std::cout << mline << "\n" << wline << "\n";
  for (const Column& c : cols)
    if (worst_scene.count(c.key)) std::cout << fmt::format("  worst {:<14} {}\n", c.header, worst_scene[c.key]);

  // bench.json
  nlohmann::json j;
  j["frames"] = a.frames;
  j["generator"] = a.generator;
  j["depth"] = a.oracle_depth ? "oracle" : "stereo";
  j["near_m"] = kNearM;
  j["distance_bins_m"] = kDistanceBins;
  j["scenes"] = nlohmann::json::array();
  auto num = [](double v) { return std::isnan(v) ? nlohmann::json(nullptr) : nlohmann::json(v); };
  for (const auto& r : results) {
    nlohmann::json s{{"name", r.name}, {"ok", r.ok}, {"simulated", r.simulated}};
    if (!r.ok) s["error"] = r.error;
    else {
      for (const auto& [k, v] : r.figures) s["figures"][k] = num(v);
      s["report"] = to_json(r.report);
    }
    j["scenes"].push_back(s);
  }
  for (const Column& c : cols) {
    j["mean"][c.key] = num(mean[c.key]);
    j["worst"][c.key] = {{"value", num(worst[c.key])}, {"scene", worst_scene.count(c.key) ? worst_scene[c.key] : ""}};
  }
  const fs::path json_path = fs::path(a.out) / "bench.json";
  std::ofstream(json_path) << j.dump(2) << "\n";

  // bench.png: the DEM's pedestrian and obstacle figures per scene.
  std::vector<std::string> names;
  for (const auto& r : ok) names.push_back(r.name);
  names.push_back("mean");
  std::vector<PlotSeries> series;
  std::size_t i = 0;
  for (const Column& c : cols) {
    if (c.key == "fps" || c.key.rfind("dem", 0) != 0 || c.key.find(".all.precision") != std::string::npos) continue;
    PlotSeries s{c.header, {}, plot_color(i++)};
    for (const auto& r : ok) s.values.push_back(r.figures.count(c.key) ? r.figures.at(c.key) : NAN);
    s.values.push_back(mean[c.key]);
    series.push_back(std::move(s));
  }
  PlotOptions po;
  po.title = fmt::format("bench scenes: DEM per scene ({} frames each, {})", a.frames,
                         a.oracle_depth ? "oracle depth" : "stereo");
  po.width = std::max(1000, 150 * int(names.size()));
  const fs::path png_path = fs::path(a.out) / "bench.png";
  cv::imwrite(png_path.string(), bar_chart(names, series, po));
  std::cout << "wrote " << json_path.string() << " and " << png_path.string() << "\n";
  return ok.size() == results.size() ? 0 : 1;
}

const RegisterBench kBenchScenes(
    "scenes",
    "Many-scene benchmark: simulate (cached), run and evaluate each scene; per scene, mean and worst",
    [](CLI::App& app) -> std::function<int()> {
      auto a = std::make_shared<Args>();
      app.add_option("--seeds", a->seeds, "Random scenes: seeds A:B (B exclusive) or a list 13,21; '' for none")
          ->capture_default_str();
      app.add_option("--generator", a->generator, "Random scene generator version of --seeds (docs/scenarios.md)")
          ->capture_default_str()
          ->check(CLI::Range(1, sim::kRandomGeneratorLatest));
      app.add_option("--scenarios", a->scenarios, "Built-in scenarios too, comma-separated (warehouse-busy,occlusion)");
      app.add_option("--frames", a->frames, "Frames a scene")->capture_default_str()->check(CLI::Range(1, 100000));
      app.add_option("--out", a->out, "Output folder: scenes/<name>/ runs, bench.json, bench.png")->required();
      app.add_option("--cache", a->cache, "Sequence cache (default: ~/.cache/omnistereo/scenes)");
      app.add_option("--config", a->config, "Pipeline options YAML for every run");
      app.add_flag("--oracle-depth", a->oracle_depth, "Run the stages after stereo on GT depth");
      app.add_flag("--refresh", a->refresh, "Render the scenes again even when cached");
      return [a] { return run(*a); };
    });

}  // namespace
}  // namespace omni::cli
