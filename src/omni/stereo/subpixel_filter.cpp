#include "omni/stereo/subpixel_filter.hpp"

#include <immintrin.h>

#include <algorithm>
#include <atomic>
#include <cmath>

#include "omni/core/error.hpp"

// The SIMD policies return vectors by value and are always inlined into the AVX2 functions, so
// GCC's note that __m256 returns change the ABI without AVX does not apply.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wpsabi"
#endif

namespace omni {

namespace {

std::atomic<bool> use_avx2{true};  // subpixel_detail::set_use_avx2 (tests)

// One pixel's tap: where |v - c| <= tol, sum += add and count += add_count. |v - inf| is inf or
// NaN, and NaN compares false, so invalid centres and neighbours drop out without a branch.
inline void tap(float v, float c, float add, float add_count, float tol, float& sum,
                float& count) {
  if (std::abs(v - c) <= tol) {
    sum += add;
    count += add_count;
  }
}

// 4 (SSE) or 8 (AVX2) lanes of float.
struct Sse {
  static constexpr int kLanes = 4;
  using V = __m128;
  static V load(const float* p) { return _mm_loadu_ps(p); }
  static void store(float* p, V v) { _mm_storeu_ps(p, v); }
  static V set1(float x) { return _mm_set1_ps(x); }
  static V zero() { return _mm_setzero_ps(); }
  static V add(V a, V b) { return _mm_add_ps(a, b); }
  static V sub(V a, V b) { return _mm_sub_ps(a, b); }
  static V div(V a, V b) { return _mm_div_ps(a, b); }
  static V max(V a, V b) { return _mm_max_ps(a, b); }
  static V and_(V a, V b) { return _mm_and_ps(a, b); }
  static V andnot(V a, V b) { return _mm_andnot_ps(a, b); }
  static V or_(V a, V b) { return _mm_or_ps(a, b); }
  static V le(V a, V b) { return _mm_cmple_ps(a, b); }
  static V gt(V a, V b) { return _mm_cmpgt_ps(a, b); }
};

// The horizontal pass of one row: s[x], n[x] = sum and count of the neighbours x - R .. x + R
// (inside the row) within tol of c[x], added in the order dx = -R .. R. The columns whose whole
// window is inside the row 4 at a time in SSE (the same operations in the same order: the same
// bits as the scalar loop; SSE by hand because GCC keeps the float select in a branch).
template <class P, int R>
[[gnu::always_inline]] inline void row_pass_simd(const float* c, int width, float tol, float* s,
                                                 float* n) {
  using V = typename P::V;
  const auto scalar = [&](int x) {
    float sum = 0.0f, count = 0.0f;
    for (int dx = -R; dx <= R; ++dx)
      if (x + dx >= 0 && x + dx < width) tap(c[x + dx], c[x], c[x + dx], 1.0f, tol, sum, count);
    s[x] = sum;
    n[x] = count;
  };
  int x = 0;
  for (; x < std::min(R, width); ++x) scalar(x);
  const V vtol = P::set1(tol), one = P::set1(1.0f);
  for (; x + P::kLanes <= width - R; x += P::kLanes) {
    const V centre = P::load(c + x);
    V sum = P::zero(), count = P::zero();
    for (int dx = -R; dx <= R; ++dx) {
      const V v = P::load(c + x + dx);
      const V near = P::le(P::andnot(P::set1(-0.0f), P::sub(v, centre)), vtol);
      sum = P::add(sum, P::and_(near, v));
      count = P::add(count, P::and_(near, one));
    }
    P::store(s + x, sum);
    P::store(n + x, count);
  }
  for (; x < width; ++x) scalar(x);
}

// The vertical pass of one output row: the rows rows[0 .. k) (value rows v, their row sums and
// counts) whose pixel is within tol of the centre c, then the mean, or c where none is.
template <class P>
[[gnu::always_inline]] inline void column_pass_simd(const float* const* v, const float* const* rs,
                                                    const float* const* rc, int k, const float* c,
                                                    int width, float tol, float* out) {
  using V = typename P::V;
  const V vtol = P::set1(tol), zero = P::zero(), one = P::set1(1.0f);
  int x = 0;
  for (; x + P::kLanes <= width; x += P::kLanes) {
    const V centre = P::load(c + x);
    V sum = zero, count = zero;
    for (int i = 0; i < k; ++i) {
      const V near = P::le(P::andnot(P::set1(-0.0f), P::sub(P::load(v[i] + x), centre)), vtol);
      sum = P::add(sum, P::and_(near, P::load(rs[i] + x)));
      count = P::add(count, P::and_(near, P::load(rc[i] + x)));
    }
    const V any = P::gt(count, zero);
    const V mean = P::div(sum, P::max(count, one));
    P::store(out + x, P::or_(P::and_(any, mean), P::andnot(any, centre)));
  }
  for (; x < width; ++x) {
    float sum = 0.0f, count = 0.0f;
    for (int i = 0; i < k; ++i) tap(v[i][x], c[x], rs[i][x], rc[i][x], tol, sum, count);
    out[x] = count > 0.0f ? sum / count : c[x];
  }
}

#if defined(__GNUC__) || defined(__clang__)
#pragma GCC push_options
#pragma GCC target("avx2")
struct Avx2 {
  static constexpr int kLanes = 8;
  using V = __m256;
  static V load(const float* p) { return _mm256_loadu_ps(p); }
  static void store(float* p, V v) { _mm256_storeu_ps(p, v); }
  static V set1(float x) { return _mm256_set1_ps(x); }
  static V zero() { return _mm256_setzero_ps(); }
  static V add(V a, V b) { return _mm256_add_ps(a, b); }
  static V sub(V a, V b) { return _mm256_sub_ps(a, b); }
  static V div(V a, V b) { return _mm256_div_ps(a, b); }
  static V max(V a, V b) { return _mm256_max_ps(a, b); }
  static V and_(V a, V b) { return _mm256_and_ps(a, b); }
  static V andnot(V a, V b) { return _mm256_andnot_ps(a, b); }
  static V or_(V a, V b) { return _mm256_or_ps(a, b); }
  static V le(V a, V b) { return _mm256_cmp_ps(a, b, _CMP_LE_OQ); }
  static V gt(V a, V b) { return _mm256_cmp_ps(a, b, _CMP_GT_OQ); }
};
template <int R>
void row_pass_avx2(const float* c, int width, float tol, float* s, float* n) {
  row_pass_simd<Avx2, R>(c, width, tol, s, n);
}
void column_pass_avx2(const float* const* v, const float* const* rs, const float* const* rc,
                      int k, const float* c, int width, float tol, float* out) {
  column_pass_simd<Avx2>(v, rs, rc, k, c, width, tol, out);
}
#pragma GCC pop_options
bool has_avx2() {
  static const bool ok = __builtin_cpu_supports("avx2");
  return ok;
}
#else
template <int R>
void row_pass_avx2(const float* c, int width, float tol, float* s, float* n) {
  row_pass_simd<Sse, R>(c, width, tol, s, n);
}
void column_pass_avx2(const float* const* v, const float* const* rs, const float* const* rc,
                      int k, const float* c, int width, float tol, float* out) {
  column_pass_simd<Sse>(v, rs, rc, k, c, width, tol, out);
}
bool has_avx2() { return false; }
#endif

// The passes with 8 lanes where the CPU has AVX2 (the same operations per lane: the same bits).
template <int R>
void row_pass(const float* c, int width, float tol, float* s, float* n) {
  if (has_avx2() && use_avx2)
    row_pass_avx2<R>(c, width, tol, s, n);
  else
    row_pass_simd<Sse, R>(c, width, tol, s, n);
}
void column_pass(const float* const* v, const float* const* rs, const float* const* rc, int k,
                 const float* c, int width, float tol, float* out) {
  if (has_avx2() && use_avx2)
    column_pass_avx2(v, rs, rc, k, c, width, tol, out);
  else
    column_pass_simd<Sse>(v, rs, rc, k, c, width, tol, out);
}

// Separable: first each row's neighbours within the tolerance of their own row's centre (x - R ..
// x + R), then the rows y - R .. y + R whose centre column is within the tolerance of the output
// pixel, weighted by their counts (10 comparisons a pixel instead of 25 for 5x5). Each pass is one
// loop over the row with all taps in registers.
template <int R>
void smooth_rows(const cv::Mat& in, cv::Mat& out, int row_begin, int row_end, float tol,
                 SubpixelFilterScratch& scratch) {
  const int width = in.cols, height = in.rows;
  const int first = std::max(0, row_begin - R), last = std::min(height, row_end + R);
  scratch.row_sum.create(last - first, width, CV_32FC1);
  scratch.row_count.create(last - first, width, CV_32FC1);
  for (int y = first; y < last; ++y)
    row_pass<R>(in.ptr<float>(y), width, tol, scratch.row_sum.ptr<float>(y - first),
                scratch.row_count.ptr<float>(y - first));
  for (int y = row_begin; y < row_end; ++y) {
    const float* v[2 * R + 1];
    const float* rs[2 * R + 1];
    const float* rc[2 * R + 1];
    int k = 0;
    for (int dy = std::max(-R, -y); dy <= std::min(R, height - 1 - y); ++dy, ++k) {
      v[k] = in.ptr<float>(y + dy);
      rs[k] = scratch.row_sum.ptr<float>(y + dy - first);
      rc[k] = scratch.row_count.ptr<float>(y + dy - first);
    }
    column_pass(v, rs, rc, k, in.ptr<float>(y), width, tol, out.ptr<float>(y));
  }
}

}  // namespace

namespace subpixel_detail {
void set_use_avx2(bool on) { use_avx2 = on; }
}  // namespace subpixel_detail

void smooth_subpixel_rows(const cv::Mat& in, cv::Mat& out, int row_begin, int row_end,
                          const SubpixelFilterOptions& options,
                          SubpixelFilterScratch& scratch) {
  OMNI_CHECK(in.type() == CV_32FC1 && out.type() == CV_32FC1 && in.size() == out.size() &&
             in.data != out.data)
      << "two float disparity maps of one size";
  OMNI_CHECK(row_begin >= 0 && row_begin <= row_end && row_end <= in.rows) << "rows in the map";
  const float tol = float(options.tolerance_px);
  switch (options.radius) {
    case 0:
      in.rowRange(row_begin, row_end).copyTo(out.rowRange(row_begin, row_end));
      break;
    case 1:
      smooth_rows<1>(in, out, row_begin, row_end, tol, scratch);
      break;
    case 2:
      smooth_rows<2>(in, out, row_begin, row_end, tol, scratch);
      break;
    default:
      OMNI_CHECK(false) << "radius " << options.radius;
  }
}

}  // namespace omni
