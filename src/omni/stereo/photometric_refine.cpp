#include "omni/stereo/photometric_refine.hpp"

#include <smmintrin.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "omni/core/error.hpp"

namespace omni {

void PhotometricRefiner::begin(const cv::Mat& left, const cv::Mat& right, cv::Mat& disparity,
                               const PhotometricRefineOptions& options) {
  OMNI_CHECK(left.type() == CV_8UC1 && right.type() == CV_8UC1 && disparity.type() == CV_32FC1 &&
             left.size() == right.size() && left.size() == disparity.size())
      << "two grey images and a float disparity map of one size";
  OMNI_CHECK(left.cols >= 4) << "at least 4 columns";
  options_ = options;
  left_ = &left;
  right_ = &right;
  disparity_ = &disparity;
  terms4_.create(left.size(), CV_32FC4);
  weight_.create(left.size(), CV_32FC1);
}

namespace photometric_detail {

void pack_row(const cv::Mat& src, int y, float* scratch, float* packed) {
  const int w = src.cols, h = src.rows;
  float* column = scratch;
  float* grey = scratch + w;
  float* grad = scratch + 2 * w;
  const std::uint8_t* up = src.ptr<std::uint8_t>(std::max(y - 1, 0));
  const std::uint8_t* mid = src.ptr<std::uint8_t>(y);
  const std::uint8_t* down = src.ptr<std::uint8_t>(std::min(y + 1, h - 1));
  for (int x = 0; x < w; ++x) column[x] = float(up[x]) + 2.0f * float(mid[x]) + float(down[x]);
  grey[0] = (3.0f * column[0] + column[1]) / 16.0f;
  for (int x = 1; x < w - 1; ++x)
    grey[x] = (column[x - 1] + 2.0f * column[x] + column[x + 1]) / 16.0f;
  grey[w - 1] = (column[w - 2] + 3.0f * column[w - 1]) / 16.0f;
  grad[0] = grad[w - 1] = 0.0f;
  for (int x = 1; x < w - 1; ++x) grad[x] = 0.5f * (grey[x + 1] - grey[x - 1]);
  for (int x = 0; x < w - 1; ++x) {
    packed[4 * x] = grey[x];
    packed[4 * x + 1] = grey[x + 1] - grey[x];
    packed[4 * x + 2] = grad[x];
    packed[4 * x + 3] = grad[x + 1] - grad[x];
  }
  packed[4 * (w - 1)] = grey[w - 1];
  packed[4 * (w - 1) + 1] = 0.0f;
  packed[4 * (w - 1) + 2] = grad[w - 1];
  packed[4 * (w - 1) + 3] = 0.0f;
}

// Per pixel with a disparity d: the left image at x + s and the right one at x + s - d, both
// interpolated linearly, with s = frac(d) / 2 so that both samples sit at mirrored fractions and
// are smoothed alike by the interpolation (interpolating the right image alone would blur it more
// than the left one, by an amount that depends on the fraction). Residual e = L - R, G the mean
// of the two gradients.
void terms_row_scalar(const float* pl, const float* pr, const float* d, int w, float* t,
                      float* wt) {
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
    const float al = xl - float(il), ar = xr - float(ir);
    const float* a = pl + 4 * il;
    const float* b = pr + 4 * ir;
    const float e = (a[0] + al * a[1]) - (b[0] + ar * b[1]);
    const float g = 0.5f * ((a[2] + al * a[3]) + (b[2] + ar * b[3]));
    t[0] = g;
    t[1] = g * g;
    t[2] = e;
    t[3] = e * g;
    wt[x] = 1.0f;
  }
}

// 4 pixels at a time: positions and masks in SSE, each pixel's two packed samples loaded as one
// vector and transposed, so the 4 interpolations are 4-wide too.
void terms_row(const float* pl, const float* pr, const float* d, int w, float* t, float* wt) {
  const __m128 inf = _mm_set1_ps(std::numeric_limits<float>::infinity());
  const __m128 sign = _mm_set1_ps(-0.0f), half = _mm_set1_ps(0.5f), one = _mm_set1_ps(1.0f);
  const __m128i last = _mm_set1_epi32(w - 3), safe = _mm_set1_epi32(1);
  int x = 0;
  for (; x + 4 <= w; x += 4) {
    const __m128 dv = _mm_loadu_ps(d + x);
    const __m128 finite = _mm_cmplt_ps(_mm_andnot_ps(sign, dv), inf);
    const __m128 ds = _mm_and_ps(finite, dv);  // 0 where invalid: no conversion of inf
    const __m128 fx = _mm_add_ps(_mm_set1_ps(float(x)), _mm_setr_ps(0.0f, 1.0f, 2.0f, 3.0f));
    const __m128 xl = _mm_add_ps(
        fx, _mm_mul_ps(half, _mm_sub_ps(ds, _mm_cvtepi32_ps(_mm_cvttps_epi32(ds)))));
    const __m128 xr = _mm_sub_ps(xl, ds);
    __m128 ok = _mm_and_ps(finite, _mm_and_ps(_mm_cmpge_ps(xl, one), _mm_cmpge_ps(xr, one)));
    // Lanes already rejected convert 1 (a safe index) instead of their positions.
    __m128i il = _mm_cvttps_epi32(_mm_or_ps(_mm_and_ps(ok, xl), _mm_andnot_ps(ok, one)));
    __m128i ir = _mm_cvttps_epi32(_mm_or_ps(_mm_and_ps(ok, xr), _mm_andnot_ps(ok, one)));
    const __m128i beyond = _mm_or_si128(_mm_cmpgt_epi32(il, last), _mm_cmpgt_epi32(ir, last));
    ok = _mm_andnot_ps(_mm_castsi128_ps(beyond), ok);
    il = _mm_blendv_epi8(safe, il, _mm_castps_si128(ok));
    ir = _mm_blendv_epi8(safe, ir, _mm_castps_si128(ok));
    const __m128 al = _mm_sub_ps(xl, _mm_cvtepi32_ps(il));
    const __m128 ar = _mm_sub_ps(xr, _mm_cvtepi32_ps(ir));
    alignas(16) int li[4], ri[4];
    _mm_store_si128(reinterpret_cast<__m128i*>(li), il);
    _mm_store_si128(reinterpret_cast<__m128i*>(ri), ir);
    __m128 lv = _mm_loadu_ps(pl + 4 * li[0]), ldv = _mm_loadu_ps(pl + 4 * li[1]);
    __m128 lg = _mm_loadu_ps(pl + 4 * li[2]), ldg = _mm_loadu_ps(pl + 4 * li[3]);
    _MM_TRANSPOSE4_PS(lv, ldv, lg, ldg);
    __m128 rv = _mm_loadu_ps(pr + 4 * ri[0]), rdv = _mm_loadu_ps(pr + 4 * ri[1]);
    __m128 rg = _mm_loadu_ps(pr + 4 * ri[2]), rdg = _mm_loadu_ps(pr + 4 * ri[3]);
    _MM_TRANSPOSE4_PS(rv, rdv, rg, rdg);
    const __m128 e = _mm_and_ps(
        ok, _mm_sub_ps(_mm_add_ps(lv, _mm_mul_ps(al, ldv)), _mm_add_ps(rv, _mm_mul_ps(ar, rdv))));
    const __m128 g = _mm_and_ps(
        ok, _mm_mul_ps(half, _mm_add_ps(_mm_add_ps(lg, _mm_mul_ps(al, ldg)),
                                        _mm_add_ps(rg, _mm_mul_ps(ar, rdg)))));
    __m128 t0 = g, t1 = _mm_mul_ps(g, g), t2 = e, t3 = _mm_mul_ps(e, g);
    _MM_TRANSPOSE4_PS(t0, t1, t2, t3);  // back to 4 floats a pixel
    _mm_storeu_ps(t + 4 * x, t0);
    _mm_storeu_ps(t + 4 * x + 4, t1);
    _mm_storeu_ps(t + 4 * x + 8, t2);
    _mm_storeu_ps(t + 4 * x + 12, t3);
    _mm_storeu_ps(wt + x, _mm_and_ps(ok, one));
  }
  // The tail: the reference on the last pixels (positions and bounds are absolute).
  if (x < w) {
    thread_local std::vector<float> tail_t, tail_w;
    tail_t.assign(std::size_t(4 * w), 0.0f);
    tail_w.assign(std::size_t(w), 0.0f);
    terms_row_scalar(pl, pr, d, w, tail_t.data(), tail_w.data());
    std::copy(tail_t.begin() + 4 * x, tail_t.end(), t + 4 * x);
    std::copy(tail_w.begin() + x, tail_w.end(), wt + x);
  }
}

}  // namespace photometric_detail

void PhotometricRefiner::terms(int row_begin, int row_end) {
  const int w = left_->cols;
  thread_local std::vector<float> scratch, packed_left, packed_right;
  scratch.resize(std::size_t(3 * w));
  packed_left.resize(std::size_t(4 * w));
  packed_right.resize(std::size_t(4 * w));
  for (int y = row_begin; y < row_end; ++y) {
    photometric_detail::pack_row(*left_, y, scratch.data(), packed_left.data());
    photometric_detail::pack_row(*right_, y, scratch.data(), packed_right.data());
    photometric_detail::terms_row(packed_left.data(), packed_right.data(),
                                  disparity_->ptr<float>(y), w, terms4_.ptr<float>(y),
                                  weight_.ptr<float>(y));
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
// delta = -(N sum eG - sum G sum e) / (N sum G^2 - (sum G)^2). Window sums (zero beyond the
// image): a running sum over the rows per column (the 5 terms of the column's window), then a
// running sum of those along the row, 4 terms in one SSE register.
void PhotometricRefiner::apply(int row_begin, int row_end) {
  const int w = disparity_->cols, h = disparity_->rows, r = options_.window_px / 2;
  // Column sums with r zero columns on both sides, so the running sum along the row needs no
  // tests at the borders.
  thread_local std::vector<float> col4_buf, colw_buf, sum4_buf, sumw_buf;
  col4_buf.assign(std::size_t(4 * (w + 2 * r)), 0.0f);
  colw_buf.assign(std::size_t(w + 2 * r), 0.0f);
  sum4_buf.resize(std::size_t(4 * w));
  sumw_buf.resize(std::size_t(w));
  float* const col4 = col4_buf.data() + 4 * r;
  float* const colw = colw_buf.data() + r;
  float* const sum4 = sum4_buf.data();
  float* const sumw = sumw_buf.data();
  // col += row `in` - row `out` (either may be -1: none).
  const auto update = [&](int in, int out) {
    const float* ti = in >= 0 ? terms4_.ptr<float>(in) : nullptr;
    const float* to = out >= 0 ? terms4_.ptr<float>(out) : nullptr;
    const float* wi = in >= 0 ? weight_.ptr<float>(in) : nullptr;
    const float* wo = out >= 0 ? weight_.ptr<float>(out) : nullptr;
    if (ti && to) {
      for (int i = 0; i < 4 * w; ++i) col4[i] += ti[i] - to[i];
      for (int x = 0; x < w; ++x) colw[x] += wi[x] - wo[x];
    } else if (ti) {
      for (int i = 0; i < 4 * w; ++i) col4[i] += ti[i];
      for (int x = 0; x < w; ++x) colw[x] += wi[x];
    } else if (to) {
      for (int i = 0; i < 4 * w; ++i) col4[i] -= to[i];
      for (int x = 0; x < w; ++x) colw[x] -= wo[x];
    }
  };
  for (int y = std::max(0, row_begin - r); y < std::min(h, row_begin + r); ++y) update(y, -1);
  const float min_count = 0.5f * float(options_.window_px * options_.window_px);
  const float min_var = float(options_.min_gradient_var), max_step = float(options_.max_step_px);
  for (int y = row_begin; y < row_end; ++y) {
    // Rows y - r .. y + r: add row y + r, drop row y - r - 1.
    update(y + r < h ? y + r : -1, y > row_begin && y - r - 1 >= 0 ? y - r - 1 : -1);
    __m128 s = _mm_setzero_ps();
    float sw = 0.0f;
    for (int x = -r; x < r; ++x) {
      s = _mm_add_ps(s, _mm_loadu_ps(col4 + 4 * x));
      sw += colw[x];
    }
    for (int x = 0; x < w; ++x) {
      s = _mm_add_ps(s, _mm_loadu_ps(col4 + 4 * (x + r)));
      sw += colw[x + r];
      _mm_storeu_ps(sum4 + 4 * x, s);
      sumw[x] = sw;
      s = _mm_sub_ps(s, _mm_loadu_ps(col4 + 4 * (x - r)));
      sw -= colw[x - r];
    }
    fit_row(sum4, sumw, disparity_->ptr<float>(y), w, min_count, min_var, max_step);
  }
}

}  // namespace omni
