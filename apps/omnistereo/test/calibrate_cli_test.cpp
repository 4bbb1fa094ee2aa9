// `omnistereo calibrate` end to end: synthetic corners in, rig.yaml and report out.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "cli_support.hpp"
#include "omni/camera/rig_io.hpp"

namespace omni::test {
namespace {

TEST(CalibrateCli, RecoversTheRigFromCornerFiles) {
  const auto dir = fresh_dir("calibrate");
  const std::string d = dir.string();
  ASSERT_EQ(omnistereo("calibrate --synthesize " + d + " --views 20 --noise 0.2 --seed 3").exit_code, 0);
  const std::string corners = "--left-corners " + d + "/left_corners.yaml --right-corners " + d +
                              "/right_corners.yaml --object-points " + d + "/object_points.yaml";
  const CommandResult r = omnistereo("calibrate " + corners + " --image-size 1024x1024 --out " + d +
                                     "/rig.yaml --report " + d + "/report.json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const Rig truth = read_rig(d + "/truth_rig.yaml"), rig = read_rig(d + "/rig.yaml");
  EXPECT_NEAR(rig.left().model.fx() / truth.left().model.fx(), 1.0, 0.005);
  EXPECT_NEAR(rig.baseline(), truth.baseline(), 0.002);
  std::ifstream in(d + "/report.json");
  const auto rep = nlohmann::json::parse(in);
  EXPECT_EQ(rep["views_used"], 20);
  EXPECT_EQ(rep["left"]["K"].size(), 3u);
  EXPECT_EQ(rep["right"]["D"].size(), 4u);
  EXPECT_NEAR(rep["stereo"]["T"][0].get<double>(), -0.30, 0.002);
  EXPECT_LT(rep["stereo"]["rms"].get<double>(), 0.4);

  // Never overwrites what is there; a wrong image size and a missing file are named.
  const CommandResult again = omnistereo("calibrate " + corners + " --image-size 1024x1024 --out " + d + "/rig.yaml");
  EXPECT_EQ(again.exit_code, 1);
  EXPECT_NE(again.output.find("--force"), std::string::npos) << again.output;
  const CommandResult small = omnistereo("calibrate " + corners + " --image-size 300x300 --out " + d + "/x.yaml");
  EXPECT_EQ(small.exit_code, 1);
  EXPECT_NE(small.output.find("300x300"), std::string::npos) << small.output;
  const CommandResult missing = omnistereo("calibrate --left-corners " + d + "/nope.yaml --right-corners " + d +
                                           "/right_corners.yaml --object-points " + d +
                                           "/object_points.yaml --image-size 1024x1024 --out " + d + "/y.yaml");
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_NE(missing.output.find("nope.yaml"), std::string::npos) << missing.output;
  EXPECT_FALSE(std::filesystem::exists(d + "/y.yaml"));
}

TEST(CalibrateCli, FewerThanThreeViewsAndBadSizeFail) {
  const std::string d = fresh_dir("calibrate_few").string();
  ASSERT_EQ(omnistereo("calibrate --synthesize " + d + " --views 2").exit_code, 0);
  const CommandResult r = omnistereo("calibrate --left-corners " + d + "/left_corners.yaml --right-corners " + d +
                                     "/right_corners.yaml --object-points " + d +
                                     "/object_points.yaml --image-size 1024x1024 --out " + d + "/rig.yaml");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("at least 3 views"), std::string::npos) << r.output;
  // A malformed flag value is bad usage.
  EXPECT_EQ(omnistereo("calibrate --left-corners a --right-corners b --object-points c --image-size big --out " + d + "/z.yaml").exit_code, 2);
}

}  // namespace
}  // namespace omni::test

namespace omni::test {
namespace {

TEST(CalibrateCli, RecoversTheSimulatedRigFromRenderedChessboards) {
  const std::string d = fresh_dir("calibrate_board").string();
  const CommandResult sim = omnistereo("--quiet simulate --scenario calibration-board --frames 12 --out " + d + "/cal");
  ASSERT_EQ(sim.exit_code, 0) << sim.output;
  const CommandResult r = omnistereo("calibrate --left-images '" + d + "/cal/left/*.png' --right-images '" + d +
                                     "/cal/right/*.png' --board 9x6 --square 0.12 --out " + d + "/rig.yaml");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const Rig truth = read_rig(d + "/cal/rig.yaml"), rig = read_rig(d + "/rig.yaml");
  for (Side s : {Side::kLeft, Side::kRight}) {
    EXPECT_NEAR(rig.camera(s).model.fx() / truth.camera(s).model.fx(), 1.0, 0.01);
    EXPECT_NEAR(rig.camera(s).model.fy() / truth.camera(s).model.fy(), 1.0, 0.01);
  }
  EXPECT_NEAR(rig.baseline(), truth.baseline(), 0.003);
}

}  // namespace
}  // namespace omni::test
