#include "omni/camera/mounting.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <random>
#include <string>

#include "omni/core/error.hpp"

namespace omni {
namespace {

// Three placements on the floor around the default rig, clear of the ego body.
// (The body hides the floor from about x -3.1 to 1.6 m and y -1.5 to 1.0 m from 4.5 m up.)
const std::vector<FloorPlacement> kPlacements = {{2.2, 1.0, 0}, {-1.0, 2.8, 0}, {0.0, -1.8, 0}, {-4.2, 0.6, 90}};
const cv::Size kBoard{9, 6};
constexpr double kSquare = 0.15;

Rig with_mounting(const Rig& rig, const Rigid3& vehicle_from_left) {
  RigCamera l = rig.left(), r = rig.right();
  const Rigid3 left_from_right = rig.right_from_left().inverse();
  l.vehicle_from_camera = vehicle_from_left;
  r.vehicle_from_camera = vehicle_from_left * left_from_right;
  return Rig(l, r, rig.body());
}

std::string error_text(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "(no error)";
}

void expect_recovers(const Rig& truth, const Rig& start, const std::vector<FloorBoard>& boards) {
  const MountingResult r = calibrate_mounting(start, Side::kLeft, boards);
  const MountingAngles want = mounting_angles(truth.left().vehicle_from_camera);
  const MountingAngles got = r.angles;
  EXPECT_NEAR(got.height_m, want.height_m, 0.01);
  EXPECT_NEAR(got.tilt_deg, want.tilt_deg, 0.2);
  EXPECT_NEAR(got.yaw_deg, want.yaw_deg, 0.2);
  EXPECT_NEAR(got.x_m, want.x_m, 0.02);
  EXPECT_NEAR(got.y_m, want.y_m, 0.02);
  EXPECT_LT(r.rms_px, 0.5);
  EXPECT_GT(r.height_sigma_m, 0.0);
  EXPECT_LT(r.height_sigma_m, 0.01);
  // The right camera moved with the left one.
  EXPECT_TRUE(r.rig.right_from_left().is_approx(truth.right_from_left(), 1e-9));
  EXPECT_NEAR((r.rig.right().vehicle_from_camera.translation() -
               truth.right().vehicle_from_camera.translation()).norm(), 0.0, 0.02);
}

TEST(Mounting, AnglesOfTheDefaultRigAndRoundTrip) {
  const MountingAngles a = mounting_angles(default_forklift_rig().left().vehicle_from_camera);
  EXPECT_NEAR(a.height_m, 4.5, 1e-12);
  EXPECT_NEAR(a.tilt_deg, 0.0, 1e-6);
  EXPECT_NEAR(a.yaw_deg, 0.0, 1e-9);
  EXPECT_NEAR(a.y_m, 0.15, 1e-12);
  const MountingAngles b = mounting_angles(mounting_pose(0.2, -0.1, 3.0, 30, 8, 6));
  EXPECT_NEAR(b.height_m, 3.0, 1e-12);
  EXPECT_NEAR(b.yaw_deg, 30, 1e-9);
  EXPECT_NEAR(b.pitch_deg, 8, 1e-9);
  EXPECT_NEAR(b.roll_deg, 6, 1e-9);
  EXPECT_NEAR(b.tilt_deg, 9.99, 0.05);
  // Positive pitch leans the optical axis backwards, positive roll to the left.
  EXPECT_NEAR(std::abs(mounting_angles(mounting_pose(0, 0, 3, 0, 10, 0)).tilt_heading_deg), 180, 1e-9);
  EXPECT_NEAR(mounting_angles(mounting_pose(0, 0, 3, 0, 0, 10)).tilt_heading_deg, 90, 1e-9);
}

TEST(Mounting, FloorBoardFrameLiesFaceUp) {
  const Rigid3 b = floor_board_pose(1.0, 2.0, 90);
  EXPECT_TRUE((b * Eigen::Vector3d(0, 0, 0)).isApprox(Eigen::Vector3d(1, 2, 0)));
  // The first row runs along the yaw (here +y), the columns to its right (here +x).
  EXPECT_TRUE((b * Eigen::Vector3d(1, 0, 0)).isApprox(Eigen::Vector3d(1, 3, 0), 1e-12));
  EXPECT_TRUE((b * Eigen::Vector3d(0, 1, 0)).isApprox(Eigen::Vector3d(2, 2, 0), 1e-12));
  EXPECT_NEAR(b.rotation().col(2).z(), -1.0, 1e-12);
}

TEST(Mounting, RecoversTheDefaultRigFromNoisyCorners) {
  const Rig truth = default_forklift_rig();
  // The rig as the stereo calibration leaves it: mounting off by 20 cm, 3 and 5 degrees.
  const Rig start = with_mounting(truth, mounting_pose(0.1, 0.2, 4.3, 5, 3, 0));
  expect_recovers(truth, start, synthesize_floor_boards(truth, Side::kLeft, kBoard, kSquare, kPlacements, 0.3, 1));
}

TEST(Mounting, RecoversATiltedLowerMountingFromTheDefaultStart) {
  DefaultRigOptions lens;
  lens.k = {0.02, -0.004, 0.0005, -0.00003};
  const Rig lens_rig = default_forklift_rig(lens);
  // A lower body for the lower mounting (from 3 m a 2.2 m body hides most of the floor).
  const Rig base(lens_rig.left(), lens_rig.right(), EgoBody{{-0.4, 0.0, 0.6}, {2.4, 1.2, 1.2}});
  const Rig truth = with_mounting(base, mounting_pose(0.3, 0.1, 3.0, 30, 8, 6));  // 10 deg tilt
  const std::vector<FloorPlacement> places = {{2.0, 1.0, 10}, {-1.0, 2.3, -20}, {0.0, -1.6, 20}};
  expect_recovers(truth, base, synthesize_floor_boards(truth, Side::kLeft, kBoard, kSquare, places, 0.3, 2));
}

TEST(Mounting, OneBoardWithoutNoiseGivesTheMountingExactly) {
  const Rig truth = with_mounting(default_forklift_rig(), mounting_pose(0.1, 0.1, 4.4, 3, 2, -1));
  const auto boards = synthesize_floor_boards(truth, Side::kLeft, kBoard, kSquare, {kPlacements[0]}, 0.0, 3);
  const MountingResult r = calibrate_mounting(default_forklift_rig(), Side::kLeft, boards);
  const MountingAngles want = mounting_angles(truth.left().vehicle_from_camera);
  EXPECT_NEAR(r.angles.height_m, want.height_m, 1e-6);
  EXPECT_NEAR(r.angles.tilt_deg, want.tilt_deg, 1e-5);
  EXPECT_NEAR(r.angles.yaw_deg, want.yaw_deg, 1e-5);
  EXPECT_LT(r.rms_px, 1e-6);
  ASSERT_EQ(r.boards.size(), 1u);
  EXPECT_EQ(r.boards[0].corners, 54);
}

TEST(Mounting, TheRightCameraWorksToo) {
  const Rig truth = with_mounting(default_forklift_rig(), mounting_pose(0, 0.15, 4.5, -4, 2, -3));
  const auto boards = synthesize_floor_boards(truth, Side::kRight, kBoard, kSquare, kPlacements, 0.2, 4);
  const MountingResult r = calibrate_mounting(default_forklift_rig(), Side::kRight, boards);
  const MountingAngles want = mounting_angles(truth.right().vehicle_from_camera);
  EXPECT_EQ(r.side, Side::kRight);
  EXPECT_NEAR(r.angles.height_m, want.height_m, 0.01);
  EXPECT_NEAR(r.angles.tilt_deg, want.tilt_deg, 0.2);
  EXPECT_NEAR(mounting_angles(r.rig.left().vehicle_from_camera).yaw_deg, -4, 0.2);
}

TEST(Mounting, CornersNumberedFromTheOtherEndAreTurnedRound) {
  const Rig truth = default_forklift_rig();
  auto boards = synthesize_floor_boards(truth, Side::kLeft, kBoard, kSquare, kPlacements, 0.2, 5);
  std::reverse(boards[1].corners.begin(), boards[1].corners.end());
  const MountingResult r = calibrate_mounting(truth, Side::kLeft, boards);
  EXPECT_EQ(r.boards[1].order, 1);
  EXPECT_EQ(r.boards[0].order, 0);
  EXPECT_NEAR(r.angles.height_m, 4.5, 0.01);
  // Taken as given, the turned board contradicts the others.
  MountingOptions keep;
  keep.either_order = false;
  EXPECT_NE(error_text([&] { calibrate_mounting(truth, Side::kLeft, boards, keep); }).find("board_1"),
            std::string::npos);
}

TEST(Mounting, APresentMountingTurnedRoundTurnsNoBoard) {
  const Rig truth = default_forklift_rig();
  // The rig says the image top points backwards: every board's nearer order is the wrong one.
  const Rig start = with_mounting(truth, mounting_pose(0, 0.15, 4.5, 180, 0, 0));
  const auto boards = synthesize_floor_boards(truth, Side::kLeft, kBoard, kSquare, kPlacements, 0.2, 9);
  const MountingResult r = calibrate_mounting(start, Side::kLeft, boards);
  EXPECT_NEAR(r.angles.yaw_deg, 0.0, 0.2);
  EXPECT_NEAR(r.angles.height_m, 4.5, 0.01);
  for (const auto& b : r.boards) EXPECT_EQ(b.order, 0) << b.name;
}

TEST(Mounting, AMirroredCornerListIsReadTheRightWay) {
  const Rig truth = default_forklift_rig();
  auto boards = synthesize_floor_boards(truth, Side::kLeft, kBoard, kSquare, kPlacements, 0.2, 8);
  for (int r = 0; r < kBoard.height; ++r)
    std::reverse(boards[2].corners.begin() + r * kBoard.width, boards[2].corners.begin() + (r + 1) * kBoard.width);
  const MountingResult m = calibrate_mounting(truth, Side::kLeft, boards);
  EXPECT_EQ(m.boards[2].order, 2);
  EXPECT_NEAR(m.angles.height_m, 4.5, 0.01);
}

TEST(Mounting, ACommonErrorOfThePlacementsLeavesHeightAndTilt) {
  const Rig truth = default_forklift_rig();
  auto boards = synthesize_floor_boards(truth, Side::kLeft, kBoard, kSquare, kPlacements, 0.2, 6);
  // Every placement measured from an origin 3 cm off and an x axis 1 degree off (a rigid motion
  // of the floor): x, y and yaw move with it, height and tilt do not.
  const Rigid3 err = Rigid3::from_axis_angle(Eigen::Vector3d::UnitZ(), 1.0 * M_PI / 180, {0.03, -0.02, 0});
  for (auto& b : boards) {
    const Eigen::Vector3d p = err * Eigen::Vector3d(b.x_m, b.y_m, 0);
    b.x_m = p.x(), b.y_m = p.y(), b.yaw_deg += 1.0;
  }
  const MountingResult exact = calibrate_mounting(truth, Side::kLeft,
      synthesize_floor_boards(truth, Side::kLeft, kBoard, kSquare, kPlacements, 0.2, 6));
  const MountingResult r = calibrate_mounting(truth, Side::kLeft, boards);
  EXPECT_NEAR(r.angles.height_m, exact.angles.height_m, 1e-6);
  EXPECT_NEAR(r.angles.tilt_deg, exact.angles.tilt_deg, 1e-5);
  EXPECT_NEAR(r.angles.yaw_deg, exact.angles.yaw_deg + 1.0, 1e-5);
  EXPECT_NEAR(r.angles.height_m, 4.5, 0.01);
}

TEST(Mounting, PlacementsMeasuredWithinTheirSigmaLeaveHeightAndTilt) {
  const Rig truth = default_forklift_rig();
  const Rig start = with_mounting(truth, mounting_pose(0.1, 0.2, 4.3, 5, 3, 0));
  for (unsigned seed = 1; seed <= 3; ++seed) {
    auto boards = synthesize_floor_boards(truth, Side::kLeft, kBoard, kSquare, kPlacements, 0.3, seed);
    // Each place measured independently, 1 cm and 0.5 degrees (1 sigma) off.
    std::mt19937 rng(seed);
    std::normal_distribution<double> cm(0, 0.01), deg(0, 0.5);
    for (auto& b : boards) b.x_m += cm(rng), b.y_m += cm(rng), b.yaw_deg += deg(rng);
    const MountingResult r = calibrate_mounting(start, Side::kLeft, boards);
    EXPECT_NEAR(r.angles.height_m, 4.5, 0.01) << "seed " << seed;
    EXPECT_NEAR(r.angles.tilt_deg, 0.0, 0.2) << "seed " << seed;
    EXPECT_NEAR(r.angles.yaw_deg, 0.0, 0.5) << "seed " << seed;
    EXPECT_GT(r.corner_sigma_px, 0.2);
    EXPECT_LT(r.corner_sigma_px, 0.4);
  }
}

TEST(Mounting, BadInputIsNamed) {
  const Rig rig = default_forklift_rig();
  const auto good = synthesize_floor_boards(rig, Side::kLeft, kBoard, kSquare, kPlacements, 0.2, 7);
  EXPECT_NE(error_text([&] { calibrate_mounting(rig, Side::kLeft, {}); }).find("at least one board"),
            std::string::npos);
  // Too few corners.
  FloorBoard few = good[0];
  few.board_size = {2, 2};
  few.corners.resize(4);
  EXPECT_NE(error_text([&] { calibrate_mounting(rig, Side::kLeft, {few}); }).find("at least 6 corners"),
            std::string::npos);
  // A corner count other than the board's.
  FloorBoard odd = good[0];
  odd.corners.pop_back();
  EXPECT_NE(error_text([&] { calibrate_mounting(rig, Side::kLeft, {odd}); }).find("54 corners"),
            std::string::npos);
  // A square or place out of all reason.
  FloorBoard huge = good[0];
  huge.square_m = 1e300;
  EXPECT_NE(error_text([&] { calibrate_mounting(rig, Side::kLeft, {huge}); }).find("square size"), std::string::npos);
  FloorBoard far = good[0];
  far.x_m = NAN;
  EXPECT_NE(error_text([&] { calibrate_mounting(rig, Side::kLeft, {far}); }).find("placement within"), std::string::npos);
  // A corner outside the image, and one that is not a number.
  FloorBoard out = good[0];
  out.corners[3] = {1500, 20};
  const std::string outside = error_text([&] { calibrate_mounting(rig, Side::kLeft, {out}); });
  EXPECT_NE(outside.find("board_0 corner 3"), std::string::npos) << outside;
  EXPECT_NE(outside.find("1024x1024 image"), std::string::npos) << outside;
  FloorBoard nan = good[0];
  nan.corners[5].x = NAN;
  EXPECT_NE(error_text([&] { calibrate_mounting(rig, Side::kLeft, {nan}); }).find("corner 5"), std::string::npos);
  // A board seen from below: its columns on the left of the first row (a mirrored board).
  FloorBoard mirrored = good[0];
  for (int r = 0; r < kBoard.height; ++r)
    std::reverse(mirrored.corners.begin() + r * kBoard.width, mirrored.corners.begin() + (r + 1) * kBoard.width);
  MountingOptions as_given;
  as_given.either_order = false;
  const std::string below = error_text([&] { calibrate_mounting(rig, Side::kLeft, {mirrored}, as_given); });
  EXPECT_NE(below.find("below the floor"), std::string::npos) << below;
  // One placement measured 40 cm off: the fit fails and names that board.
  auto wrong = good;
  wrong[2].x_m += 0.4;
  const std::string misfit = error_text([&] { calibrate_mounting(rig, Side::kLeft, wrong); });
  EXPECT_NE(misfit.find("board_2"), std::string::npos) << misfit;
  EXPECT_NE(misfit.find("measured place"), std::string::npos) << misfit;
  // With the places held as measured, the pixels do not fit, and the same board is named.
  MountingOptions held;
  held.placement_sigma_m = 0;
  const std::string held_misfit = error_text([&] { calibrate_mounting(rig, Side::kLeft, wrong, held); });
  EXPECT_NE(held_misfit.find("board_2"), std::string::npos) << held_misfit;
  EXPECT_NE(held_misfit.find("px rms"), std::string::npos) << held_misfit;
}

TEST(Mounting, SynthesisRefusesBoardsTheCameraCannotSee) {
  const Rig rig = default_forklift_rig();
  // Under the vehicle: hidden by the ego body.
  const std::string hidden = error_text([&] {
    synthesize_floor_boards(rig, Side::kLeft, kBoard, kSquare, {{-0.8, -0.3, 0}}, 0.2, 1);
  });
  EXPECT_NE(hidden.find("ego body"), std::string::npos) << hidden;
  // A camera looking up: the board lies behind it.
  const Rig up = with_mounting(rig, mounting_pose(0, 0.15, 4.5, 0, 180, 0));
  const std::string behind = error_text([&] {
    synthesize_floor_boards(up, Side::kLeft, kBoard, kSquare, {kPlacements[0]}, 0.2, 1);
  });
  EXPECT_NE(behind.find("field of view"), std::string::npos) << behind;
  // And corners of a board behind the camera, given to the solver, are named.
  FloorBoard back = synthesize_floor_boards(rig, Side::kLeft, kBoard, kSquare, {kPlacements[0]}, 0.0, 1)[0];
  back.corners[0] = {1023, 1023};  // the image corner lies outside the 190-degree circle
  const std::string corner = error_text([&] { calibrate_mounting(rig, Side::kLeft, {back}); });
  EXPECT_NE(corner.find("field of view"), std::string::npos) << corner;
}

}  // namespace
}  // namespace omni
