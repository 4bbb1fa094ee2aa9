#include "omni/stereo/subpixel_filter.hpp"

#include <xmmintrin.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "omni/core/error.hpp"

namespace omni {

namespace {

// sum[x] += v[x] and count[x] += 1 where |v[x] - c[x]| <= tol, for x in [0, n). Written with
// SSE (4 columns at a time) because GCC keeps the float select in a branch and does not vectorise
// it. |v - inf| is inf or NaN, and NaN compares false, so invalid centres and neighbours drop out
// without a branch.
void add_near(const float* v, const float* c, float* sum, float* count, int n, float tol) {
  const __m128 tolerance = _mm_set1_ps(tol), one = _mm_set1_ps(1.0f);
  const __m128 sign = _mm_set1_ps(-0.0f);
  int x = 0;
  for (; x + 4 <= n; x += 4) {
    const __m128 value = _mm_loadu_ps(v + x);
    const __m128 diff = _mm_andnot_ps(sign, _mm_sub_ps(value, _mm_loadu_ps(c + x)));
    const __m128 near = _mm_cmple_ps(diff, tolerance);
    _mm_storeu_ps(sum + x, _mm_add_ps(_mm_loadu_ps(sum + x), _mm_and_ps(near, value)));
    _mm_storeu_ps(count + x, _mm_add_ps(_mm_loadu_ps(count + x), _mm_and_ps(near, one)));
  }
  for (; x < n; ++x)
    if (std::abs(v[x] - c[x]) <= tol) {
      sum[x] += v[x];
      count[x] += 1.0f;
    }
}

// Per row, one pass over the row for each window offset (clipped at the image's borders); a
// centre without any neighbour within the tolerance (an invalid one) keeps its own value.
template <int R>
void smooth_rows(const cv::Mat& in, cv::Mat& out, int row_begin, int row_end, float tol) {
  const int width = in.cols, height = in.rows;
  const std::size_t columns = std::size_t(width);
  std::vector<float> sum(columns), count(columns);
  for (int y = row_begin; y < row_end; ++y) {
    const float* c = in.ptr<float>(y);
    std::fill(sum.begin(), sum.end(), 0.0f);
    std::fill(count.begin(), count.end(), 0.0f);
    for (int dy = std::max(-R, -y); dy <= std::min(R, height - 1 - y); ++dy)
      for (int dx = -R; dx <= R; ++dx) {
        // Columns x0 .. x1 - 1 have their neighbour x + dx inside the row: shift the row instead.
        const int x0 = std::max(0, -dx), x1 = std::min(width, width - dx);
        add_near(in.ptr<float>(y + dy) + x0 + dx, c + x0, sum.data() + x0, count.data() + x0,
                 x1 - x0, tol);
      }
    float* o = out.ptr<float>(y);
    for (int x = 0; x < width; ++x)
      o[x] = count[std::size_t(x)] > 0.0f ? sum[std::size_t(x)] / count[std::size_t(x)] : c[x];
  }
}

}  // namespace

void smooth_subpixel_rows(const cv::Mat& in, cv::Mat& out, int row_begin, int row_end,
                          const SubpixelFilterOptions& options) {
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
      smooth_rows<1>(in, out, row_begin, row_end, tol);
      break;
    case 2:
      smooth_rows<2>(in, out, row_begin, row_end, tol);
      break;
    default:
      OMNI_CHECK(false) << "radius " << options.radius;
  }
}

}  // namespace omni
