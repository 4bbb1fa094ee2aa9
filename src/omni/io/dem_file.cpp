#include "omni/io/dem_file.hpp"

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "omni/core/error.hpp"
#include "omni/core/input_limits.hpp"
#include "omni/io/json_input.hpp"
#include "omni/io/output_file.hpp"
#include "omni/io/png_header.hpp"
#include "omni/io/sequence.hpp"

namespace omni {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

double grid_number(const json& j, const char* key, const std::string& file) {
  if (!j.contains(key)) throw Error(file, key, "a number", "nothing (missing)");
  if (!j[key].is_number() || !std::isfinite(j[key].get<double>()) ||
      std::abs(j[key].get<double>()) > 1e6)
    throw Error(file, key, "a finite number (m, |x| <= 10^6)", brief(j[key]));
  return j[key].get<double>();
}

int grid_int(const json& j, const char* key, const std::string& file) {
  if (!j.contains(key)) throw Error(file, key, "a positive integer", "nothing (missing)");
  if (!j[key].is_number_integer() || j[key].get<std::int64_t>() <= 0 ||
      j[key].get<std::int64_t>() > limits::kMaxImageSide)
    throw Error(file, key,
                "a positive integer up to " + std::to_string(limits::kMaxImageSide) + " cells",
                brief(j[key]));
  return int(j[key].get<std::int64_t>());
}

}  // namespace

DemCellsWriter::DemCellsWriter(fs::path dem_dir) : dir_(std::move(dem_dir)) {
  make_output_subdir(dir_);
  make_output_subdir(dir_ / "raw");
}

void DemCellsWriter::write(std::int64_t frame, const DemCells& cells) {
  OMNI_CHECK(cells.states.type() == CV_8UC1 && !cells.states.empty())
      << "DEM cell states must be a non-empty CV_8U image";
  const DemGrid grid = cells.grid();
  if (!grid_) {
    write_dem_grid(dir_, grid);
    grid_ = grid;
  }
  OMNI_CHECK(*grid_ == grid) << "the DEM grid changed within a run";
  // Written under a temporary name and renamed, so a crash never leaves a half-written image.
  write_image_atomic(dir_ / "raw" / frame_file_name(frame), cells.states);
}

void write_dem_grid(const fs::path& dem_dir, const DemGrid& grid) {
  write_json_atomic(dem_dir / "grid.json", json{{"x_min", grid.x_min},
                                                {"y_min", grid.y_min},
                                                {"cell_m", grid.cell_m},
                                                {"cols", grid.cols},
                                                {"rows", grid.rows}});
}

DemGrid read_dem_grid(const fs::path& dem_dir) {
  const std::string file = (dem_dir / "grid.json").string();
  return parse_dem_grid(read_text_file(file, "a DEM grid.json file", limits::kMaxSmallJsonBytes),
                        file);
}

DemGrid parse_dem_grid(std::string_view text, const std::string& file) {
  const json j = parse_json(text, file);
  if (!j.is_object()) throw Error(file, "", "a JSON object", brief(j));
  DemGrid g;
  g.x_min = grid_number(j, "x_min", file);
  g.y_min = grid_number(j, "y_min", file);
  g.cell_m = grid_number(j, "cell_m", file);
  if (!(g.cell_m > 0) || !std::isfinite(g.cell_m))
    throw Error(file, "cell_m", "a positive number", brief(j["cell_m"]));
  g.cols = grid_int(j, "cols", file);
  g.rows = grid_int(j, "rows", file);
  return g;
}

std::optional<DemCells> read_dem_cells(const fs::path& dem_dir, const DemGrid& grid,
                                       std::int64_t frame) {
  // The states are in raw/NNNNNN.png; a run written before dem/NNNNNN.png became a picture (no
  // raw/ folder) had them there.
  std::error_code ec;
  const bool has_raw = fs::exists(fs::symlink_status(dem_dir / "raw", ec));
  const fs::path path = (has_raw ? dem_dir / "raw" : dem_dir) / frame_file_name(frame);
  if (!fs::exists(fs::symlink_status(path, ec))) return std::nullopt;
  check_readable_file(path, "an 8-bit PNG of DEM cell states", limits::kMaxImageBytes);
  check_png_size(path, grid.cols, grid.rows, "the size of grid.json");
  cv::Mat img;
  try {
    img = cv::imread(path.string(), cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    throw Error(path.string(), "", "an 8-bit PNG of DEM cell states", e.what());
  }
  if (img.empty()) throw Error(path.string(), "", "an 8-bit PNG of DEM cell states", "unreadable");
  if (img.type() != CV_8UC1)
    throw Error(path.string(), "", "an 8-bit single-channel image",
                std::to_string(img.channels()) + " channels, depth " + std::to_string(img.depth()));
  if (img.cols != grid.cols || img.rows != grid.rows)
    throw Error(path.string(), "",
                "the size of grid.json (" + std::to_string(grid.cols) + "x" +
                    std::to_string(grid.rows) + ")",
                std::to_string(img.cols) + "x" + std::to_string(img.rows));
  return DemCells{img, grid.x_min, grid.y_min, grid.cell_m};
}

}  // namespace omni
