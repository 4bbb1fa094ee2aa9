#include "omni/stereo/median.hpp"

#include <gtest/gtest.h>

#include <cstring>
#include <opencv2/imgproc.hpp>

namespace omni {
namespace {

// Floats with many ties (a few grey levels) and the SGM finishing's +-1e6 invalid markers.
cv::Mat random_image(int w, int h, int seed) {
  cv::Mat im(h, w, CV_32FC1);
  cv::RNG rng{std::uint64_t(seed)};
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const int kind = rng.uniform(0, 10);
      im.at<float>(y, x) = kind == 0   ? -1e6f
                           : kind == 1 ? 1e6f
                           : kind < 5  ? float(rng.uniform(0, 4))
                                       : rng.uniform(0.0f, 64.0f);
    }
  return im;
}

bool same_bits(const cv::Mat& a, const cv::Mat& b) {
  if (a.size() != b.size() || a.type() != b.type()) return false;
  for (int y = 0; y < a.rows; ++y)
    if (std::memcmp(a.ptr(y), b.ptr(y), a.cols * a.elemSize()) != 0) return false;
  return true;
}

TEST(Median, SameAsOpenCvOnWholeImages) {
  // Widths below, at and above the 8-lane blocks, and heights below the window.
  const int sizes[][2] = {{1, 1}, {2, 7}, {7, 3}, {8, 8}, {9, 2}, {23, 17}, {64, 40}, {515, 37}};
  int seed = 1;
  for (const auto& s : sizes)
    for (const int k : {3, 5}) {
      const cv::Mat in = random_image(s[0], s[1], seed++);
      cv::Mat ours, theirs;
      median_blur_rows(in, ours, k, 0, in.rows);
      cv::medianBlur(in, theirs, k);
      EXPECT_TRUE(same_bits(ours, theirs)) << s[0] << "x" << s[1] << ", " << k << "x" << k;
    }
}

// Row blocks read their neighbours' rows: any split of the rows gives the whole image's result.
TEST(Median, SameAsOpenCvInRowBlocks) {
  const cv::Mat in = random_image(100, 31, 42);
  for (const int k : {3, 5}) {
    cv::Mat ours, theirs;
    cv::medianBlur(in, theirs, k);
    for (const int y : {0, 1, 2, 5, 17, 29, 30, 31}) {
      median_blur_rows(in, ours, k, y, in.rows);
      median_blur_rows(in, ours, k, 0, y);
      EXPECT_TRUE(same_bits(ours, theirs)) << "split at " << y << ", " << k << "x" << k;
    }
  }
}

}  // namespace
}  // namespace omni
