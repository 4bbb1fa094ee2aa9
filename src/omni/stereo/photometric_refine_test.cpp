#include "omni/stereo/photometric_refine.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

#include "omni/core/error.hpp"

namespace omni {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

// A smooth random texture (a sum of sines below 0.3 cycles/px), so that sub-pixel shifts are
// exact: the left image is t(x, y), the right one t(x + d(y), y) plus a grey-level offset, so the
// left pixel x matches the right pixel x - d(y).
struct Pair {
  cv::Mat left, right, truth;
};
Pair shifted_pair(int w, int h, double d0, double d_per_row, double offset) {
  cv::RNG rng(3);
  struct Wave {
    double fx, fy, phase, amp;
  };
  std::vector<Wave> waves;
  for (int i = 0; i < 24; ++i)
    waves.push_back({rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3), rng.uniform(0.0, 6.283),
                     rng.uniform(3.0, 9.0)});
  const auto texture = [&](double x, double y) {
    double v = 120;
    for (const Wave& wv : waves) v += wv.amp * std::sin(6.283 * (wv.fx * x + wv.fy * y) + wv.phase);
    return v;
  };
  Pair p{cv::Mat(h, w, CV_8UC1), cv::Mat(h, w, CV_8UC1), cv::Mat(h, w, CV_32FC1)};
  for (int y = 0; y < h; ++y) {
    const double d = d0 + d_per_row * y;
    for (int x = 0; x < w; ++x) {
      p.left.at<std::uint8_t>(y, x) = cv::saturate_cast<std::uint8_t>(texture(x, y));
      p.right.at<std::uint8_t>(y, x) = cv::saturate_cast<std::uint8_t>(texture(x + d, y) + offset);
      p.truth.at<float>(y, x) = float(d);
    }
  }
  return p;
}

void refine(const Pair& p, cv::Mat& disparity, const PhotometricRefineOptions& o, int blocks) {
  PhotometricRefiner r;
  r.begin(p.left, p.right, disparity, o);
  const int h = disparity.rows;
  for (int b = 0; b < blocks; ++b) r.terms(h * b / blocks, h * (b + 1) / blocks);
  for (int b = 0; b < blocks; ++b) r.apply(h * b / blocks, h * (b + 1) / blocks);
}

// Median |d - truth| over the interior, away from the borders and the unmatched left columns.
double median_abs_error(const cv::Mat& d, const cv::Mat& truth) {
  std::vector<float> e;
  for (int y = 8; y < d.rows - 8; ++y)
    for (int x = 24; x < d.cols - 8; ++x) e.push_back(std::abs(d.at<float>(y, x) - truth.at<float>(y, x)));
  std::nth_element(e.begin(), e.begin() + e.size() / 2, e.end());
  return e[e.size() / 2];
}

PhotometricRefineOptions on() {
  PhotometricRefineOptions o;
  o.window_px = 13;
  return o;
}

TEST(PhotometricRefine, RemovesASubpixelBiasAndNoiseOnASlantedPlane) {
  // The floor in a tilted channel: disparity changes from row to row, fractions of every value;
  // a grey-level offset of 6 between the cameras.
  const Pair p = shifted_pair(160, 120, 10.1, 0.03, 6.0);
  cv::Mat noise(p.truth.size(), CV_32FC1), d;
  cv::RNG(9).fill(noise, cv::RNG::NORMAL, 0.0, 0.1);
  d = p.truth + noise + 0.2;  // the matcher's: locked 0.2 px off, 0.1 px noise
  const double before = median_abs_error(d, p.truth);
  refine(p, d, on(), 2);
  const double after = median_abs_error(d, p.truth);
  std::printf("median |error| %.3f px -> %.3f px\n", before, after);
  // Measured 0.199 -> 0.070 px: one Gauss-Newton step (what the front end runs) takes out two
  // thirds of a 0.2 px offset on this texture; a wrong sign or scale would leave >= 0.2 px.
  EXPECT_GT(before, 0.19);
  EXPECT_LT(after, 0.09);
}

TEST(PhotometricRefine, LeavesInvalidAndUntexturedPixelsAlone) {
  Pair p = shifted_pair(96, 64, 8.4, 0.0, 0.0);
  cv::Mat d = p.truth + 0.2;
  d.at<float>(30, 40) = kInf;
  p.left.colRange(60, 96).setTo(100);  // no texture: nothing to fit
  p.right.colRange(40, 96).setTo(100);
  const cv::Mat before = d.clone();
  refine(p, d, on(), 1);
  EXPECT_EQ(d.at<float>(30, 40), kInf);
  EXPECT_EQ(cv::norm(d.colRange(75, 96), before.colRange(75, 96), cv::NORM_INF), 0.0);
  EXPECT_LT(std::abs(d.at<float>(20, 30) - p.truth.at<float>(20, 30)), 0.05);
}

TEST(PhotometricRefine, RowBlocksChangeOnlyTheRoundingAndBadOptionsAreRejected) {
  const Pair p = shifted_pair(96, 64, 9.7, 0.02, 3.0);
  cv::Mat a = p.truth - 0.15, b = a.clone();
  refine(p, a, on(), 1);
  refine(p, b, on(), 3);
  EXPECT_LT(cv::norm(a, b, cv::NORM_INF), 1e-4);
  PhotometricRefineOptions bad;
  bad.window_px = 4;
  EXPECT_THROW(bad.check(), Error);
  bad.window_px = 0;
  EXPECT_NO_THROW(bad.check());
  bad.max_step_px = 0;
  EXPECT_THROW(bad.check(), Error);
}

// The SSE terms kernel gives its scalar reference's bits, on disparities with every fraction,
// invalid pixels and positions beyond both borders.
TEST(PhotometricRefine, SseTermsAgreeWithTheScalarReference) {
  const Pair p = shifted_pair(203, 8, 7.3, 0.5, 4.0);
  cv::Mat d(p.truth.size(), CV_32FC1);
  cv::RNG(4).fill(d, cv::RNG::UNIFORM, 0.0, 40.0);
  for (int x = 0; x < d.cols; x += 7) d.at<float>(3, x) = kInf;
  std::vector<float> scratch(3 * 203), pl(4 * 203), pr(4 * 203);
  std::vector<float> ta(4 * 203), tb(4 * 203), wa(203), wb(203);
  for (int y = 0; y < d.rows; ++y) {
    photometric_detail::pack_row(p.left, y, scratch.data(), pl.data());
    photometric_detail::pack_row(p.right, y, scratch.data(), pr.data());
    photometric_detail::terms_row(pl.data(), pr.data(), d.ptr<float>(y), 203, ta.data(), wa.data());
    photometric_detail::terms_row_scalar(pl.data(), pr.data(), d.ptr<float>(y), 203, tb.data(),
                                         wb.data());
    EXPECT_EQ(0, std::memcmp(ta.data(), tb.data(), ta.size() * sizeof(float))) << "row " << y;
    EXPECT_EQ(0, std::memcmp(wa.data(), wb.data(), wa.size() * sizeof(float))) << "row " << y;
  }
}

}  // namespace
}  // namespace omni
