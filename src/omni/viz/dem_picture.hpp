#pragma once
// A picture of one frame's DEM cell states that a person can read (OUT/dem/NNNNNN.png with
// `run --viz`): oriented as the top view (driving direction up, vehicle +y to the left), each
// cell a square of its state's colour (the top view's colours), with a legend, a 1 m scale bar
// and the frame's number and time. The raw states stay in OUT/dem/raw/ (docs/formats.md).
#include <cstdint>
#include <opencv2/core.hpp>

#include "omni/io/dem_file.hpp"

namespace omni {

// BGR colour of a cell state, the same in the top view and this picture.
cv::Scalar dem_state_color(DemCellState s);

// pixels_per_cell: side of a cell's square, px (>= 1).
cv::Mat draw_dem_picture(const DemCells& cells, std::int64_t frame, std::int64_t timestamp_ns,
                         int pixels_per_cell = 3);

}  // namespace omni
