#pragma once
// Per-frame DEM cell states as the pipeline writes them for evaluation (docs/formats.md, section
// Results): OUT/dem/raw/NNNNNN.png, 8-bit, one pixel a cell (row = iy, column = ix), values
// DemCellState; and OUT/dem/grid.json {"x_min", "y_min", "cell_m", "cols", "rows"}, written once a
// run. Cell (ix, iy) has its centre at (x_min + (ix + 0.5) cell_m, y_min + (iy + 0.5) cell_m) in
// the vehicle frame.
#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <string_view>

namespace omni {

enum class DemCellState : std::uint8_t {
  kUnknown = 0,  // no or too few points to decide
  kGround = 1,
  kObstacle = 2,
  kOutside = 255  // outside the area of interest
};

// The grid geometry (grid.json).
struct DemGrid {
  double x_min = 0, y_min = 0;  // m, vehicle frame: the outer corner of cell (0, 0)
  double cell_m = 0.1;          // m, cell side
  int cols = 0, rows = 0;       // cells along x, along y

  Eigen::Vector2d cell_center(int ix, int iy) const {
    return {x_min + (ix + 0.5) * cell_m, y_min + (iy + 0.5) * cell_m};
  }
  bool operator==(const DemGrid&) const = default;
};

struct DemCells {
  cv::Mat states;  // CV_8U, rows x cols, DemCellState values; row = iy, column = ix
  double x_min = 0, y_min = 0, cell_m = 0.1;

  DemGrid grid() const { return {x_min, y_min, cell_m, states.cols, states.rows}; }
  Eigen::Vector2d cell_center(int ix, int iy) const { return grid().cell_center(ix, iy); }
  DemCellState at(int ix, int iy) const { return DemCellState(states.at<std::uint8_t>(iy, ix)); }
};

// Writes DEM cell images into one folder (created if missing; a symlink there is refused) and
// grid.json with the first frame, each file atomically (output_file.hpp).
class DemCellsWriter {
 public:
  explicit DemCellsWriter(std::filesystem::path dem_dir);
  const std::filesystem::path& dir() const { return dir_; }
  // Writes dem_dir/raw/NNNNNN.png (and grid.json the first time; dem_dir/NNNNNN.png is left for
  // a picture, viz/draw.hpp draw_dem_picture). Every frame of a run must have the
  // same grid (a broken invariant otherwise). Throws WriteError naming the file on failure.
  void write(std::int64_t frame, const DemCells& cells);

 private:
  std::filesystem::path dir_;
  std::optional<DemGrid> grid_;
};

void write_dem_grid(const std::filesystem::path& dem_dir, const DemGrid& grid);
// Reads dem_dir/grid.json. Throws omni::Error naming the file and the field.
DemGrid read_dem_grid(const std::filesystem::path& dem_dir);
// read_dem_grid on the text of a grid.json; file names it in errors.
DemGrid parse_dem_grid(std::string_view text, const std::string& file);
// Reads dem_dir/raw/NNNNNN.png (dem_dir/NNNNNN.png in a run without raw/, written before the
// pictures); nullopt when the frame has no image. Throws omni::Error naming the file
// when it is unreadable, not 8-bit single channel or not of the grid's size.
std::optional<DemCells> read_dem_cells(const std::filesystem::path& dem_dir, const DemGrid& grid,
                                       std::int64_t frame);

}  // namespace omni
