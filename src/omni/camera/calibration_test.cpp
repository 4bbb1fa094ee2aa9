#include "omni/camera/calibration.hpp"

#include <gtest/gtest.h>

#include "omni/core/testing.hpp"

#include <filesystem>
#include <fstream>

#include "omni/core/error.hpp"

namespace omni {
namespace {

namespace fs = std::filesystem;

Rig test_rig() {
  DefaultRigOptions o;
  o.k = {0.02, -0.004, 0.0005, -0.00003};
  return default_forklift_rig(o);
}

TEST(Calibration, RecoversAKnownRigFromNoisyCorners) {
  const Rig truth = test_rig();
  const CornerViews views = synthesize_board_views(truth, {9, 6}, 0.08, 24, 0.2, 7);
  ASSERT_EQ(views.size(), 24u);
  const CalibrationResult r = calibrate_stereo(views);
  EXPECT_EQ(r.views_used, 24);
  for (const auto& [est, ref] : {std::pair{&r.rig.left(), &truth.left()}, {&r.rig.right(), &truth.right()}}) {
    EXPECT_NEAR(est->model.fx() / ref->model.fx(), 1.0, 0.005);
    EXPECT_NEAR(est->model.fy() / ref->model.fy(), 1.0, 0.005);
    EXPECT_NEAR(est->model.cx(), ref->model.cx(), 2.0);
  }
  EXPECT_NEAR(r.rig.baseline(), truth.baseline(), 0.002);
  // T in OpenCV's convention: the right camera sits at +x of the left one.
  EXPECT_NEAR(r.T[0], -0.30, 0.002);
  EXPECT_GT(r.stereo_rms_px, 0.1);
  EXPECT_LT(r.stereo_rms_px, 0.35);
  ASSERT_EQ(r.per_view.size(), 24u);
  for (const auto& v : r.per_view) EXPECT_LT(v.left_rms_px, 0.5) << v.name;
}

TEST(Calibration, FewerThanThreeViewsIsAClearError) {
  CornerViews views = synthesize_board_views(test_rig(), {9, 6}, 0.08, 2, 0.2, 1);
  try {
    calibrate_stereo(views);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("at least 3 views"), std::string::npos) << e.what();
  }
}

class CornerFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = testing::fresh_temp_dir("corner_files");
    views_ = synthesize_board_views(test_rig(), {9, 6}, 0.08, 5, 0.0, 3);
    write_corner_files(views_, p("left.yaml"), p("right.yaml"), p("object.yaml"));
  }
  std::string p(const std::string& n) const { return (dir_ / n).string(); }
  std::string error_of(cv::Size size = {1024, 1024}) const {
    try {
      read_corner_files(p("left.yaml"), p("right.yaml"), p("object.yaml"), size);
    } catch (const Error& e) {
      return e.what();
    }
    return "";
  }
  fs::path dir_;
  CornerViews views_;
};

TEST_F(CornerFiles, RoundTrip) {
  const CornerViews back = read_corner_files(p("left.yaml"), p("right.yaml"), p("object.yaml"), {1024, 1024});
  ASSERT_EQ(back.size(), 5u);
  EXPECT_NEAR(back.left[4][53].x, views_.left[4][53].x, 1e-9);
  EXPECT_NEAR(back.object_points[2][10].x, views_.object_points[2][10].x, 1e-12);
}

TEST_F(CornerFiles, BadInputNamesFileAndField) {
  EXPECT_NE(error_of({500, 500}).find("inside the 500x500 image"), std::string::npos);
  fs::remove(p("right.yaml"));
  EXPECT_NE(error_of().find("right.yaml"), std::string::npos);
  EXPECT_NE(error_of().find("no such file"), std::string::npos);
  std::ofstream(p("right.yaml")) << "%YAML:1.0\n---\nimage_0: [1.0, 2.0, 3.0]\n";
  const std::string odd = error_of();
  EXPECT_NE(odd.find("'image_0'"), std::string::npos) << odd;
  EXPECT_NE(odd.find("3 values"), std::string::npos) << odd;
  std::ofstream(p("right.yaml")) << "%YAML:1.0\n---\nimage_0: [1.0, 2.0,";  // truncated
  EXPECT_NE(error_of().find("right.yaml"), std::string::npos);
}

}  // namespace
}  // namespace omni
