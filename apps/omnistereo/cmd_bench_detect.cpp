// `omnistereo bench detect`: the window detector's stages (ACF channels, the window scan with the
// soft cascade, NMS) against OpenCV's HOG people detector (cv::HOGDescriptor with
// getDefaultPeopleDetector, one scale) on the same 512 x 512 image, interleaved and repeated in
// one run (medians), with the same thread count on both sides.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <iostream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/objdetect.hpp>
#include <random>

#include "bench_clock.hpp"
#include "command.hpp"
#include "omni/core/error.hpp"
#include "omni/core/thread_pool.hpp"
#include "omni/detect/window_detector.hpp"
#include "omni/pipeline/pipeline.hpp"
#include "omni/sim/scenario.hpp"
#include "omni/sim/simulator.hpp"

namespace omni::cli {
namespace {

struct Args {
  std::string image, model, scenario = "warehouse-busy";
  int frame = 40, repeat = 30, threads = 2;
  bool json = false;
};

// Without a trained model: 2048 depth-2 trees on random features, thresholds at the feature's
// value in a random window of the image (so splits are live), no cascade: every window sums all
// trees, the scan's worst case.
BoostModel stand_in_model(const WindowDetectorOptions& o, const AcfChannels& ch) {
  const AcfWindowLayout layout = o.layout();
  BoostModel m(BoostVariant::kReal, 2, layout.num_features(), layout.to_json());
  std::mt19937 rng(1);
  std::vector<float> f(std::size_t(layout.num_features()));
  const int positions = ch.rows - layout.window_cells + 1;
  for (int t = 0; t < 2048; ++t) {
    acf_window_features(ch, layout, int(rng() % positions), int(rng() % positions), f.data());
    std::array<std::int32_t, 3> feat;
    std::array<float, 3> thr;
    std::array<float, 4> leaves;
    for (int k = 0; k < 3; ++k) {
      feat[k] = std::int32_t(rng() % f.size());
      thr[k] = f[std::size_t(feat[k])];
    }
    for (float& l : leaves) l = float(int(rng() % 200) - 100) * 1e-3f;
    m.add_tree(feat, thr, leaves);
  }
  return m;
}

int run_bench(const Args& a) {
  ThreadPool::set_shared_size(std::size_t(a.threads));
  cv::setNumThreads(a.threads);
  ThreadPool& pool = ThreadPool::shared();
  cv::Mat image;
  std::string source;
  if (!a.image.empty()) {
    image = cv::imread(a.image, cv::IMREAD_GRAYSCALE);
    if (image.empty()) throw Error(a.image, "--image", "a readable image file");
    source = a.image;
  } else {
    sim::Simulator simulator(sim::load_scenario(a.scenario));
    sim::SimFrame frame;
    simulator.render(a.frame, frame, false);
    image = frame.images.left;
    source = a.scenario + " frame " + std::to_string(a.frame) + " (left)";
  }
  WindowDetectorOptions o;
  if (!a.model.empty()) o.model = a.model;
  const std::string model_path = resolve_window_model(o.model);
  // Both detectors see the same 512 x 512 gray image.
  cv::Mat img512;
  acf_input_image(image, 512, img512);
  BoostModel model;
  std::string model_desc;
  if (model_path.empty()) {
    model = stand_in_model(o, compute_acf_channels(img512, 1.0, o.acf));
    model_desc = "none trained: 2048 random depth-2 trees, no cascade (worst case)";
  } else {
    model = load_window_model(model_path, o);
    model_desc = model_path + " (" + std::to_string(model.num_trees()) + " trees, cascade " +
                 (model.has_cascade() ? "on" : "off") + ")";
  }
  WindowDetector det(model, o);
  cv::HOGDescriptor hog;  // 64 x 128 window, 8 x 8 cells, 9 bins: Dalal and Triggs
  hog.setSVMDetector(cv::HOGDescriptor::getDefaultPeopleDetector());
  hog.nlevels = 1;
  std::vector<ScoredBox> boxes;
  std::vector<cv::Rect> found;
  std::vector<double> weights;
  det.detect(img512, boxes, &pool);  // warm-up
  hog.detectMultiScale(img512, found, weights, 0, {8, 8}, {0, 0}, 1.05, 2.0);
  // The channels alone too, for their CPU time (the detector's own timings are wall time).
  AcfChannelComputer computer(o.acf);
  AcfChannels channels;
  std::vector<double> ch, sc, nm, tot, cpu, ch_cpu, hog_ms, hog_cpu;
  for (int i = 0; i < a.repeat; ++i) {
    double c0 = cpu_ms();
    computer.compute(img512, channels, &pool);
    ch_cpu.push_back(cpu_ms() - c0);
    auto t0 = std::chrono::steady_clock::now();
    c0 = cpu_ms();
    det.detect(img512, boxes, &pool);
    tot.push_back(ms_since(t0));
    cpu.push_back(cpu_ms() - c0);
    ch.push_back(det.timing().channels_ms);
    sc.push_back(det.timing().scan_ms);
    nm.push_back(det.timing().nms_ms);
    t0 = std::chrono::steady_clock::now();
    c0 = cpu_ms();
    hog.detectMultiScale(img512, found, weights, 0, {8, 8}, {0, 0}, 1.05, 2.0);
    hog_ms.push_back(ms_since(t0));
    hog_cpu.push_back(cpu_ms() - c0);
  }
  const nlohmann::json j = {{"image", source},
                            {"threads", a.threads},
                            {"repeat", a.repeat},
                            {"model", model_desc},
                            {"acf",
                             {{"channels_ms", median(ch)},
                              {"channels_cpu_ms", median(ch_cpu)},
                              {"scan_ms", median(sc)},
                              {"nms_ms", median(nm)},
                              {"total_ms", median(tot)},
                              {"cpu_ms", median(cpu)},
                              {"windows_scanned", det.timing().windows_scanned},
                              {"windows_passed", det.timing().windows_passed},
                              {"detections", boxes.size()}}},
                            {"hog",
                             {{"ms", median(hog_ms)},
                              {"cpu_ms", median(hog_cpu)},
                              {"window", "64x128, stride 8 px, 1 scale"},
                              {"detections", found.size()}}},
                            {"speedup", median(hog_ms) / std::max(1e-9, median(tot))}};
  if (a.json) {
    std::cout << j.dump(2) << "\n";
    return 0;
  }
  std::printf(
      "window detector vs OpenCV HOG people detector on %s, 512 x 512, %d threads,\n"
      "median of %d interleaved runs (wall ms; cpu ms over all threads: on a busy\n"
      "machine wall time includes waiting for a core, cpu time does not)\n",
      source.c_str(), a.threads, a.repeat);
  std::printf("model: %s\n", model_desc.c_str());
  std::printf("  ACF channels   %7.2f ms  %7.2f cpu-ms\n", median(ch), median(ch_cpu));
  std::printf("  window scan    %7.2f ms  (%d windows of 80 x 80 px at 4 px, %d passed)\n",
              median(sc), det.timing().windows_scanned, det.timing().windows_passed);
  std::printf("  NMS            %7.2f ms  (%zu detections)\n", median(nm), boxes.size());
  std::printf("  total          %7.2f ms  %7.2f cpu-ms\n", median(tot), median(cpu));
  std::printf("  HOG            %7.2f ms  %7.2f cpu-ms  (64 x 128 windows at 8 px, %zu found)\n",
              median(hog_ms), median(hog_cpu), found.size());
  std::printf("  speed-up over HOG %.1fx\n", j["speedup"].get<double>());
  return 0;
}

const RegisterBench kBenchDetect(
    "detect", "Window pedestrian detector (channels, scan, NMS) vs OpenCV HOG, one 512 x 512 frame",
    [](CLI::App& app) -> std::function<int()> {
      auto a = std::make_shared<Args>();
      app.add_option("--image", a->image, "Fisheye image (default: a simulated frame)")
          ->check(kExistingPath);
      app.add_option("--scenario", a->scenario, "Scenario to render when no --image");
      app.add_option("--frame", a->frame, "Frame of the scenario");
      app.add_option("--model", a->model, "Model file (default: the shipped pedestrian model)");
      app.add_option("--repeat", a->repeat, "Runs of each detector (median reported)")
          ->check(CLI::Range(1, 1000));
      app.add_option("--bench-threads", a->threads, "Threads for both detectors")
          ->check(CLI::Range(1, 64));
      app.add_flag("--json", a->json, "Print JSON");
      return [a] { return run_bench(*a); };
    });

}  // namespace
}  // namespace omni::cli
