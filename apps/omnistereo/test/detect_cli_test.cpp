// `omnistereo detect` end to end: a model file, an image of any size, JSON and overlay out.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <random>

#include "cli_support.hpp"
#include "omni/boost/train.hpp"
#include "omni/detect/window_features.hpp"

namespace omni {
namespace {

namespace fs = std::filesystem;

// A 4-tree model for the detector's default layout, trained on random features (it scores any
// window; the thresholds below decide what passes).
fs::path tiny_model(const fs::path& dir) {
  const AcfWindowLayout layout;
  const int n = layout.num_features();
  std::mt19937 rng(3);
  std::normal_distribution<float> g;
  std::vector<float> pos(std::size_t(30) * n), neg(std::size_t(30) * n);
  for (float& v : pos) v = 1 + g(rng);
  for (float& v : neg) v = g(rng);
  BoostTrainOptions bo;
  bo.num_trees = 4;
  ThreadPool pool(1);
  const BoostModel m = train_boost({pos.data(), 30, std::size_t(n)},
                                   {neg.data(), 30, std::size_t(n)}, n, layout.to_json(), bo, pool);
  m.save((dir / "model.json").string());
  return dir / "model.json";
}

TEST(DetectCli, AnyImageSizeGivesBoxesInItsPixels) {
  const fs::path dir = test::fresh_dir("detect");
  const fs::path model = tiny_model(dir);
  cv::Mat img(600, 700, CV_8UC3);
  cv::randu(img, 0, 255);
  cv::imwrite((dir / "in.png").string(), img);
  // Every window passes: no cascade, the lowest threshold.
  std::ofstream(dir / "all.yaml") << "cascade: false\n";
  const auto r = test::omnistereo("detect --image " + (dir / "in.png").string() + " --model " +
                                  model.string() + " --config " + (dir / "all.yaml").string() +
                                  " --threshold=-1e30 --json " + (dir / "d.json").string() +
                                  " --png " + (dir / "d.png").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  nlohmann::json j;
  std::ifstream(dir / "d.json") >> j;
  EXPECT_EQ(j["width"], 700);
  EXPECT_EQ(j["height"], 600);
  ASSERT_GT(j["detections"].size(), 0u);
  EXPECT_NE(r.output.find(std::to_string(j["detections"].size()) + " people found"),
            std::string::npos)
      << r.output;
  for (const auto& d : j["detections"]) {
    const double x0 = d["box"][0], y0 = d["box"][1], x1 = d["box"][2], y1 = d["box"][3];
    EXPECT_NEAR(x1 - x0, 80.0 * 700 / 512, 1e-6);  // the 80-px window in the input's pixels
    EXPECT_NEAR(y1 - y0, 80.0 * 600 / 512, 1e-6);
    EXPECT_GE(x0, -0.5);
    EXPECT_LE(x1, 699.5);
    EXPECT_NEAR(double(d["center"][0]), 0.5 * (x0 + x1), 1e-9);
    EXPECT_TRUE(d["score"].is_number());
  }
  const cv::Mat png = cv::imread((dir / "d.png").string());
  EXPECT_EQ(png.cols, 700);
}

TEST(DetectCli, BenchComparesWithHogInOneRun) {
  const fs::path dir = test::fresh_dir("bench_detect");
  const fs::path model = tiny_model(dir);
  cv::Mat img(300, 300, CV_8U);
  cv::randu(img, 0, 255);
  cv::imwrite((dir / "in.png").string(), img);
  const auto r = test::omnistereo("bench detect --image " + (dir / "in.png").string() +
                                  " --model " + model.string() + " --repeat 1 --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json j = nlohmann::json::parse(r.output.substr(r.output.find('{')));
  EXPECT_EQ(j["acf"]["windows_scanned"], 109 * 109);
  for (const char* k : {"channels_ms", "channels_cpu_ms", "scan_ms", "nms_ms", "total_ms"})
    EXPECT_TRUE(j["acf"][k].is_number()) << k;
  EXPECT_TRUE(j["hog"]["ms"].is_number());
  EXPECT_GT(double(j["speedup"]), 0.0);
}

TEST(DetectCli, ZeroPeopleAndBadInput) {
  const fs::path dir = test::fresh_dir("detect0");
  const fs::path model = tiny_model(dir);
  const std::string t265 = std::string(OMNI_SHARED_DIR) + "/data/t265-fisheye/robot1.png";
  if (fs::exists(t265)) {
    const auto r = test::omnistereo("detect --image " + t265 + " --model " + model.string() +
                                    " --threshold=1e30");
    EXPECT_EQ(r.exit_code, 0) << r.output;
    EXPECT_NE(r.output.find("0 people found"), std::string::npos) << r.output;
  }
  std::ofstream(dir / "junk.png") << "not an image";
  EXPECT_EQ(test::omnistereo("detect --image " + (dir / "junk.png").string() + " --model " +
                             model.string())
                .exit_code,
            1);
  EXPECT_EQ(
      test::omnistereo("detect --image " + (dir / "junk.png").string() + " --model none").exit_code,
      1);
  EXPECT_EQ(test::omnistereo("detect --image /no/such.png").exit_code, 2);
  // A model for another layout names both.
  std::ofstream(dir / "cfg.yaml") << "acf: {norm_radius: 3}\n";
  cv::imwrite((dir / "ok.png").string(), cv::Mat(64, 64, CV_8U, cv::Scalar(9)));
  const auto bad = test::omnistereo("detect --image " + (dir / "ok.png").string() + " --model " +
                                    model.string() + " --config " + (dir / "cfg.yaml").string());
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.output.find("norm_radius"), std::string::npos) << bad.output;
}

}  // namespace
}  // namespace omni
