#include "omni/stereo/subpixel_filter.hpp"

#include <xmmintrin.h>

#include <algorithm>
#include <cmath>

#include "omni/core/error.hpp"

namespace omni {

namespace {

// sum[x] += add_sum[x] and count[x] += add_count[x] where |v[x] - c[x]| <= tol, for x in [0, n).
// Written with SSE (4 columns at a time) because GCC keeps the float select in a branch and does
// not vectorise it. |v - inf| is inf or NaN, and NaN compares false, so invalid centres and
// neighbours drop out without a branch.
void add_near(const float* v, const float* c, const float* add_sum, const float* add_count,
              float* sum, float* count, int n, float tol) {
  const __m128 tolerance = _mm_set1_ps(tol), sign = _mm_set1_ps(-0.0f);
  int x = 0;
  for (; x + 4 <= n; x += 4) {
    const __m128 diff = _mm_andnot_ps(sign, _mm_sub_ps(_mm_loadu_ps(v + x), _mm_loadu_ps(c + x)));
    const __m128 near = _mm_cmple_ps(diff, tolerance);
    _mm_storeu_ps(sum + x, _mm_add_ps(_mm_loadu_ps(sum + x), _mm_and_ps(near, _mm_loadu_ps(add_sum + x))));
    _mm_storeu_ps(count + x,
                  _mm_add_ps(_mm_loadu_ps(count + x), _mm_and_ps(near, _mm_loadu_ps(add_count + x))));
  }
  for (; x < n; ++x)
    if (std::abs(v[x] - c[x]) <= tol) {
      sum[x] += add_sum[x];
      count[x] += add_count[x];
    }
}

// out[x] = sum[x] / count[x], or c[x] where count[x] is 0 (SSE, as add_near).
void mean_or_centre(const float* sum, const float* count, const float* c, float* out, int n) {
  const __m128 zero = _mm_setzero_ps();
  int x = 0;
  for (; x + 4 <= n; x += 4) {
    const __m128 k = _mm_loadu_ps(count + x);
    const __m128 any = _mm_cmpgt_ps(k, zero);
    const __m128 mean = _mm_div_ps(_mm_loadu_ps(sum + x), _mm_max_ps(k, _mm_set1_ps(1.0f)));
    _mm_storeu_ps(out + x, _mm_or_ps(_mm_and_ps(any, mean), _mm_andnot_ps(any, _mm_loadu_ps(c + x))));
  }
  for (; x < n; ++x) out[x] = count[x] > 0.0f ? sum[x] / count[x] : c[x];
}

// Separable: first each row's neighbours within the tolerance of their own row's centre (x - R ..
// x + R), then the rows y - R .. y + R whose centre column is within the tolerance of the output
// pixel, weighted by their counts (10 comparisons a pixel instead of 25 for 5x5).
template <int R>
void smooth_rows(const cv::Mat& in, cv::Mat& out, int row_begin, int row_end, float tol,
                 SubpixelFilterScratch& scratch) {
  const int width = in.cols, height = in.rows;
  const int first = std::max(0, row_begin - R), last = std::min(height, row_end + R);
  scratch.row_sum.create(last - first, width, CV_32FC1);
  scratch.row_count.create(last - first, width, CV_32FC1);
  scratch.row_sum.setTo(0.0f);
  scratch.row_count.setTo(0.0f);
  scratch.ones.create(1, width, CV_32FC1);
  scratch.ones.setTo(1.0f);
  const float* ones = scratch.ones.ptr<float>();
  for (int y = first; y < last; ++y) {
    const float* c = in.ptr<float>(y);
    float* s = scratch.row_sum.ptr<float>(y - first);
    float* n = scratch.row_count.ptr<float>(y - first);
    for (int dx = -R; dx <= R; ++dx) {
      // Columns x0 .. x1 - 1 have their neighbour x + dx inside the row.
      const int x0 = std::max(0, -dx), x1 = std::min(width, width - dx);
      add_near(c + x0 + dx, c + x0, c + x0 + dx, ones, s + x0, n + x0, x1 - x0, tol);
    }
  }
  scratch.sum.create(1, width, CV_32FC1);
  scratch.count.create(1, width, CV_32FC1);
  float* sum = scratch.sum.ptr<float>();
  float* count = scratch.count.ptr<float>();
  for (int y = row_begin; y < row_end; ++y) {
    const float* c = in.ptr<float>(y);
    std::fill(sum, sum + width, 0.0f);
    std::fill(count, count + width, 0.0f);
    for (int dy = std::max(-R, -y); dy <= std::min(R, height - 1 - y); ++dy)
      add_near(in.ptr<float>(y + dy), c, scratch.row_sum.ptr<float>(y + dy - first),
               scratch.row_count.ptr<float>(y + dy - first), sum, count, width, tol);
    mean_or_centre(sum, count, c, out.ptr<float>(y), width);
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
