// simulate -> run -> evaluate through the command line, and how `run` copes with damaged input.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "cli_support.hpp"

namespace omni::test {
namespace {

namespace fs = std::filesystem;

std::vector<std::string> lines(const fs::path& p) {
  std::ifstream in(p);
  std::vector<std::string> out;
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

// A 4-frame warehouse-basic clip shared by the tests (simulated once).
const fs::path& sequence() {
  static const fs::path seq = [] {
    const fs::path dir = fresh_dir("run_seq") / "seq";
    const CommandResult r = omnistereo("--quiet simulate --scenario warehouse-basic --frames 4 --out " + dir.string());
    EXPECT_EQ(r.exit_code, 0) << r.output;
    return dir;
  }();
  return seq;
}

// --frames means the same for run and stereo: N is a count, A:B an index range (issue 19, trap 1).
TEST(RunCli, FramesIsACountOrARange) {
  const fs::path dir = fresh_dir("run_frames");
  const auto frames_of = [&](const fs::path& out) {
    std::vector<int> idx;
    for (const std::string& l : lines(out / "obstacles.jsonl")) idx.push_back(nlohmann::json::parse(l)["frame"]);
    return idx;
  };
  const std::string in = " --input " + sequence().string();
  ASSERT_EQ(omnistereo("--quiet run" + in + " --frames 2 --out " + (dir / "n").string()).exit_code, 0);
  EXPECT_EQ(frames_of(dir / "n"), (std::vector<int>{0, 1}));
  ASSERT_EQ(omnistereo("--quiet run" + in + " --frames 1:3 --out " + (dir / "r").string()).exit_code, 0);
  EXPECT_EQ(frames_of(dir / "r"), (std::vector<int>{1, 2}));
  ASSERT_EQ(omnistereo("--quiet run" + in + " --frames 3: --out " + (dir / "f").string()).exit_code, 0);
  EXPECT_EQ(frames_of(dir / "f"), (std::vector<int>{3}));
  ASSERT_EQ(omnistereo("--quiet stereo" + in + " --frames 1 --no-ply --out " + (dir / "s").string()).exit_code, 0);
  EXPECT_TRUE(fs::exists(dir / "s" / "000000"));
  EXPECT_FALSE(fs::exists(dir / "s" / "000001"));
  for (const char* bad : {"x", "3:1", "-2", "1:2:3"}) {
    const CommandResult r = omnistereo("run" + in + " --frames " + bad + " --out " + (dir / "bad").string());
    EXPECT_EQ(r.exit_code, 2) << bad;
    EXPECT_NE(r.output.find("--frames"), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(dir / "bad")) << bad;  // nothing written
  }
}

TEST(RunCli, SimulateRunEvaluate) {
  const fs::path out = fresh_dir("run_out") / "out";
  const CommandResult r = omnistereo("--quiet run --input " + sequence().string() + " --out " + out.string() + " --viz");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(lines(out / "obstacles.jsonl").size(), 4u);
  EXPECT_EQ(lines(out / "scan.jsonl").size(), 4u);
  EXPECT_TRUE(fs::exists(out / "dem" / "grid.json"));
  EXPECT_EQ(cv::imread((out / "dem" / "raw" / "000003.png").string(), cv::IMREAD_UNCHANGED).type(), CV_8UC1);
  EXPECT_EQ(cv::imread((out / "dem" / "000003.png").string(), cv::IMREAD_UNCHANGED).type(), CV_8UC3);  // the picture
  EXPECT_TRUE(fs::exists(out / "viz" / "000003.png"));
  EXPECT_TRUE(fs::exists(out / "overlay.mp4"));
  std::ifstream t(out / "timing.json");
  const auto timing = nlohmann::json::parse(t);
  EXPECT_GT(timing["fps"].get<double>(), 0.0);
  EXPECT_TRUE(timing["stages"].contains("match"));
  for (const char* stage : {"fuse", "track", "vote"}) EXPECT_TRUE(timing["stages"].contains(stage)) << stage;

  const CommandResult e = omnistereo("evaluate --gt " + sequence().string() + " --pred " +
                                     (out / "obstacles.jsonl").string() + " --report " + (out / "report.json").string());
  ASSERT_EQ(e.exit_code, 0) << e.output;
  EXPECT_NE(e.output.find("DEM"), std::string::npos);
  std::ifstream rep(out / "report.json");
  const auto report = nlohmann::json::parse(rep);
  EXPECT_EQ(report["frames"], 4);
  EXPECT_GT(report["detection"]["dem"]["all"]["tp"].get<int>(), 0);
  EXPECT_TRUE(report.contains("dem_cells"));
  // Table I: the final list's true positives, single frame and after the vote.
  EXPECT_NE(e.output.find("Table I)"), std::string::npos) << e.output;
  EXPECT_EQ(report["classification"]["single_frame"]["confusion"].size(), 3u);
  EXPECT_EQ(report["classification"]["matched"], report["detection"]["fused"]["all"]["tp"]);
  // The window detector's curve picture beside the report, when its results have windows.
  EXPECT_EQ(fs::exists(out / "report_window_curve.png"), report["curves"].contains("window"))
      << report["curves"].dump();

  // The output folder is never overwritten without --force.
  EXPECT_EQ(omnistereo("--quiet run --input " + sequence().string() + " --out " + out.string()).exit_code, 1);
  const CommandResult missing = omnistereo("evaluate --gt " + sequence().string() + " --pred " + (out / "nope.jsonl").string());
  EXPECT_NE(missing.exit_code, 0);
  EXPECT_NE(missing.output.find("nope.jsonl"), std::string::npos) << missing.output;
}

TEST(RunCli, DamagedSequenceKeepsTheGoodFrames) {
  const fs::path dir = fresh_dir("run_damaged");
  const fs::path seq = dir / "seq";
  fs::copy(sequence(), seq, fs::copy_options::recursive);
  fs::remove(seq / "right" / "000001.png");
  {
    std::ofstream csv(seq / "frames.csv", std::ios::app);
    csv << "7,not-a-time,0,0,0,1,0,0,0\n";
  }
  const CommandResult r = omnistereo("run --input " + seq.string() + " --out " + (dir / "out").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("right/000001.png"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("frames.csv:6"), std::string::npos) << r.output;
  EXPECT_EQ(lines(dir / "out" / "obstacles.jsonl").size(), 3u);
}

TEST(RunCli, OracleDepthRunsTheStagesAfterStereoOnGroundTruth) {
  const fs::path dir = fresh_dir("run_oracle");
  const fs::path seq = dir / "seq";
  fs::copy(sequence(), seq, fs::copy_options::recursive);
  fs::remove(seq / "gt" / "depth_left" / "000002.tiff");
  const CommandResult r = omnistereo("run --oracle-depth --input " + seq.string() + " --out " + (dir / "out").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("depth_left/000002.tiff"), std::string::npos) << r.output;
  EXPECT_EQ(lines(dir / "out" / "obstacles.jsonl").size(), 3u);
  std::ifstream t(dir / "out" / "timing.json");
  const auto timing = nlohmann::json::parse(t);
  EXPECT_FALSE(timing["stages"].contains("match"));  // no stereo ran

  const CommandResult e = omnistereo("evaluate --gt " + seq.string() + " --pred " + (dir / "out" / "obstacles.jsonl").string() +
                                     " --report " + (dir / "report.json").string());
  ASSERT_EQ(e.exit_code, 0) << e.output;
  std::ifstream rep(dir / "report.json");
  const auto report = nlohmann::json::parse(rep);
  // Exact depth: on warehouse-basic the DEM cells are right almost everywhere.
  EXPECT_GT(report["dem_cells"]["accuracy"].get<double>(), 0.97);
}

TEST(RunCli, BadRigAndConfigAreNamed) {
  const fs::path dir = fresh_dir("run_bad");
  const fs::path seq = dir / "seq";
  fs::copy(sequence(), seq, fs::copy_options::recursive);
  std::ofstream(dir / "bad.yaml") << "dem:\n  cell_size_m: 0.1\n  no_such_key: 3\n";
  const CommandResult c = omnistereo("run --input " + seq.string() + " --out " + (dir / "o1").string() +
                                     " --config " + (dir / "bad.yaml").string());
  EXPECT_EQ(c.exit_code, 1);
  EXPECT_NE(c.output.find("dem.no_such_key"), std::string::npos) << c.output;
  EXPECT_FALSE(fs::exists(dir / "o1"));

  // A rig.yaml whose image size does not match the images: every frame is reported, none lost
  // silently, and the run fails.
  std::ifstream in(seq / "rig.yaml");
  std::string rig((std::istreambuf_iterator<char>(in)), {});
  in.close();
  for (std::size_t p = rig.find("[ 1024, 1024 ]"); p != std::string::npos; p = rig.find("[ 1024, 1024 ]"))
    rig.replace(p, 14, "[ 800, 800 ]");
  std::ofstream(seq / "rig.yaml") << rig;
  const CommandResult r = omnistereo("run --input " + seq.string() + " --out " + (dir / "o2").string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("800x800"), std::string::npos) << r.output;
}

// What the rig sets (camera height, ego box) is not an option: --dump-config prints the
// sequence's values, and a config file that sets them is refused instead of ignored (issue 19,
// trap 3).
TEST(RunCli, DumpConfigShowsWhatTheRigSets) {
  const fs::path dir = fresh_dir("run_rig_derived");
  const fs::path seq = dir / "seq";
  fs::copy(sequence(), seq, fs::copy_options::recursive);
  std::ifstream in(seq / "rig.yaml");
  std::string rig((std::istreambuf_iterator<char>(in)), {});
  in.close();
  const std::string at_45 = "4.5000000000000000e+00", at_30 = "3.0000000000000000e+00";
  int moved = 0;
  for (std::size_t p = rig.find(at_45); p != std::string::npos; p = rig.find(at_45), ++moved)
    rig.replace(p, at_45.size(), at_30);
  ASSERT_EQ(moved, 2) << rig;  // both cameras now 3 m over the floor
  std::ofstream(seq / "rig.yaml") << rig;

  const CommandResult d = omnistereo("run --dump-config --input " + seq.string());
  ASSERT_EQ(d.exit_code, 0) << d.output;
  EXPECT_NE(d.output.find("camera height: 3.000 m"), std::string::npos) << d.output;
  EXPECT_EQ(d.output.find("camera_height_m"), std::string::npos) << d.output;
  EXPECT_NE(omnistereo("run --dump-config").output.find("camera height: 4.500 m"), std::string::npos);

  // The dump loads back as a config; a key the rig sets does not.
  std::ofstream(dir / "dump.yaml") << d.output;
  EXPECT_EQ(omnistereo("run --dump-config --config " + (dir / "dump.yaml").string()).exit_code, 0);
  std::ofstream(dir / "height.yaml") << "dem:\n  camera_height_m: 3.0\n";
  const CommandResult h = omnistereo("run --dump-config --config " + (dir / "height.yaml").string());
  EXPECT_EQ(h.exit_code, 1);
  EXPECT_NE(h.output.find("dem.camera_height_m"), std::string::npos) << h.output;
}

// run --world: the final obstacles' places in the world frame of frames.csv's poses, beside the
// vehicle-frame ones; a sequence without poses has no world frame (issue 19).
TEST(RunCli, WorldFrameObstaclesFollowTheEgoPose) {
  const fs::path dir = fresh_dir("run_world");
  ASSERT_EQ(omnistereo("--quiet run --input " + sequence().string() + " --frames 2 --world --out " +
                       (dir / "w").string()).exit_code, 0);
  const std::vector<std::string> csv = lines(sequence() / "frames.csv");
  const std::vector<std::string> out = lines(dir / "w" / "obstacles.jsonl");
  ASSERT_EQ(out.size(), 2u);
  for (std::size_t i = 0; i < out.size(); ++i) {
    // frames.csv: index,timestamp_ns,x,y,z,qw,qx,qy,qz; warehouse-basic's ego faces +x.
    std::stringstream row(csv[i + 1]);
    std::vector<double> v;
    for (std::string cell; std::getline(row, cell, ',');) v.push_back(std::stod(cell));
    ASSERT_NEAR(v[5], 1.0, 1e-9);
    const auto line = nlohmann::json::parse(out[i]);
    ASSERT_FALSE(line["obstacles"].empty());
    for (const auto& o : line["obstacles"]) {
      ASSERT_TRUE(o.contains("world")) << o.dump();
      EXPECT_NEAR(o["world"]["center"][0].get<double>(), o["cuboid"]["center"][0].get<double>() + v[2], 1e-9);
      EXPECT_NEAR(o["world"]["center"][1].get<double>(), o["cuboid"]["center"][1].get<double>() + v[3], 1e-9);
    }
    for (const auto& o : line["hypotheses"]["dem"]) EXPECT_FALSE(o.contains("world"));
  }
  // Without poses: refused before anything is written.
  const fs::path seq = dir / "nopose";
  fs::copy(sequence(), seq, fs::copy_options::recursive);
  std::ofstream(seq / "frames.csv") << "index,timestamp_ns\n0,0\n1,100000000\n";
  const CommandResult r = omnistereo("run --input " + seq.string() + " --world --out " + (dir / "x").string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("--world"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir / "x"));
}

// run --mask: masked pixels give no evidence, a mask of the wrong size names its file and flag
// before anything is written.
TEST(RunCli, MasksHideImageRegions) {
  const fs::path dir = fresh_dir("run_mask");
  const std::string in = " --input " + sequence().string() + " --frames 2";
  const cv::Mat none(1024, 1024, CV_8U, cv::Scalar(0)), small(512, 512, CV_8U, cv::Scalar(255));
  cv::imwrite((dir / "none.png").string(), none);
  cv::imwrite((dir / "small.png").string(), small);
  const auto obstacles_of = [&](const fs::path& out) {
    std::size_t n = 0;
    for (const std::string& l : lines(out / "obstacles.jsonl")) n += nlohmann::json::parse(l)["obstacles"].size();
    return n;
  };
  ASSERT_EQ(omnistereo("--quiet run" + in + " --out " + (dir / "open").string()).exit_code, 0);
  EXPECT_GT(obstacles_of(dir / "open"), 0u);
  const CommandResult m = omnistereo("--quiet run" + in + " --mask " + (dir / "none.png").string() +
                                     " --out " + (dir / "masked").string());
  ASSERT_EQ(m.exit_code, 0) << m.output;
  EXPECT_EQ(obstacles_of(dir / "masked"), 0u);  // nothing left to see
  const CommandResult r = omnistereo("run" + in + " --mask-right " + (dir / "small.png").string() +
                                     " --out " + (dir / "bad").string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("small.png"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("--mask-right"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir / "bad"));
}

}  // namespace
}  // namespace omni::test

namespace omni::test {
namespace {

// bench scenes: simulates, runs and evaluates each scene; a second call takes the sequences from
// the cache and evaluates again.
TEST(BenchScenesCli, TablePerSceneWithMeanAndWorstAndACache) {
  const std::string d = fresh_dir("bench_scenes").string();
  const std::string cmd = "--quiet bench scenes --seeds 13 --scenarios warehouse-basic --frames 2 --out " + d +
                          "/out --cache " + d + "/cache";
  const CommandResult r = omnistereo(cmd);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* row : {"seed-13 ", "warehouse-basic ", "mean ", "worst ", "dem ped R", "cells"})
    EXPECT_NE(r.output.find(row), std::string::npos) << row << "\n" << r.output;
  std::ifstream in(d + "/out/bench.json");
  const auto j = nlohmann::json::parse(in);
  ASSERT_EQ(j["scenes"].size(), 2u);
  for (const auto& s : j["scenes"]) {
    EXPECT_TRUE(s["ok"].get<bool>()) << s.dump();
    EXPECT_TRUE(s["simulated"].get<bool>());
    EXPECT_EQ(s["report"]["frames"], 2);
    EXPECT_TRUE(s["figures"].contains("dem.pedestrian.recall"));
  }
  EXPECT_TRUE(j["worst"].contains("dem_cells"));
  EXPECT_TRUE(std::filesystem::exists(d + "/out/bench.png"));
  const CommandResult again = omnistereo(cmd);
  ASSERT_EQ(again.exit_code, 0) << again.output;
  std::ifstream in2(d + "/out/bench.json");
  const auto j2 = nlohmann::json::parse(in2);
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_FALSE(j2["scenes"][i]["simulated"].get<bool>());
    auto a = j["scenes"][i]["figures"], b = j2["scenes"][i]["figures"];
    a.erase("fps");
    b.erase("fps");
    EXPECT_EQ(a, b) << "same sequences, same results";
  }
  EXPECT_EQ(omnistereo("bench scenes --seeds 5:3 --out " + d + "/bad").exit_code, 2);
}

// Tracking on bad poses: frames.csv without poses, then with a 10 m jump between two frames. The
// run warns, says so at the end, and writes tracked obstacles and tracks.jsonl all the same.
TEST(RunCli, TrackingCopesWithMissingAndJumpingPoses) {
  const fs::path dir = fresh_dir("run_poses");
  const fs::path seq = dir / "seq";
  fs::copy(sequence(), seq, fs::copy_options::recursive);
  const std::vector<std::string> csv = lines(seq / "frames.csv");
  ASSERT_EQ(csv.size(), 5u);
  {
    std::ofstream out(seq / "frames.csv");
    out << "index,timestamp_ns\n";
    for (std::size_t i = 1; i < csv.size(); ++i) out << csv[i].substr(0, csv[i].find(',', csv[i].find(',') + 1)) << "\n";
  }
  const CommandResult r = omnistereo("run --oracle-depth --tracks --input " + seq.string() + " --out " + (dir / "a").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("no ego pose"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("4 frames without an ego pose"), std::string::npos) << r.output;
  EXPECT_EQ(lines(dir / "a" / "tracks.jsonl").size(), 4u);
  const auto last = nlohmann::json::parse(lines(dir / "a" / "obstacles.jsonl").back());
  ASSERT_FALSE(last["obstacles"].empty());
  EXPECT_TRUE(last["obstacles"][0].contains("track_state"));
  int kept = 0;  // obstacles tracked through all 4 frames
  for (const auto& o : last["obstacles"]) kept += o["track_age"] == 4;
  EXPECT_GT(kept, 0);

  {  // Frame 2's pose 10 m away from frame 1's.
    std::ofstream out(seq / "frames.csv");
    out << csv[0] << "\n";
    for (std::size_t i = 1; i < csv.size(); ++i) {
      std::vector<std::string> cells;
      std::stringstream ss(csv[i]);
      for (std::string c; std::getline(ss, c, ',');) cells.push_back(c);
      if (i == 3) cells[2] = std::to_string(std::stod(cells[2]) + 10.0);
      for (std::size_t k = 0; k < cells.size(); ++k) out << (k ? "," : "") << cells[k];
      out << "\n";
    }
  }
  const CommandResult j = omnistereo("run --oracle-depth --input " + seq.string() + " --out " + (dir / "b").string());
  ASSERT_EQ(j.exit_code, 0) << j.output;
  EXPECT_NE(j.output.find("tracks reset: the ego pose jumped"), std::string::npos) << j.output;
  EXPECT_NE(j.output.find("tracking: reset"), std::string::npos) << j.output;

  const CommandResult e = omnistereo("evaluate --gt " + seq.string() + " --pred " + (dir / "b" / "obstacles.jsonl").string());
  ASSERT_EQ(e.exit_code, 0) << e.output;
  EXPECT_NE(e.output.find("MOTA"), std::string::npos) << e.output;
  std::ifstream rep(dir / "b" / "report.json");
  const auto report = nlohmann::json::parse(rep);
  EXPECT_TRUE(report["tracking"]["sources"].contains("fused"));
  EXPECT_TRUE(report["tracking"]["sources"]["fused"]["all"].contains("mota"));
}

}  // namespace
}  // namespace omni::test
