#pragma once
// The features of one detection window: every cell of the aggregated channels under an 80 x 80
// px window (20 x 20 cells at shrink 4) in each of the 8 channels, 3200 floats. Feature f is
// channel c, window cell (row, col) with f = (c * window_cells + row) * window_cells + col.
//
// The boosted model scores a window in place (boost/model.hpp: feature f at base[offsets[f]]):
// base = the window's top-left cell in channel 0, offsets from acf_window_offsets for the
// channel planes' size. The trainer copies the same features out with acf_window_features, so
// training and detection read identical numbers.
#include <nlohmann/json.hpp>

#include <cstdint>
#include <vector>

#include "omni/detect/acf_channels.hpp"

namespace omni {

struct AcfWindowLayout {
  int window_cells = 20;  // cells per window side (80 px at shrink 4)
  AcfOptions channels;    // how the channels are computed

  int window_px() const { return window_cells * channels.shrink; }
  int num_features() const { return window_cells * window_cells * AcfChannels::kChannels; }

  // The model's feature layout (boost/model.hpp): a model trained on one layout refuses another.
  //   {"kind": "acf", "window_cells": [20, 20], "channels": 8, "shrink": 4,
  //    "channel_kinds": ["gray", "gradient_magnitude", "orientation_0", ...],
  //    "feature_order": "channel,row,col",
  //    "acf": {"smooth_radius": 1, "norm_radius": 5, "norm_const": 0.005,
  //            "cell_smooth_radius": 1}}
  nlohmann::json to_json() const;
};

// offsets[f] for channel planes of rows x cols cells (AcfChannels layout): the position of
// feature f relative to the window's top-left cell in channel 0.
std::vector<std::int32_t> acf_window_offsets(const AcfWindowLayout& layout, int rows, int cols);

// Whether a window with top-left cell (cell_row, cell_col) lies inside the channels.
inline bool acf_window_fits(const AcfChannels& ch, const AcfWindowLayout& layout, int cell_row,
                            int cell_col) {
  return cell_row >= 0 && cell_col >= 0 && cell_row + layout.window_cells <= ch.rows &&
         cell_col + layout.window_cells <= ch.cols;
}

// Copies the features of the window with top-left cell (cell_row, cell_col) into out
// (layout.num_features() floats), in feature order. Throws omni::Error when the window does not
// fit in the channels (acf_window_fits) or the channels' shrink differs from the layout's.
void acf_window_features(const AcfChannels& ch, const AcfWindowLayout& layout, int cell_row,
                         int cell_col, float* out);

// Convenience for training-set tools: the features of the window centred (as nearly as the cell
// grid allows) on pixel (u, v) of the acf_image_size(scale) image. The top-left cell is
// round(u / shrink) - window_cells / 2 (likewise for v), clamped into the channels.
void acf_window_features_at(const AcfChannels& ch, const AcfWindowLayout& layout, double u,
                            double v, float* out);

}  // namespace omni
