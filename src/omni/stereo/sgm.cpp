#include "omni/stereo/sgm.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <limits>
#include <opencv2/imgproc.hpp>

#include "omni/core/error.hpp"
#include "omni/core/thread_pool.hpp"
#include "omni/stereo/median.hpp"
#include "omni/stereo/speckle.hpp"

#if defined(__SSE4_1__) && !defined(OMNI_SGM_FORCE_SCALAR)
#include <immintrin.h>
#define OMNI_SGM_SSE 1
#else
#define OMNI_SGM_SSE 0
#endif
// AVX2 kernels beside the SSE4.1 ones, picked at run time (GCC/clang target pragma, x86 only).
#if OMNI_SGM_SSE && (defined(__GNUC__) || defined(__clang__)) && !defined(OMNI_SGM_NO_AVX2)
#define OMNI_SGM_AVX2 1
#else
#define OMNI_SGM_AVX2 0
#endif

namespace omni {

namespace {

// Path costs are exact in 8 bits: after subtracting the previous pixel's minimum, a path cost is
// at most max census cost + P2 <= 31 + 220 < 256 (checked in SgmOptions::check). 8-bit path costs
// give 16 SIMD lanes; the sums over paths, which need more range, are 16-bit.
using PathCost = std::uint8_t;
constexpr PathCost kInf = 0xFF;  // pad value around each pixel's disparity vector
constexpr int kPad = 16;         // pad entries before and after each disparity vector
constexpr int kCensusPadX = 4, kCensusPadY = 3;

// One aggregation path's input at one pixel.
struct PathIn {
  const PathCost* prev;    // L of the previous pixel along the path, d = 0 (pads around it)
  std::uint16_t prev_min;  // min over d of prev
  std::uint16_t p2;        // the (adapted) P2 for this step
  PathCost* out;           // L of this pixel
};

// a / b rounded to nearest, b > 0.
inline int div_round(int a, int b) { return a >= 0 ? (a + b / 2) / b : -((-a + b / 2) / b); }

#if OMNI_SGM_SSE
inline __m128i loadu(const void* p) { return _mm_loadu_si128(static_cast<const __m128i*>(p)); }
inline void storeu(void* p, __m128i v) { _mm_storeu_si128(static_cast<__m128i*>(p), v); }
inline std::uint16_t hmin_u16(__m128i v) {
  return std::uint16_t(_mm_cvtsi128_si32(_mm_minpos_epu16(v)) & 0xFFFF);
}
#endif

}  // namespace

// Per-strip buffers, allocated once per image size.
struct SgmMatcher::Workspace {
  int W = 0, D = 0, Dp = 0;
  // Vertical/diagonal paths: [path][row parity] rows of (W + 2) pixels of Dp entries; pixel x is
  // at index x + 1 so x = -1 and x = W are path starts (zeros).
  std::vector<PathCost> vert[3][2];
  std::vector<std::uint8_t> vert_min[3][2];
  std::vector<PathCost> horiz[2];                  // R-L path costs, ping-pong by x parity
  std::vector<PathCost> zeros;                     // a row path's start: zeros, kInf pads
  std::vector<PathCost> lr;                        // W x Dp: L-R path costs of the row
  std::vector<std::uint8_t> cost;                  // W x D
  std::vector<std::uint16_t> pixel_sum;            // D: one pixel's sum over all paths
  std::vector<std::int16_t> right_min, right_arg;  // reversed right-disparity tracking, W + D + 8
  // The D = 32 kernel (sgm_kernel_d32.inl): R-L path costs of the row (W x Dp), a row's P2 per
  // path (the vertical ones, then L-R; the last: scratch), W + 1, and the right image's minima
  // as keys, W + D + 8.
  std::vector<PathCost> rl;
  std::vector<std::uint8_t> p2[5];
  std::vector<std::uint16_t> right_key;
  std::vector<std::int32_t> winners;  // 6 x W: each pixel's winner (sgm_kernel_d32.inl)
  std::size_t candidates = 0, lr_consistent = 0;   // MatchStats of this strip

  void allocate(int width, int d) {
    W = width;
    D = d;
    Dp = D + 2 * kPad;
    const std::size_t row = std::size_t(W + 2) * Dp;
    for (auto& pv : vert)
      for (auto& v : pv) v.assign(row, 0);
    for (auto& pm : vert_min)
      for (auto& v : pm) v.assign(std::size_t(W + 2), 0);
    for (auto& h : horiz) h.assign(std::size_t(Dp), kInf);
    zeros.assign(std::size_t(Dp), kInf);
    std::fill(zeros.begin() + kPad, zeros.begin() + kPad + D, 0);
    reset_pads();
    cost.assign(std::size_t(W) * D, 0);
    pixel_sum.assign(std::size_t(D), 0);
    right_min.assign(std::size_t(W + D + 8), 0);
    right_arg.assign(std::size_t(W + D + 8), 0);
    for (auto& p : p2) p.assign(std::size_t(W + 1), 0);
    right_key.assign(std::size_t(W + D + 8), 0);
    winners.assign(std::size_t(W) * 6, 0);
    // L-R costs of every pixel of the row (added to the sums in the R-L sweep), kInf pads.
    lr.assign(std::size_t(W) * Dp, kInf);
    rl.assign(std::size_t(W) * Dp, kInf);
  }
  // Path starts: all zeros inside, kInf pads.
  void reset_pads() {
    for (auto& pv : vert)
      for (auto& v : pv) {
        std::fill(v.begin(), v.end(), 0);
        for (int x = 0; x < W + 2; ++x) {
          PathCost* p = v.data() + std::size_t(x) * Dp;
          std::fill(p, p + kPad, kInf);
          std::fill(p + kPad + D, p + Dp, kInf);
        }
      }
    for (auto& pm : vert_min)
      for (auto& v : pm) std::fill(v.begin(), v.end(), 0);
  }
  PathCost* vert_px(int path, int parity, int x) {
    return vert[path][parity].data() + std::size_t(x + 1) * Dp + kPad;
  }
  PathCost* rl_px(int x) { return horiz[x & 1].data() + kPad; }
};

bool is_valid_disparity(float d) { return std::isfinite(d); }

void SgmOptions::check() const {
  require(max_disparity >= 16 && max_disparity <= 1024 && max_disparity % 16 == 0, "max_disparity",
          "a multiple of 16 in [16, 1024]");
  require(census == "cs9x7" || census == "5x5", "census", "cs9x7 or 5x5");
  require(paths == 3 || paths == 4 || paths == 5 || paths == 8, "paths", "3, 4, 5 or 8");
  require(p1 >= 1 && p1 <= 100, "p1", "an integer in [1, 100]");
  require(p2 > p1 && p2 <= 220, "p2", "an integer in (p1, 220]");
  require(ad_cap >= 0 && ad_cap <= 32, "ad_cap", "an integer in [0, 32]");
  require(ad_shift >= 0 && ad_shift <= 4, "ad_shift", "an integer in [0, 4]");
  require(ad_dead_zone >= 0 && ad_dead_zone <= 32, "ad_dead_zone", "grey levels in [0, 32]");
  // 8-bit path costs: a step adds at most p2 + the largest cost.
  require(p2 + ad_cap <= 220, "p2", "at most 220 - ad_cap (8-bit path costs)");
  require(p2_gamma >= 0, "p2_gamma", "a non-negative number (0 = no adaptation)");
  require(uniqueness_percent >= 0 && uniqueness_percent < 100, "uniqueness_percent",
          "a percentage in [0, 100)");
  require(lr_max_diff >= -1, "lr_max_diff", "-1 (off) or a tolerance >= 0 px");
  require(speckle_window >= 0, "speckle_window", "a non-negative pixel count");
  require(speckle_range > 0, "speckle_range", "a positive disparity step");
  require(median == 0 || median == 3 || median == 5, "median", "0, 3 or 5");
  require(prefilter == 0 || prefilter == 3, "prefilter", "0 or 3");
  require(subpixel_fit == "equiangular" || subpixel_fit == "parabola", "subpixel_fit",
          "equiangular or parabola");
  require(subpixel_costs == "all" || subpixel_costs == "rows", "subpixel_costs", "all or rows");
}

void check_stereo_pair(const cv::Mat& left, const cv::Mat& right, int max_disparity) {
  const auto check_one = [](const cv::Mat& im, const char* field) {
    if (im.empty()) throw Error("", field, "a non-empty image", "empty");
    if (im.type() != CV_8UC1)
      throw Error("", field, "an 8-bit single-channel image",
                  "OpenCV type " + std::to_string(im.type()));
  };
  check_one(left, "left_image");
  check_one(right, "right_image");
  if (left.size() != right.size())
    throw Error(
        "", "right_image",
        "the left image's size " + std::to_string(left.cols) + "x" + std::to_string(left.rows),
        std::to_string(right.cols) + "x" + std::to_string(right.rows));
  if (left.cols <= max_disparity)
    throw Error("", "max_disparity",
                "fewer disparities than image columns (" + std::to_string(left.cols) + ")",
                std::to_string(max_disparity));
}

SgmMatcher::SgmMatcher(const SgmOptions& options) : options_(options) {
  check_options(options_);
  // P2 adapted to the intensity step: strong edges (likely depth edges) allow jumps cheaply.
  p2_lut_.resize(256);
  for (int di = 0; di < 256; ++di) {
    double p2 = options_.p2;
    if (options_.p2_gamma > 0) p2 = options_.p2 / (1.0 + di / options_.p2_gamma);
    p2_lut_[std::size_t(di)] = std::uint8_t(std::max<double>(options_.p1 + 1, std::lround(p2)));
  }
}

SgmMatcher::~SgmMatcher() = default;

int SgmMatcher::search_size() const {
  return window_first_.empty() ? options_.max_disparity : window_size_;
}

void SgmMatcher::set_row_windows(std::vector<int> first, int size) {
  if (!first.empty()) {
    OMNI_CHECK(size >= 16 && size % 16 == 0 && size <= options_.max_disparity)
        << "window size " << size;
    for (std::size_t y = 0; y < first.size(); ++y) {
      OMNI_CHECK(first[y] >= 0 && first[y] + size <= options_.max_disparity)
          << "row " << y << " window [" << first[y] << ", " << first[y] + size << ")";
      OMNI_CHECK(y == 0 || std::abs(first[y] - first[y - 1]) <= kMaxWindowStep)
          << "row " << y << ": window step " << first[y] - first[y - 1];
    }
  }
  window_first_ = std::move(first);
  window_size_ = window_first_.empty() ? 0 : size;
  workspaces_.clear();  // sized by the search range
}

void SgmMatcher::prepare(int width, int height) {
  if (width == width_ && height == height_ && !workspaces_.empty()) return;
  OMNI_CHECK(window_first_.empty() || int(window_first_.size()) == height)
      << "row windows for " << window_first_.size() << " rows, image of " << height;
  width_ = width;
  height_ = height;
  const std::size_t n = std::size_t(width) * height;
  census_left_.assign(n, 0);
  plane_stride_ = std::size_t(width + options_.max_disparity + 32);
  right_planes_.assign(std::size_t(height) * 8 * plane_stride_, 0);
  if (options_.ad_cap > 0) right_grey_reversed_.assign(std::size_t(height) * plane_stride_, 0);
  if (options_.paths == 8) volume_.assign(n * std::size_t(search_size()), 0);
  workspaces_.clear();
  for (int s = 0; s < strips_; ++s) {
    workspaces_.push_back(std::make_unique<Workspace>());
    workspaces_.back()->allocate(width, search_size());
  }
}

namespace {
// fn(y0, y1) over all rows: in parallel on the shared pool, or on the calling thread.
void for_rows(int rows, bool parallel, const std::function<void(std::size_t, std::size_t)>& fn) {
  if (parallel)
    ThreadPool::shared().parallel_for(0, std::size_t(rows), fn);
  else
    fn(0, std::size_t(rows));
}
}  // namespace

namespace {

// A census comparison: bit i of a pixel's census is I(p + (ay, ax)) > I(p + (by, bx)).
struct CensusPair {
  int ay, ax, by, bx;
};
// Centre-symmetric 9x7: each pixel of the upper half window against its mirror (31 bits).
constexpr auto kCensusCs9x7 = [] {
  std::array<CensusPair, 31> p{};
  std::size_t i = 0;
  for (int dy = 0; dy <= 3; ++dy)
    for (int dx = -4; dx <= 4; ++dx)
      if (dy > 0 || dx > 0) p[i++] = {dy, dx, -dy, -dx};
  return p;
}();
// 5x5: each pixel of the window against the centre (24 bits).
constexpr auto kCensus5x5 = [] {
  std::array<CensusPair, 24> p{};
  std::size_t i = 0;
  for (int dy = -2; dy <= 2; ++dy)
    for (int dx = -2; dx <= 2; ++dx)
      if (dy != 0 || dx != 0) p[i++] = {dy, dx, 0, 0};
  return p;
}();

// The census of one row. rows[kCensusPadY + dy]: the padded row dy below it, at its first pixel;
// grey levels biased by 128. The comparisons are a compile-time list, so that the loop unrolls
// into loads at constant offsets from the row pointers. Written as 32-bit words (out, the left
// image) or as the right image's nibble planes (see cost_row; plane k at planes + k * stride,
// reversed), where either is not null.
template <const auto& kPairs>
void census_row(const std::uint8_t* const* rows, int W, std::uint32_t* out, std::uint8_t* planes,
                std::size_t stride) {
  constexpr int n = int(kPairs.size());
  constexpr int np = 2 * ((n + 7) / 8);  // nibble planes: 8 (cs9x7) or 6 (5x5)
  const auto at = [&](int dy, int dx, int x) { return rows[kCensusPadY + dy] + dx + x; };
  int x = 0;
#if OMNI_SGM_SSE
  // 16 pixels at a time: byte compares shifted into 4 bytes of (up to) 8 bits each (bit 7 - j
  // of byte g is comparison 8 g + j), then interleaved into 32-bit words.
  for (; x + 16 <= W; x += 16) {
    __m128i bytes[4] = {};
#pragma GCC unroll 32
    for (int i = 0; i < n; ++i) {
      const CensusPair& q = kPairs[std::size_t(i)];
      const __m128i gt = _mm_cmpgt_epi8(loadu(at(q.ay, q.ax, x)), loadu(at(q.by, q.bx, x)));
      __m128i& acc = bytes[i / 8];
      acc = _mm_sub_epi8(_mm_add_epi8(acc, acc), gt);  // acc * 2 + (a > b)
    }
    if (out) {
      const __m128i lo01 = _mm_unpacklo_epi8(bytes[0], bytes[1]);
      const __m128i hi01 = _mm_unpackhi_epi8(bytes[0], bytes[1]);
      const __m128i lo23 = _mm_unpacklo_epi8(bytes[2], bytes[3]);
      const __m128i hi23 = _mm_unpackhi_epi8(bytes[2], bytes[3]);
      storeu(out + x, _mm_unpacklo_epi16(lo01, lo23));
      storeu(out + x + 4, _mm_unpackhi_epi16(lo01, lo23));
      storeu(out + x + 8, _mm_unpacklo_epi16(hi01, hi23));
      storeu(out + x + 12, _mm_unpackhi_epi16(hi01, hi23));
    }
    if (planes) {
      // Nibble 2 g of a census is byte g's low half, nibble 2 g + 1 its high half.
      const __m128i low4 = _mm_set1_epi8(0x0F);
      const __m128i reverse = _mm_setr_epi8(15, 14, 13, 12, 11, 10, 9, 8, 7, 6, 5, 4, 3, 2, 1, 0);
      for (int k = 0; k < np; ++k) {
        const __m128i b = k % 2 ? _mm_srli_epi16(bytes[k / 2], 4) : bytes[k / 2];
        storeu(planes + std::size_t(k) * stride + (W - 16 - x),
               _mm_shuffle_epi8(_mm_and_si128(b, low4), reverse));
      }
    }
  }
#endif
  for (; x < W; ++x) {
    std::uint32_t c = 0;
    for (int g = 0; g < 4; ++g) {
      std::uint32_t acc = 0;
      for (int i = 8 * g; i < std::min(n, 8 * g + 8); ++i) {
        const CensusPair& q = kPairs[std::size_t(i)];
        acc = acc * 2 +
              std::uint32_t(std::int8_t(*at(q.ay, q.ax, x)) > std::int8_t(*at(q.by, q.bx, x)));
      }
      c |= (acc & 0xFF) << (8 * g);
    }
    if (out) out[x] = c;
    if (planes)
      for (int k = 0; k < np; ++k)
        planes[std::size_t(k) * stride + (W - 1 - x)] = std::uint8_t((c >> (4 * k)) & 15);
  }
}

}  // namespace

void SgmMatcher::census(const cv::Mat& image, std::uint32_t* words, std::uint8_t* planes,
                        cv::Mat& padded, bool parallel) {
  cv::copyMakeBorder(image, padded, kCensusPadY, kCensusPadY, kCensusPadX, kCensusPadX,
                     cv::BORDER_REPLICATE);
  // Grey levels biased by 128 once, so that the byte compares can be signed (SSE has no
  // unsigned byte compare): a > b  <=>  int8(a ^ 0x80) > int8(b ^ 0x80).
  cv::bitwise_xor(padded, cv::Scalar(0x80), padded);
  const int W = width_;
  const bool cs = options_.census == "cs9x7";
  for_rows(height_, parallel, [&](std::size_t b, std::size_t e) {
    for (int y = int(b); y < int(e); ++y) {
      const std::uint8_t* rows[2 * kCensusPadY + 1];
      for (int k = 0; k < 2 * kCensusPadY + 1; ++k)
        rows[k] = padded.ptr<std::uint8_t>(y + k) + kCensusPadX;
      std::uint32_t* o = words ? words + std::size_t(y) * W : nullptr;
      std::uint8_t* p = planes ? planes + std::size_t(y) * 8 * plane_stride_ : nullptr;
      if (cs)
        census_row<kCensusCs9x7>(rows, W, o, p, plane_stride_);
      else
        census_row<kCensus5x5>(rows, W, o, p, plane_stride_);
    }
  });
}

// The AD term's right rows, reversed like the census planes (index j = W - 1 - x), so that the D
// right pixels of one left pixel are contiguous.
void SgmMatcher::reverse_right_rows(const cv::Mat& image) {
  const int W = width_;
  for (int y = 0; y < height_; ++y) {
    const std::uint8_t* g = image.ptr<std::uint8_t>(y);
    std::uint8_t* out = right_grey_reversed_.data() + std::size_t(y) * plane_stride_;
    for (int x = 0; x < W; ++x) out[W - 1 - x] = g[x];
  }
}

void SgmMatcher::compute(const cv::Mat& left, const cv::Mat& right, cv::Mat& disparity,
                         cv::Mat* confidence) {
  begin(left, right, confidence != nullptr);
  ThreadPool::shared().parallel_for(0, std::size_t(strips_), [&](std::size_t b, std::size_t e) {
    for (std::size_t s = b; s < e; ++s) match_strip(int(s));
  });
  if (options_.paths == 8) {
    ThreadPool::shared().parallel_for(0, std::size_t(strips_), [&](std::size_t b, std::size_t e) {
      for (std::size_t s = b; s < e; ++s) match_strip_second_pass(int(s));
    });
  }
  finish(disparity, confidence);
}

void SgmMatcher::set_strips(int strips) {
  OMNI_CHECK(strips >= 1 && strips <= 64) << "strips " << strips;
  if (strips != strips_) workspaces_.clear();
  strips_ = strips;
}

void SgmMatcher::begin(const cv::Mat& left, const cv::Mat& right, bool want_confidence) {
  begin_setup(left, right, want_confidence);
  prepare_side(0, true);
  prepare_side(1, true);
}

void SgmMatcher::begin_setup(const cv::Mat& left, const cv::Mat& right, bool want_confidence) {
  check_stereo_pair(left, right, options_.max_disparity);
  prepare(left.cols, left.rows);
  left_ = left;
  right_ = right;
  want_confidence_ = want_confidence;
  disp16_.create(height_, width_, CV_16SC1);
  dispf_.create(height_, width_, CV_32FC1);
  confidence_.create(height_, width_, CV_32FC1);
}

void SgmMatcher::begin_side(int side) { prepare_side(side, false); }

void SgmMatcher::prepare_side(int side, bool parallel) {
  const cv::Mat& image = side == 0 ? left_ : right_;
  // The left census as words, the right one as nibble planes (what cost_row reads).
  std::uint32_t* words = side == 0 ? census_left_.data() : nullptr;
  std::uint8_t* planes = side == 1 ? right_planes_.data() : nullptr;
  cv::Mat& padded = padded_[side];
  if (options_.prefilter == 3) {
    cv::GaussianBlur(image, smooth_[side], cv::Size(3, 3), 0.8, 0.8, cv::BORDER_REPLICATE);
    census(smooth_[side], words, planes, padded, parallel);
  } else {
    census(image, words, planes, padded, parallel);
  }
  if (side == 1 && options_.ad_cap > 0)
    reverse_right_rows(options_.prefilter == 3 ? smooth_[1] : right_);
}

void SgmMatcher::match_strip(int strip) { run_strip(strip, true, options_.paths != 8, left_); }

void SgmMatcher::match_strip_second_pass(int strip) {
  if (options_.paths == 8) run_strip(strip, false, true, left_);
}

void SgmMatcher::finish(cv::Mat& disparity, cv::Mat* confidence) {
  finish_all({{this, &disparity, confidence}}, int(ThreadPool::shared().size()));
}

void SgmMatcher::finish_all(const std::vector<FinishJob>& jobs, int tasks_each) {
  const std::size_t per = std::size_t(tasks_each), tasks = jobs.size() * per;
  const auto each_task = [&](void (SgmMatcher::*step)(int)) {
    ThreadPool::shared().parallel_for(
        0, tasks,
        [&](std::size_t b, std::size_t e) {
          for (std::size_t i = b; i < e; ++i) (jobs[i / per].matcher->*step)(int(i % per));
        },
        tasks);
  };
  for (const FinishJob& j : jobs) j.matcher->finish_begin(*j.disparity, j.confidence, tasks_each);
  each_task(&SgmMatcher::finish_speckle);
  for (const FinishJob& j : jobs) j.matcher->finish_merge();
  each_task(&SgmMatcher::finish_rows);
  each_task(&SgmMatcher::finish_median);
  for (const FinishJob& j : jobs) j.matcher->finish_end();
}

void SgmMatcher::finish_begin(cv::Mat& disparity, cv::Mat* confidence, int tasks) {
  stats_ = {};
  for (auto& ws : workspaces_) {
    stats_.candidates += ws->candidates;
    stats_.lr_consistent += ws->lr_consistent;
    ws->candidates = ws->lr_consistent = 0;
  }
  finish_tasks_ = std::clamp(tasks, 1, height_);
  if (options_.speckle_window > 0)
    speckle_.begin(disp16_, -16, options_.speckle_window, cvRound(options_.speckle_range * 16.0),
                   finish_tasks_);
  disparity.create(height_, width_, CV_32FC1);
  out_disparity_ = &disparity;
  out_confidence_ = confidence;
  if (confidence) confidence->create(height_, width_, CV_32FC1);
  if (options_.median > 0) {
    median_in_.create(height_, width_, CV_32FC1);
    median_out_.create(height_, width_, CV_32FC1);
  }
}

void SgmMatcher::finish_speckle(int task) {
  if (options_.speckle_window > 0) speckle_.run_strip(task);
}

void SgmMatcher::finish_merge() {
  if (options_.speckle_window > 0) speckle_.merge();
}

namespace {
// The median sees invalid pixels as a checkerboard of very low and very high values, which
// cancel out: +inf alone (or any one value) would pull the median of a pixel beside invalid ones
// up (measured: +0.1 px at the far end of the warehouse floor).
constexpr float kMedianLow = -1e6f, kMedianHigh = 1e6f;
}  // namespace

void SgmMatcher::finish_rows(int task) {
  const float inf = std::numeric_limits<float>::infinity();
  const bool med = options_.median > 0;
  for (int y = task_row(task); y < task_row(task + 1); ++y) {
    const std::int16_t* s = disp16_.ptr<std::int16_t>(y);
    const float* f = dispf_.ptr<float>(y);
    float* d = out_disparity_->ptr<float>(y);
    // The selects below read both sides first: GCC vectorises no loop with a load in one arm.
    for (int x = 0; x < width_; ++x) {
      const float fx = f[x];
      d[x] = s[x] < 0 ? inf : fx;
    }
    if (med) {
      float* m = median_in_.ptr<float>(y);
      for (int x = 0; x < width_; ++x) {
        const float fx = f[x], marker = (x + y) & 1 ? kMedianHigh : kMedianLow;
        m[x] = s[x] < 0 ? marker : fx;
      }
    }
  }
}

void SgmMatcher::finish_median(int task) {
  const int y0 = task_row(task), y1 = task_row(task + 1);
  if (options_.median > 0) {
    median_blur_rows(median_in_, median_out_, options_.median, y0, y1);
    for (int y = y0; y < y1; ++y) {
      float* d = out_disparity_->ptr<float>(y);
      const float* mr = median_out_.ptr<float>(y);
      // Invalid stays invalid, never filled; mostly invalid neighbours: keep the pixel's own.
      // (Written as a select of loaded values so that it vectorises; d is +inf or below
      // kMedianHigh.)
      for (int x = 0; x < width_; ++x) {
        const float dx = d[x], mx = mr[x];
        d[x] = (dx < kMedianHigh) & (mx > kMedianLow) & (mx < kMedianHigh) ? mx : dx;
      }
    }
  }
  if (out_confidence_) {
    for (int y = y0; y < y1; ++y) {
      const float* d = out_disparity_->ptr<float>(y);
      const float* c = confidence_.ptr<float>(y);
      float* o = out_confidence_->ptr<float>(y);
      for (int x = 0; x < width_; ++x) {
        const float cx = c[x];
        o[x] = d[x] < kMedianHigh ? cx : 0.0f;  // d: +inf = invalid
      }
    }
  }
}

void SgmMatcher::finish_end() {
  out_disparity_ = out_confidence_ = nullptr;
  left_.release();
  right_.release();
}

// Everything one strip pass needs (built by SgmMatcher::run_strip, run by run_strip_kernel).
// One row's AD-census term (see cost_row); cap 0: census only.
struct AdRow {
  int cap, shift, dead;
  const std::uint8_t* left;
  const std::uint8_t* right_reversed;
};

struct StripJob {
  SgmMatcher::Workspace* ws;
  const SgmOptions* options;
  int W, H, D, y0, y1;
  const int* first;  // per row, the window's first disparity; null: 0
  bool down, final_pass, want_confidence;
  const std::uint32_t* census_left;
  const std::uint8_t* right_planes;
  std::size_t plane_stride;
  std::uint16_t* volume;
  const cv::Mat* left;
  const cv::Mat* ad_left;                   // the AD term's left image (census input)
  const std::uint8_t* ad_right_reversed;    // its right rows, reversed, plane_stride apart
  cv::Mat *disp16, *dispf, *confidence;
  const std::uint8_t* p2_lut;
};

// Row y's AD-census term for cost_row (cap 0: none).
inline AdRow ad_row(const StripJob& j, int y) {
  const SgmOptions& o = *j.options;
  if (o.ad_cap <= 0) return {0, 0, 0, nullptr, nullptr};
  return {o.ad_cap, o.ad_shift, o.ad_dead_zone, j.ad_left->ptr<std::uint8_t>(y),
          j.ad_right_reversed + std::size_t(y) * j.plane_stride};
}

namespace {

#if OMNI_SGM_SSE
// SSE4.1, the x86-64-v2 baseline: 16 8-bit lanes.
namespace sse {
struct S {
  static constexpr int kBytes = 16;
  using V = __m128i;
  static V load(const void* p) { return _mm_loadu_si128(static_cast<const __m128i*>(p)); }
  static void store(void* p, V v) { _mm_storeu_si128(static_cast<__m128i*>(p), v); }
  static V set1_8(int x) { return _mm_set1_epi8(char(x)); }
  static V set1_16(int x) { return _mm_set1_epi16(short(x)); }
  static V zero() { return _mm_setzero_si128(); }
  static V min_u8(V a, V b) { return _mm_min_epu8(a, b); }
  static V adds_u8(V a, V b) { return _mm_adds_epu8(a, b); }
  static V sub_8(V a, V b) { return _mm_sub_epi8(a, b); }
  static V add_8(V a, V b) { return _mm_add_epi8(a, b); }
  static V cmpgt_8(V a, V b) { return _mm_cmpgt_epi8(a, b); }
  static V blend(V a, V b, V mask) { return _mm_blendv_epi8(a, b, mask); }
  static V add_16(V a, V b) { return _mm_add_epi16(a, b); }
  static V min_16(V a, V b) { return _mm_min_epi16(a, b); }
  static V max_16(V a, V b) { return _mm_max_epi16(a, b); }
  static V cmplt_16(V a, V b) { return _mm_cmplt_epi16(a, b); }
  static V xor_(V a, V b) { return _mm_xor_si128(a, b); }
  static V subs_u8(V a, V b) { return _mm_subs_epu8(a, b); }
  static V absdiff_u8(V a, V b) { return _mm_or_si128(_mm_subs_epu8(a, b), _mm_subs_epu8(b, a)); }
  static V shr_u8(V v, int n) {
    return _mm_and_si128(_mm_srl_epi16(v, _mm_cvtsi32_si128(n)), _mm_set1_epi8(char(0xFF >> n)));
  }
  static V shuffle(V a, V b) { return _mm_shuffle_epi8(a, b); }
  static V widen_lo(V v) { return _mm_unpacklo_epi8(v, _mm_setzero_si128()); }
  static V widen_hi(V v) { return _mm_unpackhi_epi8(v, _mm_setzero_si128()); }
  static V bcast128(__m128i v) { return v; }
  static V lanes8() { return _mm_setr_epi8(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15); }
  static V lanes16() { return _mm_setr_epi16(0, 1, 2, 3, 4, 5, 6, 7); }
  static std::uint16_t hmin_u8(V v) {
    const __m128i m = _mm_min_epu8(v, _mm_srli_epi16(v, 8));
    return hmin_u16(_mm_and_si128(m, _mm_set1_epi16(0xFF)));
  }
  static void to8lanes(V vmin, V vmin2, V vidx, __m128i& m, __m128i& m2, __m128i& idx) {
    m = vmin;
    m2 = vmin2;
    idx = vidx;
  }
};
#define OMNI_SGM_KERNEL_SIMD 1
#include "omni/stereo/sgm_kernels.inl"
#undef OMNI_SGM_KERNEL_SIMD
}  // namespace sse

#if OMNI_SGM_AVX2
// AVX2 (x86-64-v3), chosen at run time: 32 8-bit lanes. Compiled for AVX2 by the target pragma
// only, so the rest of the binary stays x86-64-v2.
#pragma GCC push_options
#pragma GCC target("avx2")
namespace avx2 {
struct S {
  static constexpr int kBytes = 32;
  using V = __m256i;
  static V load(const void* p) { return _mm256_loadu_si256(static_cast<const __m256i*>(p)); }
  static void store(void* p, V v) { _mm256_storeu_si256(static_cast<__m256i*>(p), v); }
  static V set1_8(int x) { return _mm256_set1_epi8(char(x)); }
  static V set1_16(int x) { return _mm256_set1_epi16(short(x)); }
  static V zero() { return _mm256_setzero_si256(); }
  static V min_u8(V a, V b) { return _mm256_min_epu8(a, b); }
  static V adds_u8(V a, V b) { return _mm256_adds_epu8(a, b); }
  static V sub_8(V a, V b) { return _mm256_sub_epi8(a, b); }
  static V add_8(V a, V b) { return _mm256_add_epi8(a, b); }
  static V cmpgt_8(V a, V b) { return _mm256_cmpgt_epi8(a, b); }
  static V blend(V a, V b, V mask) { return _mm256_blendv_epi8(a, b, mask); }
  static V add_16(V a, V b) { return _mm256_add_epi16(a, b); }
  static V min_16(V a, V b) { return _mm256_min_epi16(a, b); }
  static V max_16(V a, V b) { return _mm256_max_epi16(a, b); }
  static V cmplt_16(V a, V b) { return _mm256_cmpgt_epi16(b, a); }
  static V xor_(V a, V b) { return _mm256_xor_si256(a, b); }
  static V subs_u8(V a, V b) { return _mm256_subs_epu8(a, b); }
  static V absdiff_u8(V a, V b) {
    return _mm256_or_si256(_mm256_subs_epu8(a, b), _mm256_subs_epu8(b, a));
  }
  static V shr_u8(V v, int n) {
    return _mm256_and_si256(_mm256_srl_epi16(v, _mm_cvtsi32_si128(n)),
                            _mm256_set1_epi8(char(0xFF >> n)));
  }
  static V shuffle(V a, V b) { return _mm256_shuffle_epi8(a, b); }  // within 128-bit lanes
  static V widen_lo(V v) { return _mm256_cvtepu8_epi16(_mm256_castsi256_si128(v)); }
  static V widen_hi(V v) { return _mm256_cvtepu8_epi16(_mm256_extracti128_si256(v, 1)); }
  static V bcast128(__m128i v) { return _mm256_broadcastsi128_si256(v); }
  static V lanes8() {
    return _mm256_setr_epi8(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19,
                            20, 21, 22, 23, 24, 25, 26, 27, 28, 29, 30, 31);
  }
  static V lanes16() {
    return _mm256_setr_epi16(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
  }
  static std::uint16_t hmin_u8(V v) {
    __m128i m = _mm_min_epu8(_mm256_castsi256_si128(v), _mm256_extracti128_si256(v, 1));
    m = _mm_min_epu8(m, _mm_srli_epi16(m, 8));
    return hmin_u16(_mm_and_si128(m, _mm_set1_epi16(0xFF)));
  }
  // 16 lanes (d mod 16) -> 8 lanes (d mod 8), exactly what the SSE path holds: per lane the
  // smallest sum, its first disparity, and the second smallest.
  static void to8lanes(V vmin, V vmin2, V vidx, __m128i& m, __m128i& m2, __m128i& idx) {
    const __m128i ml = _mm256_castsi256_si128(vmin), mh = _mm256_extracti128_si256(vmin, 1);
    const __m128i il = _mm256_castsi256_si128(vidx), ih = _mm256_extracti128_si256(vidx, 1);
    const __m128i take_hi = _mm_or_si128(
        _mm_cmpgt_epi16(ml, mh), _mm_and_si128(_mm_cmpeq_epi16(ml, mh), _mm_cmpgt_epi16(il, ih)));
    m = _mm_min_epi16(ml, mh);
    idx = _mm_blendv_epi8(il, ih, take_hi);
    m2 = _mm_min_epi16(
        _mm_min_epi16(_mm256_castsi256_si128(vmin2), _mm256_extracti128_si256(vmin2, 1)),
        _mm_max_epi16(ml, mh));
  }
};
#define OMNI_SGM_KERNEL_SIMD 1
#include "omni/stereo/sgm_kernels.inl"
#undef OMNI_SGM_KERNEL_SIMD
#include "omni/stereo/sgm_kernel_d32.inl"
}  // namespace avx2
#pragma GCC pop_options
#endif  // OMNI_SGM_AVX2

#else
namespace scalar {
#define OMNI_SGM_KERNEL_SIMD 0
#include "omni/stereo/sgm_kernels.inl"
#undef OMNI_SGM_KERNEL_SIMD
}  // namespace scalar
#endif  // OMNI_SGM_SSE

}  // namespace

bool SgmMatcher::avx2_available() {
#if OMNI_SGM_AVX2
  static const bool ok = __builtin_cpu_supports("avx2");
  return ok;
#else
  return false;
#endif
}

void SgmMatcher::run_strip(int strip, bool down, bool final_pass, const cv::Mat& left) {
  StripJob j;
  j.ws = workspaces_[std::size_t(strip)].get();
  j.options = &options_;
  j.W = width_;
  j.H = height_;
  j.D = search_size();
  j.first = window_first_.empty() ? nullptr : window_first_.data();
  // Equal work per strip: a warm-up row (cost row and vertical paths only) costs about 0.4 of an
  // output row, so the strips after the first are shorter by the warm-up's cost.
  const auto boundary = [&](int s) {
    if (s <= 0) return 0;
    if (s >= strips_) return height_;
    const double warm = 0.4 * kStripOverlapRows;
    const double share = (height_ + (strips_ - 1) * warm) / strips_;
    return std::clamp(int(std::lround(s * share - (s - 1) * warm)), 0, height_);
  };
  j.y0 = boundary(strip);
  j.y1 = boundary(strip + 1);
  j.down = down;
  j.final_pass = final_pass;
  j.want_confidence = want_confidence_;
  j.census_left = census_left_.data();
  j.right_planes = right_planes_.data();
  j.plane_stride = plane_stride_;
  j.volume = volume_.data();
  j.left = &left;
  j.ad_left = options_.prefilter == 3 ? &smooth_[0] : &left_;
  j.ad_right_reversed = right_grey_reversed_.data();
  j.disp16 = &disp16_;
  j.dispf = &dispf_;
  j.confidence = &confidence_;
  j.p2_lut = p2_lut_.data();
#if OMNI_SGM_SSE
#if OMNI_SGM_AVX2
  if (use_avx2_ && avx2_available() && search_size() % 32 == 0) {
    if (search_size() == 32 && options_.paths != 8)
      avx2::d32::run_strip_kernel(j);  // the front end's windows
    else
      avx2::run_strip_kernel(j);
    return;
  }
#endif
  sse::run_strip_kernel(j);
#else
  scalar::run_strip_kernel(j);
#endif
}

}  // namespace omni
