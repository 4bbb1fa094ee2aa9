// `omnistereo calibrate --from-kalibr`: what Kalibr does not record (the field of view, the
// mounting) is said, not silently assumed (issue 19, trap 4).
#include <gtest/gtest.h>

#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "cli_support.hpp"
#include "omni/camera/rig_io.hpp"

namespace omni::test {
namespace {

// A 170-degree equidistant lens (f = 270 px) whose image circle, 400 px in radius, sits inside a
// 1024 x 1024 frame: theta at the rim = 400 / 270 rad = 84.9 degrees.
void write_camchain(const std::filesystem::path& p) {
  std::ofstream(p) << R"(cam0:
  camera_model: pinhole
  intrinsics: [270.0, 270.0, 511.5, 511.5]
  distortion_model: equidistant
  distortion_coeffs: [0.0, 0.0, 0.0, 0.0]
  resolution: [1024, 1024]
cam1:
  T_cn_cnm1:
  - [1.0, 0.0, 0.0, -0.30]
  - [0.0, 1.0, 0.0, 0.0]
  - [0.0, 0.0, 1.0, 0.0]
  - [0.0, 0.0, 0.0, 1.0]
  camera_model: pinhole
  intrinsics: [270.0, 270.0, 511.5, 511.5]
  distortion_model: equidistant
  distortion_coeffs: [0.0, 0.0, 0.0, 0.0]
  resolution: [1024, 1024]
)";
}

TEST(KalibrCli, SaysWhatItAssumesAndFindsTheImageCircle) {
  const auto dir = fresh_dir("kalibr");
  write_camchain(dir / "camchain.yaml");
  const std::string in = "calibrate --from-kalibr " + (dir / "camchain.yaml").string();

  // Without images: the frame's corners bound the view, and the output says so, and where the
  // mounting came from.
  const CommandResult bare = omnistereo(in + " --out " + (dir / "bare.yaml").string());
  ASSERT_EQ(bare.exit_code, 0) << bare.output;
  EXPECT_NE(bare.output.find("image corners"), std::string::npos) << bare.output;
  EXPECT_NE(bare.output.find("--fov-deg"), std::string::npos) << bare.output;
  EXPECT_NE(bare.output.find("built-in forklift rig"), std::string::npos) << bare.output;

  // With pictures of the cameras: the lit disc gives the lens's 170 degrees.
  cv::Mat shot(1024, 1024, CV_8U, cv::Scalar(0));
  cv::circle(shot, {512, 512}, 400, cv::Scalar(140), cv::FILLED);
  cv::imwrite((dir / "l0.png").string(), shot);
  cv::imwrite((dir / "r0.png").string(), shot);
  const CommandResult lit = omnistereo(in + " --left-images " + (dir / "l*.png").string() +
                                       " --right-images " + (dir / "r*.png").string() + " --out " +
                                       (dir / "lit.yaml").string());
  ASSERT_EQ(lit.exit_code, 0) << lit.output;
  EXPECT_NE(lit.output.find("image circle"), std::string::npos) << lit.output;
  const Rig rig = read_rig((dir / "lit.yaml").string());
  EXPECT_NEAR(rig.left().model.fov_deg(), 169.8, 1.0);
  EXPECT_NEAR(rig.right().model.fov_deg(), 169.8, 1.0);

  const CommandResult missing =
      omnistereo("calibrate --from-kalibr " + (dir / "nope.yaml").string() + " --out " + (dir / "x.yaml").string());
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_NE(missing.output.find("no such file"), std::string::npos) << missing.output;
}

}  // namespace
}  // namespace omni::test
