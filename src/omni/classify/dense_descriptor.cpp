// OpenCV computes the border padding, the central differences and cartToPolar (vectorised); the
// orientation binning and the cell sums are ours: one plane per orientation, plain loops over
// contiguous rows that the compiler vectorises, running box sums instead of an integral image
// (the sums stay the size of a cell, so float keeps them exact to 1e-6 relative).
#include "omni/classify/dense_descriptor.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <opencv2/imgproc.hpp>

#include "omni/classify/image_buffer.hpp"
#include "omni/core/error.hpp"
#include "omni/core/options.hpp"

#if defined(__SSE2__) && !defined(OMNI_CLASSIFY_FORCE_SCALAR)
#include <immintrin.h>
#define OMNI_DESCRIPTOR_SSE 1
#else
#define OMNI_DESCRIPTOR_SSE 0
#endif

namespace omni {

void DescriptorOptions::check() const {
  require(cell_px >= 2 && cell_px <= 16, "cell_px", "px in [2, 16]");
  require(stride_px >= 1 && stride_px <= 8, "stride_px", "px in [1, 8]");
  require(norm_eps > 0 && norm_eps <= 100, "norm_eps", "grey levels per pixel in (0, 100]");
}

int descriptor_grid_count(int n, int stride_px) {
  const int off = stride_px / 2;
  return n > off ? (n - 1 - off) / stride_px + 1 : 0;
}

DenseDescriptor::DenseDescriptor(const DescriptorOptions& options) : options_(options) {
  options_.check();
}

void DenseDescriptor::compute(const cv::Mat& gray, DescriptorGrid& out) {
  OMNI_CHECK(gray.type() == CV_8UC1 && !gray.empty()) << "an 8-bit gray image";
  constexpr int B = DescriptorOptions::kOrientations, D = DescriptorOptions::kDims;
  const int c = options_.cell_px, s = options_.stride_px, pad = c + 1;
  const int w = gray.cols, h = gray.rows, wp = w + 2 * pad, hp = h + 2 * pad;
  // Views of the largest buffers so far: OpenCV writes into a view of the right size and type
  // without reallocating, so images of varying sizes allocate nothing once the buffers fit.
  const cv::Size size(wp, hp);
  cv::Mat padded = image_view(padded_, size, CV_8UC1), gx = image_view(gx_, size, CV_32F),
          gy = image_view(gy_, size, CV_32F), mag = image_view(mag_, size, CV_32F),
          angle = image_view(angle_, size, CV_32F);
  // BORDER_ISOLATED: padded and gray may be views of larger buffers, whose other pixels (left
  // from earlier images) must not be read as the border.
  cv::copyMakeBorder(gray, padded, pad, pad, pad, pad, cv::BORDER_REPLICATE | cv::BORDER_ISOLATED);
  cv::Sobel(padded, gx, CV_32F, 1, 0, 1, 1.0, 0.0, cv::BORDER_REPLICATE | cv::BORDER_ISOLATED);
  cv::Sobel(padded, gy, CV_32F, 0, 1, 1, 1.0, 0.0, cv::BORDER_REPLICATE | cv::BORDER_ISOLATED);
  cv::cartToPolar(gx, gy, mag, angle);

  // Orientation bins, one plane per bin: the soft weights of all 6 bins computed branch-free
  // (w_k = max(0, 1 - circular distance of t to k)), so the loop vectorises over pixels.
  const std::size_t plane = std::size_t(wp) * std::size_t(hp);
  bins_.resize(plane * B);
  constexpr float kPi = std::numbers::pi_v<float>;
  constexpr float kPerBin = float(B) / kPi;
  trow_.resize(std::size_t(wp));
  for (int y = 0; y < hp; ++y) {
    const float* m = mag.ptr<float>(y);
    const float* a = angle.ptr<float>(y);
    float* t = trow_.data();
    int x0 = 0;
#if OMNI_DESCRIPTOR_SSE
    const __m128 pi = _mm_set1_ps(kPi), per_bin = _mm_set1_ps(kPerBin), half = _mm_set1_ps(0.5F);
    for (; x0 + 4 <= wp; x0 += 4) {
      const __m128 av = _mm_loadu_ps(a + x0);
      const __m128 folded = _mm_sub_ps(av, _mm_and_ps(_mm_cmpge_ps(av, pi), pi));
      _mm_storeu_ps(t + x0, _mm_sub_ps(_mm_mul_ps(folded, per_bin), half));
    }
#endif
    for (int x = x0; x < wp; ++x) {
      const float folded = a[x] >= kPi ? a[x] - kPi : a[x];
      t[x] = folded * kPerBin - 0.5F;  // [-0.5, B - 0.5), bin units
    }
    float* b = bins_.data() + std::size_t(y) * std::size_t(wp);
    for (int k = 0; k < B; ++k) {
      float* bk = b + std::size_t(k) * plane;
      const float fk = float(k);
      int x = 0;
#if OMNI_DESCRIPTOR_SSE
      const __m128 kv = _mm_set1_ps(fk), nb = _mm_set1_ps(float(B)), one = _mm_set1_ps(1.0F);
      const __m128 abs_mask = _mm_castsi128_ps(_mm_set1_epi32(0x7fffffff));
      for (; x + 4 <= wp; x += 4) {
        const __m128 d0 = _mm_and_ps(_mm_sub_ps(_mm_loadu_ps(t + x), kv), abs_mask);
        const __m128 d = _mm_min_ps(d0, _mm_sub_ps(nb, d0));
        const __m128 weight = _mm_max_ps(_mm_sub_ps(one, d), _mm_setzero_ps());
        _mm_storeu_ps(bk + x, _mm_mul_ps(_mm_loadu_ps(m + x), weight));
      }
#endif
      for (; x < wp; ++x) {
        const float d0 = std::fabs(t[x] - fk);
        const float d1 = float(B) - d0;
        const float d = d0 < d1 ? d0 : d1;
        const float weight = 1.0F - d;
        bk[x] = weight > 0.0F ? m[x] * weight : 0.0F;
      }
    }
  }
  // Cell sums per plane: vertical running sums over c rows (vectorised along the row), then
  // horizontal sums of c of them: box(y, x) = sum_{j < c, i < c} bins(y + j, x + i), for the
  // top-left pixels y in [0, hp - c], x in [0, wp - c].
  const int bw = wp - c + 1, bh = hp - c + 1;
  hsum_.resize(std::size_t(wp) * std::size_t(bh));
  box_.resize(std::size_t(bw) * std::size_t(bh) * B);
  for (int k = 0; k < B; ++k) {
    const float* bk = bins_.data() + std::size_t(k) * plane;
    float* v0 = hsum_.data();
    for (int x = 0; x < wp; ++x) v0[x] = 0.0F;
    for (int j = 0; j < c; ++j)
      for (int x = 0; x < wp; ++x) v0[x] += bk[std::size_t(j) * std::size_t(wp) + std::size_t(x)];
    for (int y = 1; y < bh; ++y) {
      const float* prev = hsum_.data() + std::size_t(y - 1) * std::size_t(wp);
      const float* add = bk + std::size_t(y + c - 1) * std::size_t(wp);
      const float* sub = bk + std::size_t(y - 1) * std::size_t(wp);
      float* o = hsum_.data() + std::size_t(y) * std::size_t(wp);
      for (int x = 0; x < wp; ++x) o[x] = prev[x] + add[x] - sub[x];
    }
    float* box = box_.data() + std::size_t(k) * std::size_t(bw) * std::size_t(bh);
    for (int y = 0; y < bh; ++y) {
      const float* v = hsum_.data() + std::size_t(y) * std::size_t(wp);
      float* o = box + std::size_t(y) * std::size_t(bw);
      for (int x = 0; x < bw; ++x) o[x] = 0.0F;
      for (int i = 0; i < c; ++i)
        for (int x = 0; x < bw; ++x) o[x] += v[x + i];
    }
  }
  // Descriptors: the 4 cells around each grid position, normalised.
  out.cols = descriptor_grid_count(w, s);
  out.rows = descriptor_grid_count(h, s);
  out.data.resize(out.size() * D);
  const float eps = float(options_.norm_eps) * float(4 * c * c);
  const float eps2 = eps * eps;
  const std::size_t bplane = std::size_t(bw) * std::size_t(bh);
  for (int j = 0; j < out.rows; ++j) {
    const int yp = j * s + s / 2 + pad;
    const std::size_t top = std::size_t(yp - c) * std::size_t(bw);
    const std::size_t bottom = std::size_t(yp) * std::size_t(bw);
    for (int i = 0; i < out.cols; ++i) {
      const int xp = i * s + s / 2 + pad;
      float* d = out.data.data() + (std::size_t(j) * std::size_t(out.cols) + std::size_t(i)) * D;
      const std::size_t cells[4] = {top + std::size_t(xp - c), top + std::size_t(xp),
                                    bottom + std::size_t(xp - c), bottom + std::size_t(xp)};
      float n2 = 0.0F;
      for (int q = 0; q < 4; ++q)
        for (int k = 0; k < B; ++k) {
          const float v = box_[std::size_t(k) * bplane + cells[q]];
          d[q * B + k] = v;
          n2 += v * v;
        }
      const float inv = 1.0F / std::sqrt(n2 + eps2);
      for (int k = 0; k < D; ++k) d[k] *= inv;
    }
  }
}

}  // namespace omni
