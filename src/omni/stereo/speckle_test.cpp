#include "omni/stereo/speckle.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "omni/core/testing.hpp"
#include "omni/stereo/sgm.hpp"

namespace omni {
namespace {

// Piecewise smooth random disparities (1/16 px) with invalid holes: many small and large blobs.
cv::Mat random_disparity(int w, int h, int seed) {
  cv::Mat noise(h / 4 + 1, w / 4 + 1, CV_32FC1), big;
  cv::RNG rng{std::uint64_t(seed)};
  rng.fill(noise, cv::RNG::UNIFORM, 0.0, 40.0);
  cv::resize(noise, big, cv::Size(w, h), 0, 0, cv::INTER_NEAREST);
  cv::Mat d(h, w, CV_16SC1);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const double v = big.at<float>(y, x) * 16 + rng.uniform(-20, 21);
      d.at<std::int16_t>(y, x) = rng.uniform(0, 10) == 0 ? std::int16_t(-16) : std::int16_t(v);
    }
  return d;
}

void expect_same_as_opencv(const cv::Mat& d, int max_size, int max_diff) {
  cv::Mat expected = d.clone();
  cv::filterSpeckles(expected, -16, max_size, max_diff);
  ASSERT_GT(cv::countNonZero(expected != d), 0) << "some speckles to remove";
  for (int strips : {1, 2, 3, 7}) {
    cv::Mat got = d.clone();
    SpeckleFilter f;
    f.begin(got, -16, max_size, max_diff, strips);
    for (int s = f.strips() - 1; s >= 0; --s) f.run_strip(s);
    f.merge();
    EXPECT_EQ(cv::countNonZero(got != expected), 0) << "strips " << strips;
  }
  cv::Mat got = d.clone();
  filter_speckles(got, -16, max_size, max_diff);
  EXPECT_EQ(cv::countNonZero(got != expected), 0);
}

TEST(Speckle, SameAsOpenCvOnRandomBlobs) {
  for (int seed = 1; seed <= 4; ++seed) {
    const cv::Mat d = random_disparity(157 + 40 * seed, 95 + 23 * seed, seed);
    expect_same_as_opencv(d, 100, 32);
    expect_same_as_opencv(d, 20, 16);
    expect_same_as_opencv(d, 400, 48);
  }
}

TEST(Speckle, SameAsOpenCvOnSgmDisparities) {
  const cv::Mat left = cv::imread(testing::data_file("middlebury/cones/im2.png"), cv::IMREAD_GRAYSCALE);
  const cv::Mat right = cv::imread(testing::data_file("middlebury/cones/im6.png"), cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(left.empty() || right.empty());
  SgmOptions o;
  o.max_disparity = 64;
  o.speckle_window = 0;
  o.median = 0;
  SgmMatcher sgm(o);
  cv::Mat disp;
  sgm.compute(left, right, disp);
  cv::Mat d16(disp.size(), CV_16SC1);
  for (int y = 0; y < disp.rows; ++y)
    for (int x = 0; x < disp.cols; ++x) {
      const float v = disp.at<float>(y, x);
      d16.at<std::int16_t>(y, x) = std::isfinite(v) ? std::int16_t(v * 16 + 0.5f) : -16;
    }
  expect_same_as_opencv(d16, 100, 32);
  expect_same_as_opencv(d16, 300, 16);
}

}  // namespace
}  // namespace omni
