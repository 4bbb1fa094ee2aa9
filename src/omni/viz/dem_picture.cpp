#include "omni/viz/dem_picture.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <opencv2/imgproc.hpp>
#include <string>
#include <utility>


namespace omni {

cv::Scalar dem_state_color(DemCellState s) {
  switch (s) {
    case DemCellState::kGround: return {90, 60, 40};     // dark blue
    case DemCellState::kObstacle: return {50, 95, 160};  // brown: apart from every class colour
    case DemCellState::kUnknown: return {55, 55, 55};    // grey
    case DemCellState::kOutside: return {25, 25, 25};    // the top view's background
  }
  return {25, 25, 25};
}

cv::Mat draw_dem_picture(const DemCells& cells, std::int64_t frame, std::int64_t timestamp_ns,
                         int pixels_per_cell) {
  const int k = std::max(1, pixels_per_cell);
  const int cols = cells.states.cols, rows = cells.states.rows;
  // Up = +x (the last column at the top), left = +y (the last row on the left); a strip below
  // for the legend, the scale bar and the caption, so that no cell is hidden.
  const int line = 18, strip = 2 * line + 8;
  cv::Mat img(cols * k + strip, rows * k, CV_8UC3, dem_state_color(DemCellState::kOutside));
  for (int iy = 0; iy < rows; ++iy)
    for (int ix = 0; ix < cols; ++ix) {
      const int u = (rows - 1 - iy) * k, v = (cols - 1 - ix) * k;
      img(cv::Rect(u, v, k, k)).setTo(dem_state_color(cells.at(ix, iy)));
    }
  // The vehicle's origin (0, 0), when on the grid: a small cross.
  const double u0 = (rows - (0 - cells.y_min) / cells.cell_m) * k;
  const double v0 = (cols - (0 - cells.x_min) / cells.cell_m) * k;
  const cv::Scalar text(230, 230, 230);
  if (u0 >= 0 && u0 < img.cols && v0 >= 0 && v0 < cols * k) {
    cv::line(img, {int(u0) - 5, int(v0)}, {int(u0) + 5, int(v0)}, text, 1);
    cv::line(img, {int(u0), int(v0) - 5}, {int(u0), int(v0) + 5}, text, 1);
  }
  const auto put = [&](const std::string& s, int x, int y) {
    cv::putText(img, s, {x, y}, cv::FONT_HERSHEY_SIMPLEX, 0.4, text, 1, cv::LINE_AA);
    int base = 0;
    return x + cv::getTextSize(s, cv::FONT_HERSHEY_SIMPLEX, 0.4, 1, &base).width;
  };
  // Legend: a swatch (outlined, so that unknown's grey shows on the background) and a name each.
  int x = 6;
  const int y1 = cols * k + line;
  for (const auto& [name, state] : {std::pair{"ground", DemCellState::kGround},
                                    std::pair{"obstacle", DemCellState::kObstacle},
                                    std::pair{"unknown", DemCellState::kUnknown}}) {
    cv::rectangle(img, {x, y1 - 10}, {x + 10, y1}, dem_state_color(state), cv::FILLED);
    cv::rectangle(img, {x, y1 - 10}, {x + 10, y1}, {120, 120, 120}, 1);
    x = put(name, x + 14, y1) + 10;
  }
  // Scale bar: 1 m, then the frame and its time.
  const int bar = int(std::lround(1.0 / cells.cell_m * k)), y2 = y1 + line;
  cv::line(img, {6, y2 - 4}, {6 + bar, y2 - 4}, text, 2);
  x = put("1 m", 10 + bar, y2);
  put(fmt::format("frame {}  t {:.2f} s", frame, timestamp_ns * 1e-9), x + 12, y2);
  return img;
}

}  // namespace omni
