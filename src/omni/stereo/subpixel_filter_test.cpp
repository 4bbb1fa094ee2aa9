#include "omni/stereo/subpixel_filter.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>

#include "omni/core/error.hpp"

namespace omni {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

// A slanted plane's disparities, with Gaussian noise of sigma px.
cv::Mat noisy_plane(int w, int h, double sigma, std::uint64_t seed) {
  cv::Mat d(h, w, CV_32FC1), noise(h, w, CV_32FC1);
  cv::RNG rng(seed);
  rng.fill(noise, cv::RNG::NORMAL, 0.0, sigma);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) d.at<float>(y, x) = 12.0f + 0.3f * x / 10 + 0.45f * y / 10;
  return d + noise;
}

cv::Mat filtered(const cv::Mat& in, const SubpixelFilterOptions& o, int blocks = 1) {
  cv::Mat out(in.size(), CV_32FC1);
  SubpixelFilterScratch scratch;
  for (int b = 0; b < blocks; ++b)
    smooth_subpixel_rows(in, out, in.rows * b / blocks, in.rows * (b + 1) / blocks, o, scratch);
  return out;
}

// Mean and standard deviation of (a - truth) over the interior (2 px from the borders).
std::pair<double, double> error_stats(const cv::Mat& a, const cv::Mat& truth) {
  cv::Scalar mean, sd;
  const cv::Rect inner(2, 2, a.cols - 4, a.rows - 4);
  cv::meanStdDev(cv::Mat(a - truth)(inner), mean, sd);
  return {mean[0], sd[0]};
}

TEST(SubpixelFilter, ReducesNoiseOnASlantedPlaneWithoutABias) {
  const cv::Mat truth = noisy_plane(96, 64, 0.0, 1);
  const cv::Mat noisy = noisy_plane(96, 64, 0.15, 1);
  const auto [mean_in, sd_in] = error_stats(noisy, truth);
  for (const int radius : {1, 2}) {
    const auto [mean, sd] = error_stats(filtered(noisy, {radius, 1.0}), truth);
    // White noise: the mean of 9 / 25 samples has 1/3 / 1/5 of the spread.
    EXPECT_LT(sd, sd_in / (radius == 1 ? 2.7 : 4.0)) << "radius " << radius;
    EXPECT_NEAR(mean, mean_in, 0.005) << "radius " << radius;
  }
}

TEST(SubpixelFilter, KeepsDepthEdgesAndBorders) {
  // Two fronto-parallel surfaces, 3 px apart, meeting at x = 20: no pixel moves at all.
  cv::Mat d(30, 40, CV_32FC1, cv::Scalar(10.25f));
  d.colRange(20, 40).setTo(13.25f);
  const cv::Mat out = filtered(d, {2, 1.0});
  EXPECT_EQ(cv::norm(out, d, cv::NORM_INF), 0.0);
}

TEST(SubpixelFilter, InvalidStaysInvalidAndIsNeverAveraged) {
  cv::Mat d = noisy_plane(40, 30, 0.1, 3);
  cv::Mat truth_valid(d.size(), CV_8UC1, cv::Scalar(1));
  cv::RNG rng(5);
  for (int i = 0; i < 300; ++i) {
    const int x = rng.uniform(0, d.cols), y = rng.uniform(0, d.rows);
    d.at<float>(y, x) = kInf;
    truth_valid.at<std::uint8_t>(y, x) = 0;
  }
  const cv::Mat out = filtered(d, {2, 1.0});
  for (int y = 0; y < d.rows; ++y)
    for (int x = 0; x < d.cols; ++x) {
      const float v = out.at<float>(y, x);
      if (truth_valid.at<std::uint8_t>(y, x)) {
        ASSERT_TRUE(std::isfinite(v)) << x << ", " << y;
        ASSERT_NEAR(v, d.at<float>(y, x), 1.0) << x << ", " << y;
      } else {
        ASSERT_EQ(v, kInf) << x << ", " << y;
      }
    }
}

TEST(SubpixelFilter, SameResultInAnyRowBlocksAndOffCopies) {
  const cv::Mat d = noisy_plane(64, 48, 0.2, 7);
  const cv::Mat one = filtered(d, {2, 1.0}, 1);
  EXPECT_EQ(cv::norm(one, filtered(d, {2, 1.0}, 5), cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(d, filtered(d, {0, 1.0}, 3), cv::NORM_INF), 0.0);
}

// The SSE and AVX2 passes give the bits of the plain definition: per row, the neighbours within the
// tolerance of the row's own pixel (sum, count, dx = -R .. R); per output pixel, the rows whose
// pixel is within the tolerance of the centre (dy = -R .. R), the mean of their sums.
cv::Mat reference(const cv::Mat& in, int r, float tol) {
  cv::Mat sum(in.size(), CV_32FC1, 0.0f), count(in.size(), CV_32FC1, 0.0f), out(in.size(), CV_32FC1);
  for (int y = 0; y < in.rows; ++y)
    for (int x = 0; x < in.cols; ++x)
      for (int dx = -r; dx <= r; ++dx)
        if (x + dx >= 0 && x + dx < in.cols &&
            std::abs(in.at<float>(y, x + dx) - in.at<float>(y, x)) <= tol) {
          sum.at<float>(y, x) += in.at<float>(y, x + dx);
          count.at<float>(y, x) += 1.0f;
        }
  for (int y = 0; y < in.rows; ++y)
    for (int x = 0; x < in.cols; ++x) {
      float s = 0.0f, n = 0.0f;
      for (int dy = -r; dy <= r; ++dy)
        if (y + dy >= 0 && y + dy < in.rows &&
            std::abs(in.at<float>(y + dy, x) - in.at<float>(y, x)) <= tol) {
          s += sum.at<float>(y + dy, x);
          n += count.at<float>(y + dy, x);
        }
      out.at<float>(y, x) = n > 0.0f ? s / n : in.at<float>(y, x);
    }
  return out;
}

TEST(SubpixelFilter, SimdGivesTheBitsOfThePlainDefinition) {
  cv::Mat d = noisy_plane(67, 41, 0.6, 3);  // an odd width: SSE and scalar columns
  for (int y = 0; y < d.rows; y += 3)
    for (int x = (y * 7) % 5; x < d.cols; x += 5) d.at<float>(y, x) = kInf;
  d.colRange(30, 40) += 3.0;  // depth edges
  for (const bool avx2 : {true, false}) {
    subpixel_detail::set_use_avx2(avx2);
    for (const int r : {1, 2}) {
      const cv::Mat a = filtered(d, {r, 1.0}, 2), b = reference(d, r, 1.0f);
      EXPECT_EQ(0, std::memcmp(a.data, b.data, a.total() * a.elemSize()))
          << "radius " << r << (avx2 ? ", AVX2 where present" : ", SSE");
    }
  }
  subpixel_detail::set_use_avx2(true);
}

TEST(SubpixelFilter, BadOptionsAreRejected) {
  EXPECT_THROW((SubpixelFilterOptions{3, 1.0}.check()), Error);
  EXPECT_THROW((SubpixelFilterOptions{2, 0.0}.check()), Error);
  EXPECT_NO_THROW((SubpixelFilterOptions{2, 0.5}.check()));
}

}  // namespace
}  // namespace omni
