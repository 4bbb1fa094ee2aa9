#include "omni/stereo/photometric_refine.hpp"

#include <xmmintrin.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>

#include "omni/core/error.hpp"

namespace omni {

void PhotometricRefiner::begin(const cv::Mat& left, const cv::Mat& right, cv::Mat& disparity,
                               const PhotometricRefineOptions& options) {
  OMNI_CHECK(left.type() == CV_8UC1 && right.type() == CV_8UC1 && disparity.type() == CV_32FC1 &&
             left.size() == right.size() && left.size() == disparity.size())
      << "two grey images and a float disparity map of one size";
  options_ = options;
  left_ = &left;
  right_ = &right;
  disparity_ = &disparity;
  for (cv::Mat* m : {&grey_[0], &grey_[1], &gradient_[0], &gradient_[1], &weight_, &sum_weight_})
    m->create(left.size(), CV_32FC1);
  terms4_.create(left.size(), CV_32FC4);
  sums4_.create(left.size(), CV_32FC4);
}

// Grey levels as float, smoothed with [1 2 1] / 4 both ways (borders replicated), and their
// central-difference row gradient (0 in the first and last column).
void PhotometricRefiner::prepare(int row_begin, int row_end) {
  const int w = left_->cols, h = left_->rows;
  for (int side = 0; side < 2; ++side) {
    const cv::Mat& src = side == 0 ? *left_ : *right_;
    for (int y = row_begin; y < row_end; ++y) {
      float* grey = grey_[side].ptr<float>(y);
      float* grad = gradient_[side].ptr<float>(y);
      const std::uint8_t* up = src.ptr<std::uint8_t>(std::max(y - 1, 0));
      const std::uint8_t* mid = src.ptr<std::uint8_t>(y);
      const std::uint8_t* down = src.ptr<std::uint8_t>(std::min(y + 1, h - 1));
      float* column = grad;  // the column sums, until the gradient overwrites them
      for (int x = 0; x < w; ++x) column[x] = float(up[x]) + 2.0f * float(mid[x]) + float(down[x]);
      grey[0] = (3.0f * column[0] + column[1]) / 16.0f;
      for (int x = 1; x < w - 1; ++x)
        grey[x] = (column[x - 1] + 2.0f * column[x] + column[x + 1]) / 16.0f;
      grey[w - 1] = (column[w - 2] + 3.0f * column[w - 1]) / 16.0f;
      grad[0] = grad[w - 1] = 0.0f;
      for (int x = 1; x < w - 1; ++x) grad[x] = 0.5f * (grey[x + 1] - grey[x - 1]);
    }
  }
}

// Per pixel with a disparity d: the left image at x + s and the right one at x + s - d, both
// interpolated linearly, with s = frac(d) / 2 so that both samples sit at mirrored fractions and
// are smoothed alike by the interpolation (interpolating the right image alone would blur it more
// than the left one, by an amount that depends on the fraction). Residual e = L - R, G the mean
// of the two gradients.
void PhotometricRefiner::residuals(int row_begin, int row_end) {
  const int w = left_->cols;
  const auto sample = [](const float* row, float pos, int i) {
    const float a = pos - float(i);
    return row[i] + a * (row[i + 1] - row[i]);
  };
  for (int y = row_begin; y < row_end; ++y) {
    const float* lv = grey_[0].ptr<float>(y);
    const float* lg = gradient_[0].ptr<float>(y);
    const float* rv = grey_[1].ptr<float>(y);
    const float* rg = gradient_[1].ptr<float>(y);
    const float* d = disparity_->ptr<float>(y);
    float* t = terms4_.ptr<float>(y);  // 4 floats a pixel
    float* wt = weight_.ptr<float>(y);
    for (int x = 0; x < w; ++x, t += 4) {
      t[0] = t[1] = t[2] = t[3] = wt[x] = 0.0f;
      if (!std::isfinite(d[x])) continue;
      // Disparities are >= 0 and positions left of column 1 are rejected, so int() truncates
      // like floor() wherever it matters.
      const float xl = float(x) + 0.5f * (d[x] - float(int(d[x])));
      const float xr = xl - d[x];
      if (xl < 1.0f || xr < 1.0f) continue;
      const int il = int(xl), ir = int(xr);
      if (il > w - 3 || ir > w - 3) continue;
      const float e = sample(lv, xl, il) - sample(rv, xr, ir);
      const float g = 0.5f * (sample(lg, xl, il) + sample(rg, xr, ir));
      t[0] = g;
      t[1] = g * g;
      t[2] = e;
      t[3] = e * g;
      wt[x] = 1.0f;
    }
  }
}

namespace {

// One row of the fit from the window sums (sums: G, G^2, e, eG a pixel; count: valid pixels),
// applied to d where the pixel is valid, the window has enough pixels and texture, and the step is
// small. SSE 4 pixels at a time (GCC keeps the selects in branches); the same operations in the
// same order as the scalar tail, so both give the same bits.
void fit_row(const float* sums, const float* count, float* d, int n, float min_count,
             float min_var, float max_step) {
  const __m128 inf = _mm_set1_ps(std::numeric_limits<float>::infinity());
  const __m128 sign = _mm_set1_ps(-0.0f), lowest = _mm_set1_ps(min_count);
  const __m128 var = _mm_set1_ps(min_var), step = _mm_set1_ps(max_step);
  int x = 0;
  for (; x + 4 <= n; x += 4) {
    __m128 sg = _mm_loadu_ps(sums + 4 * x), sgg = _mm_loadu_ps(sums + 4 * x + 4);
    __m128 se = _mm_loadu_ps(sums + 4 * x + 8), seg = _mm_loadu_ps(sums + 4 * x + 12);
    _MM_TRANSPOSE4_PS(sg, sgg, se, seg);
    const __m128 k = _mm_loadu_ps(count + x), disparity = _mm_loadu_ps(d + x);
    const __m128 den = _mm_sub_ps(_mm_mul_ps(k, sgg), _mm_mul_ps(sg, sg));
    const __m128 num = _mm_sub_ps(_mm_mul_ps(k, seg), _mm_mul_ps(sg, se));
    const __m128 delta = _mm_div_ps(_mm_xor_ps(num, sign), den);
    const __m128 ok = _mm_and_ps(
        _mm_and_ps(_mm_cmplt_ps(disparity, inf), _mm_cmpge_ps(k, lowest)),
        _mm_and_ps(_mm_cmpgt_ps(den, _mm_mul_ps(_mm_mul_ps(var, k), k)),
                   _mm_cmple_ps(_mm_andnot_ps(sign, delta), step)));
    _mm_storeu_ps(d + x, _mm_or_ps(_mm_and_ps(ok, _mm_add_ps(disparity, delta)),
                                   _mm_andnot_ps(ok, disparity)));
  }
  for (; x < n; ++x) {
    const float* s = sums + 4 * x;
    if (!std::isfinite(d[x]) || count[x] < min_count) continue;
    const float den = count[x] * s[1] - s[0] * s[0];
    if (!(den > min_var * count[x] * count[x])) continue;  // den / n^2: the gradient's variance
    const float delta = -(count[x] * s[3] - s[0] * s[2]) / den;
    if (std::abs(delta) <= max_step) d[x] += delta;
  }
}

}  // namespace

// The window's least-squares fit of e = -delta G + b (b: grey-level offset between the cameras):
// delta = -(N sum eG - sum G sum e) / (N sum G^2 - (sum G)^2).
void PhotometricRefiner::apply(int row_begin, int row_end) {
  const int k = options_.window_px;
  // Box sums over this block's rows; rows beyond the block come from the whole map (a ROI's
  // border), zero beyond the image.
  cv::boxFilter(terms4_.rowRange(row_begin, row_end), sums4_.rowRange(row_begin, row_end), -1,
                cv::Size(k, k), cv::Point(-1, -1), false, cv::BORDER_CONSTANT);
  cv::boxFilter(weight_.rowRange(row_begin, row_end), sum_weight_.rowRange(row_begin, row_end), -1,
                cv::Size(k, k), cv::Point(-1, -1), false, cv::BORDER_CONSTANT);
  const float min_count = 0.5f * float(k * k);
  const float min_var = float(options_.min_gradient_var), max_step = float(options_.max_step_px);
  for (int y = row_begin; y < row_end; ++y)
    fit_row(sums4_.ptr<float>(y), sum_weight_.ptr<float>(y), disparity_->ptr<float>(y),
            disparity_->cols, min_count, min_var, max_step);
}

}  // namespace omni
