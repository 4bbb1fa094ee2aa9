// `omnistereo calibrate` end to end: synthetic corners in, rig.yaml and report out.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "cli_support.hpp"
#include "omni/camera/field_of_view.hpp"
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

namespace omni::test {
namespace {

// Default options on chessboard images of a lens whose distortion polynomial stops increasing
// before 190 degrees (186.4): the field of view comes from the image circle, below the turn.
TEST(CalibrateCli, DefaultOptionsWorkOnALensThatTurnsBefore190Degrees) {
  const std::string d = fresh_dir("calibrate_turning").string();
  DefaultRigOptions lens;
  lens.k = {-0.02, -0.024, 0.0, 0.0};
  lens.fov_deg = 180;
  write_rig(default_forklift_rig(lens), d + "/turning_rig.yaml");
  std::ifstream builtin(std::string(OMNI_SOURCE_DIR) + "/scenarios/calibration-board.yaml");
  std::stringstream scenario;
  scenario << builtin.rdbuf() << "rig:\n  file: turning_rig.yaml\n";
  std::ofstream(d + "/board.yaml") << scenario.str();
  const CommandResult sim = omnistereo("--quiet simulate --scenario " + d + "/board.yaml --frames 12 --out " + d + "/cal");
  ASSERT_EQ(sim.exit_code, 0) << sim.output;
  const CommandResult r = omnistereo("calibrate --left-images '" + d + "/cal/left/*.png' --right-images '" + d +
                                     "/cal/right/*.png' --board 9x6 --square 0.12 --out " + d +
                                     "/rig.yaml --report " + d + "/report.json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("field of view"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("image circle centre"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("board found in 12 left, 12 right, 12 both"), std::string::npos) << r.output;
  const Rig truth = read_rig(d + "/cal/rig.yaml"), rig = read_rig(d + "/rig.yaml");
  std::ifstream in(d + "/report.json");
  const auto rep = nlohmann::json::parse(in);
  for (Side s : {Side::kLeft, Side::kRight}) {
    const auto& cam = rep[s == Side::kLeft ? "left" : "right"];
    const auto& f = cam["field_of_view"];
    // The rendered images end at the truth's 180 degrees: the rim the finder must see.
    const Fisheye& m = truth.camera(s).model;
    const double rim_px = m.fx() * m.distort_theta(M_PI / 2);
    EXPECT_EQ(f["measured_at"], "image circle") << f.dump();
    ASSERT_TRUE(cam["image_circle"]["found"].get<bool>()) << cam.dump();
    EXPECT_NEAR(cam["image_circle"]["radius_px"].get<double>(), rim_px, 3.0) << cam.dump();
    EXPECT_NEAR(cam["image_circle"]["centre"][0].get<double>(), m.cx(), 2.0) << cam.dump();
    // The boards reach 65 degrees off-axis, so the fitted polynomial beyond is an extrapolation:
    // the field of view is the rim's angle or, where the fit turns before it, just below the turn.
    const double fov = rig.camera(s).model.fov_deg();
    EXPECT_GT(fov, 150.0) << f.dump();
    EXPECT_LE(fov, f["reach_deg"].get<double>() + 1e-9) << f.dump();
    EXPECT_LT(fov, f["polynomial_turn_deg"].get<double>()) << f.dump();
    EXPECT_NEAR(rig.camera(s).model.fx() / m.fx(), 1.0, 0.01);
  }
  EXPECT_EQ(rep["views"]["found_both"], 12);
}

TEST(CalibrateCli, OversizedBoardsAndImageSizesAreClearErrors) {
  const std::string d = fresh_dir("calibrate_sizes").string();
  const CommandResult board = omnistereo("calibrate --left-images '" + d + "/*.png' --right-images '" + d +
                                         "/*.png' --board 100000x100000 --square 0.1 --out " + d + "/rig.yaml");
  EXPECT_EQ(board.exit_code, 2) << board.output;  // a flag value out of range: bad usage
  EXPECT_NE(board.output.find("--board"), std::string::npos) << board.output;
  const CommandResult size = omnistereo("calibrate --left-corners a --right-corners b --object-points c "
                                        "--image-size 99999999999x1 --out " + d + "/rig.yaml");
  EXPECT_EQ(size.exit_code, 2) << size.output;
  EXPECT_NE(size.output.find("--image-size"), std::string::npos) << size.output;
  EXPECT_EQ(size.output.find("stoi"), std::string::npos) << size.output;
}

}  // namespace
}  // namespace omni::test
