// k-means is OpenCV's (cv::kmeans, k-means++ seeding); the assignment kernel is ours: the
// argmin of |c|^2 - 2 x.c over the centres, 4 descriptors against 8 centres at a time in SSE
// registers (each centre value loaded once for 4 descriptors), a scalar path elsewhere.
#include "omni/classify/codebook.hpp"

#include <cmath>
#include <limits>
#include <opencv2/core.hpp>

#include "omni/core/error.hpp"
#include "omni/core/options.hpp"

#if defined(__SSE2__) && !defined(OMNI_CLASSIFY_FORCE_SCALAR)
#include <immintrin.h>
#define OMNI_CODEBOOK_SSE 1
#else
#define OMNI_CODEBOOK_SSE 0
#endif

namespace omni {

void CodebookTrainOptions::check() const {
  require(words >= 2 && words <= 1024, "words", "an integer in [2, 1024]");
  require(iterations >= 1 && iterations <= 1000, "iterations", "an integer in [1, 1000]");
  require(epsilon > 0 && std::isfinite(epsilon), "epsilon", "a number > 0");
  require(attempts >= 1 && attempts <= 10, "attempts", "an integer in [1, 10]");
}

Codebook::Codebook(std::vector<float> centers) : centers_(std::move(centers)) {
  OMNI_CHECK(centers_.size() % kDims == 0 && !centers_.empty()) << "words x 24 floats";
  words_ = int(centers_.size() / kDims);
  padded_ = (words_ + 7) / 8 * 8;
  ct_.assign(std::size_t(kDims) * std::size_t(padded_), 0.0F);
  norms_.assign(std::size_t(padded_), std::numeric_limits<float>::infinity());
  for (int k = 0; k < words_; ++k) {
    float n2 = 0.0F;
    for (int d = 0; d < kDims; ++d) {
      const float v = center(k)[d];
      ct_[std::size_t(d) * std::size_t(padded_) + std::size_t(k)] = v;
      n2 += v * v;
    }
    norms_[std::size_t(k)] = n2;
  }
}

namespace {

// The nearest of `words` centres from the scores dist[0 .. padded) (lower index on ties).
inline std::uint16_t argmin(const float* dist, int words) {
  int best = 0;
  float best_d = dist[0];
  for (int k = 1; k < words; ++k)
    if (dist[k] < best_d) best_d = dist[k], best = k;
  return std::uint16_t(best);
}

}  // namespace

void Codebook::assign(const float* descriptors, std::size_t n, std::uint16_t* words) const {
  constexpr int D = kDims;
  const int P = padded_;
  alignas(16) float dist[4][1024 + 8];
  std::size_t i = 0;
#if OMNI_CODEBOOK_SSE
  for (; i + 4 <= n; i += 4) {
    const float* x0 = descriptors + i * D;
    const float* x1 = x0 + D;
    const float* x2 = x1 + D;
    const float* x3 = x2 + D;
    for (int kb = 0; kb < P; kb += 8) {
      const __m128 n0 = _mm_loadu_ps(norms_.data() + kb), n1 = _mm_loadu_ps(norms_.data() + kb + 4);
      __m128 a00 = n0, a01 = n1, a10 = n0, a11 = n1, a20 = n0, a21 = n1, a30 = n0, a31 = n1;
      const float* ct = ct_.data() + kb;
      for (int d = 0; d < D; ++d, ct += P) {
        const __m128 c0 = _mm_loadu_ps(ct), c1 = _mm_loadu_ps(ct + 4);
        const __m128 m0 = _mm_set1_ps(-2.0F * x0[d]), m1 = _mm_set1_ps(-2.0F * x1[d]);
        const __m128 m2 = _mm_set1_ps(-2.0F * x2[d]), m3 = _mm_set1_ps(-2.0F * x3[d]);
        a00 = _mm_add_ps(a00, _mm_mul_ps(m0, c0)), a01 = _mm_add_ps(a01, _mm_mul_ps(m0, c1));
        a10 = _mm_add_ps(a10, _mm_mul_ps(m1, c0)), a11 = _mm_add_ps(a11, _mm_mul_ps(m1, c1));
        a20 = _mm_add_ps(a20, _mm_mul_ps(m2, c0)), a21 = _mm_add_ps(a21, _mm_mul_ps(m2, c1));
        a30 = _mm_add_ps(a30, _mm_mul_ps(m3, c0)), a31 = _mm_add_ps(a31, _mm_mul_ps(m3, c1));
      }
      _mm_store_ps(dist[0] + kb, a00), _mm_store_ps(dist[0] + kb + 4, a01);
      _mm_store_ps(dist[1] + kb, a10), _mm_store_ps(dist[1] + kb + 4, a11);
      _mm_store_ps(dist[2] + kb, a20), _mm_store_ps(dist[2] + kb + 4, a21);
      _mm_store_ps(dist[3] + kb, a30), _mm_store_ps(dist[3] + kb + 4, a31);
    }
    for (int j = 0; j < 4; ++j) words[i + std::size_t(j)] = argmin(dist[j], words_);
  }
#endif
  for (; i < n; ++i) {
    const float* x = descriptors + i * D;
    for (int k = 0; k < P; ++k) dist[0][k] = norms_[std::size_t(k)];
    for (int d = 0; d < D; ++d) {
      const float m = -2.0F * x[d];
      const float* ct = ct_.data() + std::size_t(d) * std::size_t(P);
      for (int k = 0; k < P; ++k) dist[0][k] += m * ct[k];
    }
    words[i] = argmin(dist[0], words_);
  }
}

nlohmann::json Codebook::to_json() const {
  nlohmann::json out = nlohmann::json::array();
  for (int k = 0; k < words_; ++k)
    out.push_back(std::vector<float>(center(k), center(k) + kDims));
  return out;
}

Codebook Codebook::from_json(const nlohmann::json& j, const std::string& file,
                             const std::string& field) {
  if (!j.is_array() || j.size() < 2 || j.size() > 1024)
    throw Error(file, field, "a list of 2 to 1024 centres");
  std::vector<float> centers;
  centers.reserve(j.size() * kDims);
  for (std::size_t k = 0; k < j.size(); ++k) {
    const std::string f = field + "[" + std::to_string(k) + "]";
    if (!j[k].is_array() || j[k].size() != std::size_t(kDims))
      throw Error(file, f, "a list of " + std::to_string(kDims) + " numbers");
    for (const auto& v : j[k]) {
      if (!v.is_number() || !std::isfinite(v.get<double>()))
        throw Error(file, f, "finite numbers");
      centers.push_back(v.get<float>());
    }
  }
  return Codebook(std::move(centers));
}

Codebook train_codebook(const float* descriptors, std::size_t n,
                        const CodebookTrainOptions& options) {
  options.check();
  if (n < std::size_t(options.words))
    throw Error("", "descriptors", "at least as many descriptors as words (" +
                                       std::to_string(options.words) + ")",
                std::to_string(n));
  const cv::Mat samples(int(n), Codebook::kDims, CV_32F, const_cast<float*>(descriptors));
  cv::Mat labels, centers;
  cv::theRNG().state = options.seed ? options.seed : 1;
  cv::kmeans(samples, options.words, labels,
             cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, options.iterations,
                              options.epsilon),
             options.attempts, cv::KMEANS_PP_CENTERS, centers);
  std::vector<float> out(std::size_t(options.words) * Codebook::kDims);
  for (int k = 0; k < options.words; ++k)
    for (int d = 0; d < Codebook::kDims; ++d)
      out[std::size_t(k) * Codebook::kDims + std::size_t(d)] = centers.at<float>(k, d);
  return Codebook(std::move(out));
}

}  // namespace omni
