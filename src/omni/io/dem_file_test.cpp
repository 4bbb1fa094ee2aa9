#include "omni/io/dem_file.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "omni/core/error.hpp"
#include "omni/core/testing.hpp"
#include "omni/io/output_file.hpp"

namespace omni {
namespace {

namespace fs = std::filesystem;


fs::path temp_dir(const std::string& name) {
  return testing::fresh_temp_dir("io_dem_" + name);
}

DemCells make_cells() {
  DemCells c;
  c.states = cv::Mat(80, 220, CV_8U, cv::Scalar(std::uint8_t(DemCellState::kGround)));
  c.states.at<std::uint8_t>(3, 7) = std::uint8_t(DemCellState::kObstacle);
  c.states.at<std::uint8_t>(0, 0) = std::uint8_t(DemCellState::kOutside);
  c.states.at<std::uint8_t>(79, 219) = std::uint8_t(DemCellState::kUnknown);
  c.x_min = -11;
  c.y_min = -4;
  c.cell_m = 0.1;
  return c;
}

TEST(DemFile, RoundTripsCellsAndGrid) {
  const fs::path dir = temp_dir("roundtrip") / "dem";
  const DemCells cells = make_cells();
  {
    DemCellsWriter w(dir);
    w.write(3, cells);
    w.write(4, cells);
  }
  EXPECT_TRUE(fs::exists(dir / "raw" / "000003.png"));
  EXPECT_FALSE(fs::exists(dir / "raw" / "000003.png.tmp.png"));
  const DemGrid grid = read_dem_grid(dir);
  EXPECT_EQ(grid, cells.grid());
  EXPECT_EQ(grid.cols, 220);
  EXPECT_EQ(grid.rows, 80);
  const auto back = read_dem_cells(dir, grid, 4);
  ASSERT_TRUE(back.has_value());
  EXPECT_EQ(cv::countNonZero(back->states != cells.states), 0);
  EXPECT_EQ(back->at(7, 3), DemCellState::kObstacle);
  EXPECT_EQ(back->at(0, 0), DemCellState::kOutside);
  // Cell (ix, iy) centre: (x_min + (ix + 0.5) cell, y_min + (iy + 0.5) cell).
  EXPECT_NEAR(back->cell_center(7, 3).x(), -11 + 0.75, 1e-12);
  EXPECT_NEAR(back->cell_center(7, 3).y(), -4 + 0.35, 1e-12);
  EXPECT_FALSE(read_dem_cells(dir, grid, 5).has_value());  // no image: nothing, not an error

  // A run written before raw/ existed kept the states in dem/NNNNNN.png.
  const fs::path old = temp_dir("roundtrip_old") / "dem";
  fs::create_directories(old);
  write_dem_grid(old, grid);
  cv::imwrite((old / "000004.png").string(), cells.states);
  const auto old_back = read_dem_cells(old, grid, 4);
  ASSERT_TRUE(old_back.has_value());
  EXPECT_EQ(cv::countNonZero(old_back->states != cells.states), 0);
}

TEST(DemFile, ErrorsNameTheFile) {
  const fs::path dir = temp_dir("errors");
  fs::create_directories(dir);
  EXPECT_THROW(read_dem_grid(dir), Error);
  std::ofstream(dir / "grid.json")
      << R"({"x_min": 0, "y_min": 0, "cell_m": -1, "cols": 2, "rows": 2})";
  try {
    read_dem_grid(dir);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(e.file().find("grid.json"), std::string::npos);
    EXPECT_EQ(e.field(), "cell_m");
  }
  const DemGrid grid{0, 0, 0.1, 4, 4};
  cv::imwrite((dir / "000001.png").string(), cv::Mat(3, 4, CV_8U, cv::Scalar(1)));
  try {
    read_dem_cells(dir, grid, 1);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(e.file().find("000001.png"), std::string::npos) << e.what();
  }
  std::ofstream(dir / "000002.png") << "not a png";
  EXPECT_THROW(read_dem_cells(dir, grid, 2), Error);
}

// The cells folder and its files are never written through a link.
TEST(DemFile, WriterNeverWritesThroughASymlink) {
  const fs::path dir = temp_dir("links");
  fs::create_directories(dir / "outside");
  fs::create_directories(dir / "out");
  fs::create_directory_symlink(dir / "outside", dir / "out" / "dem");
  EXPECT_THROW(DemCellsWriter(dir / "out" / "dem"), WriteError);
  fs::remove(dir / "out" / "dem");
  std::ofstream(dir / "outside" / "precious.png") << "keep";
  fs::create_directories(dir / "out" / "dem" / "raw");
  fs::create_symlink(dir / "outside" / "precious.png", dir / "out" / "dem" / "raw" / "000003.png");
  DemCellsWriter w(dir / "out" / "dem");
  DemCells cells;
  cells.states = cv::Mat(2, 3, CV_8U, cv::Scalar(1));
  w.write(3, cells);
  EXPECT_FALSE(fs::is_symlink(dir / "out" / "dem" / "raw" / "000003.png"));
  EXPECT_EQ(fs::file_size(dir / "outside" / "precious.png"), 4u);
  EXPECT_TRUE(read_dem_cells(dir / "out" / "dem", read_dem_grid(dir / "out" / "dem"), 3).has_value());
}

}  // namespace
}  // namespace omni
