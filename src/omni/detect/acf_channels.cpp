#include "omni/detect/acf_channels.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <opencv2/imgproc.hpp>

#include "omni/core/error.hpp"
#include "omni/core/thread_pool.hpp"

#if defined(__SSE4_1__) && !defined(OMNI_ACF_FORCE_SCALAR)
#include <immintrin.h>
#define OMNI_ACF_SSE 1
#else
#define OMNI_ACF_SSE 0
#endif

namespace omni {

void AcfOptions::check() const {
  require(shrink >= 1 && shrink <= 16, "shrink", "px in [1, 16]");
  require(smooth_radius >= 0 && smooth_radius <= 8, "smooth_radius", "px in [0, 8]");
  require(norm_radius >= 0 && norm_radius <= 16, "norm_radius", "px in [0, 16]");
  require(norm_const > 0 && std::isfinite(norm_const), "norm_const", "a number > 0");
  require(cell_smooth_radius >= 0 && cell_smooth_radius <= 4, "cell_smooth_radius",
          "cells in [0, 4]");
}

const std::vector<std::string>& acf_channel_kinds() {
  static const std::vector<std::string> kinds = {
      "gray",          "gradient_magnitude", "orientation_0", "orientation_1",
      "orientation_2", "orientation_3",      "orientation_4", "orientation_5"};
  return kinds;
}

int acf_image_size(double scale, int shrink, int base_size) {
  if (!(scale > 0) || !std::isfinite(scale) || shrink < 1)
    throw Error("", "scale", "a scale > 0", std::to_string(scale));
  const int size = int(std::lround(base_size * scale / shrink)) * shrink;
  if (size < 2 * shrink || size > 16384)
    throw Error("", "scale", "a scale giving 2 to 16384 / shrink cells a side",
                std::to_string(scale));
  return size;
}

void acf_input_image(const cv::Mat& image, int size, cv::Mat& out) {
  if (image.empty()) throw Error("", "image", "a non-empty image");
  if (image.depth() != CV_8U) throw Error("", "image", "an 8-bit image (gray, BGR or BGRA)");
  cv::Mat gray;
  switch (image.channels()) {
    case 1:
      gray = image;
      break;
    case 3:
      cv::cvtColor(image, gray, cv::COLOR_BGR2GRAY);
      break;
    case 4:
      cv::cvtColor(image, gray, cv::COLOR_BGRA2GRAY);
      break;
    default:
      throw Error("", "image", "1, 3 or 4 channels");
  }
  if (gray.cols == size && gray.rows == size) {
    gray.copyTo(out);
    return;
  }
  const bool shrinking = gray.cols >= size && gray.rows >= size;
  cv::resize(gray, out, {size, size}, 0, 0, shrinking ? cv::INTER_AREA : cv::INTER_LINEAR);
}

namespace {

// ACF's triangle filter of radius r: [1 2 .. r+1 .. 2 1] / (r+1)^2, times gain.
cv::Mat triangle_kernel(int r, double gain) {
  cv::Mat k(2 * r + 1, 1, CV_32F);
  const double norm = gain / double((r + 1) * (r + 1));
  for (int i = -r; i <= r; ++i) k.at<float>(i + r) = float((r + 1 - std::abs(i)) * norm);
  return k;
}

// Runs fn(begin, end) over [0, n) on the pool, or inline.
template <class Fn>
void for_rows(ThreadPool* pool, int n, Fn&& fn) {
  if (pool && pool->size() > 1) {
    pool->parallel_for(0, std::size_t(n),
                       [&](std::size_t b, std::size_t e) { fn(int(b), int(e)); });
  } else {
    fn(0, n);
  }
}

// Orientation bin boundaries k pi / 6, k = 1..5: pixel (gx, gy) folded into gy >= 0 has
// orientation >= k pi/6 iff gy cos - gx sin >= 0. 90 degrees exactly: cos 0, sin 1.
constexpr int kOrients = 6;
struct Boundaries {
  float c[kOrients - 1], s[kOrients - 1];
  Boundaries() {
    for (int k = 1; k < kOrients; ++k) {
      const double a = k * std::numbers::pi / kOrients;
      c[k - 1] = k * 2 == kOrients ? 0.0f : float(std::cos(a));
      s[k - 1] = k * 2 == kOrients ? 1.0f : float(std::sin(a));
    }
  }
};
const Boundaries& boundaries() {
  static const Boundaries b;
  return b;
}

inline int orientation_bin(float gx, float gy, const Boundaries& b) {
  if (gy < 0 || (gy == 0 && gx < 0)) {
    gx = -gx;
    gy = -gy;
  }
  int bin = 0;
  for (int k = 0; k < kOrients - 1; ++k) bin += gy * b.c[k] - gx * b.s[k] >= 0 ? 1 : 0;
  return bin;
}

// Unnormalised magnitude of pixel rows [y0, y1); p: the smoothed image with a 1-px replicated
// border.
void magnitude_rows(const cv::Mat& p, cv::Mat& mag, int y0, int y1) {
  const int w = mag.cols;
  for (int y = y0; y < y1; ++y) {
    const float* pc = p.ptr<float>(y + 1) + 1;
    const float* pu = p.ptr<float>(y) + 1;
    const float* pd = p.ptr<float>(y + 2) + 1;
    float* m = mag.ptr<float>(y);
    int x = 0;
#if OMNI_ACF_SSE
    const __m128 half = _mm_set1_ps(0.5f);
    for (; x + 4 <= w; x += 4) {
      const __m128 gx =
          _mm_mul_ps(_mm_sub_ps(_mm_loadu_ps(pc + x + 1), _mm_loadu_ps(pc + x - 1)), half);
      const __m128 gy = _mm_mul_ps(_mm_sub_ps(_mm_loadu_ps(pd + x), _mm_loadu_ps(pu + x)), half);
      _mm_storeu_ps(m + x, _mm_sqrt_ps(_mm_add_ps(_mm_mul_ps(gx, gx), _mm_mul_ps(gy, gy))));
    }
#endif
    for (; x < w; ++x) {
      const float gx = (pc[x + 1] - pc[x - 1]) * 0.5f, gy = (pd[x] - pu[x]) * 0.5f;
      m[x] = std::sqrt(gx * gx + gy * gy);
    }
  }
}

struct CellPass {
  const cv::Mat* padded;
  cv::Mat* mag;         // in: magnitude; out: normalised magnitude
  const cv::Mat* mean;  // local mean magnitude, or nullptr (no normalisation)
  float norm_const;
  int shrink;
  AcfChannels* out;
};

// Generic cell rows [r0, r1): any shrink.
void cell_rows_scalar(const CellPass& j, int r0, int r1) {
  const Boundaries& b = boundaries();
  const int s = j.shrink, cols = j.out->cols;
  const float inv = 1.0f / float(s * s);
  float acc[AcfChannels::kChannels];
  for (int r = r0; r < r1; ++r) {
    for (int c = 0; c < cols; ++c) {
      std::fill(acc, acc + AcfChannels::kChannels, 0.0f);
      for (int dy = 0; dy < s; ++dy) {
        const int y = r * s + dy;
        const float* pc = j.padded->ptr<float>(y + 1) + 1;
        const float* pu = j.padded->ptr<float>(y) + 1;
        const float* pd = j.padded->ptr<float>(y + 2) + 1;
        float* m = j.mag->ptr<float>(y);
        const float* mm = j.mean ? j.mean->ptr<float>(y) : nullptr;
        for (int dx = 0; dx < s; ++dx) {
          const int x = c * s + dx;
          const float gx = (pc[x + 1] - pc[x - 1]) * 0.5f, gy = (pd[x] - pu[x]) * 0.5f;
          float mag = m[x];
          if (mm) m[x] = mag = mag / (mm[x] + j.norm_const);
          acc[0] += pc[x];
          acc[1] += mag;
          acc[2 + orientation_bin(gx, gy, b)] += mag;
        }
      }
      for (int k = 0; k < AcfChannels::kChannels; ++k)
        j.out->channel(k)[std::size_t(r) * cols + c] = acc[k] * inv;
    }
  }
}

#if OMNI_ACF_SSE
// shrink 4: one SSE vector is one cell's row of 4 pixels.
void cell_rows_sse4(const CellPass& j, int r0, int r1) {
  const Boundaries& b = boundaries();
  const int cols = j.out->cols;
  const std::size_t plane = j.out->plane();
  const __m128 half = _mm_set1_ps(0.5f), zero = _mm_setzero_ps(), inv = _mm_set1_ps(1.0f / 16);
  const __m128 sign = _mm_set1_ps(-0.0f), nc = _mm_set1_ps(j.norm_const);
  __m128 bc[kOrients - 1], bs[kOrients - 1];
  for (int k = 0; k < kOrients - 1; ++k) {
    bc[k] = _mm_set1_ps(b.c[k]);
    bs[k] = _mm_set1_ps(b.s[k]);
  }
  for (int r = r0; r < r1; ++r) {
    float* out0 = j.out->data.data() + std::size_t(r) * cols;
    for (int c = 0; c < cols; ++c) {
      const int x = c * 4;
      __m128 acc[AcfChannels::kChannels];
      for (auto& a : acc) a = zero;
      for (int dy = 0; dy < 4; ++dy) {
        const int y = r * 4 + dy;
        const float* pc = j.padded->ptr<float>(y + 1) + 1;
        const float* pu = j.padded->ptr<float>(y) + 1;
        const float* pd = j.padded->ptr<float>(y + 2) + 1;
        float* m = j.mag->ptr<float>(y) + x;
        const __m128 I = _mm_loadu_ps(pc + x);
        __m128 gx =
            _mm_mul_ps(_mm_sub_ps(_mm_loadu_ps(pc + x + 1), _mm_loadu_ps(pc + x - 1)), half);
        __m128 gy = _mm_mul_ps(_mm_sub_ps(_mm_loadu_ps(pd + x), _mm_loadu_ps(pu + x)), half);
        __m128 mag = _mm_loadu_ps(m);
        if (j.mean) {
          mag = _mm_div_ps(mag, _mm_add_ps(_mm_loadu_ps(j.mean->ptr<float>(y) + x), nc));
          _mm_storeu_ps(m, mag);
        }
        // Fold into gy >= 0: negate where gy < 0, or gy == 0 and gx < 0.
        const __m128 flip = _mm_or_ps(_mm_cmplt_ps(gy, zero),
                                      _mm_and_ps(_mm_cmpeq_ps(gy, zero), _mm_cmplt_ps(gx, zero)));
        const __m128 fs = _mm_and_ps(flip, sign);
        gx = _mm_xor_ps(gx, fs);
        gy = _mm_xor_ps(gy, fs);
        __m128 prev = _mm_castsi128_ps(_mm_set1_epi32(-1));  // orientation >= 0: always
        for (int k = 0; k < kOrients - 1; ++k) {
          const __m128 ge =
              _mm_cmpge_ps(_mm_sub_ps(_mm_mul_ps(gy, bc[k]), _mm_mul_ps(gx, bs[k])), zero);
          acc[2 + k] = _mm_add_ps(acc[2 + k], _mm_and_ps(_mm_andnot_ps(ge, prev), mag));
          prev = ge;
        }
        acc[2 + kOrients - 1] = _mm_add_ps(acc[2 + kOrients - 1], _mm_and_ps(prev, mag));
        acc[0] = _mm_add_ps(acc[0], I);
        acc[1] = _mm_add_ps(acc[1], mag);
      }
      // Horizontal sums, 4 channels at a time.
      for (int g = 0; g < 2; ++g) {
        __m128 a0 = acc[4 * g], a1 = acc[4 * g + 1], a2 = acc[4 * g + 2], a3 = acc[4 * g + 3];
        _MM_TRANSPOSE4_PS(a0, a1, a2, a3);
        alignas(16) float sum[4];
        _mm_store_ps(sum, _mm_mul_ps(_mm_add_ps(_mm_add_ps(a0, a1), _mm_add_ps(a2, a3)), inv));
        for (int k = 0; k < 4; ++k) out0[std::size_t(4 * g + k) * plane + c] = sum[k];
      }
    }
  }
}
#endif

}  // namespace

AcfChannelComputer::AcfChannelComputer(const AcfOptions& options) : options_(options) {
  check_options(options_);
}

void AcfChannelComputer::compute(const cv::Mat& gray, AcfChannels& out, ThreadPool* pool) {
  const int s = options_.shrink;
  if (gray.empty() || gray.type() != CV_8UC1)
    throw Error("", "image", "an 8-bit single-channel image");
  if (gray.cols % s || gray.rows % s || gray.cols < 2 * s || gray.rows < 2 * s)
    throw Error(
        "", "image",
        "sides that are multiples of shrink (" + std::to_string(s) + " px), at least 2 cells",
        std::to_string(gray.cols) + " x " + std::to_string(gray.rows));
  const int w = gray.cols, h = gray.rows;
  out.rows = h / s;
  out.cols = w / s;
  out.shrink = s;
  out.data.resize(AcfChannels::kChannels * out.plane());

  // Smoothed gray in [0, 1], written inside a 1-px border that replicates the edge pixels.
  padded_.create(h + 2, w + 2, CV_32F);
  cv::Mat inner = padded_(cv::Rect(1, 1, w, h));
  if (options_.smooth_radius > 0) {
    const int r = options_.smooth_radius;
    cv::sepFilter2D(gray, inner, CV_32F, triangle_kernel(r, 1.0 / 255), triangle_kernel(r, 1.0),
                    {-1, -1}, 0, cv::BORDER_REFLECT);
  } else {
    gray.convertTo(inner, CV_32F, 1.0 / 255);
  }
  for (int y = 1; y <= h; ++y) {
    float* p = padded_.ptr<float>(y);
    p[0] = p[1];
    p[w + 1] = p[w];
  }
  std::copy_n(padded_.ptr<float>(1), w + 2, padded_.ptr<float>(0));
  std::copy_n(padded_.ptr<float>(h), w + 2, padded_.ptr<float>(h + 1));

  mag_.create(h, w, CV_32F);
  for_rows(pool, h, [&](int y0, int y1) { magnitude_rows(padded_, mag_, y0, y1); });
  const cv::Mat* mean = nullptr;
  if (options_.norm_radius > 0) {
    const cv::Mat k = triangle_kernel(options_.norm_radius, 1.0);
    cv::sepFilter2D(mag_, mag_mean_, CV_32F, k, k, {-1, -1}, 0, cv::BORDER_REFLECT);
    mean = &mag_mean_;
  }
  const CellPass job{&padded_, &mag_, mean, float(options_.norm_const), s, &out};
  for_rows(pool, out.rows, [&](int r0, int r1) {
#if OMNI_ACF_SSE
    if (s == 4) return cell_rows_sse4(job, r0, r1);
#endif
    cell_rows_scalar(job, r0, r1);
  });

  if (options_.cell_smooth_radius > 0) {
    const cv::Mat k = triangle_kernel(options_.cell_smooth_radius, 1.0);
    for (int c = 0; c < AcfChannels::kChannels; ++c) {
      cv::Mat plane(out.rows, out.cols, CV_32F, out.channel(c));
      cv::sepFilter2D(plane, cell_tmp_, CV_32F, k, k, {-1, -1}, 0, cv::BORDER_REFLECT);
      cell_tmp_.copyTo(plane);
    }
  }
}

AcfChannels compute_acf_channels(const cv::Mat& image, double scale, const AcfOptions& options,
                                 ThreadPool* pool) {
  cv::Mat gray;
  acf_input_image(image, acf_image_size(scale, options.shrink), gray);
  AcfChannels out;
  AcfChannelComputer(options).compute(gray, out, pool);
  return out;
}

}  // namespace omni
