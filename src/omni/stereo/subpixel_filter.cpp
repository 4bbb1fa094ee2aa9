#include "omni/stereo/subpixel_filter.hpp"

#include <xmmintrin.h>

#include <algorithm>
#include <cmath>

#include "omni/core/error.hpp"

namespace omni {

namespace {

// One pixel's tap: where |v - c| <= tol, sum += add and count += add_count. |v - inf| is inf or
// NaN, and NaN compares false, so invalid centres and neighbours drop out without a branch.
inline void tap(float v, float c, float add, float add_count, float tol, float& sum,
                float& count) {
  if (std::abs(v - c) <= tol) {
    sum += add;
    count += add_count;
  }
}
inline void tap4(__m128 v, __m128 c, __m128 add, __m128 add_count, __m128 tol, __m128& sum,
                 __m128& count) {
  const __m128 near = _mm_cmple_ps(_mm_andnot_ps(_mm_set1_ps(-0.0f), _mm_sub_ps(v, c)), tol);
  sum = _mm_add_ps(sum, _mm_and_ps(near, add));
  count = _mm_add_ps(count, _mm_and_ps(near, add_count));
}

// The horizontal pass of one row: s[x], n[x] = sum and count of the neighbours x - R .. x + R
// (inside the row) within tol of c[x], added in the order dx = -R .. R. The columns whose whole
// window is inside the row 4 at a time in SSE (the same operations in the same order: the same
// bits as the scalar loop; SSE by hand because GCC keeps the float select in a branch).
template <int R>
void row_pass(const float* c, int width, float tol, float* s, float* n) {
  const auto scalar = [&](int x) {
    float sum = 0.0f, count = 0.0f;
    for (int dx = -R; dx <= R; ++dx)
      if (x + dx >= 0 && x + dx < width) tap(c[x + dx], c[x], c[x + dx], 1.0f, tol, sum, count);
    s[x] = sum;
    n[x] = count;
  };
  int x = 0;
  for (; x < std::min(R, width); ++x) scalar(x);
  const __m128 vtol = _mm_set1_ps(tol), one = _mm_set1_ps(1.0f);
  for (; x + 4 <= width - R; x += 4) {
    const __m128 centre = _mm_loadu_ps(c + x);
    __m128 sum = _mm_setzero_ps(), count = _mm_setzero_ps();
    for (int dx = -R; dx <= R; ++dx) {
      const __m128 v = _mm_loadu_ps(c + x + dx);
      tap4(v, centre, v, one, vtol, sum, count);
    }
    _mm_storeu_ps(s + x, sum);
    _mm_storeu_ps(n + x, count);
  }
  for (; x < width; ++x) scalar(x);
}

// The vertical pass of one output row: the rows rows[0 .. k) (value rows v, their row sums and
// counts) whose pixel is within tol of the centre c, then the mean, or c where none is.
void column_pass(const float* const* v, const float* const* rs, const float* const* rc, int k,
                 const float* c, int width, float tol, float* out) {
  const __m128 vtol = _mm_set1_ps(tol), zero = _mm_setzero_ps(), one = _mm_set1_ps(1.0f);
  int x = 0;
  for (; x + 4 <= width; x += 4) {
    const __m128 centre = _mm_loadu_ps(c + x);
    __m128 sum = zero, count = zero;
    for (int i = 0; i < k; ++i)
      tap4(_mm_loadu_ps(v[i] + x), centre, _mm_loadu_ps(rs[i] + x), _mm_loadu_ps(rc[i] + x), vtol,
           sum, count);
    const __m128 any = _mm_cmpgt_ps(count, zero);
    const __m128 mean = _mm_div_ps(sum, _mm_max_ps(count, one));
    _mm_storeu_ps(out + x, _mm_or_ps(_mm_and_ps(any, mean), _mm_andnot_ps(any, centre)));
  }
  for (; x < width; ++x) {
    float sum = 0.0f, count = 0.0f;
    for (int i = 0; i < k; ++i) tap(v[i][x], c[x], rs[i][x], rc[i][x], tol, sum, count);
    out[x] = count > 0.0f ? sum / count : c[x];
  }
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
