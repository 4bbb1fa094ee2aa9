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
    // Columns gathered a block of features at a time: each row's block is one cache line or two.
    constexpr std::size_t kBlock = 16;
    std::vector<std::vector<float>> cols(kBlock);
    for (auto& c : cols) c.reserve(rows.size());
    for (std::size_t fb = f0; fb < f1; fb += kBlock) {
      const std::size_t nb = std::min(kBlock, f1 - fb);
      for (std::size_t j = 0; j < nb; ++j) cols[j].clear();
      for (const float* r : rows)
        for (std::size_t j = 0; j < nb; ++j)
          if (std::isfinite(r[fb + j])) cols[j].push_back(r[fb + j]);
      for (std::size_t j = 0; j < nb; ++j) {
        std::vector<float>& v = cols[j];
        float* e = q.edges_.data() + (fb + j) * kEdges;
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
    }
  };
  if (pool)
    pool->parallel_for(0, std::size_t(num_features), fit_features, pool->size() * 4);
  else
    fit_features(0, std::size_t(num_features));
  return q;
}

namespace {
// The number of the 255 non-decreasing edges that are <= x, by a branch-free binary search
// (x is not NaN).
inline std::uint8_t count_le(const float* e, float x) {
  int pos = 0;
  for (int step = 128; step > 0; step >>= 1) pos += (e[pos + step - 1] <= x) ? step : 0;
  return std::uint8_t(pos);
}
}  // namespace

std::uint8_t FeatureQuantizer::bin(int feature, float x) const {
  if (std::isnan(x)) return 0;
  return count_le(edges_.data() + std::size_t(feature) * kEdges, x);
}

std::span<const float> FeatureQuantizer::edges(int feature) const {
  return {edges_.data() + std::size_t(feature) * kEdges, std::size_t(kEdges)};
}

void FeatureQuantizer::quantize(const float* x, std::uint8_t* out) const {
  const float* e = edges_.data();
  for (int f = 0; f < num_features_; ++f, e += kEdges)
    out[f] = std::isnan(x[f]) ? 0 : count_le(e, x[f]);
}

}  // namespace omni
