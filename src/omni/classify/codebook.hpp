#pragma once
// The visual codebook (the paper, section V.A): K centroids of the 24-d local descriptors from
// k-means, and the nearest-word (Euclidean) assignment of descriptors to them.
#include <nlohmann/json.hpp>

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "omni/classify/dense_descriptor.hpp"

namespace omni {

class ThreadPool;

struct CodebookTrainOptions {
  int words = 100;         // K, [2, 1024] (the paper: 100)
  int iterations = 20;     // k-means iterations at most, [1, 1000]
  double epsilon = 1e-4;   // stop when no centre moves more than this, descriptor units
  int attempts = 1;        // k-means restarts (the best compactness wins), [1, 10]
  std::uint64_t seed = 1;  // k-means++ initialisation

  template <class V>
  void visit(V& v) {
    v("words", words, "[2, 1024], codebook size K");
    v("iterations", iterations, "[1, 1000], k-means iterations at most");
    v("epsilon", epsilon, "> 0, centre movement that stops k-means");
    v("attempts", attempts, "[1, 10], k-means restarts");
    v("seed", seed, "random seed of the k-means++ initialisation");
  }
  void check() const;
};

class Codebook {
 public:
  static constexpr int kDims = DescriptorOptions::kDims;

  Codebook() = default;
  // centers: words x kDims floats, row-major.
  explicit Codebook(std::vector<float> centers);

  int words() const { return words_; }
  bool empty() const { return words_ == 0; }
  const std::vector<float>& centers() const { return centers_; }
  const float* center(int k) const { return centers_.data() + std::size_t(k) * kDims; }

  // words[i] = the index of the centre nearest (Euclidean) descriptor i (n descriptors of kDims
  // floats, contiguous); ties go to the lower index. Values are compared in 16-bit fixed point
  // (1/4096) where SSE2 is available: a centre less than about 1e-3 (squared distance) farther
  // than the nearest may win a near tie. Descriptor and centre values must lie in [0, 8). No
  // allocation, no throw.
  void assign(const float* descriptors, std::size_t n, std::uint16_t* words) const;

  nlohmann::json to_json() const;  // [[24 floats], ...]
  // Throws omni::Error(file, field) on a malformed codebook.
  static Codebook from_json(const nlohmann::json& j, const std::string& file,
                            const std::string& field);

 private:
  int words_ = 0, padded_ = 0;  // padded_: words rounded up to a multiple of 8
  std::vector<float> centers_;
  // Centres transposed for the assignment kernel: ct_[d * padded_ + k] = centre k's value d, and
  // norms_[k] = |centre k|^2 (+inf for the padding), so that the nearest centre minimises
  // norms_[k] - 2 x . c_k.
  std::vector<float> ct_, norms_;
  // The same in 16-bit fixed point (kScale units) for the SSE kernel (codebook.cpp).
  static constexpr float kScale = 4096.0F;
  std::vector<std::int16_t> cq_;
  std::vector<std::int32_t> qnorms_;
};

// k-means (cv::kmeans, k-means++ initialisation from options.seed) over n descriptors.
// Deterministic for a given seed and input. Throws omni::Error when n < words.
Codebook train_codebook(const float* descriptors, std::size_t n,
                        const CodebookTrainOptions& options);

}  // namespace omni
