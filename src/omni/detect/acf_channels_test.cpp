#include "omni/detect/acf_channels.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <opencv2/imgproc.hpp>
#include <random>

#include "omni/core/error.hpp"
#include "omni/core/thread_pool.hpp"
#include "omni/detect/window_features.hpp"

namespace omni {
namespace {

// A plain, slow reference of the channels as acf_channels.hpp defines them: double precision,
// explicit loops, reflect borders written out, atan2 for the orientation.
std::vector<double> tri(int r) {
  std::vector<double> k(2 * r + 1);
  for (int i = -r; i <= r; ++i) k[i + r] = double(r + 1 - std::abs(i)) / double((r + 1) * (r + 1));
  return k;
}
int reflect(int i, int n) {  // OpenCV's BORDER_REFLECT: fedcba|abcdef|fedcba
  while (i < 0 || i >= n) i = i < 0 ? -i - 1 : 2 * n - i - 1;
  return i;
}
using Img = std::vector<double>;
Img filter(const Img& in, int w, int h, int r) {
  if (r == 0) return in;
  const auto k = tri(r);
  Img tmp(in.size()), out(in.size());
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      double s = 0;
      for (int i = -r; i <= r; ++i) s += k[i + r] * in[y * w + reflect(x + i, w)];
      tmp[y * w + x] = s;
    }
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      double s = 0;
      for (int i = -r; i <= r; ++i) s += k[i + r] * tmp[reflect(y + i, h) * w + x];
      out[y * w + x] = s;
    }
  return out;
}

std::vector<double> reference_channels(const cv::Mat& gray, const AcfOptions& o) {
  const int w = gray.cols, h = gray.rows, s = o.shrink, rows = h / s, cols = w / s;
  Img I(std::size_t(w) * h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) I[y * w + x] = gray.at<std::uint8_t>(y, x) / 255.0;
  I = filter(I, w, h, o.smooth_radius);
  const auto at = [&](int x, int y) {
    return I[std::clamp(y, 0, h - 1) * w + std::clamp(x, 0, w - 1)];
  };
  Img gx(I.size()), gy(I.size()), M(I.size());
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      gx[y * w + x] = (at(x + 1, y) - at(x - 1, y)) / 2;
      gy[y * w + x] = (at(x, y + 1) - at(x, y - 1)) / 2;
      M[y * w + x] = std::hypot(gx[y * w + x], gy[y * w + x]);
    }
  if (o.norm_radius > 0) {
    const Img S = filter(M, w, h, o.norm_radius);
    for (std::size_t i = 0; i < M.size(); ++i) M[i] /= S[i] + o.norm_const;
  }
  std::vector<double> ch(std::size_t(8) * rows * cols, 0.0);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const std::size_t cell = std::size_t(y / s) * cols + x / s, plane = std::size_t(rows) * cols;
      double a = std::atan2(gy[y * w + x], gx[y * w + x]);
      if (a < 0) a += std::numbers::pi;
      if (a >= std::numbers::pi) a -= std::numbers::pi;
      const int bin = std::min(5, int(a * 6 / std::numbers::pi + 1e-9));
      ch[cell] += I[y * w + x];
      ch[plane + cell] += M[y * w + x];
      ch[(2 + bin) * plane + cell] += M[y * w + x];
    }
  for (double& v : ch) v /= s * s;
  if (o.cell_smooth_radius > 0)
    for (int c = 0; c < 8; ++c) {
      Img p(ch.begin() + c * rows * cols, ch.begin() + (c + 1) * rows * cols);
      p = filter(p, cols, rows, o.cell_smooth_radius);
      std::copy(p.begin(), p.end(), ch.begin() + c * rows * cols);
    }
  return ch;
}

cv::Mat noise_image(int w, int h, std::uint32_t seed) {
  std::mt19937 rng(seed);
  cv::Mat img(h, w, CV_8U);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) img.at<std::uint8_t>(y, x) = std::uint8_t(rng() % 256);
  // Some structure on top of the noise: blobs and bars at all orientations.
  cv::GaussianBlur(img, img, {0, 0}, 1.2);
  for (int i = 0; i < 12; ++i)
    cv::line(img, {int(rng() % w), int(rng() % h)}, {int(rng() % w), int(rng() % h)},
             cv::Scalar(double(rng() % 256)), 3);
  return img;
}

// Every channel agrees within float tolerance, except where a gradient lies on one of the two
// exact bin boundaries, 0 / pi (bins 0 and 5) and pi / 2 (bins 2 and 3): a gx or gy exactly 0 in
// float can be a tiny non-zero in double, which moves that pixel's magnitude to the neighbouring
// bin. So bins 0 + 5 and 2 + 3 are compared as sums, and each alone only counted (at most
// max_tie_cells of the cells; none when the smoothing is off and the arithmetic exact).
void expect_matches_reference(const cv::Mat& gray, const AcfOptions& o, ThreadPool* pool,
                              double max_tie_cells = 0) {
  AcfChannels ch;
  AcfChannelComputer(o).compute(gray, ch, pool);
  const auto ref = reference_channels(gray, o);
  ASSERT_EQ(ch.data.size(), ref.size());
  const std::size_t plane = ch.plane();
  const auto close = [](double a, double b) { return std::abs(a - b) <= 1e-4 * (1 + std::abs(b)); };
  std::size_t bad = 0, ties = 0;
  for (std::size_t i = 0; i < plane; ++i) {
    const auto got = [&](int c) { return double(ch.data[c * plane + i]); };
    const auto want = [&](int c) { return ref[c * plane + i]; };
    for (int c : {0, 1, 3, 6})
      if (!close(got(c), want(c)) && bad++ < 5)
        ADD_FAILURE() << "channel " << c << " cell " << i << ": " << got(c) << " vs " << want(c);
    for (auto [c, d] : {std::pair{2, 7}, std::pair{4, 5}}) {
      if (!close(got(c) + got(d), want(c) + want(d)) && bad++ < 5)
        ADD_FAILURE() << "channels " << c << "+" << d << " cell " << i;
      ties += !close(got(c), want(c));
    }
    double sum = 0;
    for (int b = 0; b < 6; ++b) sum += got(2 + b);
    if (!close(sum, got(1)) && bad++ < 5) ADD_FAILURE() << "bins do not sum to the magnitude " << i;
  }
  EXPECT_EQ(bad, 0u);
  EXPECT_LE(double(ties), max_tie_cells * double(plane)) << ties << " cells";
}

TEST(AcfChannels, MatchesPlainReferenceShrink4) {
  ThreadPool pool(2);
  expect_matches_reference(noise_image(96, 64, 1), AcfOptions{}, &pool, 0.5);
  expect_matches_reference(noise_image(128, 128, 2), AcfOptions{}, nullptr, 0.5);
}

TEST(AcfChannels, MatchesPlainReferenceOtherOptions) {
  AcfOptions o;
  o.smooth_radius = 0;
  o.norm_radius = 0;
  o.cell_smooth_radius = 0;
  expect_matches_reference(noise_image(64, 48, 3), o, nullptr);
  o.shrink = 3;  // the scalar path
  o.smooth_radius = 2;
  o.norm_radius = 3;
  o.cell_smooth_radius = 1;
  expect_matches_reference(noise_image(63, 45, 4), o, nullptr, 0.5);
}

TEST(AcfChannels, SizesAndLayout) {
  const cv::Mat img = noise_image(512, 512, 5);
  AcfChannels ch;
  AcfChannelComputer().compute(img, ch);
  EXPECT_EQ(ch.rows, 128);
  EXPECT_EQ(ch.cols, 128);
  EXPECT_EQ(ch.data.size(), 128u * 128 * 8);
  EXPECT_EQ(acf_channel_kinds().size(), 8u);
  EXPECT_EQ(acf_image_size(1.0), 512);
  EXPECT_EQ(acf_image_size(1.25), 640);
  EXPECT_EQ(acf_image_size(0.7), 360);
  EXPECT_THROW(acf_image_size(0.0), Error);
  EXPECT_THROW(AcfChannelComputer().compute(cv::Mat(30, 32, CV_8U, cv::Scalar(0)), ch), Error);
  EXPECT_THROW(AcfChannelComputer().compute(cv::Mat(32, 32, CV_32F, cv::Scalar(0)), ch), Error);
}

TEST(AcfChannels, ConstantImageHasNoGradient) {
  const cv::Mat img(64, 64, CV_8U, cv::Scalar(200));
  AcfChannels ch;
  AcfChannelComputer().compute(img, ch);
  for (int c = 0; c < 8; ++c)
    for (int r = 0; r < ch.rows; ++r)
      for (int k = 0; k < ch.cols; ++k) {
        if (c == 0) {
          EXPECT_NEAR(ch.at(c, r, k), 200.0 / 255, 1e-5);
        } else {
          EXPECT_EQ(ch.at(c, r, k), 0.0f) << c;
        }
      }
}

// An edge whose intensity changes along direction a (image axes) lights the orientation bin of
// a mod pi, and only that bin, along the edge.
int dominant_bin_of_edge(double angle_deg) {
  const int n = 128;
  cv::Mat img(n, n, CV_8U);
  const double a = angle_deg * std::numbers::pi / 180;
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      const double d = (x - n / 2.0) * std::cos(a) + (y - n / 2.0) * std::sin(a);
      img.at<std::uint8_t>(y, x) = std::uint8_t(std::lround(125 + 95 * std::tanh(d / 1.5)));
    }
  AcfChannels ch;
  AcfChannelComputer().compute(img, ch);
  std::array<double, 6> total{};
  for (int b = 0; b < 6; ++b)
    for (std::size_t i = 0; i < ch.plane(); ++i) total[b] += ch.channel(2 + b)[i];
  const int best = int(std::max_element(total.begin(), total.end()) - total.begin());
  double rest = 0, all = 0;
  for (int b = 0; b < 6; ++b) (b == best ? all : rest) += total[b];
  EXPECT_GT(all, 4 * rest) << angle_deg;
  return best;
}

TEST(AcfChannels, EdgesLightTheirOrientation) {
  // A vertical edge (dark left, bright right): gradient along +x, orientation 0.
  EXPECT_EQ(dominant_bin_of_edge(0), 0);
  EXPECT_EQ(dominant_bin_of_edge(180), 0);  // bright left: same orientation mod pi
  // A horizontal edge: gradient along y, orientation 90 degrees: bin 3 ([90, 120)).
  EXPECT_EQ(dominant_bin_of_edge(91), 3);
  EXPECT_EQ(dominant_bin_of_edge(45), 1);
  EXPECT_EQ(dominant_bin_of_edge(75), 2);
  EXPECT_EQ(dominant_bin_of_edge(135), 4);
  EXPECT_EQ(dominant_bin_of_edge(165), 5);
  EXPECT_EQ(dominant_bin_of_edge(-15), 5);
}

TEST(AcfChannels, VerticalEdgeLightsBinZeroAtTheEdgeCells) {
  cv::Mat img(64, 64, CV_8U, cv::Scalar(30));
  img(cv::Rect(32, 0, 32, 64)).setTo(220);
  AcfOptions o;
  o.cell_smooth_radius = 0;
  AcfChannels ch;
  AcfChannelComputer(o).compute(img, ch);
  for (int r = 0; r < ch.rows; ++r) {
    EXPECT_GT(ch.at(2, r, 7) + ch.at(2, r, 8), 0.1) << r;  // cells at x = 28..35
    EXPECT_EQ(ch.at(2, r, 2), 0.0f);                       // far from the edge
    for (int b = 1; b < 6; ++b) EXPECT_EQ(ch.at(2 + b, r, 8), 0.0f);
    EXPECT_NEAR(ch.at(1, r, 8), ch.at(2, r, 8), 1e-6);  // the magnitude is all in bin 0
  }
}

TEST(AcfChannels, NormalisationMakesEdgesNearlyContrastInvariant) {
  // Steps of 40 and 220 grey levels: raw magnitudes 0.18 : 1, normalised nearly equal (the
  // norm_const keeps it from being exact, and keeps flat noise from being amplified).
  cv::Mat lo(64, 64, CV_8U, cv::Scalar(100)), hi(64, 64, CV_8U, cv::Scalar(20));
  lo(cv::Rect(32, 0, 32, 64)).setTo(140);
  hi(cv::Rect(32, 0, 32, 64)).setTo(240);
  AcfChannels a, b;
  AcfChannelComputer().compute(lo, a);
  AcfChannelComputer().compute(hi, b);
  const double ratio = a.at(1, 8, 8) / b.at(1, 8, 8);
  EXPECT_GT(ratio, 0.8);
  EXPECT_LT(ratio, 1.0);
  AcfOptions raw;
  raw.norm_radius = 0;
  AcfChannelComputer(raw).compute(lo, a);
  AcfChannelComputer(raw).compute(hi, b);
  EXPECT_NEAR(a.at(1, 8, 8) / b.at(1, 8, 8), 40.0 / 220.0, 1e-3);
}

TEST(AcfChannels, InputImageAnySizeGrayOrColour) {
  cv::Mat bgr(300, 420, CV_8UC3, cv::Scalar(10, 20, 30)), out;
  acf_input_image(bgr, 512, out);
  EXPECT_EQ(out.type(), CV_8UC1);
  EXPECT_EQ(out.cols, 512);
  EXPECT_EQ(out.rows, 512);
  acf_input_image(cv::Mat(1024, 1024, CV_8U, cv::Scalar(7)), 512, out);
  EXPECT_EQ(out.at<std::uint8_t>(100, 100), 7);
  EXPECT_THROW(acf_input_image(cv::Mat(), 512, out), Error);
  EXPECT_THROW(acf_input_image(cv::Mat(8, 8, CV_16U), 512, out), Error);
  const AcfChannels ch = compute_acf_channels(bgr, 0.5);
  EXPECT_EQ(ch.rows, 64);
}

TEST(AcfWindowFeatures, OffsetsAndCopiesAgree) {
  const cv::Mat img = noise_image(160, 128, 6);
  AcfChannels ch;
  AcfChannelComputer().compute(img, ch);
  AcfWindowLayout layout;
  ASSERT_EQ(layout.num_features(), 3200);
  ASSERT_EQ(layout.window_px(), 80);
  const auto off = acf_window_offsets(layout, ch.rows, ch.cols);
  std::vector<float> f(3200);
  acf_window_features(ch, layout, 7, 11, f.data());
  const float* base = ch.channel(0) + 7 * ch.cols + 11;
  for (int i = 0; i < 3200; ++i) ASSERT_EQ(base[off[i]], f[i]) << i;
  // Feature (c, row, col) order.
  EXPECT_EQ(f[(3 * 20 + 4) * 20 + 5], ch.at(3, 7 + 4, 11 + 5));
  EXPECT_THROW(acf_window_features(ch, layout, 13, 0, f.data()), Error);  // 13 + 20 > 32
  acf_window_features_at(ch, layout, 80, 64, f.data());  // centred at cell (16, 20)
  EXPECT_EQ(f[0], ch.at(0, 16 - 10, 20 - 10));
  const auto j = layout.to_json();
  EXPECT_EQ(j["kind"], "acf");
  EXPECT_EQ(j["window_cells"][0], 20);
  EXPECT_EQ(j["channel_kinds"].size(), 8u);
}

}  // namespace
}  // namespace omni
