#pragma once
// Aggregated channel features (Dollár, Appel, Belongie, Perona, "Fast Feature Pyramids for Object
// Detection", PAMI 2014), as the paper's sliding-window pedestrian detector uses them (section
// III.B): the fisheye frame resized to 512 x 512 (scale s: 512 s), 8 channels, each averaged over
// shrink x shrink pixel cells (4 x 4: 128 x 128 x 8 floats).
//
// Channels, in this order (AcfChannels::kChannels = 8):
//   0      gray intensity in [0, 1] (the pre-smoothed image);
//   1      normalised gradient magnitude M / (S + norm_const), S = M triangle-filtered with
//          norm_radius (ACF's gradMag normalisation: contrast-invariant edges);
//   2..7   the normalised magnitude binned by gradient orientation over [0, pi): channel 2 + k
//          holds pixels whose orientation lies in [k pi/6, (k+1) pi/6) (hard binning, ACF's
//          default softBin = 0). Orientation is atan2(gy, gx) in image axes (x right, y down),
//          folded into [0, pi): a vertical edge (intensity changing along x) is bin 0.
// Steps: gray/255 -> triangle filter of smooth_radius (ACF: 1) -> central-difference gradients
// (the image extended by replicating its border pixels) -> magnitude, normalisation, bins ->
// cell means -> triangle filter of cell_smooth_radius over each aggregated channel (ACF's
// pyramid smoothing, 1).
//
// OpenCV does the resizing and the separable filters (cv::sepFilter2D, vectorised); the
// gradient, binning and aggregation pass is ours because it fuses what OpenCV would do in 10
// passes over the image (SSE4.1, 4 lanes = one cell row segment of 4 px; scalar elsewhere).
#include <opencv2/core.hpp>

#include <cstddef>
#include <string>
#include <vector>

#include "omni/core/options.hpp"

namespace omni {

class ThreadPool;

struct AcfOptions {
  int shrink = 4;              // px, side of the aggregation cell, [1, 16]
  int smooth_radius = 1;       // px, triangle pre-filter on the image, [0, 8], 0 = none
  int norm_radius = 5;         // px, triangle filter of the magnitude normalisation, [0, 16]
  double norm_const = 0.005;   // added to the local mean magnitude (gray in [0, 1]), > 0
  int cell_smooth_radius = 1;  // cells, triangle filter on the aggregated channels, [0, 4]

  template <class V>
  void visit(V& v) {
    v("shrink", shrink, "px, cell side, [1, 16]");
    v("smooth_radius", smooth_radius, "px, triangle pre-filter radius, [0, 8], 0 = none");
    v("norm_radius", norm_radius, "px, gradient normalisation radius, [0, 16], 0 = none");
    v("norm_const", norm_const, "> 0, added to the local mean magnitude");
    v("cell_smooth_radius", cell_smooth_radius, "cells, channel smoothing radius, [0, 4]");
  }
  void check() const;
};

// The 8 aggregated channels of one image: planes of rows x cols cells, channel-major, each plane
// row-major: channel c, cell (row, col) is data[(c * rows + row) * cols + col].
struct AcfChannels {
  static constexpr int kChannels = 8;
  int rows = 0, cols = 0;  // cells
  int shrink = 4;          // px per cell side of the image they were computed on
  std::vector<float> data;

  std::size_t plane() const { return std::size_t(rows) * std::size_t(cols); }
  const float* channel(int c) const { return data.data() + std::size_t(c) * plane(); }
  float* channel(int c) { return data.data() + std::size_t(c) * plane(); }
  float at(int c, int row, int col) const {
    return data[(std::size_t(c) * std::size_t(rows) + std::size_t(row)) * std::size_t(cols) +
                std::size_t(col)];
  }
};

// The channels' names, in order: "gray", "gradient_magnitude", "orientation_0" ... "orientation_5".
const std::vector<std::string>& acf_channel_kinds();

// The side (px) of the square image the detector works on at scale s: 512 s rounded to a
// multiple of shrink (scale 1 is the paper's 512 x 512). Throws omni::Error for a scale that
// gives fewer than 2 cells.
int acf_image_size(double scale, int shrink = 4, int base_size = 512);

// The detector's input image: image (8-bit gray, BGR or BGRA, any size) converted to gray and
// resized to size x size px (area averaging when shrinking, bilinear when enlarging). out is
// reused. Throws omni::Error for an empty or non-8-bit image.
void acf_input_image(const cv::Mat& image, int size, cv::Mat& out);

// Computes the channels of 8-bit gray images whose sides are multiples of options.shrink; holds
// the per-image buffers (one computer per thread). Not thread-safe; the work inside is
// parallelised over cell rows on the given pool (nullptr: the calling thread only).
class AcfChannelComputer {
 public:
  explicit AcfChannelComputer(const AcfOptions& options = {});
  const AcfOptions& options() const { return options_; }

  // out is reused (no allocation once sized). Throws omni::Error when gray is not CV_8UC1 or its
  // sides are not multiples of shrink (at least 2 cells each).
  void compute(const cv::Mat& gray, AcfChannels& out, ThreadPool* pool = nullptr);

  // The normalised magnitude image of the last compute (px, CV_32F), for tests and pictures.
  const cv::Mat& magnitude() const { return mag_; }

 private:
  AcfOptions options_;
  cv::Mat smooth_, padded_, mag_, mag_mean_, cell_tmp_;
};

// One-shot convenience: the channels of `image` (any size, gray or colour) at scale s (resized to
// acf_image_size(s) first).
AcfChannels compute_acf_channels(const cv::Mat& image, double scale = 1.0,
                                 const AcfOptions& options = {}, ThreadPool* pool = nullptr);

}  // namespace omni
