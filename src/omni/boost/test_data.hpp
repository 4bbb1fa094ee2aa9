#pragma once
// Synthetic two-class data for the boost layer's tests only.
#include <cstddef>
#include <vector>

#include "omni/boost/train.hpp"
#include "omni/core/random.hpp"

namespace omni::testing {

// Rows of num_features uniform [0, 1) values; a sample is positive when
// x0 + x1 > 1 and (x2 > 0.3 or x3 < 0.2) -- a diagonal boundary and a disjunction, which depth-2
// trees need many rounds to fit. flip: probability that a label is flipped (noise).
struct SyntheticSet {
  int num_features = 0;
  std::vector<float> pos, neg;  // row-major
  FeatureRows positives() const { return {pos.data(), pos.size() / num_features, std::size_t(num_features)}; }
  FeatureRows negatives() const { return {neg.data(), neg.size() / num_features, std::size_t(num_features)}; }
};

inline bool synthetic_label(const float* x) {
  return x[0] + x[1] > 1.0F && (x[2] > 0.3F || x[3] < 0.2F);
}

inline SyntheticSet make_synthetic(std::size_t count, int num_features, double flip,
                                   std::uint64_t seed) {
  SyntheticSet s;
  s.num_features = num_features;
  SplitMix64 rng{seed};
  std::vector<float> x(static_cast<std::size_t>(num_features));
  for (std::size_t i = 0; i < count; ++i) {
    for (float& v : x) v = float(rng.uniform());
    bool label = synthetic_label(x.data());
    if (rng.uniform() < flip) label = !label;
    auto& out = label ? s.pos : s.neg;
    out.insert(out.end(), x.begin(), x.end());
  }
  return s;
}

}  // namespace omni::testing
