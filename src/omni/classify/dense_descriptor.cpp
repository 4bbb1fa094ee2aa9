// OpenCV computes the border padding, the central differences and cartToPolar (vectorised); the
// orientation binning and the cell sums are ours: plain loops over contiguous rows that the
// compiler vectorises, running box sums instead of an integral image (the sums stay the size of a
// cell, so float keeps them exact to 1e-6 relative).
#include "omni/classify/dense_descriptor.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <opencv2/imgproc.hpp>

#include "omni/core/error.hpp"
#include "omni/core/options.hpp"

namespace omni {

void DescriptorOptions::check() const {
  require(cell_px >= 2 && cell_px <= 16, "cell_px", "px in [2, 16]");
  require(stride_px >= 1 && stride_px <= 8, "stride_px", "px in [1, 8]");
  require(norm_eps > 0 && norm_eps <= 100, "norm_eps", "grey levels per pixel in (0, 100]");
}

int descriptor_grid_count(int n, int stride_px) {
  const int off = stride_px / 2;
  return n > off ? (n - 1 - off) / stride_px + 1 : 0;
}

DenseDescriptor::DenseDescriptor(const DescriptorOptions& options) : options_(options) {
  options_.check();
}

void DenseDescriptor::compute(const cv::Mat& gray, DescriptorGrid& out) {
  OMNI_CHECK(gray.type() == CV_8UC1 && !gray.empty()) << "an 8-bit gray image";
  constexpr int B = DescriptorOptions::kOrientations, D = DescriptorOptions::kDims;
  const int c = options_.cell_px, s = options_.stride_px, pad = c + 1;
  const int w = gray.cols, h = gray.rows, wp = w + 2 * pad, hp = h + 2 * pad;
  cv::copyMakeBorder(gray, padded_, pad, pad, pad, pad, cv::BORDER_REPLICATE);
  cv::Sobel(padded_, gx_, CV_32F, 1, 0, 1, 1.0, 0.0, cv::BORDER_REPLICATE);
  cv::Sobel(padded_, gy_, CV_32F, 0, 1, 1, 1.0, 0.0, cv::BORDER_REPLICATE);
  cv::cartToPolar(gx_, gy_, mag_, angle_);

  // Orientation bins, 6 floats a pixel.
  bins_.resize(std::size_t(wp) * std::size_t(hp) * B);
  constexpr float kPi = std::numbers::pi_v<float>;
  constexpr float kPerBin = float(B) / kPi;
  for (int y = 0; y < hp; ++y) {
    const float* m = mag_.ptr<float>(y);
    const float* a = angle_.ptr<float>(y);
    float* b = bins_.data() + std::size_t(y) * std::size_t(wp) * B;
    for (int x = 0; x < wp; ++x) {
      float ang = a[x];
      ang = ang >= kPi ? ang - kPi : ang;
      const float t = ang * kPerBin - 0.5F;
      const float fl = std::floor(t);
      const float frac = t - fl;
      int b0 = int(fl);
      b0 = b0 < 0 ? b0 + B : (b0 >= B ? b0 - B : b0);
      const int b1 = b0 + 1 == B ? 0 : b0 + 1;
      float* px = b + x * B;
      for (int k = 0; k < B; ++k) px[k] = 0.0F;
      px[b0] += m[x] * (1.0F - frac);
      px[b1] += m[x] * frac;
    }
  }
  // The rows and columns of the padded image outside [1, hp - 2] x [1, wp - 2] have no central
  // difference of their own; no cell reaches them.
  // Horizontal sums over c pixels: hsum(y, x) = sum_{i < c} bins(y, x + i).
  const int hw = wp - c + 1, bh = hp - c + 1;
  hsum_.resize(std::size_t(hw) * std::size_t(hp) * B);
  for (int y = 0; y < hp; ++y) {
    const float* b = bins_.data() + std::size_t(y) * std::size_t(wp) * B;
    float* o = hsum_.data() + std::size_t(y) * std::size_t(hw) * B;
    float acc[B] = {};
    for (int i = 0; i < c; ++i)
      for (int k = 0; k < B; ++k) acc[k] += b[i * B + k];
    for (int k = 0; k < B; ++k) o[k] = acc[k];
    for (int x = 1; x < hw; ++x) {
      for (int k = 0; k < B; ++k) {
        acc[k] += b[(x + c - 1) * B + k] - b[(x - 1) * B + k];
        o[x * B + k] = acc[k];
      }
    }
  }
  // Vertical sums over c rows: box(y, x) = sum_{j < c} hsum(y + j, x), row by row.
  const std::size_t row = std::size_t(hw) * B;
  box_.resize(row * std::size_t(bh));
  std::fill(box_.begin(), box_.begin() + std::ptrdiff_t(row), 0.0F);
  for (int j = 0; j < c; ++j) {
    const float* hs = hsum_.data() + std::size_t(j) * row;
    for (std::size_t e = 0; e < row; ++e) box_[e] += hs[e];
  }
  for (int y = 1; y < bh; ++y) {
    const float* prev = box_.data() + std::size_t(y - 1) * row;
    const float* add = hsum_.data() + std::size_t(y + c - 1) * row;
    const float* sub = hsum_.data() + std::size_t(y - 1) * row;
    float* o = box_.data() + std::size_t(y) * row;
    for (std::size_t e = 0; e < row; ++e) o[e] = prev[e] + add[e] - sub[e];
  }
  // Descriptors: the 4 cells around each grid position, normalised.
  out.cols = descriptor_grid_count(w, s);
  out.rows = descriptor_grid_count(h, s);
  out.data.resize(out.size() * D);
  const float eps = float(options_.norm_eps) * float(4 * c * c);
  const float eps2 = eps * eps;
  for (int j = 0; j < out.rows; ++j) {
    const int yp = j * s + s / 2 + pad;
    const float* top = box_.data() + std::size_t(yp - c) * row;
    const float* bottom = box_.data() + std::size_t(yp) * row;
    for (int i = 0; i < out.cols; ++i) {
      const int xp = i * s + s / 2 + pad;
      float* d = out.data.data() + (std::size_t(j) * std::size_t(out.cols) + std::size_t(i)) * D;
      const float* cells[4] = {top + (xp - c) * B, top + xp * B, bottom + (xp - c) * B,
                               bottom + xp * B};
      float n2 = 0.0F;
      for (int q = 0; q < 4; ++q)
        for (int k = 0; k < B; ++k) {
          const float v = cells[q][k];
          d[q * B + k] = v;
          n2 += v * v;
        }
      const float inv = 1.0F / std::sqrt(n2 + eps2);
      for (int k = 0; k < D; ++k) d[k] *= inv;
    }
  }
}

}  // namespace omni
