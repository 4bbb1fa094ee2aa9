// `omnistereo train classifier`: the obstacle classifier's codebook and its two boosted models
// (pedestrian vs rest, AGV vs rest) from obstacle image datasets (omnistereo dataset obstacles),
// and its single-frame evaluation on held-out ones (docs/classification.md).
#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <set>
#include <sstream>

#include "cmd_dataset_files.hpp"
#include "command.hpp"
#include "obstacle_dataset.hpp"
#include "omni/boost/train.hpp"
#include "omni/classify/geometry_features.hpp"
#include "omni/classify/obstacle_classifier.hpp"
#include "omni/core/error.hpp"
#include "omni/core/log.hpp"
#include "omni/core/progress.hpp"
#include "omni/core/random.hpp"
#include "omni/core/thread_pool.hpp"
#include "omni/core/version.hpp"
#include "omni/io/output_file.hpp"

namespace omni::cli {
namespace {

namespace fs = std::filesystem;

struct Args {
  std::vector<std::string> data, eval;
  std::string out, evaluate_model, predictions;
  CodebookTrainOptions codebook;
  DescriptorOptions descriptor;
  BoostTrainOptions boost;
  std::size_t descriptors = 1000000;
  std::size_t max_other = 0;       // 0 = all
  std::size_t max_pedestrian = 0;  // 0 = all
  double min_visible = 0.3;
  bool flip = true, force = false;
  ClassifierOptions classifier;
  // Geometry features appended to the word histograms (geometry_features.hpp): names, or
  // "none" alone.
  std::vector<std::string> geometry = {"height_m", "distance_m", "length_m", "width_m"};
};

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

struct Loaded {
  std::vector<cv::Mat> images;
  std::vector<int> labels;      // 0 pedestrian, 1 agv, 2 other
  std::vector<ObstacleShape> shapes;
  std::vector<std::string> sources, files;
  std::set<std::string> scenes;
};

// At most `max` of the samples (0 = all), a seeded pick; the salt keeps the classes' picks apart.
void seeded_pick(std::vector<const ObstacleSample*>& samples, std::size_t max,
                 std::uint64_t seed, std::uint64_t salt) {
  if (max == 0 || samples.size() <= max) return;
  SplitMix64 rng{mix64(seed ^ salt)};
  for (std::size_t i = samples.size() - 1; i > 0; --i)
    std::swap(samples[i], samples[rng.below(i + 1)]);
  samples.resize(max);
}

// The usable samples of the datasets: those labelled from a GT object less than min_visible
// visible are left out (the image shows mostly its occluder, the label is a guess).
Loaded load(const std::vector<std::string>& dirs, double min_visible, std::size_t max_other,
            std::size_t max_pedestrian, std::uint64_t seed) {
  Loaded l;
  for (const std::string& dir : dirs) {
    const ObstacleDataset ds = read_obstacle_dataset(dir);
    std::vector<const ObstacleSample*> keep, pedestrian, other;
    for (const ObstacleSample& s : ds.samples) {
      if (s.gt_id >= 0 && s.gt_visible < min_visible) continue;
      const int label = obstacle_label_index(s.label);
      (label == 2 ? other : keep).push_back(&s);
      if (label == 0) pedestrian.push_back(&s);
    }
    if (max_pedestrian > 0 && pedestrian.size() > max_pedestrian) {
      seeded_pick(pedestrian, max_pedestrian, seed, 0x7065646573ULL);  // "pedes"
      const std::set<const ObstacleSample*> picked(pedestrian.begin(), pedestrian.end());
      std::erase_if(keep, [&](const ObstacleSample* s) {
        return obstacle_label_index(s->label) == 0 && !picked.count(s);
      });
    }
    seeded_pick(other, max_other, seed, 0x6f74686572ULL);  // "other"
    keep.insert(keep.end(), other.begin(), other.end());
    for (const ObstacleSample* s : keep) {
      const fs::path p = fs::path(dir) / s->file;
      cv::Mat img = cv::imread(p.string(), cv::IMREAD_GRAYSCALE);
      if (img.empty()) throw Error(p.string(), "", "a readable PNG obstacle image");
      l.images.push_back(img);
      l.labels.push_back(obstacle_label_index(s->label));
      l.shapes.push_back({s->height_m, s->distance_m, s->length_m, s->width_m});
      l.sources.push_back(s->source);
      l.files.push_back((fs::path(dir) / s->file).string());
      l.scenes.insert(s->scene);
    }
  }
  return l;
}

// A dataset written before the footprint's sides were recorded cannot feed a model that uses them
// (checked once per dataset, before any features are computed).
void require_shapes(const Loaded& l, const std::vector<std::string>& geometry) {
  const bool sides = std::find(geometry.begin(), geometry.end(), "length_m") != geometry.end() ||
                     std::find(geometry.begin(), geometry.end(), "width_m") != geometry.end();
  if (!sides) return;
  for (std::size_t i = 0; i < l.shapes.size(); ++i)
    if (std::isnan(l.shapes[i].length_m) || std::isnan(l.shapes[i].width_m))
      throw Error((fs::path(l.files[i]).parent_path().parent_path() / "obstacles.csv").string(),
                  "length_m",
                  "the length_m and width_m columns (a dataset made by this version of dataset "
                  "obstacles) for a model that uses length_m or width_m");
}

// Features of every image (and of its mirror image with flip), rows of num_features floats.
std::vector<float> compute_features(const Loaded& l, const ClassifierModel& m, bool flip,
                                    ThreadPool& pool, const std::string& label) {
  const std::size_t nf = std::size_t(m.num_features()), copies = flip ? 2 : 1;
  std::vector<float> rows(l.images.size() * copies * nf);
  Progress progress(label, l.images.size(), globals().quiet);
  std::mutex mu;
  pool.parallel_for(
      0, l.images.size(),
      [&](std::size_t b, std::size_t e) {
        BowFeatureExtractor ex(m.descriptor, &m.codebook);
        cv::Mat mirrored;
        for (std::size_t i = b; i < e; ++i) {
          m.features(ex, l.images[i], l.shapes[i], rows.data() + i * copies * nf);
          if (flip) {
            cv::flip(l.images[i], mirrored, 1);
            m.features(ex, mirrored, l.shapes[i], rows.data() + (i * copies + 1) * nf);
          }
          std::lock_guard<std::mutex> lock(mu);
          progress.step();
        }
      },
      pool.size() * 8);
  progress.finish();
  return rows;
}

// Single-frame figures: confusion[true][predicted] over pedestrian, agv, other.
struct Confusion {
  std::size_t m[3][3] = {};
  double recall(int c) const {
    const std::size_t n = m[c][0] + m[c][1] + m[c][2];
    return n ? double(m[c][c]) / double(n) : 0.0;
  }
  double precision(int c) const {
    const std::size_t n = m[0][c] + m[1][c] + m[2][c];
    return n ? double(m[c][c]) / double(n) : 0.0;
  }
  std::string table() const {
    std::string t = "| class | recall | precision | n |\n|---|---|---|---|\n";
    for (int c = 0; c < 3; ++c)
      t += fmt::format("| {} | {:.3f} | {:.3f} | {} |\n", kObstacleLabels[c], recall(c),
                       precision(c), m[c][0] + m[c][1] + m[c][2]);
    t += "\nconfusion (rows: true class, columns: predicted)\n\n| | pedestrian | agv | other |\n"
         "|---|---|---|---|\n";
    for (int c = 0; c < 3; ++c)
      t += fmt::format("| {} | {} | {} | {} |\n", kObstacleLabels[c], m[c][0], m[c][1], m[c][2]);
    return t;
  }
  nlohmann::json to_json() const {
    nlohmann::json j;
    for (int c = 0; c < 3; ++c)
      j[kObstacleLabels[c]] = {
          {"recall", recall(c)}, {"precision", precision(c)}, {"row", {m[c][0], m[c][1], m[c][2]}}};
    return j;
  }
};

int predicted_index(ObjectClass c) {
  return c == ObjectClass::kPedestrian ? 0 : c == ObjectClass::kAgv ? 1 : 2;
}

Confusion evaluate(const Loaded& l, const std::vector<float>& rows, const ClassifierModel& m,
                   const ClassifierOptions& opt, const std::string& source = "") {
  Confusion c;
  const std::size_t nf = std::size_t(m.num_features());
  for (std::size_t i = 0; i < l.images.size(); ++i) {
    if (!source.empty() && l.sources[i] != source) continue;
    const float* x = rows.data() + i * nf;
    const double pp = BoostModel::probability(m.pedestrian.score(x));
    const double pa = BoostModel::probability(m.agv.score(x));
    ++c.m[l.labels[i]][predicted_index(decide_class(pp, pa, l.shapes[i].height_m, opt))];
  }
  return c;
}

// The --geometry names, none for "none"; anything else (an unknown name, one twice, nothing)
// is bad usage.
std::vector<std::string> checked_geometry(const std::vector<std::string>& names) {
  if (names.size() == 1 && names[0] == "none") return {};
  if (names.empty() || !valid_geometry_features(names))
    throw UsageError("", "--geometry",
                     fmt::format("none or distinct names among {}",
                                 fmt::join(geometry_feature_names(), ", ")),
                     fmt::format("{}", fmt::join(names, ",")));
  return names;
}

int run(Args& a) {
  const auto t0 = std::chrono::steady_clock::now();
  ThreadPool pool(globals().threads > 0 ? std::size_t(globals().threads) : 0);
  check_options(a.descriptor);
  check_options(a.codebook);
  check_options(a.boost);
  check_options(a.classifier);
  const std::vector<std::string> geometry = checked_geometry(a.geometry);
  std::vector<std::pair<std::string, Loaded>> evals;
  for (const std::string& e : a.eval) evals.emplace_back(e, load({e}, a.min_visible, 0, 0, 1));

  std::shared_ptr<ClassifierModel> model = std::make_shared<ClassifierModel>();
  Loaded train;
  std::string command;
  double codebook_s = 0, features_s = 0, boost_s[2] = {};
  std::size_t n_descriptors = 0;
  if (!a.evaluate_model.empty()) {
    *model = ClassifierModel::load(a.evaluate_model);
    for (const auto& [dir, e] : evals) require_shapes(e, model->geometry);
  } else {
    if (a.data.empty() || a.out.empty())
      throw UsageError("", a.data.empty() ? "--data" : "--out",
                       "--data DIR and --out MODEL (or --evaluate-only MODEL)");
    if (fs::exists(a.out) && !a.force)
      throw Error(a.out, "--out", "a new file (use --force to overwrite)", "an existing file");
    for (const std::string& d : a.data) refuse_output_is_input(a.out, "--out", {{d, "--data"}});
    train = load(a.data, a.min_visible, a.max_other, a.max_pedestrian, a.boost.seed);
    require_shapes(train, geometry);
    for (const auto& [dir, e] : evals) require_shapes(e, geometry);
    for (const std::string& s : train.scenes) {
      // "random-<seed>" (generator 1) or "random<generator>-<seed>".
      const std::size_t dash = s.find('-');
      const std::string prefix = s.substr(0, dash),
                        number = dash == std::string::npos ? "" : s.substr(dash + 1);
      const auto digits = [](const std::string& t) {
        return !t.empty() && t.size() < 10 &&
               std::all_of(t.begin(), t.end(), [](char c) { return c >= '0' && c <= '9'; });
      };
      const bool random = prefix.rfind("random", 0) == 0 &&
                          (prefix.size() == 6 || digits(prefix.substr(6))) && digits(number);
      if (!random || !is_training_seed(std::stoll(number)))
        throw Error(a.data.front(), "scene",
                    fmt::format("training scenes only (--random seeds {}-{})", kTrainSeedMin,
                                kTrainSeedMax),
                    s);
    }
    for (const auto& [dir, e] : evals)
      for (const std::string& s : e.scenes)
        if (train.scenes.count(s))
          throw Error(dir, "scene", "an evaluation set sharing no scene with the training set", s);
    std::size_t count[3] = {};
    for (int lb : train.labels) ++count[lb];
    log::info("train classifier: {} images ({} pedestrian, {} agv, {} other) from {} scenes",
              train.images.size(), count[0], count[1], count[2], train.scenes.size());
    if (count[0] == 0 || count[1] == 0 || count[2] == 0)
      throw Error(a.data.front(), "labels", "images of every class (pedestrian, agv, other)");
    // 1. The codebook: descriptors sampled evenly over the images, then k-means.
    auto t = std::chrono::steady_clock::now();
    model->descriptor = a.descriptor;
    model->geometry = geometry;
    model->image.size_px =
        train.images.empty() ? 100 : std::max(train.images[0].cols, train.images[0].rows);
    {
      const std::size_t per_image =
          std::max<std::size_t>(1, (a.descriptors + train.images.size() - 1) / train.images.size());
      std::vector<float> samples;
      samples.reserve(std::min(a.descriptors, per_image * train.images.size()) * 24 +
                      24 * per_image);
      DenseDescriptor dd(a.descriptor);
      DescriptorGrid grid;
      SplitMix64 rng{mix64(a.codebook.seed ^ 0x636f6465ULL)};
      Progress progress("descriptors", train.images.size(), globals().quiet);
      for (const cv::Mat& img : train.images) {
        dd.compute(img, grid);
        for (std::size_t k = 0; k < per_image && grid.size() > 0; ++k) {
          const std::size_t p = rng.below(grid.size());
          const float* d = grid.data.data() + p * DescriptorOptions::kDims;
          samples.insert(samples.end(), d, d + DescriptorOptions::kDims);
        }
        progress.step();
      }
      progress.finish();
      n_descriptors = samples.size() / DescriptorOptions::kDims;
      log::info("k-means: {} words over {} descriptors", a.codebook.words, n_descriptors);
      model->codebook = train_codebook(samples.data(), n_descriptors, a.codebook);
    }
    codebook_s = seconds_since(t);
    // 2. Features of every image and its mirror image.
    t = std::chrono::steady_clock::now();
    const std::vector<float> rows = compute_features(train, *model, a.flip, pool, "features");
    features_s = seconds_since(t);
    // 3. The two one-vs-rest boosted models.
    const std::size_t nf = std::size_t(model->num_features()), copies = a.flip ? 2 : 1;
    const nlohmann::json layout = model->layout();
    for (int cls = 0; cls < 2; ++cls) {
      t = std::chrono::steady_clock::now();
      std::vector<float> pos, neg;
      for (std::size_t i = 0; i < train.images.size(); ++i) {
        auto& dst = train.labels[i] == cls ? pos : neg;
        dst.insert(dst.end(), rows.begin() + std::ptrdiff_t(i * copies * nf),
                   rows.begin() + std::ptrdiff_t((i + 1) * copies * nf));
      }
      BoostTrainOptions bo = a.boost;
      bo.cascade = false;
      Progress progress(fmt::format("{} classifier", kObstacleLabels[cls]),
                        std::size_t(bo.num_trees), globals().quiet);
      BoostTrainReport report;
      BoostModel b = train_boost(
          {pos.data(), pos.size() / nf, nf}, {neg.data(), neg.size() / nf, nf}, int(nf), layout, bo,
          pool, &report, [&](int done) { progress.step(std::size_t(done) - progress.done()); });
      progress.finish();
      boost_s[cls] = seconds_since(t);
      log::info("{}: {} trees, {} positives, {} negatives, training error {:.4f} ({}), {:.1f} s",
                kObstacleLabels[cls], b.num_trees(), pos.size() / nf, neg.size() / nf,
                report.training_error.empty() ? 0.0 : report.training_error.back(),
                report.stop_reason, boost_s[cls]);
      (cls == 0 ? model->pedestrian : model->agv) = std::move(b);
    }
    command = fmt::format(
        "omnistereo train classifier{} --out {} --words {} --kmeans-iterations {} "
        "--descriptors {} --cell {} --stride {} --norm-eps {:g} --trees {} --depth {} "
        "--feature-fraction {:g} --min-visible {:g} --max-other {} --max-pedestrian {} --seed {} "
        "--geometry {}{}",
        [&] {
          std::string s;
          for (const std::string& d : a.data) s += " --data " + d;
          return s;
        }(),
        a.out, a.codebook.words, a.codebook.iterations, a.descriptors, a.descriptor.cell_px,
        a.descriptor.stride_px, a.descriptor.norm_eps, a.boost.num_trees, a.boost.depth,
        a.boost.feature_fraction, a.min_visible, a.max_other, a.max_pedestrian, a.boost.seed,
        fmt::join(a.geometry, ","),
        a.flip ? "" : " --no-flip");
    for (const std::string& e : a.eval) command += " --eval " + e;
  }

  // Evaluation (single frame) on the held-out sets.
  nlohmann::json ev = nlohmann::json::array();
  std::string report_text, predictions = "file,source,label,predicted,p_pedestrian,p_agv\n";
  for (const auto& [dir, e] : evals) {
    const std::vector<float> rows = compute_features(e, *model, false, pool, "eval features");
    const Confusion all = evaluate(e, rows, *model, a.classifier);
    if (!a.predictions.empty()) {
      const std::size_t nf = std::size_t(model->num_features());
      for (std::size_t i = 0; i < e.images.size(); ++i) {
        const float* x = rows.data() + i * nf;
        const double pp = BoostModel::probability(model->pedestrian.score(x));
        const double pa = BoostModel::probability(model->agv.score(x));
        predictions += fmt::format(
            "{},{},{},{},{:.4f},{:.4f}\n", e.files[i], e.sources[i], kObstacleLabels[e.labels[i]],
            kObstacleLabels[predicted_index(
                decide_class(pp, pa, e.shapes[i].height_m, a.classifier))],
            pp, pa);
      }
    }
    nlohmann::json by_source;
    std::string text =
        fmt::format("\nSingle-frame classification on {} (held out; scenes {}; {} images):\n\n{}",
                    dir, fmt::join(e.scenes, ", "), e.images.size(), all.table());
    for (const char* src : {"dem", "window", "gt"}) {
      const Confusion c = evaluate(e, rows, *model, a.classifier, src);
      by_source[src] = c.to_json();
      text += fmt::format("\nsource {} only:\n\n{}", src, c.table());
    }
    std::cout << text;
    report_text += text;
    ev.push_back({{"dataset", dir},
                  {"scenes", e.scenes},
                  {"images", e.images.size()},
                  {"figures", all.to_json()},
                  {"by_source", by_source}});
  }
  if (!a.predictions.empty()) write_file_atomic(a.predictions, predictions);
  if (!a.evaluate_model.empty()) return 0;

  const double total_s = seconds_since(t0);
  nlohmann::json info;
  info["command"] = command;
  info["omnistereo_version"] = kVersion;
  nlohmann::json data = nlohmann::json::array();
  for (const std::string& d : a.data) {
    const ObstacleDataset ds = read_obstacle_dataset(d);
    data.push_back({{"folder", d},
                    {"command", ds.meta.value("command", "")},
                    {"counts", ds.meta.value("counts", nlohmann::json::object())}});
  }
  info["datasets"] = data;
  info["scenes"] = train.scenes;
  info["descriptors"] = n_descriptors;
  info["seconds"] = {{"codebook", std::round(codebook_s * 10) / 10},
                     {"features", std::round(features_s * 10) / 10},
                     {"pedestrian", std::round(boost_s[0] * 10) / 10},
                     {"agv", std::round(boost_s[1] * 10) / 10},
                     {"total", std::round(total_s * 10) / 10}};
  info["threads"] = pool.size();
  info["evaluation"] = ev;
  model->info = info;
  const fs::path out = a.out;
  if (out.has_parent_path()) fs::create_directories(out.parent_path());
  const std::string doc = model->to_json().dump() + "\n";
  write_file_atomic(out, doc);
  const std::uintmax_t bytes = doc.size();
  std::size_t count[3] = {};
  for (int lb : train.labels) ++count[lb];
  fs::path txt = out;
  txt.replace_extension(".txt");
  std::ostringstream t;
  t << "# " << out.filename().string() << "\n\n"
    << "The obstacle classifier (docs/classification.md): a " << model->codebook.words()
    << "-word codebook of 24-d dense HOG-type descriptors (cells of " << a.descriptor.cell_px
    << " px, grid stride " << a.descriptor.stride_px << " px) and two boosted models of "
    << model->pedestrian.num_trees() << " and " << model->agv.num_trees() << " depth-"
    << a.boost.depth << " trees over " << model->num_histogram_features()
    << " word-histogram features"
    << (model->geometry.empty()
            ? std::string()
            : fmt::format(" and {} geometry features ({})", model->geometry.size(),
                          fmt::join(model->geometry, ", ")))
    << ", " << bytes << " bytes.\n\n"
    << "Reproduce with `make models`, which runs:\n\n";
  for (const nlohmann::json& d : data) t << "    " << d.value("command", std::string()) << "\n";
  t << "    " << command << "\n\n"
    << "Training scenes (" << train.scenes.size()
    << "): " << fmt::format("{}", fmt::join(train.scenes, ", ")) << " (the training range is "
    << kTrainSeedMin << "-" << kTrainSeedMax
    << "; the built-in scenarios and seeds 7, 13, 21, 42, 77, 500-509 are held out).\n"
    << "Training images: " << train.images.size() << " (" << count[0] << " pedestrian, " << count[1]
    << " agv, " << count[2] << " other)" << (a.flip ? ", each also mirrored" : "") << "; "
    << n_descriptors << " descriptors for k-means.\n\n"
    << "Training: " << pool.size() << " threads, " << fmt::format("{:.1f}", total_s)
    << " s wall in all (codebook " << fmt::format("{:.1f}", codebook_s) << " s, features "
    << fmt::format("{:.1f}", features_s) << " s, pedestrian model "
    << fmt::format("{:.1f}", boost_s[0]) << " s, AGV model " << fmt::format("{:.1f}", boost_s[1])
    << " s).\n"
    << report_text;
  write_file_atomic(txt, t.str());
  log::info("train classifier: -> {} ({} bytes) and {}, {:.1f} s", a.out, bytes, txt.string(),
            total_s);
  return 0;
}

const RegisterCommand kTrainClassifier(
    "classifier",
    "Train the obstacle classifier (codebook, pedestrian and AGV boosted models) from obstacle "
    "image datasets; --eval reports single-frame figures on held-out ones",
    [](CLI::App& app) -> std::function<int()> {
      auto a = std::make_shared<Args>();
      app.add_option("--data", a->data,
                     "Training dataset folder (omnistereo dataset obstacles), repeatable");
      app.add_option("--out", a->out, "Model file to write (e.g. models/obstacle-classifier.json)");
      app.add_option("--eval", a->eval, "Held-out dataset folder to report on, repeatable");
      app.add_option("--evaluate-only", a->evaluate_model, "Only evaluate this model on --eval");
      app.add_option("--predictions", a->predictions,
                     "Write each --eval image's class and probabilities (CSV: file, source, label, "
                     "predicted, p_pedestrian, p_agv)");
      app.add_option("--words", a->codebook.words, "Codebook size K")->capture_default_str();
      app.add_option("--kmeans-iterations", a->codebook.iterations, "k-means iterations at most")
          ->capture_default_str();
      app.add_option("--descriptors", a->descriptors, "Descriptors sampled for k-means")
          ->check(CLI::Range(std::size_t(100), std::size_t(20000000)))
          ->capture_default_str();
      app.add_option("--cell", a->descriptor.cell_px, "Descriptor cell side, px")
          ->capture_default_str();
      app.add_option("--stride", a->descriptor.stride_px, "Descriptor grid step, px")
          ->capture_default_str();
      app.add_option("--norm-eps", a->descriptor.norm_eps, "Descriptor normalisation floor")
          ->capture_default_str();
      app.add_option("--trees", a->boost.num_trees, "Boosting rounds a classifier")
          ->capture_default_str();
      app.add_option("--depth", a->boost.depth, "Tree depth")->capture_default_str();
      app.add_option("--feature-fraction", a->boost.feature_fraction,
                     "Fraction of the features each tree may split on")
          ->capture_default_str();
      app.add_option("--min-visible", a->min_visible,
                     "Leave out images labelled from a GT object less visible than this")
          ->check(CLI::Range(0.0, 1.0))
          ->capture_default_str();
      app.add_option("--max-other", a->max_other,
                     "At most this many 'other' images a dataset (a seeded pick; 0 = all)")
          ->capture_default_str();
      app.add_option("--max-pedestrian", a->max_pedestrian,
                     "At most this many pedestrian images a dataset (a seeded pick; 0 = all)")
          ->capture_default_str();
      app.add_option("--geometry", a->geometry,
                     "Shape features after the word histograms: none, or a list of height_m, "
                     "distance_m, length_m, width_m (the paper's classifier: none)")
          ->delimiter(',')
          ->capture_default_str();
      app.add_flag("--force", a->force, "Overwrite --out and the training record beside it");
      app.add_flag("--flip,!--no-flip", a->flip, "Also train on mirror images")
          ->capture_default_str();
      app.add_option("--seed", a->boost.seed, "Seed (descriptor sampling, k-means, boosting)")
          ->capture_default_str();
      app.add_option("--pedestrian-threshold", a->classifier.pedestrian_threshold,
                     "Evaluation: probability the pedestrian classifier needs")
          ->capture_default_str();
      app.add_option("--agv-threshold", a->classifier.agv_threshold,
                     "Evaluation: probability the AGV classifier needs")
          ->capture_default_str();
      return [a]() -> int {
        a->codebook.seed = a->boost.seed;
        return run(*a);
      };
    },
    "train");

}  // namespace
}  // namespace omni::cli
