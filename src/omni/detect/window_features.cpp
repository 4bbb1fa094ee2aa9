#include "omni/detect/window_features.hpp"

#include <algorithm>
#include <cmath>

#include "omni/core/error.hpp"

namespace omni {

nlohmann::json AcfWindowLayout::to_json() const {
  return {{"kind", "acf"},
          {"window_cells", {window_cells, window_cells}},
          {"channels", AcfChannels::kChannels},
          {"shrink", channels.shrink},
          {"channel_kinds", acf_channel_kinds()},
          {"feature_order", "channel,row,col"},
          {"acf",
           {{"smooth_radius", channels.smooth_radius},
            {"norm_radius", channels.norm_radius},
            {"norm_const", channels.norm_const},
            {"cell_smooth_radius", channels.cell_smooth_radius}}}};
}

std::vector<std::int32_t> acf_window_offsets(const AcfWindowLayout& layout, int rows, int cols) {
  const int n = layout.window_cells;
  std::vector<std::int32_t> off(std::size_t(layout.num_features()));
  std::size_t f = 0;
  for (int c = 0; c < AcfChannels::kChannels; ++c)
    for (int r = 0; r < n; ++r)
      for (int k = 0; k < n; ++k) off[f++] = std::int32_t((c * rows + r) * cols + k);
  return off;
}

void acf_window_features(const AcfChannels& ch, const AcfWindowLayout& layout, int cell_row,
                         int cell_col, float* out) {
  if (ch.shrink != layout.channels.shrink)
    throw Error("", "shrink",
                "channels computed with the layout's shrink (" +
                    std::to_string(layout.channels.shrink) + ")",
                std::to_string(ch.shrink));
  if (!acf_window_fits(ch, layout, cell_row, cell_col))
    throw Error("", "window", "a window inside the channels",
                "top-left cell (" + std::to_string(cell_row) + ", " + std::to_string(cell_col) +
                    ") of " + std::to_string(ch.rows) + " x " + std::to_string(ch.cols));
  const int n = layout.window_cells;
  for (int c = 0; c < AcfChannels::kChannels; ++c)
    for (int r = 0; r < n; ++r) {
      const float* src = ch.channel(c) + std::size_t(cell_row + r) * ch.cols + cell_col;
      out = std::copy_n(src, n, out);
    }
}

void acf_window_features_at(const AcfChannels& ch, const AcfWindowLayout& layout, double u,
                            double v, float* out) {
  const int s = layout.channels.shrink, n = layout.window_cells;
  const int col = std::clamp(int(std::lround(u / s)) - n / 2, 0, std::max(0, ch.cols - n));
  const int row = std::clamp(int(std::lround(v / s)) - n / 2, 0, std::max(0, ch.rows - n));
  acf_window_features(ch, layout, row, col, out);
}

}  // namespace omni
