#include "omni/detect/window_detector.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgproc.hpp>
#include <random>

#include "omni/boost/train.hpp"
#include "omni/core/error.hpp"
#include "omni/core/thread_pool.hpp"

namespace omni {
namespace {

// A tiny synthetic task the detector machinery can learn in a few trees: a bright disc (a
// "person" seen from above) on textured noise, against the noise alone.
void noise(cv::Mat& img, std::mt19937& rng) {
  cv::Mat n(img.size(), CV_8U);
  cv::randu(n, 60, 120);
  cv::GaussianBlur(n, n, {0, 0}, 1.0);
  n.copyTo(img);
  (void)rng;
}

void disc(cv::Mat& img, cv::Point c, int r) {
  cv::circle(img, c, r, cv::Scalar(235), -1, cv::LINE_AA);
}

struct Trained {
  BoostModel model;
  WindowDetectorOptions options;
};

const Trained& trained() {
  static const Trained t = [] {
    Trained out;
    const AcfWindowLayout layout = out.options.layout();
    const int n = layout.num_features(), px = layout.window_px();
    std::mt19937 rng(7);
    cv::theRNG().state = 7;
    std::vector<float> pos, neg;
    AcfChannelComputer computer;
    AcfChannels ch;
    cv::Mat patch(px, px, CV_8U);
    std::vector<float> f(static_cast<std::size_t>(n));
    for (int i = 0; i < 480; ++i) {
      const bool positive = i % 2 == 0;
      noise(patch, rng);
      const auto jitter = [&](int r) { return int(rng() % (2 * r + 1)) - r; };
      if (positive) {
        disc(patch, {px / 2 + jitter(2), px / 2 + jitter(2)}, 14 + int(rng() % 6));
      } else if (i % 4 == 1) {
        // Hard negatives: a disc well off the centre.
        const double a = double(rng() % 628) / 100, d = 14 + double(rng() % 17);
        disc(patch, {px / 2 + int(d * std::cos(a)), px / 2 + int(d * std::sin(a))}, 16);
      }
      computer.compute(patch, ch);
      acf_window_features(ch, layout, 0, 0, f.data());
      (positive ? pos : neg).insert((positive ? pos : neg).end(), f.begin(), f.end());
    }
    BoostTrainOptions bo;
    bo.num_trees = 32;
    bo.feature_fraction = 0.05;  // different trees, not one perfect split repeated
    ThreadPool pool(2);
    out.model =
        train_boost({pos.data(), pos.size() / n, std::size_t(n)},
                    {neg.data(), neg.size() / n, std::size_t(n)}, n, layout.to_json(), bo, pool);
    return out;
  }();
  return t;
}

// A 512 x 512 scene with discs at the given centres.
cv::Mat scene(const std::vector<cv::Point>& centres, int size = 512) {
  std::mt19937 rng(11);
  cv::theRNG().state = 11;
  cv::Mat img(size, size, CV_8U);
  noise(img, rng);
  for (const cv::Point& c : centres) disc(img, c, 16 * size / 512);
  return img;
}

const std::vector<cv::Point> kPeople = {{100, 120}, {300, 260}, {420, 90}};

int near_count(const std::vector<ScoredBox>& boxes, cv::Point2d c, double tol) {
  int k = 0;
  for (const ScoredBox& b : boxes) k += std::hypot(b.cx() - c.x, b.cy() - c.y) <= tol;
  return k;
}

TEST(WindowDetector, FindsEachDiscOnceAfterNms) {
  const Trained& t = trained();
  WindowDetector det(t.model, t.options);
  ThreadPool pool(2);
  std::vector<ScoredBox> out;
  det.detect(scene(kPeople), out, &pool);
  EXPECT_EQ(det.timing().windows_scanned, 109 * 109);
  EXPECT_GT(det.candidates().size(), out.size());  // neighbouring windows fire too
  ASSERT_EQ(out.size(), kPeople.size());
  for (const cv::Point& p : kPeople) EXPECT_EQ(near_count(out, p, 8.0), 1) << p;
  for (const ScoredBox& b : out) {
    EXPECT_NEAR(b.x1 - b.x0, 80.0, 1e-9);
    EXPECT_GE(b.score, t.options.threshold);
  }
  for (std::size_t i = 1; i < out.size(); ++i) EXPECT_GE(out[i - 1].score, out[i].score);
  // Noise alone: nothing.
  det.detect(scene({}), out, &pool);
  EXPECT_TRUE(out.empty());
}

TEST(WindowDetector, SameResultOnOneThreadAndAnyImageSize) {
  const Trained& t = trained();
  WindowDetector det(t.model, t.options);
  ThreadPool pool(2);
  std::vector<ScoredBox> a, b, big;
  det.detect(scene(kPeople), a, &pool);
  det.detect(scene(kPeople), b, nullptr);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) EXPECT_EQ(a[i].score, b[i].score);
  // The same scene at 1024 x 1024 in colour: resized to 512 first, boxes in the input's pixels.
  cv::Mat large, colour;
  cv::resize(scene(kPeople), large, {1024, 1024}, 0, 0, cv::INTER_LINEAR);
  cv::cvtColor(large, colour, cv::COLOR_GRAY2BGR);
  det.detect(colour, big, &pool);
  ASSERT_EQ(big.size(), kPeople.size());
  for (const cv::Point& p : kPeople) EXPECT_EQ(near_count(big, p * 2, 16.0), 1) << p;
  for (const ScoredBox& bx : big) EXPECT_NEAR(bx.x1 - bx.x0, 160.0, 1e-9);
}

TEST(WindowDetector, MaskedWindowsAreNotScanned) {
  const Trained& t = trained();
  // Valid: a disc of radius 230 around the centre minus a "body" box around (300, 260).
  cv::Mat mask(512, 512, CV_8U, cv::Scalar(0));
  cv::circle(mask, {256, 256}, 230, cv::Scalar(255), -1);
  mask(cv::Rect(240, 200, 120, 120)).setTo(0);
  WindowDetector det(t.model, t.options, mask);
  std::vector<ScoredBox> out;
  det.detect(scene(kPeople), out);
  EXPECT_LT(det.timing().windows_scanned, 109 * 109 * 4 / 5);
  EXPECT_EQ(near_count(out, kPeople[0], 8.0), 1);
  EXPECT_EQ(near_count(out, kPeople[1], 40.0), 0);  // on the body
  for (const ScoredBox& b : out) EXPECT_GT(mask.at<std::uint8_t>(int(b.cy()), int(b.cx())), 0);
}

TEST(WindowDetector, CascadeKeepsWhatTheFullSumKeeps) {
  const Trained& t = trained();
  ASSERT_TRUE(t.model.has_cascade());
  WindowDetectorOptions full = t.options;
  full.cascade = false;
  WindowDetector with(t.model, t.options), without(t.model, full);
  std::vector<ScoredBox> a, b;
  with.detect(scene(kPeople), a);
  without.detect(scene(kPeople), b);
  // Every window the cascade keeps has its full score; the people are found by both.
  for (const ScoredBox& x : with.candidates()) {
    bool found = false;
    for (const ScoredBox& y : without.candidates())
      found |= x.x0 == y.x0 && x.y0 == y.y0 && x.score == y.score;
    EXPECT_TRUE(found);
  }
  EXPECT_LE(with.candidates().size(), without.candidates().size());
  EXPECT_EQ(a.size(), b.size());
}

TEST(WindowDetector, ExtraScalesFindLargerDiscs) {
  const Trained& t = trained();
  // Discs twice the trained size: the 0.5 scale sees them at the trained size.
  cv::Mat img = scene({});
  disc(img, {150, 150}, 34);
  disc(img, {360, 330}, 34);
  WindowDetectorOptions two = t.options;
  two.scales = {1.0, 0.5};
  WindowDetector det(t.model, two);
  std::vector<ScoredBox> out;
  det.detect(img, out);
  int at_half = 0;
  for (const ScoredBox& b : out) at_half += b.scale_index == 1;
  EXPECT_GE(at_half, 2);
  EXPECT_EQ(near_count(out, {150, 150}, 20.0), 1);
  EXPECT_EQ(near_count(out, {360, 330}, 20.0), 1);
  for (const ScoredBox& b : out)
    if (b.scale_index == 1) {
      EXPECT_NEAR(b.x1 - b.x0, 160.0, 1e-9);
    }
}

TEST(WindowDetector, ModelForAnotherLayoutIsAnError) {
  const Trained& t = trained();
  WindowDetectorOptions other = t.options;
  other.acf.norm_radius = 3;
  try {
    WindowDetector det(t.model, other);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("norm_radius"), std::string::npos) << e.what();
  }
  WindowDetectorOptions bad = t.options;
  bad.scales = {};
  EXPECT_THROW(check_options(bad), Error);
}

}  // namespace
}  // namespace omni
