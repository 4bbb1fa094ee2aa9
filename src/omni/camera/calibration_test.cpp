#include "omni/camera/calibration.hpp"

#include <gtest/gtest.h>

#include "omni/core/testing.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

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

// A lens whose distortion polynomial stops increasing at 186.4 degrees, below the 190 that used
// to be the default field of view; rendered up to 180 degrees.
Rig turning_lens_rig() {
  DefaultRigOptions o;
  o.k = {-0.02, -0.024, 0.0, 0.0};
  o.fov_deg = 180;
  return default_forklift_rig(o);
}

TEST(Calibration, DefaultFieldOfViewStaysBelowWherePolynomialTurns) {
  const Rig truth = turning_lens_rig();
  const double turn = distortion_turn_deg(truth.left().model.k());
  ASSERT_GT(turn, 185.0);
  ASSERT_LT(turn, 188.0);
  const CornerViews views = synthesize_board_views(truth, {9, 6}, 0.08, 24, 0.2, 11);
  const CalibrationResult r = calibrate_stereo(views);  // default options: no field of view given
  for (const CameraCalibration* c : {&r.left, &r.right}) {
    EXPECT_GT(c->fov.fov_deg, 120.0);
    EXPECT_LT(c->fov.fov_deg, c->fov.turn_deg);
    // Corner files: no image circle, so the frame's corners bound the view (or the polynomial).
    EXPECT_EQ(c->fov.rim, "image corners");
    EXPECT_TRUE(c->fov.bound == "polynomial" || c->fov.bound == "image corners") << c->fov.explain();
    std::cout << c->fov.explain() << "\n";
    EXPECT_FALSE(c->fov.explain().empty());
  }
  EXPECT_EQ(r.rig.left().model.fov_deg(), r.left.fov.fov_deg);
  EXPECT_EQ(r.rig.right().model.fov_deg(), r.right.fov.fov_deg);
  // The rig's models invert: a pixel near the rim comes back to itself.
  const Fisheye& m = r.rig.left().model;
  const double rim = 0.98 * m.max_theta_rad();
  const Projection p = m.project({std::sin(rim), 0, std::cos(rim)});
  ASSERT_TRUE(p.valid);
  const Unprojection u = m.unproject(p.pixel);
  ASSERT_TRUE(u.valid);
  EXPECT_NEAR(std::acos(u.ray.z()), rim, 1e-6);
  // An explicit field of view still wins, and an impossible one stays an error.
  CalibrationOptions o;
  o.fov_deg = 150;
  EXPECT_EQ(calibrate_stereo(views, o).rig.left().model.fov_deg(), 150.0);
  o.fov_deg = 200;
  EXPECT_THROW(calibrate_stereo(views, o), Error);
}

TEST(Calibration, FieldOfViewFromTheImageCircleOrTheFrameCorners) {
  const std::array<double, 4> k{-0.02, -0.024, 0.0, 0.0};
  const double turn = distortion_turn_deg(k);
  // The image circle's rim at 80 degrees off-axis: theta_d(80 deg) * f from the centre.
  const double theta = 80.0 * M_PI / 180, t2 = theta * theta;
  const double r = 300 * theta * (1 + t2 * (k[0] + t2 * k[1]));
  ImageCircle circle;
  circle.found = true;
  circle.centre = {511.5, 511.5};
  circle.radius_px = r;
  const FieldOfViewChoice c = choose_field_of_view(300, 300, 511.5, 511.5, k, {1024, 1024}, circle);
  EXPECT_NEAR(c.fov_deg, 160.0, 0.01);
  EXPECT_EQ(c.bound, "image circle");
  // No circle: the frame's corners, here past the turn, so the polynomial caps it.
  const FieldOfViewChoice corners = choose_field_of_view(300, 300, 511.5, 511.5, k, {1024, 1024}, {});
  EXPECT_EQ(corners.bound, "polynomial");
  EXPECT_NEAR(corners.fov_deg, 0.99 * turn, 1e-6);
  EXPECT_NO_THROW(Fisheye(1024, 1024, 300, 300, 511.5, 511.5, k, corners.fov_deg));
  // A lens cropped by a small frame: the corners, below the turn.
  const FieldOfViewChoice cropped = choose_field_of_view(300, 300, 199.5, 149.5, k, {400, 300}, {});
  EXPECT_EQ(cropped.bound, "image corners");
  EXPECT_LT(cropped.fov_deg, 0.99 * turn);
  EXPECT_GT(cropped.fov_deg, 2 * std::atan2(250.0, 300.0) * 180 / M_PI);
}

TEST(Calibration, ImageCircleIsFoundInTheImages) {
  ImageCircleFinder finder;
  for (int i = 0; i < 3; ++i) {
    cv::Mat img(800, 900, CV_8UC1, cv::Scalar(2));
    cv::circle(img, {452, 397}, 371, cv::Scalar(60 + 40 * i), cv::FILLED, cv::LINE_AA);
    cv::rectangle(img, {300, 300, 60, 60}, cv::Scalar(0), cv::FILLED);  // a dark object inside
    finder.add(img);
  }
  const ImageCircle c = finder.find();
  ASSERT_TRUE(c.found);
  EXPECT_FALSE(c.cropped);
  EXPECT_NEAR(c.centre.x, 452, 1.0);
  EXPECT_NEAR(c.centre.y, 397, 1.0);
  EXPECT_NEAR(c.radius_px, 371, 1.5);
  ImageCircleFinder full;
  full.add(cv::Mat(300, 400, CV_8UC1, cv::Scalar(90)));
  EXPECT_TRUE(full.find().cropped);
}

// The stereo step refines both cameras' intrinsics with the extrinsics: what
// cv::fisheye::stereoCalibrate gives on the same corners when called directly.
TEST(Calibration, JointRefinementAgreesWithOpenCvStereoCalibrate) {
  const Rig truth = test_rig();
  const CornerViews views = synthesize_board_views(truth, {9, 6}, 0.08, 24, 0.3, 5);
  const CalibrationResult r = calibrate_stereo(views);
  cv::Matx33d K1 = cv::Matx33d::eye(), K2 = cv::Matx33d::eye();
  cv::Vec4d D1 = cv::Vec4d::all(0), D2 = cv::Vec4d::all(0);
  cv::Mat R, T;
  cv::fisheye::stereoCalibrate(
      views.object_points, views.left, views.right, K1, D1, K2, D2, views.image_size, R, T,
      cv::fisheye::CALIB_RECOMPUTE_EXTRINSIC | cv::fisheye::CALIB_CHECK_COND | cv::fisheye::CALIB_FIX_SKEW,
      {cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 200, 1e-10});
  for (int i = 0; i < 2; ++i) {
    EXPECT_NEAR(r.left.K(i, i) / K1(i, i), 1.0, 5e-4);
    EXPECT_NEAR(r.right.K(i, i) / K2(i, i), 1.0, 5e-4);
  }
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(r.T[i], T.at<double>(i), 5e-4);
  EXPECT_NEAR(r.rig.baseline(), truth.baseline(), 0.002);
  // The joint step moved the intrinsics off each camera's own result, towards one model.
  EXPECT_GT(r.left.alone_rms_px, 0.0);
  EXPECT_GT(r.left.rms_px, 0.0);
}

TEST(Calibration, ViewsWithBadCornersAreRejectedByName) {
  CornerViews views = synthesize_board_views(test_rig(), {9, 6}, 0.08, 8, 0.2, 2);
  views.left[2][17].x = NAN;
  for (auto& p : views.right[5]) p = views.right[5][0];  // all identical
  const CalibrationResult r = calibrate_stereo(views);
  EXPECT_EQ(r.views_used, 6);
  ASSERT_EQ(r.rejected.size(), 2u);
  EXPECT_NE(r.rejected[0].find("view_2: left corner 17 is not a finite number"), std::string::npos)
      << r.rejected[0];
  EXPECT_NE(r.rejected[1].find("view_5: right corners span 0.0x0.0 px"), std::string::npos) << r.rejected[1];
  // Every view collapsed: no calibration with "a 3 mm baseline", but a clear error.
  for (auto& view : views.left)
    for (auto& p : view) p = {100, 100};
  try {
    calibrate_stereo(views);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("at least 3 views"), std::string::npos) << e.what();
  }
}

TEST(Calibration, HugeBoardsAreRefusedAtOnce) {
  for (const cv::Size board : {cv::Size(100000, 100000), cv::Size(201, 3), cv::Size(150, 150), cv::Size(1, 5)}) {
    EXPECT_THROW(detect_chessboard_views({"a.png"}, {"b.png"}, board, 0.1), Error) << board;
    EXPECT_THROW(synthesize_board_views(test_rig(), board, 0.1, 3, 0, 1), Error) << board;
  }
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
