// `omnistereo import`: a recording (two folders of timed images, or two videos) becomes a
// sequence that `run` reads (issue 19: "a sequence imported from two videos and run").
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "cli_support.hpp"

namespace omni::test {
namespace {

namespace fs = std::filesystem;

std::vector<std::string> lines_of(const fs::path& p) {
  std::ifstream in(p);
  std::vector<std::string> out;
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

// Obstacles a frame of a run: what the pipeline made of the images.
std::vector<std::size_t> obstacle_counts(const fs::path& run) {
  std::vector<std::size_t> n;
  for (const std::string& l : lines_of(run / "obstacles.jsonl")) n.push_back(nlohmann::json::parse(l)["obstacles"].size());
  return n;
}

TEST(ImportCli, TimedImageFoldersAndVideosBecomeSequences) {
  const fs::path dir = fresh_dir("import");
  const fs::path seq = dir / "seq";
  ASSERT_EQ(omnistereo("--quiet simulate --scenario warehouse-basic --frames 3 --out " + seq.string()).exit_code, 0);

  // Folders: the right camera 2 ms late, one extra right image 40 ms after the last pair.
  fs::create_directories(dir / "L");
  fs::create_directories(dir / "R");
  const std::int64_t t0 = 1700000000000000000LL, dt = 100'000'000;
  for (int i = 0; i < 3; ++i) {
    const std::string name = "000000" + std::to_string(i) + ".png";
    fs::copy_file(seq / "left" / name.substr(1), dir / "L" / (std::to_string(t0 + i * dt) + ".png"));
    fs::copy_file(seq / "right" / name.substr(1), dir / "R" / (std::to_string(t0 + i * dt + 2'000'000) + ".png"));
  }
  fs::copy_file(seq / "right" / "000002.png", dir / "R" / (std::to_string(t0 + 2 * dt + 40'000'000) + ".png"));
  const std::string rig = " --rig " + (seq / "rig.yaml").string();
  const CommandResult f = omnistereo("import --left " + (dir / "L").string() + " --right " + (dir / "R").string() +
                                     rig + " --out " + (dir / "from-folders").string());
  ASSERT_EQ(f.exit_code, 0) << f.output;
  EXPECT_NE(f.output.find("imported 3 stereo frames"), std::string::npos) << f.output;
  EXPECT_NE(f.output.find("1 right images unpaired"), std::string::npos) << f.output;
  const std::vector<std::string> csv = lines_of(dir / "from-folders" / "frames.csv");
  ASSERT_EQ(csv.size(), 4u);
  EXPECT_EQ(csv[0], "index,timestamp_ns");
  EXPECT_EQ(csv[2], "1," + std::to_string(t0 + dt));
  // The same pixels give the same obstacles as the simulated sequence itself.
  ASSERT_EQ(omnistereo("--quiet run --input " + seq.string() + " --out " + (dir / "run-seq").string()).exit_code, 0);
  ASSERT_EQ(omnistereo("--quiet run --input " + (dir / "from-folders").string() + " --out " +
                       (dir / "run-folders").string()).exit_code, 0);
  EXPECT_EQ(obstacle_counts(dir / "run-folders"), obstacle_counts(dir / "run-seq"));

  // Videos (lossy): paired frame by frame, times from the frame rate, and run.
  for (const char* side : {"left", "right"}) {
    cv::VideoWriter w((dir / (std::string(side) + ".avi")).string(), cv::CAP_FFMPEG,
                      cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 10.0, cv::Size(1024, 1024));
    ASSERT_TRUE(w.isOpened());
    for (int i = 0; i < 3; ++i)
      w.write(cv::imread((seq / side / ("00000" + std::to_string(i) + ".png")).string(), cv::IMREAD_COLOR));
  }
  const CommandResult v = omnistereo("import --left " + (dir / "left.avi").string() + " --right " +
                                     (dir / "right.avi").string() + rig + " --out " + (dir / "from-videos").string());
  ASSERT_EQ(v.exit_code, 0) << v.output;
  EXPECT_EQ(lines_of(dir / "from-videos" / "frames.csv")[3], "2,200000000");
  const CommandResult r = omnistereo("run --input " + (dir / "from-videos").string() + " --out " + (dir / "run-videos").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("without an ego pose"), std::string::npos) << r.output;
  EXPECT_EQ(obstacle_counts(dir / "run-videos").size(), 3u);

  // Bad input: a video of another size than the rig names the file; mixed kinds are bad usage.
  cv::VideoWriter small((dir / "small.avi").string(), cv::CAP_FFMPEG, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'),
                        10.0, cv::Size(320, 240));
  small.write(cv::Mat(240, 320, CV_8UC3, cv::Scalar(90, 90, 90)));
  small.release();
  const CommandResult s = omnistereo("import --left " + (dir / "small.avi").string() + " --right " +
                                     (dir / "right.avi").string() + rig + " --out " + (dir / "bad").string());
  EXPECT_EQ(s.exit_code, 1);
  EXPECT_NE(s.output.find("small.avi"), std::string::npos) << s.output;
  EXPECT_NE(s.output.find("1024x1024"), std::string::npos) << s.output;
  EXPECT_FALSE(fs::exists(dir / "bad"));  // nothing written
  const CommandResult mixed = omnistereo("import --left " + (dir / "L").string() + " --right " +
                                         (dir / "right.avi").string() + rig + " --out " + (dir / "bad2").string());
  EXPECT_EQ(mixed.exit_code, 2) << mixed.output;
  EXPECT_FALSE(fs::exists(dir / "bad2"));
}

}  // namespace
}  // namespace omni::test
