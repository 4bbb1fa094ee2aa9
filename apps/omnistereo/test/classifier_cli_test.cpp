// `omnistereo dataset obstacles` and `omnistereo train classifier` end to end on tiny scenes.
#include <gtest/gtest.h>

#include <array>
#include <fstream>
#include <regex>
#include <sstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "cli_support.hpp"

namespace omni::test {
namespace {

namespace fs = std::filesystem;

// The class counts of a training record's "Training images: N (P pedestrian, A agv, O other)".
std::array<int, 3> training_counts(const fs::path& record) {
  std::ifstream in(record);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  std::smatch m;
  const std::regex re(R"(Training images: \d+ \((\d+) pedestrian, (\d+) agv, (\d+) other\))");
  if (!std::regex_search(text, m, re)) return {-1, -1, -1};
  return {std::stoi(m[1]), std::stoi(m[2]), std::stoi(m[3])};
}

TEST(ClassifierCli, DatasetTrainEvaluate) {
  const fs::path dir = fresh_dir("classifier");
  const std::string tiny = " --frames-per-seed 1 --render-size 256 --out ";
  const CommandResult d =
      omnistereo("-q dataset obstacles --seeds 1000:1004" + tiny + (dir / "train").string());
  ASSERT_EQ(d.exit_code, 0) << d.output;
  std::ifstream in(dir / "train" / "dataset.json");
  const nlohmann::json meta = nlohmann::json::parse(in);
  EXPECT_EQ(meta["format"], "omnistereo-obstacle-dataset");
  EXPECT_EQ(meta["frames"], 4);
  // Every index line names an upright obstacle image whose longer side is 100 px.
  std::ifstream csv(dir / "train" / "obstacles.csv");
  std::string line;
  std::getline(csv, line);
  EXPECT_EQ(line.rfind("file,label,source,", 0), 0u);
  int rows = 0;
  bool pedestrian = false;
  while (std::getline(csv, line)) {
    const std::string file = line.substr(0, line.find(','));
    const cv::Mat img = cv::imread((dir / "train" / file).string(), cv::IMREAD_GRAYSCALE);
    ASSERT_FALSE(img.empty()) << file;
    EXPECT_EQ(std::max(img.cols, img.rows), 100) << file;
    pedestrian = pedestrian || line.find(",pedestrian,") != std::string::npos;
    ++rows;
  }
  EXPECT_GT(rows, 10);
  EXPECT_TRUE(pedestrian);

  // Held-out scenes are refused without --allow-held-out.
  const CommandResult held =
      omnistereo("dataset obstacles --seeds 13" + tiny + (dir / "x").string());
  EXPECT_NE(held.exit_code, 0);
  EXPECT_NE(held.output.find("--allow-held-out"), std::string::npos) << held.output;
  ASSERT_EQ(omnistereo("-q dataset obstacles --seeds 500 --allow-held-out" + tiny +
                       (dir / "held").string())
                .exit_code,
            0);

  const std::string model = (dir / "m" / "cls.json").string();
  const CommandResult t =
      omnistereo("-q train classifier --data " + (dir / "train").string() + " --out " + model +
                 " --trees 4 --words 8 --descriptors 2000 --eval " + (dir / "held").string());
  ASSERT_EQ(t.exit_code, 0) << t.output;
  EXPECT_NE(t.output.find("confusion"), std::string::npos) << t.output;
  std::ifstream mi(model);
  const nlohmann::json m = nlohmann::json::parse(mi);
  EXPECT_EQ(m["format"], "omnistereo-obstacle-classifier");
  EXPECT_EQ(m["layout"]["num_features"], 204);  // 25 x 8 histograms and 4 geometry features
  EXPECT_EQ(m["layout"]["geometry"],
            nlohmann::json({"height_m", "distance_m", "length_m", "width_m"}));
  EXPECT_EQ(m["pedestrian"]["num_trees"], 4);
  // The paper's appearance-only features on request; a name the code does not know is bad usage.
  const std::string plain = (dir / "m" / "plain.json").string();
  // ... and on at most 1 pedestrian and 3 other images (seeded picks), the AGVs all kept.
  ASSERT_EQ(omnistereo("-q train classifier --data " + (dir / "train").string() + " --out " +
                       plain + " --trees 2 --words 8 --descriptors 2000 --geometry none" +
                       " --max-pedestrian 1 --max-other 3")
                .exit_code,
            0);
  const std::array<int, 3> all = training_counts(dir / "m" / "cls.txt");
  const std::array<int, 3> capped = training_counts(dir / "m" / "plain.txt");
  ASSERT_GE(all[0], 2);
  ASSERT_GE(all[2], 4);
  EXPECT_EQ(capped[0], 1);
  EXPECT_EQ(capped[1], all[1]);
  EXPECT_EQ(capped[2], 3);
  std::ifstream pi(plain);
  const nlohmann::json pm = nlohmann::json::parse(pi);
  EXPECT_EQ(pm["layout"]["num_features"], 200);
  EXPECT_EQ(pm["layout"].count("geometry"), 0u);
  const CommandResult bad = omnistereo("-q train classifier --data " + (dir / "train").string() +
                                       " --out " + plain + "x --geometry volume_m3");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.output.find("--geometry"), std::string::npos) << bad.output;
  EXPECT_TRUE(fs::exists(dir / "m" / "cls.txt"));
  // A dataset written before the footprint's sides were recorded (12 columns) still trains the
  // models that do not use them, and names the missing column for those that do.
  fs::copy(dir / "train", dir / "old", fs::copy_options::recursive);
  {
    std::ifstream csv_in(dir / "train" / "obstacles.csv");
    std::ofstream csv_out(dir / "old" / "obstacles.csv", std::ios::trunc);
    for (std::string row; std::getline(csv_in, row);)
      csv_out << row.substr(0, row.rfind(',', row.rfind(',') - 1)) << "\n";
  }
  const std::string old = " -q train classifier --data " + (dir / "old").string() +
                          " --trees 2 --words 8 --descriptors 2000 --out ";
  EXPECT_EQ(omnistereo(old + (dir / "m" / "old.json").string() + " --geometry height_m,distance_m")
                .exit_code,
            0);
  const CommandResult sides =
      omnistereo(old + (dir / "m" / "sides.json").string());  // the default uses the sides
  EXPECT_EQ(sides.exit_code, 1) << sides.output;
  EXPECT_NE(sides.output.find("length_m"), std::string::npos) << sides.output;
  EXPECT_NE(sides.output.find("obstacles.csv"), std::string::npos) << sides.output;
  // An evaluation set sharing a scene with the training set is refused.
  EXPECT_EQ(omnistereo("-q train classifier --data " + (dir / "train").string() + " --out " +
                       model + " --trees 2 --words 8 --descriptors 2000 --force --eval " +
                       (dir / "train").string())
                .exit_code,
            1);
  // The model evaluates alone.
  const CommandResult e = omnistereo("-q train classifier --evaluate-only " + model + " --eval " +
                                     (dir / "held").string());
  EXPECT_EQ(e.exit_code, 0) << e.output;
}

}  // namespace
}  // namespace omni::test
