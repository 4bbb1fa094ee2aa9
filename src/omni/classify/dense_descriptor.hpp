#pragma once
// The dense HOG-type local descriptor of the paper (section V.A, after Costea and Nedevschi's
// earlier work): at a pixel, a 16 x 16 neighbourhood in 2 x 2 cells, a 6-orientation histogram of
// gradient magnitudes per cell, concatenated into 24 numbers and L2-normalised.
//
// The paper says "4 cells of 4 x 4 pixels" for a 16 x 16 neighbourhood, which do not cover it;
// here the 4 cells tile the neighbourhood (cell_px 8), the reading that describes the whole
// 16 x 16 patch. cell_px is an option (recorded in the model), so cells of 4 px (an 8 x 8
// neighbourhood) are one setting away.
//
// Definition (the reference implementation in the test follows it literally):
// - gradients by central differences, the image's border replicated: gx = I(x+1, y) - I(x-1, y),
//   gy = I(x, y+1) - I(x, y-1), magnitude m = sqrt(gx^2 + gy^2) in grey levels;
// - orientation atan2(gy, gx) folded into [0, pi) (unsigned, as HOG): 6 bins of 30 degrees,
//   bin k centred at (k + 0.5) 30 degrees, each pixel's m split linearly between its two nearest
//   bin centres (circularly);
// - the descriptor at pixel (x, y): cells [x - c, x) and [x, x + c) by [y - c, y) and [y, y + c)
//   (c = cell_px), in the order top-left, top-right, bottom-left, bottom-right, 6 bins each;
//   pixels off the image replicate its border;
// - v / sqrt(|v|^2 + eps^2), eps = norm_eps * (2 c)^2 (norm_eps grey levels of gradient per pixel
//   of the neighbourhood): flat patches stay near zero instead of amplifying noise.
//
// "Dense" is every stride_px-th pixel in both directions: positions (i s + s/2, j s + s/2) (integer
// division), i < cols, j < rows. The paper computes every pixel (stride 1); the word assignment
// is most of the classifier's time and grows with the square of 1/stride (docs/classification.md).
#include <opencv2/core.hpp>

#include <cstddef>
#include <vector>

namespace omni {

struct DescriptorOptions {
  static constexpr int kOrientations = 6, kCells = 4, kDims = kCells * kOrientations;

  int cell_px = 8;        // px, side of each of the 2 x 2 cells, [2, 16]
  int stride_px = 3;      // px, step of the descriptor grid, [1, 8]
  double norm_eps = 1.0;  // grey levels per pixel, (0, 100]

  template <class V>
  void visit(V& v) {
    v("cell_px", cell_px, "px in [2, 16], side of each of the 2 x 2 cells");
    v("stride_px", stride_px, "px in [1, 8], step of the descriptor grid");
    v("norm_eps", norm_eps, "grey levels per pixel in (0, 100], normalisation floor");
  }
  void check() const;
  bool operator==(const DescriptorOptions&) const = default;
};

// Descriptors on the grid: position (i, j) is data[(j * cols + i) * kDims ...].
struct DescriptorGrid {
  int cols = 0, rows = 0;
  std::vector<float> data;
  std::size_t size() const { return std::size_t(cols) * std::size_t(rows); }
  const float* at(int i, int j) const {
    return data.data() +
           (std::size_t(j) * std::size_t(cols) + std::size_t(i)) * DescriptorOptions::kDims;
  }
};

// Number of grid positions along an image side of n px.
int descriptor_grid_count(int n, int stride_px);

// Computes the descriptors of 8-bit gray images. Holds its scratch buffers (reused between calls:
// no allocation once they have grown to the largest image), so one computer per thread.
class DenseDescriptor {
 public:
  DenseDescriptor() = default;
  explicit DenseDescriptor(const DescriptorOptions& options);
  const DescriptorOptions& options() const { return options_; }
  // gray: CV_8UC1, at least 1 x 1. out is resized (capacity kept).
  void compute(const cv::Mat& gray, DescriptorGrid& out);

 private:
  DescriptorOptions options_;
  cv::Mat padded_, gx_, gy_, mag_, angle_;       // buffers; compute() works on views of them
  std::vector<float> trow_, bins_, hsum_, box_;  // 6 bin planes; vertical sums; 6 cell-sum planes
};

}  // namespace omni
