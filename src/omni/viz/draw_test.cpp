#include "omni/viz/draw.hpp"
#include "omni/viz/dem_picture.hpp"

#include <gtest/gtest.h>

#include "omni/core/testing.hpp"

#include <filesystem>
#include <opencv2/videoio.hpp>

namespace omni {
namespace {

TEST(Viz, FisheyeOverlayDrawsTheCuboidWhereItProjects) {
  const Rig rig = default_forklift_rig();
  cv::Mat gray(1024, 1024, CV_8U, cv::Scalar(0));
  Obstacle o;
  o.cls = ObjectClass::kPedestrian;
  o.cuboid = {{4.0, 0.15, 0.9}, {0.5, 0.5, 1.8}, 0.0};
  const cv::Mat img = draw_fisheye_overlay(gray, rig, Side::kLeft, {o});
  ASSERT_EQ(img.type(), CV_8UC3);
  // The box's top centre lies inside its drawn outline: look for green pixels around it.
  const Eigen::Vector3d top(4.0, 0.15, 1.8);
  const Eigen::Vector2d p = rig.left().model.project(rig.left().vehicle_from_camera.inverse() * top).pixel;
  const cv::Rect around(int(p.x()) - 25, int(p.y()) - 25, 50, 50);
  std::vector<cv::Mat> ch;
  cv::split(img(around), ch);
  EXPECT_GT(cv::countNonZero(ch[1] > 150), 20);
  std::vector<cv::Mat> full;
  cv::split(img, full);
  EXPECT_EQ(cv::countNonZero(full[1](cv::Rect(0, 900, 1024, 124))), 0);  // nothing behind the rig
}

TEST(Viz, WindowDetectionsInTheirOwnColourWithALegend) {
  const Rig rig = default_forklift_rig();
  cv::Mat gray(1024, 1024, CV_8U, cv::Scalar(90));
  Obstacle w;
  w.cls = ObjectClass::kPedestrian;
  w.source = "window";
  w.cuboid = {{3.0, 1.0, 1.0}, {0.5, 0.5, 2.0}, 0.0};
  w.window = WindowBox{600, 300, 760, 460, 2.5};
  const std::vector<Obstacle> windows = {w};
  const cv::Mat img = draw_fisheye_overlay(gray, rig, Side::kLeft, {}, nullptr, &windows);
  const cv::Scalar m = window_color();
  const auto is_window = [&](cv::Vec3b p) {
    return std::abs(p[0] - m[0]) < 30 && std::abs(p[1] - m[1]) < 30 && std::abs(p[2] - m[2]) < 30;
  };
  EXPECT_TRUE(is_window(img.at<cv::Vec3b>(380, 600)));  // the box's left edge
  EXPECT_TRUE(is_window(img.at<cv::Vec3b>(460, 700)));  // its bottom edge
  EXPECT_FALSE(is_window(img.at<cv::Vec3b>(380, 680)));  // inside it: the image
  // The legend's swatch, top left, and its darkened background.
  int swatch = 0;
  for (int y = 4; y < 30; ++y)
    for (int x = 4; x < 30; ++x) swatch += is_window(img.at<cv::Vec3b>(y, x));
  EXPECT_GT(swatch, 50);
  EXPECT_LT(img.at<cv::Vec3b>(8, 60)[1], 60);
  // Without windows the legend names the classes: its first swatch is the pedestrian's colour.
  const cv::Mat plain = draw_fisheye_overlay(gray, rig, Side::kLeft, {});
  const cv::Scalar ped = class_color(ObjectClass::kPedestrian);
  const cv::Vec3b s = plain.at<cv::Vec3b>(4 + 6 + 8, 4 + 6 + 6);
  EXPECT_LT(std::abs(s[0] - ped[0]) + std::abs(s[1] - ped[1]) + std::abs(s[2] - ped[2]), 10);
  EXPECT_LT(plain.at<cv::Vec3b>(8, 60)[1], 60);
}

TEST(Viz, TopViewFillsFootprintsInTheClassColourWithALegend) {
  Obstacle agv;
  agv.cls = ObjectClass::kAgv;
  agv.cuboid = {{2.0, 1.0, 0.75}, {2.0, 1.0, 1.5}, 0.0};
  const cv::Mat top = draw_top_view(nullptr, {agv}, nullptr, nullptr, default_forklift_rig());
  // The footprint's centre, (2, 1) m: 30 px/m, x up, y left from the centre; half AGV red.
  const cv::Vec3b c = top.at<cv::Vec3b>(top.rows / 2 - 60, top.cols / 2 - 30);
  EXPECT_GT(c[2], 100);
  EXPECT_LT(c[1], 60);
  // The legend's AGV swatch, the second line.
  const cv::Scalar red = class_color(ObjectClass::kAgv);
  const cv::Vec3b s = top.at<cv::Vec3b>(4 + 6 + 18 + 8, 4 + 6 + 6);
  EXPECT_LT(std::abs(s[0] - red[0]) + std::abs(s[1] - red[1]) + std::abs(s[2] - red[2]), 10);
}

TEST(Viz, FisheyeTracksShowTheIdBesideTheClassColouredCuboid) {
  const Rig rig = default_forklift_rig();
  cv::Mat gray(1024, 1024, CV_8U, cv::Scalar(0));
  Obstacle o;
  o.id = 5;
  o.cls = ObjectClass::kPedestrian;
  o.track_state = "confirmed";
  o.cuboid = {{4.0, 0.15, 0.9}, {0.5, 0.5, 1.8}, 0.0};
  cv::Mat img = draw_fisheye_overlay(gray, rig, Side::kLeft, {o});
  draw_tracks_fisheye(img, rig, Side::kLeft, {o});
  const Eigen::Vector2d p =
      rig.left().model.project(rig.left().vehicle_from_camera.inverse() * Eigen::Vector3d(4.0, 0.15, 0))
          .pixel;
  const cv::Scalar c = id_color(5);
  const cv::Vec3b at = img.at<cv::Vec3b>(int(std::lround(p.y())), int(std::lround(p.x())));
  EXPECT_LT(std::abs(at[0] - c[0]) + std::abs(at[1] - c[1]) + std::abs(at[2] - c[2]), 30);
}

TEST(Viz, TopViewShowsCellsAndWritesVideo) {
  DemCells cells;
  cells.states = cv::Mat(40, 40, CV_8U, cv::Scalar(int(DemCellState::kGround)));
  cells.states(cv::Rect(30, 20, 3, 3)).setTo(int(DemCellState::kObstacle));
  cells.x_min = -2;
  cells.y_min = -2;
  const cv::Mat top = draw_top_view(&cells, {}, nullptr, nullptr, default_forklift_rig());
  // Cell ix = 31 (x = 1.15 m), iy = 21 (y = 0.15 m): 30 px/m, x up, y left from the centre.
  const cv::Vec3b c = top.at<cv::Vec3b>(top.rows / 2 - int(1.15 * 30), top.cols / 2 - int(0.15 * 30));
  EXPECT_GT(c[2], 150);
  const std::string path = (testing::fresh_temp_dir("viz") / "video.mp4").string();
  {
    VideoSink v(path, 10);
    for (int i = 0; i < 5; ++i) v.write(top);
    EXPECT_EQ(v.frames(), 5);
  }
  cv::VideoCapture cap(path);
  ASSERT_TRUE(cap.isOpened());
  cv::Mat f;
  EXPECT_TRUE(cap.read(f));
}

TEST(Viz, TracksTopViewDrawsTrailsAndArrowsInTheIdColour) {
  EXPECT_NE(id_color(1), id_color(2));
  EXPECT_EQ(id_color(7), id_color(7));
  cv::Mat top(360, 720, CV_8UC3, cv::Scalar(0, 0, 0));  // the default options' size (12 x 6 m)
  Obstacle o;
  o.id = 3;
  o.track_state = "confirmed";
  o.cuboid = {{2.0, 1.0, 0.9}, {0.5, 0.5, 1.8}, 0.0};
  o.velocity = {1.5, 0.0};
  o.speed = 1.5;
  Obstacle untracked = o;
  untracked.track_state.clear();
  untracked.cuboid.center = {-3.0, -3.0, 0.9};
  TrackTrail trail{3, {{-2.0, 4.0}, {-2.0, 2.0}}};
  draw_tracks_top_view(top, {o, untracked}, {trail});
  const cv::Scalar c = id_color(3);
  const auto near_colour = [&](int row, int col) {
    const cv::Vec3b p = top.at<cv::Vec3b>(row, col);
    return std::abs(p[0] - c[0]) + std::abs(p[1] - c[1]) + std::abs(p[2] - c[2]) < 60;
  };
  // The trail at x = -2 m (row 180 + 60), y from 2 to 4 m (cols 360 - 60 .. 360 - 120).
  EXPECT_TRUE(near_colour(240, 360 - 90));
  // The arrow from (2, 1) to (3.5, 1): column 330, rows 120 down to 75; the disc at (2, 1).
  EXPECT_TRUE(near_colour(100, 330));
  EXPECT_TRUE(near_colour(120, 330));
  // The footprint's edge (x = 2.25 m, row 112) is left to the class colour of draw_top_view.
  EXPECT_FALSE(near_colour(112, 330 - 6));
  // Nothing drawn for the untracked obstacle at (-3, -3).
  EXPECT_EQ(top.at<cv::Vec3b>(180 + 90, 360 + 90), cv::Vec3b(0, 0, 0));
}

// The DEM picture is oriented as the top view: +x (ahead) up, +y (left) to the left.
TEST(DemPicture, OrientedAsTheTopView) {
  DemCells cells;
  cells.states = cv::Mat(40, 100, CV_8U, cv::Scalar(int(DemCellState::kGround)));  // rows = y, cols = x
  cells.x_min = -5;
  cells.y_min = -2;
  cells.cell_m = 0.1;
  // An obstacle cell ahead and to the left: x = 4 m (ix 90), y = 1.5 m (iy 35).
  cells.states.at<std::uint8_t>(35, 90) = std::uint8_t(DemCellState::kObstacle);
  const cv::Mat img = draw_dem_picture(cells, 7, 700'000'000, 3);
  ASSERT_EQ(img.type(), CV_8UC3);
  EXPECT_EQ(img.cols, 40 * 3);
  EXPECT_GT(img.rows, 100 * 3);  // the caption strip below
  const cv::Scalar red = dem_state_color(DemCellState::kObstacle);
  const cv::Vec3b at = img.at<cv::Vec3b>((99 - 90) * 3 + 1, (39 - 35) * 3 + 1);
  EXPECT_EQ(at, cv::Vec3b(red[0], red[1], red[2]));
  // Nowhere else on the grid is red (the legend's swatch lies below it).
  cv::Mat is_red;
  cv::inRange(img(cv::Rect(0, 0, img.cols, 100 * 3)), red, red, is_red);
  EXPECT_EQ(cv::countNonZero(is_red), 9);
}

}  // namespace
}  // namespace omni
