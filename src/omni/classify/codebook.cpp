// k-means is OpenCV's (cv::kmeans, k-means++ seeding); the assignment kernel is ours: the
// argmin of |c|^2 - 2 x.c over the centres in 16-bit fixed point (pmaddwd: 8 products an
// instruction), 4 descriptors against 8 centres at a time in SSE registers with the running
// minimum kept in registers; a float scalar path elsewhere.
#include "omni/classify/codebook.hpp"

#include <algorithm>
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
  // The fixed-point tables of the SSE kernel: per block of 4 centres and pair of dimensions p,
  // 8 int16 (centre k's values 2p, 2p + 1 for the 4 centres); padding centres score int32 max.
  cq_.assign(std::size_t(padded_ / 4) * (kDims / 2) * 8, 0);
  qnorms_.assign(std::size_t(padded_), 0x7fffffff);
  for (int k = 0; k < words_; ++k) {
    std::int64_t n2 = 0;
    for (int d = 0; d < kDims; ++d) {
      const int q = std::clamp(int(center(k)[d] * kScale + 0.5F), -32768, 32767);
      cq_[(std::size_t(k / 4) * (kDims / 2) + std::size_t(d / 2)) * 8 + std::size_t(k % 4) * 2 +
          std::size_t(d % 2)] = std::int16_t(q);
      n2 += std::int64_t(q) * q;
    }
    qnorms_[std::size_t(k)] = std::int32_t(std::min<std::int64_t>(n2, 0x3fffffff));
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
  std::size_t i = 0;
#if OMNI_CODEBOOK_SSE
  // Fixed point: descriptor and centre values (all in [0, 1]) times kScale, 16-bit; pairs of
  // dimensions multiplied and summed by pmaddwd into 32 bits. score_k = |c_k|^2 - 2 x.c_k in
  // kScale^2 units: at most 24 * 2^24 < 2^31, exact integer arithmetic; the argmin is the float
  // one up to the rounding of the values to 1/4096 (docs/classification.md).
  alignas(16) std::int32_t xp[4][D / 2];
  __m128i xb[D / 2][4];  // xp broadcast, loaded once per group of 4 descriptors
  for (; i + 4 <= n; i += 4) {
    for (int j = 0; j < 4; ++j) {
      const float* x = descriptors + (i + std::size_t(j)) * D;
      for (int p = 0; p < D / 2; ++p) {
        const int lo = int(x[2 * p] * kScale + 0.5F), hi = int(x[2 * p + 1] * kScale + 0.5F);
        xp[j][p] = std::int32_t(std::uint32_t(std::min(lo, 32767)) |
                                (std::uint32_t(std::min(hi, 32767)) << 16));
      }
    }
    for (int p = 0; p < D / 2; ++p)
      for (int j = 0; j < 4; ++j) xb[p][j] = _mm_set1_epi32(xp[j][p]);
    __m128i best[4], best_k[4];
    for (int j = 0; j < 4; ++j)
      best[j] = _mm_set1_epi32(0x7fffffff), best_k[j] = _mm_setzero_si128();
    for (int kb = 0; kb < P; kb += 8) {
      const __m128i* cq =
          reinterpret_cast<const __m128i*>(cq_.data()) + std::size_t(kb / 4) * (D / 2);
      __m128i a[4][2];
      for (int j = 0; j < 4; ++j) a[j][0] = a[j][1] = _mm_setzero_si128();
      for (int p = 0; p < D / 2; ++p) {
        const __m128i c0 = _mm_load_si128(cq + p), c1 = _mm_load_si128(cq + D / 2 + p);
        for (int j = 0; j < 4; ++j) {
          a[j][0] = _mm_add_epi32(a[j][0], _mm_madd_epi16(xb[p][j], c0));
          a[j][1] = _mm_add_epi32(a[j][1], _mm_madd_epi16(xb[p][j], c1));
        }
      }
      const __m128i n0 = _mm_load_si128(reinterpret_cast<const __m128i*>(qnorms_.data() + kb));
      const __m128i n1 = _mm_load_si128(reinterpret_cast<const __m128i*>(qnorms_.data() + kb + 4));
      const __m128i k0 = _mm_setr_epi32(kb, kb + 1, kb + 2, kb + 3);
      const __m128i k1 = _mm_add_epi32(k0, _mm_set1_epi32(4));
      for (int j = 0; j < 4; ++j) {
        // score = |c|^2 - 2 x.c; strictly lower replaces, so ties keep the lower index.
        const __m128i s0 = _mm_sub_epi32(n0, _mm_slli_epi32(a[j][0], 1));
        const __m128i s1 = _mm_sub_epi32(n1, _mm_slli_epi32(a[j][1], 1));
        __m128i lt = _mm_cmplt_epi32(s0, best[j]);
        best[j] = _mm_or_si128(_mm_and_si128(lt, s0), _mm_andnot_si128(lt, best[j]));
        best_k[j] = _mm_or_si128(_mm_and_si128(lt, k0), _mm_andnot_si128(lt, best_k[j]));
        lt = _mm_cmplt_epi32(s1, best[j]);
        best[j] = _mm_or_si128(_mm_and_si128(lt, s1), _mm_andnot_si128(lt, best[j]));
        best_k[j] = _mm_or_si128(_mm_and_si128(lt, k1), _mm_andnot_si128(lt, best_k[j]));
      }
    }
    for (int j = 0; j < 4; ++j) {
      alignas(16) std::int32_t sv[4], kv[4];
      _mm_store_si128(reinterpret_cast<__m128i*>(sv), best[j]);
      _mm_store_si128(reinterpret_cast<__m128i*>(kv), best_k[j]);
      int b = 0;
      for (int l = 1; l < 4; ++l)
        if (sv[l] < sv[b] || (sv[l] == sv[b] && kv[l] < kv[b])) b = l;
      words[i + std::size_t(j)] = std::uint16_t(kv[b]);
    }
  }
#endif
  float dist[1024 + 8];
  for (; i < n; ++i) {
    const float* x = descriptors + i * D;
    for (int k = 0; k < P; ++k) dist[k] = norms_[std::size_t(k)];
    for (int d = 0; d < D; ++d) {
      const float m = -2.0F * x[d];
      const float* ct = ct_.data() + std::size_t(d) * std::size_t(P);
      for (int k = 0; k < P; ++k) dist[k] += m * ct[k];
    }
    words[i] = argmin(dist, words_);
  }
}

nlohmann::json Codebook::to_json() const {
  nlohmann::json out = nlohmann::json::array();
  for (int k = 0; k < words_; ++k) out.push_back(std::vector<float>(center(k), center(k) + kDims));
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
      if (!v.is_number() || !std::isfinite(v.get<double>())) throw Error(file, f, "finite numbers");
      centers.push_back(v.get<float>());
    }
  }
  return Codebook(std::move(centers));
}

Codebook train_codebook(const float* descriptors, std::size_t n,
                        const CodebookTrainOptions& options) {
  options.check();
  if (n < std::size_t(options.words))
    throw Error("", "descriptors",
                "at least as many descriptors as words (" + std::to_string(options.words) + ")",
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
