#include "omni/classify/dense_descriptor.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include <opencv2/imgproc.hpp>

#include "omni/classify/image_buffer.hpp"
#include "omni/core/random.hpp"

namespace omni {
namespace {

// The definition in dense_descriptor.hpp, literally: clamped reads, atan2, direct cell sums.
DescriptorGrid reference(const cv::Mat& img, const DescriptorOptions& o) {
  constexpr int B = DescriptorOptions::kOrientations, D = DescriptorOptions::kDims;
  const int w = img.cols, h = img.rows, c = o.cell_px, s = o.stride_px;
  const auto at = [&](int x, int y) {
    return double(img.at<std::uint8_t>(std::clamp(y, 0, h - 1), std::clamp(x, 0, w - 1)));
  };
  const auto bins_at = [&](int x, int y, double* bins) {
    const double gx = at(x + 1, y) - at(x - 1, y), gy = at(x, y + 1) - at(x, y - 1);
    const double m = std::sqrt(gx * gx + gy * gy);
    double a = std::atan2(gy, gx);
    if (a < 0) a += std::numbers::pi;
    if (a >= std::numbers::pi) a -= std::numbers::pi;
    const double t = a / (std::numbers::pi / B) - 0.5;
    const double fl = std::floor(t);
    const int b0 = (int(fl) + B) % B, b1 = (b0 + 1) % B;
    bins[b0] += m * (1 - (t - fl));
    bins[b1] += m * (t - fl);
  };
  DescriptorGrid g;
  g.cols = descriptor_grid_count(w, s);
  g.rows = descriptor_grid_count(h, s);
  g.data.assign(g.size() * D, 0.0F);
  for (int j = 0; j < g.rows; ++j)
    for (int i = 0; i < g.cols; ++i) {
      const int x = i * s + s / 2, y = j * s + s / 2;
      double v[D] = {};
      const int x0[4] = {x - c, x, x - c, x}, y0[4] = {y - c, y - c, y, y};
      for (int q = 0; q < 4; ++q)
        for (int yy = y0[q]; yy < y0[q] + c; ++yy)
          for (int xx = x0[q]; xx < x0[q] + c; ++xx) bins_at(xx, yy, v + q * B);
      double n2 = 0;
      for (double e : v) n2 += e * e;
      const double eps = o.norm_eps * 4 * c * c;
      for (int k = 0; k < D; ++k)
        g.data[(std::size_t(j) * g.cols + i) * D + k] = float(v[k] / std::sqrt(n2 + eps * eps));
    }
  return g;
}

cv::Mat noise(int w, int h, std::uint64_t seed) {
  cv::Mat img(h, w, CV_8UC1);
  SplitMix64 rng{seed};
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) img.at<std::uint8_t>(y, x) = std::uint8_t(rng.below(256));
  cv::GaussianBlur(img, img, cv::Size(3, 3), 0.8);  // gradients at every orientation
  return img;
}

TEST(DenseDescriptor, MatchesThePlainReference) {
  for (const auto& [cell, stride, w, h] : std::vector<std::array<int, 4>>{
           {8, 1, 23, 17}, {8, 2, 37, 29}, {4, 3, 30, 41}, {8, 2, 5, 3}}) {
    DescriptorOptions o;
    o.cell_px = cell;
    o.stride_px = stride;
    const cv::Mat img = noise(w, h, std::uint64_t(w * 100 + h));
    DescriptorGrid fast;
    DenseDescriptor(o).compute(img, fast);
    const DescriptorGrid ref = reference(img, o);
    ASSERT_EQ(fast.cols, ref.cols);
    ASSERT_EQ(fast.rows, ref.rows);
    ASSERT_EQ(fast.data.size(), ref.data.size());
    double worst = 0;
    for (std::size_t k = 0; k < ref.data.size(); ++k)
      worst = std::max(worst, double(std::abs(fast.data[k] - ref.data[k])));
    // cv::cartToPolar's angles are within about 0.3 degrees of atan2's: 1 % of a 30-degree bin.
    EXPECT_LT(worst, 4e-3) << cell << " " << stride << " " << w << "x" << h;
  }
}

TEST(DenseDescriptor, FlatImageHasZeroDescriptors) {
  DescriptorGrid g;
  DescriptorOptions o;
  o.stride_px = 2;
  DenseDescriptor(o).compute(cv::Mat(20, 30, CV_8UC1, cv::Scalar(90)), g);
  EXPECT_EQ(g.cols, 15);
  EXPECT_EQ(g.rows, 10);
  for (float v : g.data) EXPECT_EQ(v, 0.0F);
}

TEST(DenseDescriptor, EdgeOrientationsLightTheirBins) {
  // A step edge across the image at angle a (its gradient at a + 90 degrees) puts the
  // descriptor's weight into the bins around the gradient's orientation.
  DescriptorOptions o;
  o.stride_px = 1;
  for (int deg : {10, 40, 75, 100, 130, 170}) {            // gradients in bins 3, 4, 5, 0, 1, 2
    const double g = (deg + 90) * std::numbers::pi / 180;  // gradient direction
    cv::Mat img(33, 33, CV_8UC1);
    for (int y = 0; y < 33; ++y)
      for (int x = 0; x < 33; ++x)
        img.at<std::uint8_t>(y, x) =
            ((x - 16) * std::cos(g) + (y - 16) * std::sin(g)) > 0 ? 200 : 40;
    cv::GaussianBlur(img, img, cv::Size(0, 0), 1.5);  // no staircase: one orientation
    DescriptorGrid grid;
    DenseDescriptor(o).compute(img, grid);
    const float* d = grid.at(16, 16);
    double per_bin[6] = {};
    for (int q = 0; q < 4; ++q)
      for (int k = 0; k < 6; ++k) per_bin[k] += d[q * 6 + k];
    double ga = std::fmod(deg + 90.0, 180.0);  // gradient orientation in [0, 180)
    const int nearest = int(std::floor(ga / 30.0)) % 6;
    const int strongest = int(std::max_element(per_bin, per_bin + 6) - per_bin);
    EXPECT_EQ(strongest, nearest) << deg << ": " << per_bin[0] << " " << per_bin[1] << " "
                                  << per_bin[2] << " " << per_bin[3] << " " << per_bin[4] << " "
                                  << per_bin[5];
  }
}

}  // namespace
}  // namespace omni

namespace omni {
namespace {

TEST(DenseDescriptor, ReusedBuffersGiveTheSameDescriptors) {
  // A computer that has seen a larger image computes a smaller one exactly as a fresh one does
  // (its buffers are views of the larger ones).
  DenseDescriptor used{DescriptorOptions{}};
  DescriptorGrid g;
  used.compute(noise(100, 90, 1), g);
  const cv::Mat small = noise(41, 57, 2);
  DescriptorGrid a, b;
  used.compute(small, a);
  DenseDescriptor(DescriptorOptions{}).compute(small, b);
  EXPECT_EQ(a.cols, b.cols);
  EXPECT_EQ(a.data, b.data);
}

TEST(ImageView, GrowsOnlyWhenTooSmall) {
  cv::Mat buf;
  cv::Mat v = image_view(buf, cv::Size(30, 20), CV_32F);
  EXPECT_EQ(v.size(), cv::Size(30, 20));
  const uchar* data = buf.data;
  v = image_view(buf, cv::Size(10, 15), CV_32F);
  EXPECT_EQ(buf.data, data);
  EXPECT_EQ(v.size(), cv::Size(10, 15));
  v = image_view(buf, cv::Size(40, 10), CV_32F);
  EXPECT_EQ(buf.cols, 40);
  EXPECT_EQ(buf.rows, 20);
}

}  // namespace
}  // namespace omni
