// Per-feature quantisation to 256 bins for the trainer (train.hpp, FeatureQuantizer).
#include <algorithm>
#include <cmath>
#include <numeric>

#include "omni/boost/train.hpp"
#include "omni/core/error.hpp"
#include "omni/core/random.hpp"

namespace omni {
namespace {

constexpr int kEdges = FeatureQuantizer::kBins - 1;

// The rows to fit on: all of them, or max_rows drawn without replacement from the seed, in their
// original order.
std::vector<const float*> pick_rows(std::span<const FeatureRows> sets, std::uint64_t seed,
                                    std::size_t max_rows) {
  std::vector<const float*> rows;
  for (const FeatureRows& s : sets)
    for (std::size_t i = 0; i < s.count; ++i) rows.push_back(s.data + i * s.stride);
  if (rows.size() <= max_rows) return rows;
  std::vector<std::size_t> idx(rows.size());
  std::iota(idx.begin(), idx.end(), std::size_t(0));
  SplitMix64 rng{mix64(seed ^ 0x71756e7469736572ULL)};
  for (std::size_t i = 0; i < max_rows; ++i) std::swap(idx[i], idx[i + rng.below(idx.size() - i)]);
  idx.resize(max_rows);
  std::sort(idx.begin(), idx.end());
  std::vector<const float*> out(max_rows);
  for (std::size_t i = 0; i < max_rows; ++i) out[i] = rows[idx[i]];
  return out;
}

}  // namespace

FeatureQuantizer FeatureQuantizer::fit(std::initializer_list<FeatureRows> sets, int num_features,
                                       const std::string& binning, std::uint64_t seed,
                                       std::size_t max_rows, ThreadPool* pool) {
  return fit(std::span<const FeatureRows>(sets.begin(), sets.size()), num_features, binning, seed,
             max_rows, pool);
}

FeatureQuantizer FeatureQuantizer::fit(std::span<const FeatureRows> sets, int num_features,
                                       const std::string& binning, std::uint64_t seed,
                                       std::size_t max_rows, ThreadPool* pool) {
  if (binning != "quantile" && binning != "uniform")
    throw Error("", "binning", "quantile or uniform", "'" + binning + "'");
  OMNI_CHECK(num_features >= 1) << "num_features " << num_features;
  for (const FeatureRows& s : sets)
    OMNI_CHECK(s.count == 0 || (s.data && s.stride >= std::size_t(num_features)))
        << "rows of stride " << s.stride << " for " << num_features << " features";
  const std::vector<const float*> rows = pick_rows(sets, seed, std::max<std::size_t>(1, max_rows));
  const bool quantile = binning == "quantile";
  FeatureQuantizer q;
  q.num_features_ = num_features;
  q.edges_.assign(std::size_t(num_features) * kEdges, 0.0F);
  const auto fit_features = [&](std::size_t f0, std::size_t f1) {
    std::vector<float> v;
    v.reserve(rows.size());
    for (std::size_t f = f0; f < f1; ++f) {
      v.clear();
      for (const float* r : rows)
        if (std::isfinite(r[f])) v.push_back(r[f]);
      float* e = q.edges_.data() + f * kEdges;
      if (v.empty()) {  // no finite value: every finite sample in bin 255, no split possible
        std::fill(e, e + kEdges, 0.0F);
        continue;
      }
      if (quantile) {
        std::sort(v.begin(), v.end());
        for (int b = 1; b <= kEdges; ++b) e[b - 1] = v[v.size() * std::size_t(b) / kBins];
      } else {
        const auto [lo, hi] = std::minmax_element(v.begin(), v.end());
        const double a = *lo, w = double(*hi) - double(*lo);
        for (int b = 1; b <= kEdges; ++b) e[b - 1] = float(a + w * b / kBins);
        for (int b = 1; b < kEdges; ++b) e[b] = std::max(e[b], e[b - 1]);  // rounding
      }
    }
  };
  if (pool)
    pool->parallel_for(0, std::size_t(num_features), fit_features, pool->size() * 4);
  else
    fit_features(0, std::size_t(num_features));
  return q;
}

std::uint8_t FeatureQuantizer::bin(int feature, float x) const {
  if (std::isnan(x)) return 0;
  const float* e = edges_.data() + std::size_t(feature) * kEdges;
  return std::uint8_t(std::upper_bound(e, e + kEdges, x) - e);
}

std::span<const float> FeatureQuantizer::edges(int feature) const {
  return {edges_.data() + std::size_t(feature) * kEdges, std::size_t(kEdges)};
}

void FeatureQuantizer::quantize(const float* x, std::uint8_t* out) const {
  for (int f = 0; f < num_features_; ++f) out[f] = bin(f, x[f]);
}

}  // namespace omni
