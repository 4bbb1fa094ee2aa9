// `omnistereo bench classify`: the obstacle classifier on one simulated frame: classify() for N
// obstacles (default 20, the budget: 3 ms on 2 cores), median wall and CPU time, and a
// single-threaded breakdown by stage (image cut, descriptors, words and histograms, boosting).
#include <fmt/format.h>

#include <chrono>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>
#include <random>

#include "bench_clock.hpp"
#include "command.hpp"
#include "omni/classify/obstacle_classifier.hpp"
#include "omni/core/error.hpp"
#include "omni/core/thread_pool.hpp"
#include "omni/sim/scenario.hpp"
#include "omni/sim/simulator.hpp"

namespace omni::cli {
namespace {

struct Args {
  std::string model, scenario = "warehouse-busy";
  int frame = 40, repeat = 30, threads = 2, obstacles = 20;
  bool json = false;
};

// Without a trained model: a random 100-word codebook and 2048 random depth-2 trees a class
// (scoring sums every tree either way: the time is a trained model's).
std::shared_ptr<ClassifierModel> stand_in_model() {
  auto m = std::make_shared<ClassifierModel>();
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> u(0.0F, 0.4F);
  std::vector<float> centers(100 * std::size_t(Codebook::kDims));
  for (float& c : centers) c = u(rng);
  m->codebook = Codebook(centers);
  for (BoostModel* b : {&m->pedestrian, &m->agv}) {
    *b = BoostModel(BoostVariant::kReal, 2, m->num_features(), m->layout());
    for (int t = 0; t < 2048; ++t) {
      std::array<std::int32_t, 3> f;
      std::array<float, 3> thr;
      std::array<float, 4> leaves;
      for (int k = 0; k < 3; ++k) f[k] = std::int32_t(rng() % 2500), thr[k] = 0.01F;
      for (float& l : leaves) l = float(int(rng() % 200) - 100) * 1e-3F;
      b->add_tree(f, thr, leaves);
    }
  }
  return m;
}

int run_bench(const Args& a) {
  ThreadPool::set_shared_size(std::size_t(a.threads));
  ThreadPool& pool = ThreadPool::shared();
  sim::Simulator simulator(sim::load_scenario(a.scenario));
  sim::SimFrame frame;
  simulator.render(a.frame, frame, true);
  const cv::Mat& left = frame.images.left;
  // The frame's real objects (not structure), nearest first, repeated up to N.
  std::vector<Obstacle> real;
  for (const GtObject& g : frame.gt.objects)
    if (g.cls != ObjectClass::kStructure && g.cuboid.center.head<2>().norm() < 11.0) {
      Obstacle o;
      o.cuboid = g.cuboid;
      real.push_back(o);
    }
  if (real.empty()) throw Error("", "--frame", "a frame with objects within 11 m");
  std::sort(real.begin(), real.end(), [](const Obstacle& x, const Obstacle& y) {
    return x.cuboid.center.head<2>().norm() < y.cuboid.center.head<2>().norm();
  });
  std::vector<Obstacle> obstacles;
  for (int i = 0; i < a.obstacles; ++i) obstacles.push_back(real[std::size_t(i) % real.size()]);

  ClassifierOptions o;
  if (!a.model.empty()) o.model = a.model;
  std::string model_desc;
  ObstacleClassifier classifier;
  const std::string path = resolve_classifier_model(o.model);
  if (path.empty()) {
    classifier = ObstacleClassifier(simulator.rig(), o, stand_in_model());
    model_desc = "none trained: a random 100-word codebook, 2 x 2048 random depth-2 trees";
  } else {
    classifier = ObstacleClassifier(simulator.rig(), o);
    model_desc =
        fmt::format("{} ({} + {} trees, {} words, stride {} px)", path,
                    classifier.model().pedestrian.num_trees(), classifier.model().agv.num_trees(),
                    classifier.model().codebook.words(), classifier.model().descriptor.stride_px);
  }
  const ClassifierModel& m = classifier.model();
  std::vector<Classification> out;
  classifier.classify(left, obstacles, out, &pool);  // warm-up: scratch buffers grow
  std::vector<double> wall, cpu, cut, desc, words, boost;
  BowFeatureExtractor ex(m.descriptor, &m.codebook);
  DenseDescriptor dd(m.descriptor);
  DescriptorGrid grid;
  std::vector<std::uint16_t> w;
  std::vector<int> counts(16 * std::size_t(m.codebook.words()));
  std::vector<float> feat(std::size_t(m.num_features()));
  cv::Mat img, scratch;
  double positions = 0;
  for (int r = 0; r < a.repeat; ++r) {
    auto t0 = std::chrono::steady_clock::now();
    double c0 = cpu_ms();
    classifier.classify(left, obstacles, out, &pool);
    wall.push_back(ms_since(t0));
    cpu.push_back(cpu_ms() - c0);
    // Single-threaded, stage by stage.
    double s_cut = 0, s_desc = 0, s_words = 0, s_boost = 0;
    positions = 0;
    for (const Obstacle& ob : obstacles) {
      t0 = std::chrono::steady_clock::now();
      const ObstacleImageGeometry g =
          obstacle_image_geometry(simulator.rig().left(), ob.cuboid, m.image);
      if (!cut_obstacle_image(left, g, img, &scratch)) continue;
      s_cut += ms_since(t0);
      t0 = std::chrono::steady_clock::now();
      dd.compute(img, grid);
      s_desc += ms_since(t0);
      t0 = std::chrono::steady_clock::now();
      w.resize(grid.size());
      m.codebook.assign(grid.data.data(), grid.size(), w.data());
      word_histograms(w.data(), grid.cols, grid.rows, m.codebook.words(), feat.data(),
                      counts.data());
      s_words += ms_since(t0);
      positions += double(grid.size());
      t0 = std::chrono::steady_clock::now();
      volatile float sink = m.pedestrian.score(feat.data()) + m.agv.score(feat.data());
      (void)sink;
      s_boost += ms_since(t0);
    }
    cut.push_back(s_cut), desc.push_back(s_desc), words.push_back(s_words),
        boost.push_back(s_boost);
  }
  const nlohmann::json j = {{"frame", a.scenario + " frame " + std::to_string(a.frame)},
                            {"obstacles", a.obstacles},
                            {"distinct_objects", real.size()},
                            {"threads", a.threads},
                            {"repeat", a.repeat},
                            {"model", model_desc},
                            {"classify_ms", median(wall)},
                            {"classify_cpu_ms", median(cpu)},
                            {"descriptor_positions", positions},
                            {"single_thread_ms",
                             {{"cut", median(cut)},
                              {"descriptors", median(desc)},
                              {"words_histograms", median(words)},
                              {"boost", median(boost)}}}};
  if (a.json) {
    std::cout << j.dump(2) << "\n";
    return 0;
  }
  std::printf(
      "obstacle classifier on %s, %d obstacles (%zu distinct objects), %d threads,\n"
      "median of %d runs (wall ms; cpu ms over all threads)\nmodel: %s\n",
      (a.scenario + " frame " + std::to_string(a.frame)).c_str(), a.obstacles, real.size(),
      a.threads, a.repeat, model_desc.c_str());
  std::printf("  classify        %7.2f ms  %7.2f cpu-ms\n", median(wall), median(cpu));
  std::printf("  one thread, by stage (%.0f descriptor positions in all):\n", positions);
  std::printf("    image cut          %7.2f ms\n", median(cut));
  std::printf("    descriptors        %7.2f ms\n", median(desc));
  std::printf("    words, histograms  %7.2f ms\n", median(words));
  std::printf("    boosted models     %7.2f ms\n", median(boost));
  return 0;
}

const RegisterBench kBenchClassify(
    "classify", "Obstacle classifier: classify() for 20 obstacles of a simulated frame",
    [](CLI::App& app) -> std::function<int()> {
      auto a = std::make_shared<Args>();
      app.add_option("--scenario", a->scenario, "Scenario to render")->capture_default_str();
      app.add_option("--frame", a->frame, "Frame of the scenario")->capture_default_str();
      app.add_option("--model", a->model, "Model file (default: the shipped classifier)");
      app.add_option("--obstacles", a->obstacles,
                     "Obstacles a call (the frame's objects, repeated)")
          ->check(CLI::Range(1, 1000))
          ->capture_default_str();
      app.add_option("--repeat", a->repeat, "Runs (median reported)")->check(CLI::Range(1, 1000));
      app.add_option("--bench-threads", a->threads, "Threads")->check(CLI::Range(1, 64));
      app.add_flag("--json", a->json, "Print JSON");
      return [a] { return run_bench(*a); };
    });

}  // namespace
}  // namespace omni::cli
