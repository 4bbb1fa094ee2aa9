#include "omni/stereo/sgm.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "omni/core/error.hpp"
#include "omni/core/thread_pool.hpp"

#if defined(__SSE4_1__) && !defined(OMNI_SGM_FORCE_SCALAR)
#include <smmintrin.h>
#define OMNI_SGM_SSE 1
#else
#define OMNI_SGM_SSE 0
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

// Aggregates NP paths at one pixel over all D disparities; sum = sum_in (or 0) + sum of the new
// path costs. mins[p] receives min over d of path p's new costs.
// PAIR: path costs are below 128 (max census cost + P2 < 128), so two paths add exactly in 8 bits
// before widening to the 16-bit sum.
template <int NP, bool PAIR = false>
inline void aggregate(const PathIn* paths, const std::uint8_t* cost, std::uint16_t p1, int D,
                      const std::uint16_t* sum_in, std::uint16_t* sum, std::uint16_t* mins) {
#if OMNI_SGM_SSE
  const __m128i vp1 = _mm_set1_epi8(char(p1));
  const __m128i zero = _mm_setzero_si128();
  __m128i thr[NP], pm[NP], vmin[NP];
  for (int p = 0; p < NP; ++p) {
    thr[p] = _mm_set1_epi8(char(std::min<int>(paths[p].prev_min + paths[p].p2, 0xFF)));
    pm[p] = _mm_set1_epi8(char(paths[p].prev_min));
    vmin[p] = _mm_set1_epi8(-1);
  }
  for (int d = 0; d < D; d += 16) {
    const __m128i c = loadu(cost + d);
    __m128i lo = sum_in ? loadu(sum_in + d) : zero;
    __m128i hi = sum_in ? loadu(sum_in + d + 8) : zero;
    __m128i held = zero;
    for (int p = 0; p < NP; ++p) {
      const PathCost* prev = paths[p].prev + d;
      const __m128i near = _mm_adds_epu8(_mm_min_epu8(loadu(prev - 1), loadu(prev + 1)), vp1);
      const __m128i m = _mm_min_epu8(_mm_min_epu8(loadu(prev), near), thr[p]);
      const __m128i l = _mm_adds_epu8(_mm_sub_epi8(m, pm[p]), c);
      storeu(paths[p].out + d, l);
      vmin[p] = _mm_min_epu8(vmin[p], l);
      if (PAIR && p % 2 == 0 && p + 1 < NP) {
        held = l;
        continue;
      }
      const __m128i w = (PAIR && p % 2 == 1) ? _mm_add_epi8(held, l) : l;
      lo = _mm_add_epi16(lo, _mm_unpacklo_epi8(w, zero));
      hi = _mm_add_epi16(hi, _mm_unpackhi_epi8(w, zero));
    }
    storeu(sum + d, lo);
    storeu(sum + d + 8, hi);
  }
  for (int p = 0; p < NP; ++p) {
    const __m128i v = _mm_min_epu8(vmin[p], _mm_srli_epi16(vmin[p], 8));
    mins[p] = hmin_u16(_mm_and_si128(v, _mm_set1_epi16(0xFF)));
  }
#else
  for (int p = 0; p < NP; ++p) mins[p] = kInf;
  for (int d = 0; d < D; ++d) {
    unsigned acc = sum_in ? sum_in[d] : 0u;
    for (int p = 0; p < NP; ++p) {
      const PathCost* prev = paths[p].prev + d;
      const unsigned thr = std::min<unsigned>(paths[p].prev_min + paths[p].p2, 0xFF);
      const unsigned near = std::min(std::min(prev[-1], prev[1]) + unsigned(p1), 0xFFu);
      const unsigned m = std::min({unsigned(prev[0]), near, thr});
      const PathCost l = PathCost(std::min(m - paths[p].prev_min + cost[d], 0xFFu));
      paths[p].out[d] = l;
      mins[p] = std::min<std::uint16_t>(mins[p], l);
      acc += l;
    }
    sum[d] = std::uint16_t(acc);
  }
#endif
}

// Hamming costs of one row: cost[x * D + d] = popcount(cl[x] ^ cr[x - d]), `border` where x < d.
// The right census row is given as NP nibble planes, reversed: planes[k * stride + j] = nibble k
// of cr[W - 1 - j], so the D right pixels of one left pixel are contiguous bytes and a 16-lane
// byte shuffle counts the bits of 16 disparities at once (SSE has no popcount instruction).
template <int NP>
void cost_row(const std::uint32_t* cl, const std::uint8_t* planes, std::size_t stride, int W, int D,
              std::uint8_t border, std::uint8_t* cost) {
#if OMNI_SGM_SSE
  const __m128i lut = _mm_setr_epi8(0, 1, 1, 2, 1, 2, 2, 3, 1, 2, 2, 3, 2, 3, 3, 4);
  const __m128i low4 = _mm_set1_epi8(0x0F);
  const __m128i vborder = _mm_set1_epi8(char(border));
  const __m128i lane = _mm_setr_epi8(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
  for (int x = 0; x < W; ++x) {
    // Nibble k of the left census in all 16 lanes: bytes 0-3 low nibbles, 4-7 high nibbles.
    const __m128i v = _mm_cvtsi32_si128(int(cl[x]));
    const __m128i nib = _mm_and_si128(_mm_unpacklo_epi32(v, _mm_srli_epi32(v, 4)), low4);
    __m128i lb[NP];
    for (int k = 0; k < NP; ++k)
      lb[k] = _mm_shuffle_epi8(nib, _mm_set1_epi8(char((k >> 1) + 4 * (k & 1))));
    const std::uint8_t* r = planes + (W - 1 - x);
    std::uint8_t* out = cost + std::size_t(x) * D;
    for (int d = 0; d < D; d += 16) {
      __m128i c = _mm_shuffle_epi8(lut, _mm_xor_si128(lb[0], loadu(r + d)));
      for (int k = 1; k < NP; ++k)
        c = _mm_add_epi8(c, _mm_shuffle_epi8(lut, _mm_xor_si128(lb[k], loadu(r + k * stride + d))));
      if (d + 15 > x) {  // some of these disparities reach left of the right image
        const int t = std::max(x - d, -1);
        c = _mm_blendv_epi8(c, vborder, _mm_cmpgt_epi8(lane, _mm_set1_epi8(char(t))));
      }
      storeu(out + d, c);
    }
  }
#else
  for (int x = 0; x < W; ++x) {
    const std::uint8_t* r = planes + (W - 1 - x);
    std::uint8_t* out = cost + std::size_t(x) * D;
    for (int d = 0; d < D; ++d) {
      int c = 0;
      for (int k = 0; k < NP; ++k)
        c += __builtin_popcount(((cl[x] >> (4 * k)) & 15) ^ r[k * stride + d]);
      out[d] = d > x ? border : std::uint8_t(c);
    }
  }
#endif
}

}  // namespace

// Per-strip buffers, allocated once per image size.
struct SgmMatcher::Workspace {
  int W = 0, D = 0, Dp = 0;
  // Vertical/diagonal paths: [path][row parity] rows of (W + 2) pixels of Dp entries; pixel x is
  // at index x + 1 so x = -1 and x = W are path starts (zeros).
  std::vector<PathCost> vert[3][2];
  std::vector<std::uint16_t> vert_min[3][2];
  std::vector<PathCost> horiz[2];                  // ping-pong pixel buffers for L-R / R-L
  std::vector<std::uint16_t> sum;                  // W x D
  std::vector<std::uint8_t> cost;                  // W x D
  std::vector<std::int16_t> right_min, right_arg;  // reversed right-disparity tracking, W + D + 8
  std::vector<std::int16_t> best;                  // integer disparity per pixel of the row
  std::vector<unsigned> block_min;                 // per 8-disparity block minimum of one pixel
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
    for (auto& h : horiz) h.assign(std::size_t(Dp), 0);
    reset_pads();
    sum.assign(std::size_t(W) * D, 0);
    cost.assign(std::size_t(W) * D, 0);
    right_min.assign(std::size_t(W + D + 8), 0);
    right_arg.assign(std::size_t(W + D + 8), 0);
    best.assign(std::size_t(W), 0);
    block_min.assign(std::size_t(D / 8 + 1), 0);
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
    for (auto& h : horiz) {
      std::fill(h.begin(), h.end(), 0);
      std::fill(h.begin(), h.begin() + kPad, kInf);
      std::fill(h.begin() + kPad + D, h.end(), kInf);
    }
  }
  PathCost* vert_px(int path, int parity, int x) {
    return vert[path][parity].data() + std::size_t(x + 1) * Dp + kPad;
  }
};

bool is_valid_disparity(float d) { return std::isfinite(d); }

void SgmOptions::check() const {
  require(max_disparity >= 16 && max_disparity <= 1024 && max_disparity % 16 == 0, "max_disparity",
          "a multiple of 16 in [16, 1024]");
  require(census == "cs9x7" || census == "5x5", "census", "cs9x7 or 5x5");
  require(paths == 3 || paths == 4 || paths == 5 || paths == 8, "paths", "3, 4, 5 or 8");
  require(p1 >= 1 && p1 <= 100, "p1", "an integer in [1, 100]");
  require(p2 > p1 && p2 <= 220, "p2", "an integer in (p1, 220]");
  require(p2_gamma >= 0, "p2_gamma", "a non-negative number (0 = no adaptation)");
  require(uniqueness_percent >= 0 && uniqueness_percent < 100, "uniqueness_percent",
          "a percentage in [0, 100)");
  require(lr_max_diff >= -1, "lr_max_diff", "-1 (off) or a tolerance >= 0 px");
  require(speckle_window >= 0, "speckle_window", "a non-negative pixel count");
  require(speckle_range > 0, "speckle_range", "a positive disparity step");
  require(median == 0 || median == 3, "median", "0 or 3");
  require(subpixel_fit == "equiangular" || subpixel_fit == "parabola", "subpixel_fit",
          "equiangular or parabola");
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
    p2_lut_[std::size_t(di)] = std::uint16_t(std::max<double>(options_.p1 + 1, std::lround(p2)));
  }
}

SgmMatcher::~SgmMatcher() = default;

void SgmMatcher::prepare(int width, int height) {
  if (width == width_ && height == height_ && !workspaces_.empty()) return;
  width_ = width;
  height_ = height;
  const std::size_t n = std::size_t(width) * height;
  census_left_.assign(n, 0);
  census_right_.assign(n, 0);
  plane_stride_ = std::size_t(width + options_.max_disparity + 32);
  right_planes_.assign(std::size_t(height) * 8 * plane_stride_, 0);
  if (options_.paths == 8) volume_.assign(n * std::size_t(options_.max_disparity), 0);
  workspaces_.clear();
  for (int s = 0; s < strips_; ++s) {
    workspaces_.push_back(std::make_unique<Workspace>());
    workspaces_.back()->allocate(width, options_.max_disparity);
  }
}

void SgmMatcher::census(const cv::Mat& image, std::vector<std::uint32_t>& out) {
  cv::copyMakeBorder(image, padded_, kCensusPadY, kCensusPadY, kCensusPadX, kCensusPadX,
                     cv::BORDER_REPLICATE);
  const int W = width_;
  const bool cs = options_.census == "cs9x7";
  // The comparison list: (a, b) offsets; bit i of a pixel's census is I(p + a_i) > I(p + b_i).
  struct Pair {
    int ay, ax, by, bx;
  };
  std::vector<Pair> pairs;
  if (cs) {
    // Centre-symmetric census: each pixel of the upper half window against its mirror.
    for (int dy = 0; dy <= 3; ++dy)
      for (int dx = -4; dx <= 4; ++dx)
        if (dy > 0 || dx > 0) pairs.push_back({dy, dx, -dy, -dx});
  } else {
    for (int dy = -2; dy <= 2; ++dy)
      for (int dx = -2; dx <= 2; ++dx)
        if (dy != 0 || dx != 0) pairs.push_back({dy, dx, 0, 0});
  }
  ThreadPool::shared().parallel_for(0, std::size_t(height_), [&](std::size_t b, std::size_t e) {
    for (int y = int(b); y < int(e); ++y) {
      std::uint32_t* o = out.data() + std::size_t(y) * W;
      const auto row = [&](int dy, int dx) {
        return padded_.ptr<std::uint8_t>(y + kCensusPadY + dy) + kCensusPadX + dx;
      };
      int x = 0;
#if OMNI_SGM_SSE
      // 16 pixels at a time: byte compares build 4 bytes of 8 bits each, then interleave.
      const __m128i sign = _mm_set1_epi8(char(0x80));
      for (; x + 16 <= W; x += 16) {
        __m128i bytes[4] = {_mm_setzero_si128(), _mm_setzero_si128(), _mm_setzero_si128(),
                            _mm_setzero_si128()};
        for (std::size_t i = 0; i < pairs.size(); ++i) {
          const Pair& q = pairs[i];
          const __m128i va = _mm_xor_si128(loadu(row(q.ay, q.ax) + x), sign);
          const __m128i vb = _mm_xor_si128(loadu(row(q.by, q.bx) + x), sign);
          const __m128i bit = _mm_set1_epi8(char(1 << (i & 7)));
          bytes[i >> 3] = _mm_or_si128(bytes[i >> 3], _mm_and_si128(_mm_cmpgt_epi8(va, vb), bit));
        }
        const __m128i lo01 = _mm_unpacklo_epi8(bytes[0], bytes[1]);
        const __m128i hi01 = _mm_unpackhi_epi8(bytes[0], bytes[1]);
        const __m128i lo23 = _mm_unpacklo_epi8(bytes[2], bytes[3]);
        const __m128i hi23 = _mm_unpackhi_epi8(bytes[2], bytes[3]);
        storeu(o + x, _mm_unpacklo_epi16(lo01, lo23));
        storeu(o + x + 4, _mm_unpackhi_epi16(lo01, lo23));
        storeu(o + x + 8, _mm_unpacklo_epi16(hi01, hi23));
        storeu(o + x + 12, _mm_unpackhi_epi16(hi01, hi23));
      }
#endif
      for (; x < W; ++x) {
        std::uint32_t c = 0;
        for (std::size_t i = 0; i < pairs.size(); ++i) {
          const Pair& q = pairs[i];
          c |= std::uint32_t(row(q.ay, q.ax)[x] > row(q.by, q.bx)[x]) << i;
        }
        o[x] = c;
      }
    }
  });
}

void SgmMatcher::make_right_planes() {
  const int W = width_;
  const int np = options_.census == "cs9x7" ? 8 : 6;
  ThreadPool::shared().parallel_for(0, std::size_t(height_), [&](std::size_t b, std::size_t e) {
    for (int y = int(b); y < int(e); ++y) {
      const std::uint32_t* cr = census_right_.data() + std::size_t(y) * W;
      std::uint8_t* planes = right_planes_.data() + std::size_t(y) * 8 * plane_stride_;
      int x = 0;
#if OMNI_SGM_SSE
      const __m128i low4 = _mm_set1_epi8(0x0F);
      const __m128i reverse = _mm_setr_epi8(15, 14, 13, 12, 11, 10, 9, 8, 7, 6, 5, 4, 3, 2, 1, 0);
      for (; x + 16 <= W; x += 16) {
        const __m128i c0 = loadu(cr + x), c1 = loadu(cr + x + 4), c2 = loadu(cr + x + 8),
                      c3 = loadu(cr + x + 12);
        for (int k = 0; k < np; ++k) {
          const int sh = 4 * k;
          const __m128i s01 =
              _mm_packus_epi32(_mm_and_si128(_mm_srli_epi32(c0, sh), _mm_set1_epi32(15)),
                               _mm_and_si128(_mm_srli_epi32(c1, sh), _mm_set1_epi32(15)));
          const __m128i s23 =
              _mm_packus_epi32(_mm_and_si128(_mm_srli_epi32(c2, sh), _mm_set1_epi32(15)),
                               _mm_and_si128(_mm_srli_epi32(c3, sh), _mm_set1_epi32(15)));
          const __m128i bytes = _mm_and_si128(_mm_packus_epi16(s01, s23), low4);
          // Reversed: plane index j = W - 1 - x.
          storeu(planes + std::size_t(k) * plane_stride_ + (W - 16 - x),
                 _mm_shuffle_epi8(bytes, reverse));
        }
      }
#endif
      for (; x < W; ++x)
        for (int k = 0; k < np; ++k)
          planes[std::size_t(k) * plane_stride_ + (W - 1 - x)] =
              std::uint8_t((cr[x] >> (4 * k)) & 15);
    }
  });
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
  check_stereo_pair(left, right, options_.max_disparity);
  prepare(left.cols, left.rows);
  census(left, census_left_);
  census(right, census_right_);
  make_right_planes();
  left_ = left;
  want_confidence_ = want_confidence;
  disp16_.create(height_, width_, CV_16SC1);
  dispf_.create(height_, width_, CV_32FC1);
  confidence_.create(height_, width_, CV_32FC1);
}

void SgmMatcher::match_strip(int strip) { run_strip(strip, true, options_.paths != 8, left_); }

void SgmMatcher::match_strip_second_pass(int strip) {
  if (options_.paths == 8) run_strip(strip, false, true, left_);
}

void SgmMatcher::finish(cv::Mat& disparity, cv::Mat* confidence) {
  stats_ = {};
  for (auto& ws : workspaces_) {
    stats_.candidates += ws->candidates;
    stats_.lr_consistent += ws->lr_consistent;
    ws->candidates = ws->lr_consistent = 0;
  }
  if (options_.speckle_window > 0)
    cv::filterSpeckles(disp16_, -16, options_.speckle_window, options_.speckle_range * 16.0,
                       speckle_buf_);
  disparity.create(height_, width_, CV_32FC1);
  const float inf = std::numeric_limits<float>::infinity();
  for (int y = 0; y < height_; ++y) {
    const std::int16_t* s = disp16_.ptr<std::int16_t>(y);
    const float* f = dispf_.ptr<float>(y);
    float* d = disparity.ptr<float>(y);
    for (int x = 0; x < width_; ++x) d[x] = s[x] < 0 ? inf : f[x];
  }
  if (options_.median == 3) {
    cv::medianBlur(disparity, median_, 3);
    for (int y = 0; y < height_; ++y) {
      float* d = disparity.ptr<float>(y);
      const float* m = median_.ptr<float>(y);
      for (int x = 0; x < width_; ++x)
        if (std::isfinite(d[x])) d[x] = m[x];  // invalid stays invalid, never filled
    }
  }
  if (confidence) {
    confidence->create(height_, width_, CV_32FC1);
    for (int y = 0; y < height_; ++y) {
      const float* d = disparity.ptr<float>(y);
      const float* c = confidence_.ptr<float>(y);
      float* o = confidence->ptr<float>(y);
      for (int x = 0; x < width_; ++x) o[x] = std::isfinite(d[x]) ? c[x] : 0.0f;
    }
  }
  left_.release();
}

void SgmMatcher::run_strip(int strip, bool down, bool final_pass, const cv::Mat& left) {
  Workspace& ws = *workspaces_[std::size_t(strip)];
  const int W = width_, H = height_, D = options_.max_disparity;
  const int y0 = H * strip / strips_, y1 = H * (strip + 1) / strips_;
  const int first =
      down ? std::max(0, y0 - kStripOverlapRows) : std::min(H, y1 + kStripOverlapRows) - 1;
  const int last = down ? y1 - 1 : y0;
  const int step = down ? 1 : -1;
  // 3: T-B; 4: + top-left diagonal; 5 and 8: both top diagonals.
  const int n_vert = options_.paths == 3 ? 1 : options_.paths == 4 ? 2 : 3;
  // In the top-down pass the row paths (L-R, R-L) run too; the bottom-up pass has only the
  // vertical and diagonal paths.
  const bool two_pass = options_.paths == 8;
  const std::uint16_t p1 = std::uint16_t(options_.p1);
  const std::uint8_t border = options_.census == "cs9x7" ? 31 : 24;
  const std::uint16_t* p2 = p2_lut_.data();
  const bool pair_sums = border + options_.p2 < 128;
  ws.reset_pads();
  // Path dx of the previous pixel for the vertical paths: straight, then the two diagonals.
  static constexpr int kDx[3] = {0, -1, 1};

  int parity = 0;
  bool first_row = true;
  for (int y = first;; y += step) {
    const bool output = down ? y >= y0 : y < y1;
    // Row paths carry nothing from row to row: warm-up rows need only the vertical paths.
    const bool horizontal = down && output;
    const std::uint32_t* cl = census_left_.data() + std::size_t(y) * W;
    const std::uint8_t* planes = right_planes_.data() + std::size_t(y) * 8 * plane_stride_;
    if (border == 31)
      cost_row<8>(cl, planes, plane_stride_, W, D, border, ws.cost.data());
    else
      cost_row<6>(cl, planes, plane_stride_, W, D, border, ws.cost.data());

    const std::uint8_t* img = left.ptr<std::uint8_t>(y);
    const std::uint8_t* img_prev = first_row ? img : left.ptr<std::uint8_t>(y - step);
    const int cur = parity, prv = parity ^ 1;
    // Sweep 1, x ascending: vertical paths and L-R.
    const std::uint16_t* sum_in_row =
        (two_pass && !down && output) ? volume_.data() + std::size_t(y) * W * D : nullptr;
    PathIn in[4];
    std::uint16_t mins[4];
    std::uint16_t horiz_min = 0;
    int hp = 0;
    if (horizontal) {
      std::fill(ws.horiz[0].begin() + kPad, ws.horiz[0].begin() + kPad + D, 0);
      std::fill(ws.horiz[1].begin() + kPad, ws.horiz[1].begin() + kPad + D, 0);
    }
    for (int x = 0; x < W; ++x) {
      const std::uint8_t* c = ws.cost.data() + std::size_t(x) * D;
      int np = 0;
      for (int p = 0; p < n_vert; ++p) {
        const int px = x + kDx[p];
        in[np].prev = ws.vert_px(p, prv, px);
        in[np].prev_min = ws.vert_min[p][prv][std::size_t(px + 1)];
        const int pxc = std::clamp(px, 0, W - 1);
        in[np].p2 = p2[std::abs(int(img[x]) - int(img_prev[pxc]))];
        in[np].out = ws.vert_px(p, cur, x);
        ++np;
      }
      if (horizontal) {
        in[np].prev = ws.horiz[hp].data() + kPad;
        in[np].prev_min = horiz_min;
        in[np].p2 = p2[std::abs(int(img[x]) - int(img[std::max(x - 1, 0)]))];
        in[np].out = ws.horiz[hp ^ 1].data() + kPad;
        ++np;
      }
      const std::uint16_t* sin = sum_in_row ? sum_in_row + std::size_t(x) * D : nullptr;
      std::uint16_t* sout = ws.sum.data() + std::size_t(x) * D;
      if (pair_sums) {
        switch (np) {
          case 1:
            aggregate<1, true>(in, c, p1, D, sin, sout, mins);
            break;
          case 2:
            aggregate<2, true>(in, c, p1, D, sin, sout, mins);
            break;
          case 3:
            aggregate<3, true>(in, c, p1, D, sin, sout, mins);
            break;
          default:
            aggregate<4, true>(in, c, p1, D, sin, sout, mins);
            break;
        }
      } else {
        switch (np) {
          case 1:
            aggregate<1>(in, c, p1, D, sin, sout, mins);
            break;
          case 2:
            aggregate<2>(in, c, p1, D, sin, sout, mins);
            break;
          case 3:
            aggregate<3>(in, c, p1, D, sin, sout, mins);
            break;
          default:
            aggregate<4>(in, c, p1, D, sin, sout, mins);
            break;
        }
      }
      for (int p = 0; p < n_vert; ++p) ws.vert_min[p][cur][std::size_t(x + 1)] = mins[p];
      if (horizontal) {
        horiz_min = mins[np - 1];
        hp ^= 1;
      }
    }
    // Winner-take-all, uniqueness, sub-pixel, and the right image's disparities, per pixel as
    // soon as its sums are final.
    std::int16_t* out = disp16_.ptr<std::int16_t>(y);
    float* fout = dispf_.ptr<float>(y);
    float* conf = confidence_.ptr<float>(y);
    const bool subpixel = options_.subpixel;
    const bool parabola = options_.subpixel_fit == "parabola";
    const int uniq = options_.uniqueness_percent;
    const bool need_second = uniq > 0 || want_confidence_;
    const bool wta = output && final_pass;
    const bool track_right = options_.lr_max_diff >= 0;
    if (wta) {
      std::fill(ws.right_min.begin(), ws.right_min.end(), std::int16_t(0x7FFF));
      std::fill(ws.right_arg.begin(), ws.right_arg.end(), std::int16_t(-1));
    }
    const auto wta_pixel = [&](int x) {
      const std::uint16_t* s = ws.sum.data() + std::size_t(x) * D;
      int best = 0;
      unsigned best_cost = 0xFFFF;
#if OMNI_SGM_SSE
      // One branch-free pass: per-lane smallest and second smallest sums with the smallest's
      // disparity, and the right image's running minima. Sums stay below 32768, so signed
      // 16-bit compares are exact.
      std::int16_t* rmin = ws.right_min.data() + (W - 1 - x);
      std::int16_t* rarg = ws.right_arg.data() + (W - 1 - x);
      __m128i vmin = _mm_set1_epi16(0x7FFF), vmin2 = vmin, vidx = _mm_setzero_si128();
      __m128i dv = _mm_setr_epi16(0, 1, 2, 3, 4, 5, 6, 7);
      const __m128i eight = _mm_set1_epi16(8);
      if (track_right) {
        for (int d = 0; d < D; d += 8, dv = _mm_add_epi16(dv, eight)) {
          const __m128i v = loadu(s + d);
          vidx = _mm_blendv_epi8(vidx, dv, _mm_cmplt_epi16(v, vmin));
          vmin2 = _mm_min_epi16(vmin2, _mm_max_epi16(v, vmin));
          vmin = _mm_min_epi16(v, vmin);
          // Right pixel x - d: keep the smallest sum over the left pixels that map to it.
          const __m128i rm = loadu(rmin + d);
          const __m128i lt = _mm_cmplt_epi16(v, rm);
          storeu(rmin + d, _mm_min_epi16(v, rm));
          storeu(rarg + d, _mm_blendv_epi8(loadu(rarg + d), dv, lt));
        }
      } else {
        for (int d = 0; d < D; d += 8, dv = _mm_add_epi16(dv, eight)) {
          const __m128i v = loadu(s + d);
          vidx = _mm_blendv_epi8(vidx, dv, _mm_cmplt_epi16(v, vmin));
          vmin2 = _mm_min_epi16(vmin2, _mm_max_epi16(v, vmin));
          vmin = _mm_min_epi16(v, vmin);
        }
      }
      {
        const unsigned r = unsigned(_mm_cvtsi128_si32(_mm_minpos_epu16(vmin)));
        alignas(16) std::int16_t idx[8];
        _mm_store_si128(reinterpret_cast<__m128i*>(idx), vidx);
        best_cost = r & 0xFFFF;
        best = idx[r >> 16];
      }
      unsigned second = 0xFFFF;
      if (need_second) {
        // The best beyond best +- 1: those three disparities sit in three different lanes;
        // a lane whose smallest is one of them offers its second smallest instead.
        const __m128i near =
            _mm_or_si128(_mm_or_si128(_mm_cmpeq_epi16(vidx, _mm_set1_epi16(short(best - 1))),
                                      _mm_cmpeq_epi16(vidx, _mm_set1_epi16(short(best)))),
                         _mm_cmpeq_epi16(vidx, _mm_set1_epi16(short(best + 1))));
        second = hmin_u16(_mm_blendv_epi8(vmin, vmin2, near));
      }
#else
      for (int d = 0; d < D; ++d)
        if (s[d] < best_cost) best_cost = s[d], best = d;
      unsigned second = 0xFFFF;
      std::int16_t* rmin = ws.right_min.data() + (W - 1 - x);
      std::int16_t* rarg = ws.right_arg.data() + (W - 1 - x);
      for (int d = 0; d < D; ++d) {
        if (d < best - 1 || d > best + 1) second = std::min<unsigned>(second, s[d]);
        if (track_right && std::int16_t(s[d]) < rmin[d])
          rmin[d] = std::int16_t(s[d]), rarg[d] = std::int16_t(d);
      }
#endif
      ws.best[std::size_t(x)] = std::int16_t(best);
      if (need_second && uniq > 0 && second * unsigned(100 - uniq) < best_cost * 100u) {
        out[x] = -16;
        ws.best[std::size_t(x)] = -1;
        conf[x] = 0;
        return;
      }
      // Sub-pixel offset in full precision (a 1/16 px grid alone is ~0.5 % of depth at
      // 14 px); the 1/16 px copy serves the speckle filter and the left-right check.
      float offset = 0;
      if (subpixel && best > 0 && best < D - 1) {
        const int cm = s[best - 1], cp = s[best + 1];
        // Equiangular (V) fit: census/SGM cost curves are closer to |d - d0| than to a
        // parabola, which pulls sub-pixel estimates towards whole pixels.
        const int denom =
            parabola ? cm + cp - 2 * int(best_cost) : std::max(cm, cp) - int(best_cost);
        if (denom > 0) offset = (parabola ? 0.5f : 0.5f) * float(cm - cp) / float(denom);
      }
      const float df = std::max(float(best) + offset, 0.0f);
      fout[x] = df;
      out[x] = std::int16_t(std::lrint(df * 16.0f));
      conf[x] = !need_second ? 1.0f
                : second > 0 ? float(second - std::min(second, best_cost)) / float(second)
                             : 0.0f;
    };
    // Sweep 2, x descending: R-L, added to the sums in place, then WTA (fused: the sums are in L1).
    if (horizontal) {
      std::fill(ws.horiz[0].begin() + kPad, ws.horiz[0].begin() + kPad + D, 0);
      std::fill(ws.horiz[1].begin() + kPad, ws.horiz[1].begin() + kPad + D, 0);
      horiz_min = 0;
      hp = 0;
      for (int x = W - 1; x >= 0; --x) {
        in[0].prev = ws.horiz[hp].data() + kPad;
        in[0].prev_min = horiz_min;
        in[0].p2 = p2[std::abs(int(img[x]) - int(img[std::min(x + 1, W - 1)]))];
        in[0].out = ws.horiz[hp ^ 1].data() + kPad;
        std::uint16_t* s = ws.sum.data() + std::size_t(x) * D;
        aggregate<1>(in, ws.cost.data() + std::size_t(x) * D, p1, D, s, s, mins);
        horiz_min = mins[0];
        hp ^= 1;
        if (wta) wta_pixel(x);
      }
    } else if (wta) {
      for (int x = 0; x < W; ++x) wta_pixel(x);
    }
    if (output) {
      if (final_pass) {
        if (options_.lr_max_diff >= 0) {
          // Like OpenCV: the sub-pixel left disparity lands between two right pixels; the match
          // is inconsistent only when neither of them points back within the tolerance.
          const int tol = options_.lr_max_diff;
          for (int x = 0; x < W; ++x) {
            const int d16 = out[x];
            if (d16 < 0) continue;
            const int d_lo = d16 >> 4, d_hi = (d16 + 15) >> 4;
            const int x_lo = x - d_lo, x_hi = x - d_hi;
            const auto bad = [&](int xr, int d) {
              if (xr < 0 || xr >= W) return true;
              const int dr = ws.right_arg[std::size_t(W - 1 - xr)];
              return dr < 0 || std::abs(dr - d) > tol;
            };
            ++ws.candidates;
            if (bad(x_lo, d_lo) && bad(x_hi, d_hi))
              out[x] = -16;
            else
              ++ws.lr_consistent;
          }
        }
      } else {
        std::memcpy(volume_.data() + std::size_t(y) * W * D, ws.sum.data(),
                    sizeof(std::uint16_t) * std::size_t(W) * D);
      }
    }
    parity ^= 1;
    first_row = false;
    if (y == last) break;
  }
}

}  // namespace omni
