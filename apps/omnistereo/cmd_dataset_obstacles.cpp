// `omnistereo dataset obstacles`: renders simulated scenes, runs the pipeline on a few frames of
// each and writes the obstacle images the classifier will see (its own DEM and window
// hypotheses, plus the ground-truth cuboids), labelled from the ground truth
// (docs/formats.md "Obstacle image dataset", docs/classification.md).
#include <fmt/format.h>

#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "cmd_dataset_files.hpp"
#include "command.hpp"
#include "obstacle_dataset.hpp"
#include "omni/classify/geometry_features.hpp"
#include "omni/classify/obstacle_image.hpp"
#include "omni/core/error.hpp"
#include "omni/core/log.hpp"
#include "omni/core/options.hpp"
#include "omni/core/progress.hpp"
#include "omni/core/version.hpp"
#include "omni/eval/detection.hpp"
#include "omni/pipeline/pipeline.hpp"
#include "omni/sim/simulator.hpp"

namespace omni::cli {
namespace {

namespace fs = std::filesystem;

struct Args {
  std::string out, seeds = "1000:1100", config;
  std::vector<std::string> scenarios;
  int frames_per_seed = 4;
  bool gt_boxes = true;
  double gt_min_visible = 0.5, max_range_m = 12.0;
  int size_px = 100;
  int render_size = 0;
  int generator = sim::kRandomGeneratorLatest;
  bool allow_held_out = false, force = false;
};

const char* label_of(ObjectClass c) {
  switch (c) {
    case ObjectClass::kPedestrian:
      return "pedestrian";
    case ObjectClass::kAgv:
      return "agv";
    default:
      return "other";
  }
}

double footprint_overlap_area(const Cuboid& a, const Cuboid& b) {
  std::vector<cv::Point2f> pa, pb, inter;
  for (const Eigen::Vector2d& p : a.footprint()) pa.emplace_back(float(p.x()), float(p.y()));
  for (const Eigen::Vector2d& p : b.footprint()) pb.emplace_back(float(p.x()), float(p.y()));
  return std::max(0.0, double(cv::intersectConvexConvex(pa, pb, inter, true)));
}

// The GT object a hypothesis shows: the one its footprint overlaps most (at least 10 % of the
// hypothesis's footprint), else the nearest one evaluation's matching radius allows
// (docs/evaluation.md, rule 2); -1 when none. Not one-to-one: every piece of one AGV is an AGV.
int label_hypothesis(const Obstacle& h, const std::vector<GtObject>& gt, const EvalOptions& eo,
                     double* overlap) {
  const double area = std::max(1e-4, h.cuboid.size.x() * h.cuboid.size.y());
  int best = -1;
  double best_area = 0;
  for (std::size_t g = 0; g < gt.size(); ++g) {
    const double a = footprint_overlap_area(h.cuboid, gt[g].cuboid);
    if (a > best_area) best_area = a, best = int(g);
  }
  *overlap = best_area / area;
  if (best >= 0 && *overlap >= 0.1) return best;
  best = -1;
  double best_d = 1e300;
  for (std::size_t g = 0; g < gt.size(); ++g) {
    if (!can_match(h, gt[g], eo)) continue;
    const double d = (h.cuboid.center.head<2>() - gt[g].cuboid.center.head<2>()).norm();
    if (d < best_d) best_d = d, best = int(g);
  }
  return best;
}

void write_png(const fs::path& path, const cv::Mat& img) {
  if (!cv::imwrite(path.string(), img)) throw Error(path.string(), "", "a writable PNG path");
}

int run(const Args& a) {
  std::string argv_text = fmt::format(
      "omnistereo dataset obstacles --out {} --seeds {} --frames-per-seed {} --size {} "
      "--max-range {:g} --gt-min-visible {:g} --generator {}{}",
      a.out, a.seeds, a.frames_per_seed, a.size_px, a.max_range_m, a.gt_min_visible, a.generator,
      a.gt_boxes ? "" : " --no-gt-boxes");
  for (const std::string& n : a.scenarios) argv_text += " --scenario " + n;
  if (!a.config.empty()) argv_text += " --config " + a.config;
  if (a.render_size > 0) argv_text += fmt::format(" --render-size {}", a.render_size);
  if (a.allow_held_out) argv_text += " --allow-held-out";
  const std::vector<std::int64_t> seeds = checked_dataset_seeds(a.seeds, a.scenarios, a.allow_held_out);
  PipelineOptions options;
  if (!a.config.empty()) load_options_file(a.config, options);
  const fs::path out = a.out;
  if (fs::exists(out) && !fs::is_directory(out)) throw Error(a.out, "--out", "a folder", "a file");
  if (fs::exists(out) && !fs::is_empty(out) && !a.force)
    throw Error(a.out, "--out", "an empty or new folder (use --force to overwrite)",
                "a non-empty folder");
  const std::vector<sim::Scenario> scenes =
      dataset_scenes(seeds, a.scenarios, a.generator, a.render_size);
  fs::remove_all(out / "img");
  fs::create_directories(out / "img");
  std::ofstream csv(out / "obstacles.csv");
  if (!csv) throw Error(a.out, "--out", "a writable folder");
  csv << obstacle_sample_header() << "\n";

  ObstacleImageOptions image;
  image.size_px = a.size_px;
  image.check();
  const EvalOptions eo;
  std::map<std::string, std::map<std::string, std::size_t>> counts;  // source -> label -> n
  std::size_t n = 0, n_frames = 0, n_outside = 0;
  Progress progress("dataset", scenes.size() * std::size_t(a.frames_per_seed), globals().quiet);
  sim::SimFrame frame;
  FrameOutput fo;
  cv::Mat crop, scratch;
  for (const sim::Scenario& s : scenes) {
    sim::Simulator simulator(s);
    Pipeline pipeline(simulator.rig(), options);
    const RigCamera& cam = simulator.rig().left();
    const int nframes = s.frame_count();
    for (int k = 0; k < a.frames_per_seed; ++k) {
      const std::int64_t fi = std::min<std::int64_t>(
          nframes - 1, (2 * k + 1) * std::int64_t(nframes) / (2 * a.frames_per_seed));
      simulator.render(fi, frame, true);
      pipeline.process(frame.record, frame.images, fo);
      ++n_frames;
      const std::vector<GtObject>& gt = frame.gt.objects;
      const auto emit = [&](const Cuboid& cuboid, const std::string& source, int g,
                            double overlap) {
        const ObstacleImageGeometry geo = obstacle_image_geometry(cam, cuboid, image);
        if (!cut_obstacle_image(frame.images.left, geo, crop, &scratch)) {
          ++n_outside;
          return;
        }
        ObstacleSample smp;
        smp.file = fmt::format("img/{:07d}.png", n++);
        smp.label = g >= 0 ? label_of(gt[std::size_t(g)].cls) : "other";
        smp.source = source;
        smp.scene = s.name;
        smp.seed = s.seed;
        smp.frame = fi;
        if (g >= 0) {
          smp.gt_id = gt[std::size_t(g)].id;
          smp.gt_class = std::string(class_name(gt[std::size_t(g)].cls));
          smp.gt_visible = gt[std::size_t(g)].visible_left;
        }
        smp.overlap = overlap;
        const ObstacleShape shape = obstacle_shape(cuboid);
        smp.height_m = shape.height_m;
        smp.distance_m = shape.distance_m;
        smp.length_m = shape.length_m;
        smp.width_m = shape.width_m;
        write_png(out / smp.file, crop);
        csv << obstacle_sample_line(smp) << "\n";
        ++counts[source][smp.label];
      };
      for (const auto& [source, hyps] : fo.result.hypotheses)
        for (const Obstacle& h : hyps) {
          double overlap = 0;
          const int g = label_hypothesis(h, gt, eo, &overlap);
          emit(h.cuboid, source, g, overlap);
        }
      if (a.gt_boxes)
        for (std::size_t g = 0; g < gt.size(); ++g) {
          const GtObject& o = gt[g];
          if (o.cls == ObjectClass::kStructure || o.visible_left < a.gt_min_visible ||
              o.cuboid.center.head<2>().norm() > a.max_range_m)
            continue;
          emit(o.cuboid, "gt", int(g), 1.0);
        }
      progress.step();
    }
  }
  progress.finish();
  nlohmann::json meta;
  meta["format"] = "omnistereo-obstacle-dataset";
  meta["format_version"] = 1;
  meta["omnistereo_version"] = kVersion;
  meta["command"] = argv_text;
  meta["seeds"] = seeds;
  meta["scenarios"] = a.scenarios;
  std::vector<std::string> names;
  for (const sim::Scenario& s : scenes) names.push_back(s.name);
  meta["scenes"] = names;
  meta["frames_per_seed"] = a.frames_per_seed;
  meta["generator"] = a.generator;
  meta["render_size"] = a.render_size;
  meta["image"] = {{"size_px", image.size_px}, {"margin", image.margin}};
  meta["counts"] = counts;
  meta["frames"] = n_frames;
  meta["outside_field_of_view"] = n_outside;
  std::ofstream(out / "dataset.json") << meta.dump(2) << "\n";
  log::info("dataset: {} obstacle images from {} frames of {} scenes -> {}", n, n_frames,
            scenes.size(), a.out);
  for (const auto& [source, by_label] : counts)
    for (const auto& [label, c] : by_label) log::info("  {} {}: {}", source, label, c);
  return 0;
}

const RegisterCommand kDatasetObstacles(
    "obstacles",
    "Render scenes, run the pipeline and write its obstacle images labelled from the ground "
    "truth (training and evaluation data of the obstacle classifier)",
    [](CLI::App& app) -> std::function<int()> {
      auto a = std::make_shared<Args>();
      app.add_option("--out", a->out, "Output dataset folder")->required();
      app.add_option("--seeds", a->seeds,
                     "--random scene seeds: A:B (B excluded) and single seeds, comma-separated, or "
                     "none; training seeds are 1000-1999")
          ->capture_default_str();
      app.add_option("--scenario", a->scenarios,
                     "Also a built-in scenario or scenario file (evaluation only: needs "
                     "--allow-held-out)");
      app.add_option("--frames-per-seed", a->frames_per_seed,
                     "Frames a scene, spread evenly over its duration")
          ->check(CLI::Range(1, 1000))
          ->capture_default_str();
      app.add_flag("--gt-boxes,!--no-gt-boxes", a->gt_boxes,
                   "Also cut the ground-truth cuboids of visible objects (not structure)")
          ->capture_default_str();
      app.add_option("--gt-min-visible", a->gt_min_visible,
                     "GT cuboids: visible fraction in the left camera at least")
          ->check(CLI::Range(0.0, 1.0))
          ->capture_default_str();
      app.add_option("--max-range", a->max_range_m, "GT cuboids: at most this far, m")
          ->check(CLI::Range(0.5, 100.0))
          ->capture_default_str();
      app.add_option("--size", a->size_px, "Obstacle image's longer side, px (the classifier's)")
          ->check(CLI::Range(16, 256))
          ->capture_default_str();
      app.add_option("--generator", a->generator,
                     "Random scene generator version of --seeds (docs/scenarios.md)")
          ->check(CLI::Range(1, sim::kRandomGeneratorLatest))
          ->capture_default_str();
      app.add_option("--render-size", a->render_size,
                     "Render at this image side instead of the scenario's (0: the scenario's)")
          ->check(CLI::Range(0, 4096));
      app.add_option("--config", a->config, "Pipeline options YAML (omnistereo run --dump-config)");
      app.add_flag("--allow-held-out", a->allow_held_out,
                   "Allow seeds outside 1000-1999 and built-in scenarios (evaluation sets)");
      app.add_flag("--force", a->force, "Write into a non-empty --out folder");
      return [a]() -> int { return run(*a); };
    },
    "dataset");

}  // namespace
}  // namespace omni::cli
