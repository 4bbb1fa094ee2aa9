// `omnistereo dataset pedestrians` end to end on three tiny random scenes.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "cli_support.hpp"

namespace omni::test {
namespace {

namespace fs = std::filesystem;

std::vector<std::vector<std::string>> read_csv(const fs::path& p) {
  std::ifstream in(p);
  std::vector<std::vector<std::string>> rows;
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> cells;
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) cells.push_back(c);
    rows.push_back(cells);
  }
  return rows;
}

TEST(DatasetCli, WritesWindowsFramesAndManifest) {
  const fs::path dir = fresh_dir("dataset");
  const std::string common =
      "dataset pedestrians --seeds 1000:1003 --frames-per-seed 1 --render-size 256 "
      "--negatives-per-frame 5 --angles 90,180 --out ";
  const CommandResult r = omnistereo("-q " + common + (dir / "a").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::ifstream in(dir / "a" / "dataset.json");
  const nlohmann::json meta = nlohmann::json::parse(in);
  EXPECT_EQ(meta["format"], "omnistereo-pedestrian-dataset");
  EXPECT_EQ(meta["seeds"], nlohmann::json({1000, 1001, 1002}));
  const int pos = meta["counts"]["positives"], rot = meta["counts"]["rotated_positives"];
  const int neg = meta["counts"]["negatives"];
  EXPECT_GT(pos, 0);
  EXPECT_EQ(rot, 2 * pos);
  EXPECT_EQ(neg, 15);
  EXPECT_EQ(meta["counts"]["frames"], 3);

  const auto rows = read_csv(dir / "a" / "samples.csv");
  ASSERT_EQ(int(rows.size()), 1 + pos + rot + neg);
  EXPECT_EQ(rows[0][0], "file");
  int positives = 0;
  for (std::size_t i = 1; i < rows.size(); ++i) {
    ASSERT_EQ(rows[i].size(), 11u);
    const cv::Mat crop = cv::imread((dir / "a" / rows[i][0]).string(), cv::IMREAD_UNCHANGED);
    ASSERT_EQ(crop.cols, 128) << rows[i][0];
    ASSERT_EQ(crop.rows, 128);
    ASSERT_EQ(crop.type(), CV_8UC1);
    const int seed = std::stoi(rows[i][3]);
    EXPECT_TRUE(seed >= 1000 && seed < 1003);
    EXPECT_EQ(rows[i][2], "random2-" + rows[i][3]);  // generator 2, the default
    positives += rows[i][1] == "1";
    if (rows[i][1] == "1") {
      EXPECT_GE(std::stod(rows[i][9]), 0.5);  // visible enough
    }
  }
  EXPECT_EQ(positives, pos + rot);
  // Frames: 512 x 512, each with its pedestrians; negatives keep clear of them.
  std::ifstream fj(dir / "a" / "frames.jsonl");
  int frames = 0;
  for (std::string line; std::getline(fj, line); ++frames) {
    const auto f = nlohmann::json::parse(line);
    const cv::Mat img = cv::imread((dir / "a" / f["file"].get<std::string>()).string(), cv::IMREAD_UNCHANGED);
    EXPECT_EQ(img.cols, 512);
    const cv::Mat mask = cv::imread((dir / "a" / f["mask"].get<std::string>()).string(), cv::IMREAD_UNCHANGED);
    EXPECT_EQ(mask.cols, 512);
    for (std::size_t i = 1; i < rows.size(); ++i) {
      if (rows[i][1] != "0" || rows[i][3] != std::to_string(f["seed"].get<int>())) continue;
      const double u = std::stod(rows[i][6]), v = std::stod(rows[i][7]);
      EXPECT_GT(mask.at<std::uint8_t>(int(v + 0.5), int(u + 0.5)), 0);
      for (const auto& p : f["pedestrians"]) {
        const double du = std::abs(u - p["center"][0].get<double>());
        const double dv = std::abs(v - p["center"][1].get<double>());
        const double inter = std::max(0.0, 80 - du) * std::max(0.0, 80 - dv);
        EXPECT_LT(inter / (2 * 6400 - inter), 0.1);
      }
    }
  }
  EXPECT_EQ(frames, 3);

  // Deterministic: a second run writes the same samples.
  ASSERT_EQ(omnistereo("-q " + common + (dir / "b").string()).exit_code, 0);
  EXPECT_EQ(read_csv(dir / "b" / "samples.csv"), rows);

  // Evaluation scenes are refused without --allow-held-out; an existing folder without --force.
  const CommandResult held = omnistereo("dataset pedestrians --seeds 13 --out " + (dir / "c").string());
  EXPECT_EQ(held.exit_code, 2);  // a flag that asks for what is refused: bad usage
  EXPECT_NE(held.output.find("--allow-held-out"), std::string::npos) << held.output;
  const CommandResult builtin = omnistereo("dataset pedestrians --scenario warehouse-basic --out " + (dir / "c").string());
  EXPECT_EQ(builtin.exit_code, 2);
  EXPECT_EQ(omnistereo(common + (dir / "a").string()).exit_code, 1);
  EXPECT_EQ(omnistereo("dataset pedestrians --seeds 5:x --out " + (dir / "c").string()).exit_code, 2);
}

TEST(TrainDetectorCli, TrainsMinesAndRecordsProvenance) {
  const fs::path dir = fresh_dir("train_detector");
  const std::string tiny = " --frames-per-seed 1 --render-size 256 --negatives-per-frame 8 --angles 90 --out ";
  ASSERT_EQ(omnistereo("-q dataset pedestrians --seeds 1000:1003" + tiny + (dir / "train").string()).exit_code, 0);
  ASSERT_EQ(omnistereo("-q dataset pedestrians --seeds 500 --allow-held-out" + tiny + (dir / "held").string()).exit_code, 0);
  const std::string model = (dir / "m" / "ped.json").string();
  const CommandResult r = omnistereo("-q train detector --data " + (dir / "train").string() + " --out " + model +
                                     " --rounds 2,4 --eval " + (dir / "held").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::ifstream in(model);
  const nlohmann::json m = nlohmann::json::parse(in);
  EXPECT_EQ(m["format"], "omnistereo-boosted-model");
  EXPECT_EQ(m["num_trees"], 4);
  EXPECT_EQ(m["num_features"], 3200);
  EXPECT_EQ(m["layout"]["kind"], "acf");
  ASSERT_EQ(m["info"]["rounds"].size(), 2u);
  EXPECT_GT(m["info"]["rounds"][0]["mined"].get<int>(), 0);  // a 2-tree model has false positives
  EXPECT_EQ(m["info"]["rounds"][1]["negatives"].get<int>(),
            m["info"]["rounds"][0]["negatives"].get<int>() + m["info"]["rounds"][0]["mined"].get<int>());
  EXPECT_EQ(m["info"]["window_evaluation"].size(), 1u);
  std::ifstream txt(dir / "m" / "ped.txt");
  std::stringstream text;
  text << txt.rdbuf();
  EXPECT_NE(text.str().find("omnistereo train detector --data"), std::string::npos);
  EXPECT_NE(text.str().find("| round |"), std::string::npos);
  // Deterministic for any thread count.
  const std::string model2 = (dir / "m" / "ped2.json").string();
  ASSERT_EQ(omnistereo("-q --threads 1 train detector --data " + (dir / "train").string() + " --out " + model2 +
                       " --rounds 2,4").exit_code, 0);
  std::ifstream in2(model2);
  const nlohmann::json m2 = nlohmann::json::parse(in2);
  EXPECT_EQ(m2["trees"], m["trees"]);
  EXPECT_EQ(m2["cascade"], m["cascade"]);
  // Never trains on evaluation scenes; never overwrites without --force.
  const CommandResult held = omnistereo("train detector --data " + (dir / "held").string() + " --out " +
                                        (dir / "m" / "x.json").string());
  EXPECT_EQ(held.exit_code, 1);
  EXPECT_NE(held.output.find("training scenes only"), std::string::npos) << held.output;
  EXPECT_EQ(omnistereo("train detector --data " + (dir / "train").string() + " --out " + model).exit_code, 1);
  const CommandResult same = omnistereo("train detector --data " + (dir / "train").string() + " --out " +
                                        (dir / "m" / "y.json").string() + " --eval " + (dir / "train").string());
  EXPECT_EQ(same.exit_code, 1);
}

}  // namespace
}  // namespace omni::test
