#include "omni/stereo/sgm.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "omni/core/error.hpp"
#include "omni/core/testing.hpp"
#include "omni/stereo/disparity_eval.hpp"
#include "omni/stereo/disparity_io.hpp"
#include "omni/stereo/frontend.hpp"
#include "omni/stereo/opencv_sgbm.hpp"

namespace omni {
namespace {

// A Middlebury image of data/ (data/README.md); a missing file fails the test, naming it.
cv::Mat middlebury(const std::string& relative, int flags = cv::IMREAD_GRAYSCALE) {
  const std::string path = testing::data_file("middlebury/" + relative);
  cv::Mat m = cv::imread(path, flags);
  if (m.empty()) throw std::runtime_error("cannot decode test data " + path);
  return m;
}

// A random texture and its copy shifted by a constant disparity (bilinear, sub-pixel).
void shifted_pair(int w, int h, double disparity, cv::Mat& left, cv::Mat& right) {
  cv::Mat tex(h, w + 64, CV_8UC1);
  cv::RNG rng(3);
  rng.fill(tex, cv::RNG::UNIFORM, 0, 256);
  cv::GaussianBlur(tex, tex, cv::Size(3, 3), 0.8);
  left = tex(cv::Rect(32, 0, w, h)).clone();
  cv::Mat mx(h, w, CV_32FC1), my(h, w, CV_32FC1);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      // right(x) = left(x + d)
      mx.at<float>(y, x) = float(x + 32 + disparity);
      my.at<float>(y, x) = float(y);
    }
  cv::remap(tex, right, mx, my, cv::INTER_LINEAR, cv::BORDER_REFLECT);
}

double median_error(const cv::Mat& disp, double truth, int min_x, double* valid = nullptr) {
  std::vector<double> e;
  std::size_t n = 0;
  for (int y = 8; y < disp.rows - 8; ++y)
    for (int x = min_x; x < disp.cols - 8; ++x) {
      ++n;
      if (std::isfinite(disp.at<float>(y, x))) e.push_back(std::abs(disp.at<float>(y, x) - truth));
    }
  if (valid) *valid = double(e.size()) / double(n);
  if (e.empty()) return 1e9;
  std::nth_element(e.begin(), e.begin() + e.size() / 2, e.end());
  return e[e.size() / 2];
}

TEST(Sgm, ConstantDisparityWithSubpixelAccuracy) {
  // The matcher's own sub-pixel accuracy (9x7 census, P1 5, no prefilter, 3x3 median), and the
  // front end's settings, which trade a little pixel locking on this clean, noise-free texture
  // (measured 0.150 px at the quarter-pixel shifts, 0.125 with the plain settings) for a lower depth error on the
  // noisy simulator floor (docs/stereo.md): bound 0.16 px for those.
  SgmOptions plain;
  plain.census = "cs9x7";
  plain.p1 = 5;
  for (const bool frontend : {false, true})
    for (const double d : {7.0, 10.25, 20.5, 33.75}) {
      cv::Mat l, r, disp;
      shifted_pair(320, 120, d, l, r);
      SgmMatcher sgm(frontend ? frontend_matcher_defaults().sgm : plain);
      sgm.compute(l, r, disp);
      double valid = 0;
      const double err = median_error(disp, d, 64, &valid);
      std::printf("%s settings, d = %.2f: median error %.3f px\n",
                  frontend ? "front-end" : "plain", d, err);
      EXPECT_LT(err, frontend ? 0.16 : 0.15) << "d = " << d;
      EXPECT_GT(valid, 0.97) << "d = " << d;
    }
}

// A plane whose disparity grows by 0.06 px a row (the floor in a tilted channel): the top-down
// paths lag behind the change and skew the aggregated cost curve; the sub-pixel fit on the row
// paths alone is not skewed.
TEST(Sgm, SubpixelOnRowPathsIsUnbiasedOnASlantedPlane) {
  const int w = 320, h = 160;
  cv::Mat tex(h, w + 64, CV_8UC1);
  cv::RNG rng(5);
  rng.fill(tex, cv::RNG::UNIFORM, 0, 256);
  cv::GaussianBlur(tex, tex, cv::Size(3, 3), 0.8);
  const cv::Mat left = tex(cv::Rect(32, 0, w, h)).clone();
  cv::Mat mx(h, w, CV_32FC1), my(h, w, CV_32FC1);
  const auto truth = [](int y) { return 6.0 + 0.06 * y; };
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      mx.at<float>(y, x) = float(x + 32 + truth(y));
      my.at<float>(y, x) = float(y);
    }
  cv::Mat right;
  cv::remap(tex, right, mx, my, cv::INTER_LINEAR, cv::BORDER_REFLECT);
  double bias[2];
  for (int i = 0; i < 2; ++i) {
    SgmOptions o = frontend_matcher_defaults().sgm;
    o.subpixel_costs = i == 0 ? "all" : "rows";
    SgmMatcher sgm(o);
    cv::Mat disp;
    sgm.compute(left, right, disp);
    std::vector<double> e;
    for (int y = 16; y < h - 16; ++y)
      for (int x = 40; x < w - 8; ++x)
        if (std::isfinite(disp.at<float>(y, x))) e.push_back(disp.at<float>(y, x) - truth(y));
    ASSERT_GT(e.size(), 20000u);
    std::nth_element(e.begin(), e.begin() + e.size() / 2, e.end());
    bias[i] = e[e.size() / 2];
  }
  std::printf("signed median error on a slanted plane: all paths %.3f px, row paths %.3f px\n",
              bias[0], bias[1]);
  EXPECT_LT(std::abs(bias[1]), std::abs(bias[0]));
  EXPECT_LT(std::abs(bias[1]), 0.05);
}

TEST(Sgm, AllPathCountsAndCensusWindowsWork) {
  cv::Mat l, r;
  shifted_pair(256, 96, 12.5, l, r);
  for (const int paths : {3, 4, 5, 8})
    for (const std::string census : {"cs9x7", "5x5"}) {
      SgmOptions o;
      o.paths = paths;
      o.census = census;
      SgmMatcher sgm(o);
      cv::Mat disp;
      sgm.compute(l, r, disp);
      EXPECT_LT(median_error(disp, 12.5, 64), 0.2) << paths << " paths, " << census;
    }
}

TEST(Sgm, OcclusionsAreInvalidNotGuessed) {
  // A textured square at disparity 24 in front of a background at disparity 8: the background
  // strip just left of the square is visible in the left image only.
  cv::Mat bl, br, fl, fr;
  shifted_pair(320, 160, 8, bl, br);
  shifted_pair(320, 160, 24, fl, fr);
  cv::Mat l = bl.clone(), r = br.clone();
  const cv::Rect sq(140, 40, 80, 80);
  fl(sq).copyTo(l(sq));
  fr(sq - cv::Point(16, 0)).copyTo(r(sq - cv::Point(16, 0)));
  // The right image sees the square 24 px left of where the left does; fr was built with shift 24
  // relative to fl, so take the right square from fr at the same texture position.
  cv::Mat r2 = br.clone();
  fl(sq).copyTo(r2(sq - cv::Point(24, 0)));
  SgmMatcher sgm;
  cv::Mat disp;
  sgm.compute(l, r2, disp);
  // Inside the square: 24; on the background far from it: 8.
  EXPECT_NEAR(disp.at<float>(80, 180), 24.0, 0.5);
  EXPECT_NEAR(disp.at<float>(80, 290), 8.0, 0.5);
  // The occluded strip [140 - 16, 140): mostly invalid, and whatever is valid is not the
  // foreground's disparity smeared into it.
  int invalid = 0, total = 0;
  for (int y = 50; y < 110; ++y)
    for (int x = 128; x < 138; ++x) {
      ++total;
      if (!std::isfinite(disp.at<float>(y, x))) ++invalid;
    }
  EXPECT_GT(invalid, total * 6 / 10);
}

TEST(Sgm, DeterministicAcrossCalls) {
  cv::Mat l, r, d1, d2;
  shifted_pair(200, 80, 9.5, l, r);
  SgmMatcher a, b;
  b.set_strips(1);
  a.compute(l, r, d1);
  a.compute(l, r, d2);
  EXPECT_EQ(cv::norm(d1 != d2, cv::NORM_L1), 0.0);
}

// The finishing steps (speckle filter, median, confidence) over any number of row blocks give
// what one block gives (the speckle filter itself is compared with cv::filterSpeckles in
// speckle_test.cpp).
TEST(Sgm, FinishingDoesNotDependOnItsRowBlocks) {
  const cv::Mat left = middlebury("cones/im2.png");
  const cv::Mat right = middlebury("cones/im6.png");
  for (int median : {0, 3, 5}) {
    SgmOptions o;
    o.max_disparity = 64;
    o.median = median;
    SgmMatcher sgm(o);
    cv::Mat d[2], c[2];
    const int blocks[2] = {1, 7};
    for (int i = 0; i < 2; ++i) {
      sgm.begin(left, right, true);
      for (int s = 0; s < sgm.strips(); ++s) sgm.match_strip(s);
      sgm.finish_begin(d[i], &c[i], blocks[i]);
      for (int t = blocks[i] - 1; t >= 0; --t) sgm.finish_speckle(t);
      sgm.finish_merge();
      for (int t = 0; t < blocks[i]; ++t) sgm.finish_rows(t);
      for (int t = 0; t < blocks[i]; ++t) sgm.finish_median(t);
      sgm.finish_end();
    }
    EXPECT_EQ(std::memcmp(d[0].data, d[1].data, d[0].total() * sizeof(float)), 0) << median;
    EXPECT_EQ(std::memcmp(c[0].data, c[1].data, c[0].total() * sizeof(float)), 0) << median;
  }
}

// The AVX2 kernels (runtime dispatch) and the SSE4.1 ones give the same disparities and
// confidences bit for bit: same lanes per disparity class, same tie-breaking.
TEST(Sgm, Avx2AndSseKernelsAgree) {
  if (!SgmMatcher::avx2_available()) GTEST_SKIP() << "no AVX2 on this CPU";
  const cv::Mat l = middlebury("cones/im2.png");
  const cv::Mat r = middlebury("cones/im6.png");
  ASSERT_FALSE(l.empty());
  for (const int paths : {4, 8, 0})
    for (const std::string census : {"5x5", "cs9x7"}) {
      SgmOptions o;
      o.paths = paths;
      o.census = census;
      if (paths == 0) o = frontend_matcher_defaults().sgm;  // prefilter, row-path sub-pixel
      SgmMatcher a(o), b(o);
      b.set_use_avx2(false);
      cv::Mat da, db, ca, cb;
      a.compute(l, r, da, &ca);
      b.compute(l, r, db, &cb);
      ASSERT_EQ(da.size(), db.size());
      EXPECT_EQ(0, std::memcmp(da.data, db.data, da.total() * da.elemSize()))
          << paths << " paths, " << census;
      EXPECT_EQ(0, std::memcmp(ca.data, cb.data, ca.total() * ca.elemSize()))
          << paths << " paths, " << census;
      EXPECT_EQ(a.stats().lr_consistent, b.stats().lr_consistent);
      EXPECT_GT(a.stats().lr_consistent, l.total() / 2);
    }
}

// 32 disparities a row with AVX2 run their own kernel (sgm_kernel_d32.inl): the same output as
// the SSE4.1 kernels for every option it takes (the front end's, and the others), with and without
// row windows, and in several strips.
TEST(Sgm, Avx2KernelFor32DisparitiesAgreesWithSse) {
  if (!SgmMatcher::avx2_available()) GTEST_SKIP() << "no AVX2 on this CPU";
  const cv::Mat l = middlebury("cones/im2.png");
  const cv::Mat r = middlebury("cones/im6.png");
  ASSERT_FALSE(l.empty());
  std::vector<SgmOptions> variants;
  for (const int paths : {3, 4, 5}) {
    SgmOptions o = frontend_matcher_defaults().sgm;
    o.paths = paths;
    variants.push_back(o);
  }
  SgmOptions o = frontend_matcher_defaults().sgm;
  o.census = "5x5";
  o.subpixel_costs = "all";
  o.subpixel_fit = "parabola";
  o.p2 = 120;  // path costs beyond 128: no 8-bit pair sums
  variants.push_back(o);
  o = dense_matcher_options().sgm;  // no uniqueness, L-R check or speckle filter
  o.subpixel = false;
  variants.push_back(o);
  std::vector<int> first(std::size_t(l.rows));
  constexpr int kSteps[6] = {0, 1, 2, 3, 2, 1};  // 8, 12, 16, 20, 16, 12, 8, ...
  for (int y = 0; y < l.rows; ++y) first[std::size_t(y)] = 8 + 4 * kSteps[(y / 6) % 6];
  for (std::size_t v = 0; v < variants.size(); ++v)
    for (const bool windows : {false, true})
      for (const bool confidence : {true, false}) {
        SgmOptions opt = variants[v];
        opt.max_disparity = windows ? 64 : 32;
        SgmMatcher a(opt), b(opt);
        b.set_use_avx2(false);
        a.set_strips(3);
        b.set_strips(3);
        if (windows) {
          a.set_row_windows(first, 32);
          b.set_row_windows(first, 32);
        }
        cv::Mat da, db, ca, cb;
        a.compute(l, r, da, confidence ? &ca : nullptr);
        b.compute(l, r, db, confidence ? &cb : nullptr);
        EXPECT_EQ(0, std::memcmp(da.data, db.data, da.total() * da.elemSize()))
            << "variant " << v << ", windows " << windows << ", confidence " << confidence;
        if (confidence) {
          EXPECT_EQ(0, std::memcmp(ca.data, cb.data, ca.total() * ca.elemSize())) << v;
        }
        EXPECT_EQ(a.stats().lr_consistent, b.stats().lr_consistent) << v;
        EXPECT_EQ(a.stats().candidates, b.stats().candidates) << v;
      }
}

// Per-row disparity windows (the front end's floor bound): where the truth lies inside every
// row's window, the windowed search finds what the whole range finds; AVX2 and SSE agree on it.
TEST(Sgm, RowWindowsFindTheDisparitiesInsideThem) {
  cv::Mat l, r;
  shifted_pair(320, 120, 20.5, l, r);
  std::vector<int> first(120);
  for (int y = 0; y < 120; ++y) first[std::size_t(y)] = 12 + (y / 10) % 3 * 2;  // 12, 14, 16
  const SgmOptions o = frontend_matcher_defaults().sgm;
  SgmMatcher whole(o), windowed(o), sse(o);
  windowed.set_row_windows(first, 32);
  sse.set_row_windows(first, 32);
  sse.set_use_avx2(false);
  cv::Mat dw, dn, ds, cn, cs;
  whole.compute(l, r, dw);
  windowed.compute(l, r, dn, &cn);
  sse.compute(l, r, ds, &cs);
  double valid = 0;
  EXPECT_LT(median_error(dn, 20.5, 64, &valid), 0.16);
  EXPECT_GT(valid, 0.97);
  std::size_t both = 0, near = 0;
  for (int y = 8; y < 112; ++y)
    for (int x = 64; x < 312; ++x) {
      const float a = dw.at<float>(y, x), b = dn.at<float>(y, x);
      if (!std::isfinite(a) || !std::isfinite(b)) continue;
      ++both;
      near += std::abs(a - b) < 0.05f ? 1 : 0;
    }
  EXPECT_GT(double(near), 0.99 * double(both));
  EXPECT_EQ(0, std::memcmp(dn.data, ds.data, dn.total() * dn.elemSize()));
  EXPECT_EQ(0, std::memcmp(cn.data, cs.data, cn.total() * cn.elemSize()));
  // A window that leaves the range, or steps too far from row to row, is a programming error.
  SgmMatcher bad(o);
  EXPECT_ANY_THROW(bad.set_row_windows(std::vector<int>(120, 40), 32));
  std::vector<int> jump(120, 0);
  jump[60] = SgmMatcher::kMaxWindowStep + 1;
  EXPECT_ANY_THROW(bad.set_row_windows(jump, 32));
}

struct MiddleburyCase {
  std::string left, right, gt;
  double gt_scale;
  int max_disp;
};

// Middlebury scores count invalid pixels as bad, so every matcher scores best with its
// invalidation filters off: both are compared with the best settings found for them (a grid over
// penalties, block size / census, uniqueness, speckle filter, pre-filter cap; docs/stereo.md).
// OpenCV's MODE_SGBM_3WAY gives identical output with disp12MaxDiff 1 and -1 here, so neither
// side runs a left-right check in this comparison. The default (left-right checked) profile's
// numbers are printed for the record.
MatcherOptions dense_profile(int max_disp) {
  MatcherOptions o = dense_matcher_options();
  o.set_max_disparity(max_disp);
  return o;
}

void compare_with_opencv(const MiddleburyCase& c) {
  const cv::Mat l = middlebury(c.left);
  const cv::Mat r = middlebury(c.right);
  const cv::Mat gt = middlebury(c.gt, cv::IMREAD_UNCHANGED);
  MatcherOptions o = dense_profile(c.max_disp);
  cv::Mat ds, dc, dd;
  o.backend = "sgm";
  make_matcher(o)->compute(l, r, ds);
  o.backend = "opencv";
  make_matcher(o)->compute(l, r, dc);
  MatcherOptions def;
  def.set_max_disparity(c.max_disp);
  make_matcher(def)->compute(l, r, dd);
  const DisparityScore s = score_disparity(ds, gt, c.gt_scale, c.max_disp, 2.0);
  const DisparityScore v = score_disparity(dc, gt, c.gt_scale, c.max_disp, 2.0);
  const DisparityScore sd = score_disparity(dd, gt, c.gt_scale, c.max_disp, 2.0);
  std::printf(
      "%s: bad-2 sgm %.2f %% (density %.1f %%), opencv 3way %.2f %% (density %.1f %%); "
      "sgm default profile with L-R check %.2f %% (density %.1f %%)\n",
      c.left.c_str(), 100 * s.bad_rate, 100 * s.density, 100 * v.bad_rate, 100 * v.density,
      100 * sd.bad_rate, 100 * sd.density);
  EXPECT_LT(s.bad_rate, v.bad_rate);
  EXPECT_GT(s.density, 0.99);
  // The left-right checked default keeps most pixels and is more accurate where it answers.
  EXPECT_GT(sd.density, 0.8);
  EXPECT_LT(sd.mean_abs_error, v.mean_abs_error);
}

TEST(Sgm, BeatsOpenCvOnCones) {
  compare_with_opencv({"cones/im2.png", "cones/im6.png", "cones/disp2.png", 4.0, 64});
}
TEST(Sgm, BeatsOpenCvOnAloe) {
  compare_with_opencv({"aloe/aloeL.jpg", "aloe/aloeR.jpg", "aloe/aloeGT.png", 1.0, 256});
}

TEST(Sgm, BadInputIsAnError) {
  SgmMatcher sgm;
  cv::Mat d;
  const cv::Mat a(100, 200, CV_8UC1, cv::Scalar(0));
  EXPECT_THROW(sgm.compute(a, cv::Mat(100, 201, CV_8UC1), d), Error);  // different sizes
  EXPECT_THROW(sgm.compute(cv::Mat(), a, d), Error);                   // empty
  EXPECT_THROW(sgm.compute(a, cv::Mat(100, 200, CV_8UC3), d), Error);  // colour
  EXPECT_THROW(sgm.compute(a(cv::Rect(0, 0, 60, 100)), a(cv::Rect(0, 0, 60, 100)), d), Error);
  SgmOptions o;
  o.max_disparity = 60;  // not a multiple of 16
  EXPECT_THROW(SgmMatcher{o}, Error);
  o = {};
  o.p2 = 250;  // would overflow 8-bit path costs
  EXPECT_THROW(SgmMatcher{o}, Error);
  o = {};
  o.paths = 6;
  EXPECT_THROW(SgmMatcher{o}, Error);
  try {
    sgm.compute(a, cv::Mat(100, 201, CV_8UC1), d);
  } catch (const Error& e) {
    EXPECT_EQ(e.field(), "right_image");
  }
  OpenCvSgbmOptions c;
  c.max_disparity = 50;
  EXPECT_THROW(OpenCvSgbmMatcher{c}, Error);
  MatcherOptions m;
  m.backend = "cuda";
  EXPECT_THROW(make_matcher(m), Error);
}

TEST(DisparityIo, PfmRoundTripKeepsInfinity) {
  cv::Mat d(7, 5, CV_32FC1);
  for (int y = 0; y < 7; ++y)
    for (int x = 0; x < 5; ++x) d.at<float>(y, x) = float(y * 10 + x) + 0.25f;
  d.at<float>(3, 2) = std::numeric_limits<float>::infinity();
  const std::string dir = std::getenv("OMNI_TEST_TMP") ? std::getenv("OMNI_TEST_TMP") : "/tmp";
  std::filesystem::create_directories(dir);
  const std::string path = dir + "/roundtrip.pfm";
  write_pfm(path, d);
  cv::Mat back = read_pfm(path);
  ASSERT_EQ(back.size(), d.size());
  EXPECT_TRUE(std::isinf(back.at<float>(3, 2)));
  back.at<float>(3, 2) = d.at<float>(3, 2) = 0;
  EXPECT_EQ(cv::norm(back, d, cv::NORM_INF), 0.0);
  EXPECT_THROW(read_pfm(dir + "/missing.pfm"), Error);
  EXPECT_NEAR(valid_fraction(d), 1.0, 1e-12);
}

TEST(DisparityEval, CountsInvalidAsBadAndChecksSizes) {
  cv::Mat pred(4, 8, CV_32FC1, cv::Scalar(5.0f));
  cv::Mat gt(4, 8, CV_8UC1, cv::Scalar(20));  // 20 / 4 = 5 px
  pred.at<float>(0, 6) = std::numeric_limits<float>::infinity();
  pred.at<float>(1, 6) = 8.0f;
  gt.at<std::uint8_t>(2, 6) = 0;  // unknown
  const DisparityScore s = score_disparity(pred, gt, 4.0, 4, 2.0);
  EXPECT_EQ(s.counted, 15u);  // columns 4..7, minus one unknown
  EXPECT_NEAR(s.bad_rate, 2.0 / 15, 1e-12);
  EXPECT_NEAR(s.density, 14.0 / 15, 1e-12);
  EXPECT_THROW(score_disparity(pred, cv::Mat(5, 8, CV_8UC1), 4.0, 4, 2.0), Error);
}

}  // namespace
}  // namespace omni
