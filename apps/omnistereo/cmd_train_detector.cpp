// `omnistereo train detector`: trains the pedestrian window detector's boosted model
// (boost/train.hpp) on a dataset from `omnistereo dataset pedestrians`, in rounds of hard-negative
// mining as Dollár's acfTrain does: round r trains rounds[r] trees on the positives and the
// negatives so far, then runs the detector (detect/window_detector.hpp, the same code `run` uses)
// over the dataset's frames and adds its detections that overlap no pedestrian as negatives.
// Writes the model and a provenance text file beside it (docs/detector.md).
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <numeric>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "cmd_dataset_files.hpp"
#include "command.hpp"
#include "omni/boost/train.hpp"
#include "omni/core/error.hpp"
#include "omni/core/log.hpp"
#include "omni/core/progress.hpp"
#include "omni/core/random.hpp"
#include "omni/core/thread_pool.hpp"
#include "omni/core/version.hpp"
#include "omni/sim/scenario.hpp"
#include "omni/detect/acf_channels.hpp"
#include "omni/detect/window_detector.hpp"
#include "omni/detect/window_features.hpp"

namespace omni::cli {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

cv::Mat read_gray(const fs::path& p) {
  cv::Mat m = cv::imread(p.string(), cv::IMREAD_GRAYSCALE);
  if (m.empty()) throw Error(p.string(), "", "a readable PNG image");
  return m;
}

struct TrainDetectorArgs {
  std::string data, out, config;
  std::vector<int> rounds{32, 128, 512, 2048};
  int random_negatives = 10000;    // the dataset's random negatives used, at most (a seeded pick)
  int negatives_per_frame = 25;    // hard negatives a frame and round, at most
  int new_negatives = 5000;        // hard negatives a round, at most
  int max_negatives = 25000;       // negatives in the training set, at most
  double mining_threshold = -1.0;  // score a detection needs to be mined
  double pedestrian_iou = 0.1;     // a mined window overlaps every pedestrian's window less
  bool flip = true;
  bool allow_held_out = false, force = false;
  std::vector<std::string> eval;  // held-out datasets to report window figures on
  std::string evaluate_model;     // evaluate this model on --eval and exit (no training)
  std::vector<double> eval_thresholds{0, 5, 10, 15, 20, 30, 40};
  BoostTrainOptions boost;
};

// Window-level figures of a detector on a dataset's frames: its detections (after NMS) against
// the pedestrians the dataset would take as positives (visible >= min_visible, within
// max_range_m, window inside the usable image); detections on the other pedestrians are ignored.
// A detection matches a pedestrian when its window's IoU with the pedestrian's is >= 0.5.
struct WindowFigures {
  double threshold = 0;
  long tp = 0, fp = 0, fn = 0;
  long fp_near = 0;  // false positives overlapping a pedestrian's window (0.1 <= IoU < 0.5)
  double recall() const { return tp + fn > 0 ? double(tp) / double(tp + fn) : 0.0; }
  double precision() const { return tp + fp > 0 ? double(tp) / double(tp + fp) : 1.0; }
};

std::vector<WindowFigures> evaluate_windows(const BoostModel& model, WindowDetectorOptions det,
                                            const PedestrianDataset& ds,
                                            const std::vector<double>& thresholds,
                                            ThreadPool& pool) {
  const double min_visible = ds.meta.value("min_visible", 0.5);
  const double max_range = ds.meta.value("max_range_m", 12.0);
  const int win = ds.window_px, half = win / 2;
  det.threshold = *std::min_element(thresholds.begin(), thresholds.end());
  std::map<std::string, cv::Mat> masks;
  for (const DatasetFrame& f : ds.frames)
    if (!masks.count(f.mask)) masks[f.mask] = read_gray(ds.dir / f.mask);
  std::vector<std::vector<WindowFigures>> per_frame(ds.frames.size());
  pool.parallel_for(
      0, ds.frames.size(),
      [&](std::size_t b, std::size_t e) {
        std::vector<ScoredBox> boxes;
        for (std::size_t i = b; i < e; ++i) {
          const DatasetFrame& f = ds.frames[i];
          const cv::Mat& mask = masks.at(f.mask);
          WindowDetector detector(model, det, mask);
          detector.detect(read_gray(ds.dir / f.file), boxes, nullptr);
          std::vector<bool> eligible;
          for (const DatasetPedestrian& p : f.pedestrians) {
            const int cu = int(std::lround(p.u)), cv_ = int(std::lround(p.v));
            bool ok = p.visible >= min_visible && p.distance_m <= max_range && cu - half >= 0 &&
                      cv_ - half >= 0 && cu + half <= mask.cols && cv_ + half <= mask.rows;
            if (ok) {
              const cv::Rect r(cu - half, cv_ - half, win, win);
              ok = cv::countNonZero(mask(r)) >= win * win / 2;
            }
            eligible.push_back(ok);
          }
          for (double t : thresholds) {
            WindowFigures w;
            w.threshold = t;
            std::vector<bool> matched(f.pedestrians.size(), false);
            for (const ScoredBox& box : boxes) {  // decreasing score
              if (box.score < t) continue;
              int best = -1;
              double best_iou = 0.5;
              bool ignored = false, near = false;
              for (std::size_t k = 0; k < f.pedestrians.size(); ++k) {
                const double iou =
                    window_iou(box.cx(), box.cy(), f.pedestrians[k].u, f.pedestrians[k].v, win);
                near = near || iou >= 0.1;
                if (iou < 0.5) continue;
                if (!eligible[k]) {
                  ignored = true;
                } else if (!matched[k] && iou >= best_iou) {
                  best = int(k);
                  best_iou = iou;
                }
              }
              if (best >= 0) {
                matched[std::size_t(best)] = true;
                ++w.tp;
              } else if (!ignored) {
                ++w.fp;
                w.fp_near += near;
              }
            }
            for (std::size_t k = 0; k < f.pedestrians.size(); ++k)
              w.fn += eligible[k] && !matched[k];
            per_frame[i].push_back(w);
          }
        }
      },
      pool.size() * 4);
  std::vector<WindowFigures> total(thresholds.size());
  for (std::size_t k = 0; k < thresholds.size(); ++k) {
    total[k].threshold = thresholds[k];
    for (const auto& f : per_frame) {
      total[k].tp += f[k].tp;
      total[k].fp += f[k].fp;
      total[k].fn += f[k].fn;
      total[k].fp_near += f[k].fp_near;
    }
  }
  return total;
}

// The features of the window in the middle of a crop (crop_px square, window_px window).
class CropFeatures {
 public:
  CropFeatures(const AcfWindowLayout& layout, int crop_px)
      : layout_(layout), computer_(layout.channels),
        offset_cells_((crop_px - layout.window_px()) / 2 / layout.channels.shrink) {}
  void compute(const cv::Mat& crop, float* out) {
    computer_.compute(crop, channels_, nullptr);
    acf_window_features(channels_, layout_, offset_cells_, offset_cells_, out);
  }

 private:
  AcfWindowLayout layout_;
  AcfChannelComputer computer_;
  AcfChannels channels_;
  int offset_cells_;
};

// What each round did, for the provenance file.
struct RoundReport {
  int trees = 0;
  std::size_t positives = 0, negatives = 0, mined = 0;
  double train_s = 0, mine_s = 0, training_error = 0;
  std::string stop_reason;
  double windows_scanned_per_frame = 0;
};

const RegisterCommand kTrainDetector(
    "detector",
    "Train the pedestrian window detector (ACF + boosted trees) with hard-negative mining",
    [](CLI::App& app) -> std::function<int()> {
      auto a = std::make_shared<TrainDetectorArgs>();
      app.add_option("--data", a->data, "Dataset folder (omnistereo dataset pedestrians)")
          ->required()
          ->check(CLI::ExistingDirectory);
      app.add_option("--out", a->out, "Model file to write (e.g. models/pedestrian-acf.json)");
      app.add_option("--config", a->config,
                     "YAML of the window detector's options (the channels and window must be "
                     "those the detector runs with)");
      app.add_option("--rounds", a->rounds,
                     "Trees of each round; hard negatives are mined after every round but the last")
          ->delimiter(',')
          ->check(CLI::Range(1, 65536))
          ->capture_default_str();
      app.add_option("--random-negatives", a->random_negatives,
                     "The dataset's random negatives to start from, at most (a seeded pick)")
          ->check(CLI::Range(1, 10000000))
          ->capture_default_str();
      app.add_option("--negatives-per-frame", a->negatives_per_frame,
                     "Hard negatives mined a frame and round, at most")
          ->check(CLI::Range(1, 10000))
          ->capture_default_str();
      app.add_option("--new-negatives", a->new_negatives, "Hard negatives a round, at most")
          ->check(CLI::Range(0, 1000000))
          ->capture_default_str();
      app.add_option("--max-negatives", a->max_negatives, "Negatives in the training set, at most")
          ->check(CLI::Range(1, 10000000))
          ->capture_default_str();
      app.add_option("--mining-threshold", a->mining_threshold,
                     "Score a detection needs to be mined as a hard negative")
          ->capture_default_str();
      app.add_flag("--flip,!--no-flip", a->flip, "Add mirrored copies of the positives")
          ->capture_default_str();
      app.add_option("--variant", a->boost.variant, "real or discrete AdaBoost")
          ->check(CLI::IsMember({"real", "discrete"}))
          ->capture_default_str();
      app.add_option("--depth", a->boost.depth, "Tree depth")
          ->check(CLI::Range(1, 4))
          ->capture_default_str();
      app.add_option("--feature-fraction", a->boost.feature_fraction,
                     "Fraction of the features each tree may use")
          ->check(CLI::Range(1e-6, 1.0))
          ->capture_default_str();
      app.add_option("--seed", a->boost.seed, "Seed (feature sampling, quantiser, mining order)")
          ->capture_default_str();
      app.add_flag("--allow-held-out", a->allow_held_out,
                   "Allow a dataset with scenes outside the training seeds (experiments only)");
      app.add_flag("--force", a->force, "Overwrite --out");
      app.add_option("--eval", a->eval,
                     "Datasets of held-out scenes (dataset pedestrians --allow-held-out) to report "
                     "window recall and precision on")
          ->check(CLI::ExistingDirectory);
      app.add_option("--evaluate-only", a->evaluate_model,
                     "Do not train: report this model's window figures on the --eval datasets")
          ->check(CLI::ExistingFile);
      app.add_option("--eval-thresholds", a->eval_thresholds, "Detector thresholds of the report")
          ->delimiter(',')
          ->capture_default_str();
      return [a]() -> int {
        const auto t_start = Clock::now();
        if (a->rounds.empty()) throw UsageError("", "--rounds", "at least one round");
        const fs::path out = a->out;
        if (a->evaluate_model.empty() && a->out.empty())
          throw UsageError("", "--out", "the model file to write");
        if (a->evaluate_model.empty() && fs::exists(out) && !a->force)
          throw Error(a->out, "--out", "a new file (use --force to overwrite)", "an existing file");
        WindowDetectorOptions det;
        if (!a->config.empty()) load_options_file(a->config, det);
        const AcfWindowLayout layout = det.layout();
        const nlohmann::json layout_json = layout.to_json();
        const PedestrianDataset ds = read_pedestrian_dataset(a->data);
        std::vector<PedestrianDataset> evals;
        for (const std::string& e : a->eval) {
          evals.push_back(read_pedestrian_dataset(e));
          if (evals.back().window_px != ds.window_px || evals.back().image_px != ds.image_px)
            throw Error(e, "window_px", "the training dataset's window and image size");
          // An evaluation set shares no scene with the training set (--evaluate-only may report
          // on training scenes too, labelled as such: that is where a threshold is chosen).
          if (a->evaluate_model.empty())
            for (const DatasetFrame& f : evals.back().frames)
              for (const DatasetFrame& g : ds.frames)
                if (f.scene == g.scene)
                  throw Error(e, f.file, "scenes the training set does not have", f.scene);
        }
        if (a->eval_thresholds.empty()) a->eval_thresholds = {det.threshold};
        if (!a->evaluate_model.empty()) {
          const BoostModel m = load_window_model(a->evaluate_model, det);
          for (std::size_t e = 0; e < evals.size(); ++e) {
            bool training = false;
            for (const DatasetFrame& f : evals[e].frames)
              training = training || (is_training_seed(f.seed) &&
                                      sim::is_random_scenario_name(f.scene, f.seed));
            fmt::print("{} on {} ({} frames, {})\n| threshold | recall | precision | tp | fp | fn | "
                       "fp near a pedestrian |\n|---|---|---|---|---|---|---|\n",
                       a->evaluate_model, a->eval[e], evals[e].frames.size(),
                       training ? "training scenes" : "held-out scenes");
            for (const WindowFigures& w :
                 evaluate_windows(m, det, evals[e], a->eval_thresholds, ThreadPool::shared()))
              fmt::print("| {:g} | {:.3f} | {:.3f} | {} | {} | {} | {} |\n", w.threshold,
                         w.recall(), w.precision(), w.tp, w.fp, w.fn, w.fp_near);
          }
          return 0;
        }
        const std::string meta = (fs::path(a->data) / "dataset.json").string();
        if (ds.window_px != layout.window_px())
          throw Error(meta, "window_px",
                      fmt::format("{} px, the detector's window", layout.window_px()),
                      std::to_string(ds.window_px));
        if ((ds.crop_px - ds.window_px) % (2 * layout.channels.shrink) != 0)
          throw Error(meta, "crop_px",
                      fmt::format("window_px plus a multiple of {} px", 2 * layout.channels.shrink),
                      std::to_string(ds.crop_px));
        if (ds.image_px != acf_image_size(1.0, layout.channels.shrink))
          throw Error(meta, "image_px",
                      fmt::format("{} px, the detector's scale-1 image",
                                  acf_image_size(1.0, layout.channels.shrink)),
                      std::to_string(ds.image_px));
        // The split: a detector is never trained on an evaluation scene.
        if (!a->allow_held_out) {
          for (const DatasetSample& s : ds.samples)
            if (!is_training_seed(s.seed) || !sim::is_random_scenario_name(s.scene, s.seed))
              throw Error((fs::path(a->data) / "samples.csv").string(), s.file,
                          fmt::format("training scenes only (random seeds {}-{})", kTrainSeedMin,
                                      kTrainSeedMax),
                          s.scene);
          for (const DatasetFrame& f : ds.frames)
            if (!is_training_seed(f.seed) || !sim::is_random_scenario_name(f.scene, f.seed))
              throw Error((fs::path(a->data) / "frames.jsonl").string(), f.file,
                          fmt::format("training scenes only (random seeds {}-{})", kTrainSeedMin,
                                      kTrainSeedMax),
                          f.scene);
        }
        std::vector<const DatasetSample*> pos, neg;
        for (const DatasetSample& s : ds.samples) (s.positive ? pos : neg).push_back(&s);
        if (pos.empty() || neg.empty())
          throw Error(a->data, "samples.csv", "positive and negative samples",
                      fmt::format("{} positives, {} negatives", pos.size(), neg.size()));
        ThreadPool& pool = ThreadPool::shared();
        const int nf = layout.num_features();

        // Features of the crops, a chunk at a time, into the quantised set. The quantiser is
        // fitted first on a seeded subsample of both classes.
        const auto t_features = Clock::now();
        const int copies = a->flip ? 2 : 1;  // a positive and its mirror image
        const auto crop_rows = [&](const std::vector<const DatasetSample*>& list, bool flip,
                                   std::vector<float>& rows) {
          const int per = flip ? 2 : 1;
          rows.assign(list.size() * std::size_t(per) * std::size_t(nf), 0.0F);
          pool.parallel_for(
              0, list.size(),
              [&](std::size_t b, std::size_t e) {
                CropFeatures cf(layout, ds.crop_px);
                cv::Mat mirrored;
                for (std::size_t i = b; i < e; ++i) {
                  const cv::Mat crop = read_gray(ds.dir / list[i]->file);
                  if (crop.cols != ds.crop_px || crop.rows != ds.crop_px)
                    throw Error((ds.dir / list[i]->file).string(), "",
                                fmt::format("a {0} x {0} crop", ds.crop_px),
                                fmt::format("{} x {}", crop.cols, crop.rows));
                  cf.compute(crop, rows.data() + (i * per) * std::size_t(nf));
                  if (flip) {
                    cv::flip(crop, mirrored, 1);
                    cf.compute(mirrored, rows.data() + (i * per + 1) * std::size_t(nf));
                  }
                }
              },
              pool.size() * 4);
        };
        SplitMix64 rng{mix64(a->boost.seed ^ 0x747261696eULL)};
        const auto subsample = [&](std::vector<const DatasetSample*> list, std::size_t n) {
          for (std::size_t i = 0; i < std::min(n, list.size()); ++i)
            std::swap(list[i], list[i + rng.below(list.size() - i)]);
          if (list.size() > n) list.resize(n);
          return list;
        };
        if (neg.size() > std::size_t(a->random_negatives)) {
          neg = subsample(neg, std::size_t(a->random_negatives));
          std::sort(neg.begin(), neg.end());  // dataset order
        }
        std::vector<float> rows_a, rows_b;
        crop_rows(subsample(pos, 2500), false, rows_a);
        crop_rows(subsample(neg, 2500), false, rows_b);
        const FeatureRows fit_sets[] = {{rows_a.data(), rows_a.size() / nf, std::size_t(nf)},
                                        {rows_b.data(), rows_b.size() / nf, std::size_t(nf)}};
        TrainingSet set(FeatureQuantizer::fit(fit_sets, nf, "quantile", a->boost.seed, 5000, &pool));
        set.reserve(pos.size() * copies + std::size_t(a->max_negatives));
        constexpr std::size_t kChunk = 1024;
        for (int cls = 0; cls < 2; ++cls) {
          const auto& list = cls == 0 ? pos : neg;
          const std::size_t limit =
              cls == 0 ? list.size() : std::min<std::size_t>(list.size(), a->max_negatives);
          for (std::size_t b = 0; b < limit; b += kChunk) {
            const std::vector<const DatasetSample*> part(list.begin() + std::ptrdiff_t(b),
                                                         list.begin() + std::ptrdiff_t(std::min(limit, b + kChunk)));
            crop_rows(part, cls == 0 && a->flip, rows_a);
            set.add_rows({rows_a.data(), rows_a.size() / nf, std::size_t(nf)}, cls == 0, pool);
          }
        }
        rows_a = {};
        rows_b = {};
        const double features_s = seconds_since(t_features);
        log::info("train detector: {} positives ({} crops{}), {} negatives; features {:.1f} s",
                  set.num_positives(), pos.size(), a->flip ? " and their mirror images" : "",
                  set.num_negatives(), features_s);

        // Frames for mining, in a seeded order (the per-round cap takes the first ones).
        std::vector<std::size_t> frame_order(ds.frames.size());
        std::iota(frame_order.begin(), frame_order.end(), std::size_t(0));
        for (std::size_t i = 0; i + 1 < frame_order.size(); ++i)
          std::swap(frame_order[i], frame_order[i + rng.below(frame_order.size() - i)]);
        std::map<std::string, cv::Mat> masks;
        for (const DatasetFrame& f : ds.frames)
          if (!masks.count(f.mask)) masks[f.mask] = read_gray(ds.dir / f.mask);

        BoostModel model;
        std::vector<RoundReport> reports;
        for (std::size_t r = 0; r < a->rounds.size(); ++r) {
          RoundReport rep;
          rep.trees = a->rounds[r];
          rep.positives = set.num_positives();
          rep.negatives = set.num_negatives();
          BoostTrainOptions bo = a->boost;
          bo.num_trees = a->rounds[r];
          const auto t_train = Clock::now();
          BoostTrainReport br;
          {
            Progress progress(fmt::format("round {}/{}: {} trees", r + 1, a->rounds.size(), bo.num_trees),
                              std::size_t(bo.num_trees), globals().quiet);
            model = train_boost(set, layout_json, bo, pool, &br,
                                [&](int) { progress.step(); });
          }
          rep.train_s = seconds_since(t_train);
          rep.training_error = br.training_error.empty() ? 1.0 : br.training_error.back();
          rep.stop_reason = br.stop_reason;
          log::info("train detector: round {}: {} trees on {} positives, {} negatives in {:.1f} s, "
                    "training error {:.4f} ({})",
                    r + 1, model.num_trees(), rep.positives, rep.negatives, rep.train_s,
                    rep.training_error, br.stop_reason);
          if (r + 1 == a->rounds.size()) {
            reports.push_back(rep);
            break;
          }
          // Mining: the detector over every frame; its detections that overlap no pedestrian.
          const auto t_mine = Clock::now();
          WindowDetectorOptions mo = det;
          mo.threshold = a->mining_threshold;
          struct Mined {
            double score;
            std::vector<float> x;
          };
          std::vector<std::vector<Mined>> per_frame(ds.frames.size());
          std::vector<long> scanned(ds.frames.size(), 0);
          {
            Progress progress(fmt::format("round {}: mining", r + 1), ds.frames.size(), globals().quiet);
            std::mutex progress_mutex;
            pool.parallel_for(
                0, ds.frames.size(),
                [&](std::size_t b, std::size_t e) {
                  std::vector<ScoredBox> boxes;
                  for (std::size_t i = b; i < e; ++i) {
                    const DatasetFrame& f = ds.frames[i];
                    WindowDetector detector(model, mo, masks.at(f.mask));
                    detector.detect(read_gray(ds.dir / f.file), boxes, nullptr);
                    scanned[i] = detector.timing().windows_scanned;
                    const AcfChannels& ch = detector.channels(0);
                    for (const ScoredBox& box : boxes) {
                      if (int(per_frame[i].size()) >= a->negatives_per_frame) break;
                      bool clear = true;
                      for (const DatasetPedestrian& p : f.pedestrians)
                        clear = clear && window_iou(box.cx(), box.cy(), p.u, p.v,
                                                    layout.window_px()) < a->pedestrian_iou;
                      if (!clear) continue;
                      Mined m{box.score, std::vector<float>(std::size_t(nf))};
                      const int col = int(std::lround((box.x0 + 0.5) / layout.channels.shrink));
                      const int row = int(std::lround((box.y0 + 0.5) / layout.channels.shrink));
                      acf_window_features(ch, layout, row, col, m.x.data());
                      per_frame[i].push_back(std::move(m));
                    }
                    std::lock_guard<std::mutex> lock(progress_mutex);
                    progress.step();
                  }
                },
                pool.size() * 4);
          }
          std::vector<float> hard;
          const std::size_t room =
              std::size_t(std::max(0, a->max_negatives - int(set.num_negatives())));
          const std::size_t cap = std::min<std::size_t>(room, std::size_t(a->new_negatives));
          for (std::size_t i : frame_order)
            for (const Mined& m : per_frame[i])
              if (hard.size() / nf < cap) hard.insert(hard.end(), m.x.begin(), m.x.end());
          set.add_rows({hard.data(), hard.size() / nf, std::size_t(nf)}, false, pool);
          rep.mined = hard.size() / nf;
          rep.mine_s = seconds_since(t_mine);
          rep.windows_scanned_per_frame =
              ds.frames.empty() ? 0.0
                                : double(std::accumulate(scanned.begin(), scanned.end(), 0L)) /
                                      double(ds.frames.size());
          log::info("train detector: round {}: mined {} hard negatives on {} frames in {:.1f} s",
                    r + 1, rep.mined, ds.frames.size(), rep.mine_s);
          reports.push_back(rep);
        }
        const double total_s = seconds_since(t_start);
        std::vector<std::vector<WindowFigures>> eval_figures;
        for (std::size_t e = 0; e < evals.size(); ++e) {
          eval_figures.push_back(evaluate_windows(model, det, evals[e], a->eval_thresholds, pool));
          for (const WindowFigures& w : eval_figures.back())
            log::info("train detector: {} threshold {:g}: recall {:.3f} precision {:.3f} "
                      "(tp {} fp {} fn {})",
                      a->eval[e], w.threshold, w.recall(), w.precision(), w.tp, w.fp, w.fn);
        }

        // Provenance: in the model and in a text file beside it.
        std::string command = fmt::format(
            "omnistereo train detector --data {} --out {} --rounds {} --random-negatives {} "
            "--negatives-per-frame {} "
            "--new-negatives {} --max-negatives {} --mining-threshold {:g} --variant {} --depth {} "
            "--feature-fraction {:g} --seed {}{}{}",
            a->data, a->out, fmt::join(a->rounds, ","), a->random_negatives,
            a->negatives_per_frame, a->new_negatives,
            a->max_negatives, a->mining_threshold, a->boost.variant, a->boost.depth,
            a->boost.feature_fraction, a->boost.seed, a->flip ? "" : " --no-flip",
            a->config.empty() ? "" : " --config " + a->config);
        for (const std::string& e : a->eval) command += " --eval " + e;
        nlohmann::json info;
        info["command"] = command;
        info["omnistereo_version"] = kVersion;
        info["dataset"] = {{"folder", a->data}, {"command", ds.meta.value("command", "")},
                           {"seeds", ds.meta.value("seeds", nlohmann::json::array())},
                           {"counts", ds.meta.value("counts", nlohmann::json::object())}};
        nlohmann::json rounds = nlohmann::json::array();
        for (const RoundReport& rp : reports)
          rounds.push_back({{"trees", rp.trees}, {"positives", rp.positives},
                            {"negatives", rp.negatives}, {"mined", rp.mined},
                            {"train_s", std::round(rp.train_s * 10) / 10},
                            {"mine_s", std::round(rp.mine_s * 10) / 10},
                            {"training_error", rp.training_error},
                            {"stop_reason", rp.stop_reason}});
        info["rounds"] = rounds;
        info["features_s"] = std::round(features_s * 10) / 10;
        info["total_s"] = std::round(total_s * 10) / 10;
        info["threads"] = pool.size();
        nlohmann::json ev = nlohmann::json::array();
        for (std::size_t e = 0; e < evals.size(); ++e) {
          nlohmann::json rows = nlohmann::json::array();
          for (const WindowFigures& w : eval_figures[e])
            rows.push_back({{"threshold", w.threshold}, {"tp", w.tp}, {"fp", w.fp}, {"fn", w.fn},
                            {"fp_near", w.fp_near}});
          ev.push_back({{"dataset", a->eval[e]},
                        {"seeds", evals[e].meta.value("seeds", nlohmann::json::array())},
                        {"scenarios", evals[e].meta.value("scenarios", nlohmann::json::array())},
                        {"frames", evals[e].frames.size()},
                        {"figures", rows}});
        }
        info["window_evaluation"] = ev;
        model.set_info(info);
        if (out.has_parent_path()) fs::create_directories(out.parent_path());
        model.save(a->out);
        const std::uintmax_t bytes = fs::file_size(out);
        fs::path txt = out;
        txt.replace_extension(".txt");
        std::ofstream t(txt);
        t << "# " << out.filename().string() << "\n\n"
          << "The pedestrian window detector's boosted model (docs/detector.md): "
          << model.num_trees() << " depth-" << model.depth() << " trees (" << a->boost.variant
          << " AdaBoost) over " << nf << " ACF features of an " << layout.window_px() << " x "
          << layout.window_px() << " px window, " << bytes << " bytes.\n\n"
          << "Reproduce with `make models`, which runs:\n\n"
          << "    " << ds.meta.value("command", std::string("(dataset command unknown)")) << "\n"
          << "    " << command << "\n\n"
          << "Training scenes: `--random` seeds " << ds.meta.value("seeds", nlohmann::json::array()).dump()
          << " (the training range is " << kTrainSeedMin << "-" << kTrainSeedMax
          << "; the built-in scenarios and seeds 7, 13, 21, 42, 77, 500-509 are held out).\n"
          << "Dataset: " << ds.meta.value("counts", nlohmann::json::object()).dump() << "\n\n"
          << "Training: " << pool.size() << " threads, " << fmt::format("{:.1f}", total_s)
          << " s in all (features " << fmt::format("{:.1f}", features_s) << " s).\n\n"
          << "| round | trees | positives | negatives | training error | train s | mined | mine s |\n"
          << "|---|---|---|---|---|---|---|---|\n";
        for (std::size_t r = 0; r < reports.size(); ++r) {
          const RoundReport& rp = reports[r];
          t << fmt::format("| {} | {} | {} | {} | {:.4f} | {:.1f} | {} | {:.1f} |\n", r + 1,
                           rp.trees, rp.positives, rp.negatives, rp.training_error, rp.train_s,
                           rp.mined, rp.mine_s);
        }
        for (std::size_t e = 0; e < evals.size(); ++e) {
          t << "\nWindow figures on " << a->eval[e] << " (held out: seeds "
            << evals[e].meta.value("seeds", nlohmann::json::array()).dump() << ", scenarios "
            << evals[e].meta.value("scenarios", nlohmann::json::array()).dump() << ", "
            << evals[e].frames.size()
            << " frames): a detection is right when its window's IoU with a pedestrian's is >= 0.5; "
               "pedestrians less than min_visible visible or beyond max_range_m are ignored.\n\n"
            << "| threshold | recall | precision | tp | fp | fn | fp near a pedestrian |\n"
            << "|---|---|---|---|---|---|---|\n";
          for (const WindowFigures& w : eval_figures[e])
            t << fmt::format("| {:g} | {:.3f} | {:.3f} | {} | {} | {} | {} |\n", w.threshold,
                             w.recall(), w.precision(), w.tp, w.fp, w.fn, w.fp_near);
        }
        if (!t) throw Error(txt.string(), "", "a writable file");
        log::info("train detector: {} trees -> {} ({} bytes) and {}, {:.1f} s", model.num_trees(),
                  a->out, bytes, txt.string(), total_s);
        return 0;
      };
    },
    "train");

}  // namespace
}  // namespace omni::cli
