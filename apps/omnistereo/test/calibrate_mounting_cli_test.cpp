// `omnistereo calibrate mounting` end to end: synthetic floor boards in, the mounting recovered.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "cli_support.hpp"
#include "omni/camera/mounting.hpp"
#include "omni/camera/rig_io.hpp"

namespace omni::test {
namespace {

// Placements around a rig 3 m up, clear of its (lowered) ego body.
const std::string kPlaces3m =
    " --board-origin 2.0,1.0 --board-yaw 10 --board-origin -1.0,2.3 --board-yaw -20"
    " --board-origin 0,-1.6 --board-yaw 20";

void expect_same_mounting(const Rig& truth, const Rig& rig) {
  const MountingAngles want = mounting_angles(truth.left().vehicle_from_camera);
  const MountingAngles got = mounting_angles(rig.left().vehicle_from_camera);
  EXPECT_NEAR(got.height_m, want.height_m, 0.01);
  EXPECT_NEAR(got.tilt_deg, want.tilt_deg, 0.2);
  EXPECT_NEAR(got.yaw_deg, want.yaw_deg, 0.2);
  EXPECT_TRUE(rig.right_from_left().is_approx(truth.right_from_left(), 1e-6));
  EXPECT_NEAR(rig.left().model.fx(), truth.left().model.fx(), 1e-9);
}

TEST(CalibrateMountingCli, RecoversATiltedLowerMountingFromCornerFiles) {
  const std::string d = fresh_dir("mounting").string();
  // A rig as the stereo calibration leaves it (the built-in mounting), with a lower body.
  const Rig lens = default_forklift_rig();
  write_rig(Rig(lens.left(), lens.right(), EgoBody{{-0.4, 0.0, 0.6}, {2.4, 1.2, 1.2}}), d + "/start.yaml");
  const CommandResult syn = omnistereo("calibrate mounting --synthesize " + d + "/syn --rig " + d +
                                       "/start.yaml --true-mounting 0.3,0.1,3.0,30,8,6 --noise 0.3" + kPlaces3m);
  ASSERT_EQ(syn.exit_code, 0) << syn.output;
  EXPECT_NE(syn.output.find("height 3.0000 m"), std::string::npos) << syn.output;
  const std::string args = "calibrate mounting --rig " + d + "/syn/rig.yaml --corners " + d +
                           "/syn/floor_corners.yaml --board 9x6 --square 0.15" + kPlaces3m;
  const CommandResult r = omnistereo(args + " --out " + d + "/rig.yaml --report " + d + "/report.json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("tilt "), std::string::npos) << r.output;
  const Rig truth = read_rig(d + "/syn/truth_rig.yaml"), rig = read_rig(d + "/rig.yaml");
  expect_same_mounting(truth, rig);
  EXPECT_EQ(rig.body().size.z(), 1.2);  // the rest of the rig is kept

  std::ifstream in(d + "/report.json");
  const auto rep = nlohmann::json::parse(in);
  EXPECT_NEAR(rep["mounting"]["height_m"].get<double>(), 3.0, 0.01);
  EXPECT_NEAR(rep["mounting"]["tilt_deg"].get<double>(), mounting_angles(truth.left().vehicle_from_camera).tilt_deg, 0.2);
  EXPECT_NEAR(rep["previous"]["height_m"].get<double>(), 4.5, 1e-9);
  EXPECT_EQ(rep["fit"]["corners"], 162);
  EXPECT_LT(rep["fit"]["rms_px"].get<double>(), 0.6);
  EXPECT_GT(rep["sigma"]["height_m"].get<double>(), 0.0);
  ASSERT_EQ(rep["boards"].size(), 3u);
  EXPECT_EQ(rep["boards"][1]["placement"]["yaw_deg"], -20.0);
  EXPECT_EQ(rep["vehicle_from_camera"].size(), 4u);

  // Never overwrites without --force; --out may be --rig itself with it.
  const CommandResult again = omnistereo(args + " --out " + d + "/rig.yaml");
  EXPECT_EQ(again.exit_code, 1);
  EXPECT_NE(again.output.find("--force"), std::string::npos) << again.output;
  const CommandResult in_place = omnistereo("calibrate mounting --rig " + d + "/rig.yaml --corners " + d +
                                            "/syn/floor_corners.yaml --board 9x6 --square 0.15" + kPlaces3m +
                                            " --out " + d + "/rig.yaml --force");
  ASSERT_EQ(in_place.exit_code, 0) << in_place.output;
  expect_same_mounting(truth, read_rig(d + "/rig.yaml"));
}

TEST(CalibrateMountingCli, RecoversTheMountingFromRenderedFloorImages) {
  const std::string d = fresh_dir("mounting_images").string();
  const std::string places = " --board-origin 2.2,1.0 --board-yaw 0 --board-origin 0,-1.8 --board-yaw 0";
  const CommandResult syn = omnistereo("--quiet calibrate mounting --synthesize " + d +
                                       " --render --true-mounting 0.05,0.2,4.42,3,1.5,-1" + places);
  ASSERT_EQ(syn.exit_code, 0) << syn.output;
  ASSERT_TRUE(std::filesystem::exists(d + "/floor_1.png"));
  const CommandResult r = omnistereo("calibrate mounting --rig " + d + "/rig.yaml --image " + d +
                                     "/floor_0.png --image " + d + "/floor_1.png --board 9x6 --square 0.15" +
                                     places + " --out " + d + "/mounted.yaml");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  expect_same_mounting(read_rig(d + "/truth_rig.yaml"), read_rig(d + "/mounted.yaml"));
}

TEST(CalibrateMountingCli, RecoversHeightAndTiltFromTheSimulatedFloorPlane) {
  const std::string d = fresh_dir("mounting_floor").string();
  const CommandResult sim = omnistereo("--quiet simulate --scenario warehouse-basic --frames 1 --out " + d + "/seq");
  ASSERT_EQ(sim.exit_code, 0) << sim.output;
  // The start: the simulated rig's mounting off by 15 cm, 2.5 degrees of tilt and 4 of yaw.
  ASSERT_EQ(omnistereo("calibrate mounting --synthesize " + d + "/start --rig " + d +
                       "/seq/rig.yaml --true-mounting 0.05,0.1,4.35,4,2,-1.5").exit_code, 0);
  const std::string pair = " --floor-left " + d + "/seq/left/000000.png --floor-right " + d + "/seq/right/000000.png";
  const CommandResult r = omnistereo("calibrate mounting --rig " + d + "/start/truth_rig.yaml" + pair +
                                     " --yaw 0 --out " + d + "/rig.yaml --report " + d + "/report.json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const Rig truth = read_rig(d + "/seq/rig.yaml");
  const MountingAngles want = mounting_angles(truth.left().vehicle_from_camera);
  const MountingAngles got = mounting_angles(read_rig(d + "/rig.yaml").left().vehicle_from_camera);
  EXPECT_NEAR(got.height_m, want.height_m, 0.01);
  EXPECT_NEAR(got.tilt_deg, want.tilt_deg, 0.2);
  EXPECT_NEAR(got.yaw_deg, 0.0, 1e-6);  // --yaw
  EXPECT_NEAR(got.x_m, 0.05, 1e-9);     // kept
  std::ifstream in(d + "/report.json");
  const auto rep = nlohmann::json::parse(in);
  EXPECT_EQ(rep["source"], "floor plane");
  EXPECT_GT(rep["floor_plane"]["inliers"].get<int>(), 1000);
  // Half a pair is bad usage.
  EXPECT_EQ(omnistereo("calibrate mounting --rig " + d + "/seq/rig.yaml --floor-left " + d +
                       "/seq/left/000000.png --out " + d + "/x.yaml").exit_code, 2);
}

TEST(CalibrateMountingCli, BadInputIsNamed) {
  const std::string d = fresh_dir("mounting_bad").string();
  ASSERT_EQ(omnistereo("calibrate mounting --synthesize " + d).exit_code, 0);
  const std::string base = "calibrate mounting --rig " + d + "/rig.yaml --board 9x6 --square 0.15 --out " + d + "/o.yaml";
  const std::string four = " --board-origin 2.2,1 --board-yaw 0 --board-origin -1,2.8 --board-yaw 0"
                           " --board-origin 0,-1.8 --board-yaw 0 --board-origin -4.2,0.6 --board-yaw 90";
  // A missing file says so, with its path.
  const CommandResult no_corners = omnistereo(base + " --corners " + d + "/nope.yaml" + four);
  EXPECT_EQ(no_corners.exit_code, 1);
  EXPECT_NE(no_corners.output.find("no such file"), std::string::npos) << no_corners.output;
  EXPECT_NE(no_corners.output.find("nope.yaml"), std::string::npos) << no_corners.output;
  const CommandResult no_image = omnistereo(base + " --image " + d + "/nope.png --board-origin 1,1 --board-yaw 0");
  EXPECT_EQ(no_image.exit_code, 1);
  EXPECT_NE(no_image.output.find("no such file"), std::string::npos) << no_image.output;
  EXPECT_NE(no_image.output.find("nope.png"), std::string::npos) << no_image.output;
  const CommandResult no_rig = omnistereo("calibrate mounting --rig " + d + "/none.yaml --corners " + d +
                                          "/floor_corners.yaml --board 9x6 --square 0.15 --out " + d + "/o.yaml" + four);
  EXPECT_EQ(no_rig.exit_code, 1);
  EXPECT_NE(no_rig.output.find("none.yaml"), std::string::npos) << no_rig.output;
  // A malformed or missing placement is bad usage naming its flag.
  const std::string corners = base + " --corners " + d + "/floor_corners.yaml";
  const CommandResult bad_origin = omnistereo(corners + " --board-origin 2.2:1 --board-yaw 0" +
                                              four.substr(four.find(" --board-origin -1")));
  EXPECT_EQ(bad_origin.exit_code, 2);
  EXPECT_NE(bad_origin.output.find("--board-origin"), std::string::npos) << bad_origin.output;
  const CommandResult too_few = omnistereo(corners + " --board-origin 2.2,1 --board-yaw 0");
  EXPECT_EQ(too_few.exit_code, 2);
  EXPECT_NE(too_few.output.find("--board-origin"), std::string::npos) << too_few.output;
  EXPECT_NE(too_few.output.find("4"), std::string::npos) << too_few.output;
  EXPECT_EQ(omnistereo("calibrate mounting --corners " + d + "/floor_corners.yaml --board 9x6 --square 0.15 --out " +
                       d + "/o.yaml" + four).exit_code, 2);  // no --rig
  // A placement measured 40 cm off is named.
  const CommandResult off = omnistereo(corners + " --board-origin 2.6,1 --board-yaw 0" +
                                       four.substr(four.find(" --board-origin -1")));
  EXPECT_EQ(off.exit_code, 1);
  EXPECT_NE(off.output.find("image_0"), std::string::npos) << off.output;
  EXPECT_FALSE(std::filesystem::exists(d + "/o.yaml"));
  // The sub's help, and the stereo calibration's own flags still there.
  const CommandResult help = omnistereo("help calibrate mounting");
  EXPECT_EQ(help.exit_code, 0);
  EXPECT_NE(help.output.find("--board-origin"), std::string::npos) << help.output;
  const CommandResult parent = omnistereo("help calibrate");
  EXPECT_NE(parent.output.find("--left-images"), std::string::npos) << parent.output;
  EXPECT_NE(parent.output.find("mounting"), std::string::npos) << parent.output;
}

}  // namespace
}  // namespace omni::test
