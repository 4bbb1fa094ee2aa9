// Boosted model: tree storage, scoring, soft cascade. The file format is in model_io.cpp.
// Hand-written rather than OpenCV's ml::Boost: scoring windows in place through an offset table,
// the per-tree soft cascade and the 256-bin trainer are what the detector needs and cv::ml has
// none of them.
#include "omni/boost/model.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "omni/core/error.hpp"

namespace omni {

const char* to_string(BoostVariant variant) {
  return variant == BoostVariant::kReal ? "real" : "discrete";
}

BoostVariant parse_boost_variant(const std::string& text, const std::string& file) {
  if (text == "real") return BoostVariant::kReal;
  if (text == "discrete") return BoostVariant::kDiscrete;
  throw Error(file, "variant", "real or discrete", "'" + text + "'");
}

BoostModel::BoostModel(BoostVariant variant, int depth, int num_features, nlohmann::json layout)
    : variant_(variant), depth_(depth), num_features_(num_features), layout_(std::move(layout)) {
  OMNI_CHECK(depth >= 1 && depth <= kMaxDepth) << "depth " << depth;
  OMNI_CHECK(num_features >= 1) << "num_features " << num_features;
  OMNI_CHECK(layout_.is_object()) << "layout must be a JSON object";
}

std::span<const std::int32_t> BoostModel::features(int t) const {
  return {features_.data() + std::size_t(t) * nodes_per_tree(), std::size_t(nodes_per_tree())};
}
std::span<const float> BoostModel::thresholds(int t) const {
  return {thresholds_.data() + std::size_t(t) * nodes_per_tree(), std::size_t(nodes_per_tree())};
}
std::span<const float> BoostModel::leaves(int t) const {
  return {leaves_.data() + std::size_t(t) * leaves_per_tree(), std::size_t(leaves_per_tree())};
}

void BoostModel::add_tree(std::span<const std::int32_t> features,
                          std::span<const float> thresholds, std::span<const float> leaves) {
  OMNI_CHECK(int(features.size()) == nodes_per_tree() &&
             int(thresholds.size()) == nodes_per_tree() && int(leaves.size()) == leaves_per_tree())
      << "tree shape does not match depth " << depth_;
  for (std::int32_t f : features) OMNI_CHECK(f >= 0 && f < num_features_) << "feature " << f;
  features_.insert(features_.end(), features.begin(), features.end());
  thresholds_.insert(thresholds_.end(), thresholds.begin(), thresholds.end());
  leaves_.insert(leaves_.end(), leaves.begin(), leaves.end());
  ++num_trees_;
  cascade_.clear();
}

void BoostModel::truncate(int n) {
  OMNI_CHECK(n >= 0 && n <= num_trees_) << "truncate to " << n << " of " << num_trees_;
  num_trees_ = n;
  features_.resize(std::size_t(n) * nodes_per_tree());
  thresholds_.resize(std::size_t(n) * nodes_per_tree());
  leaves_.resize(std::size_t(n) * leaves_per_tree());
  if (!cascade_.empty()) cascade_.resize(std::size_t(n));
}

namespace {

// One tree of depth D: node k's children are 2k+1 (x < threshold) and 2k+2 (x >= threshold).
template <int D, class Get>
inline float eval_tree(const std::int32_t* f, const float* thr, const float* leaf, const Get& get) {
  int k = 0;
  for (int l = 0; l < D; ++l) k = 2 * k + 1 + int(get(f[k]) >= thr[k]);
  return leaf[k - ((1 << D) - 1)];
}

// Sums trees [0, n) in order; with a cascade, stops at the first running sum below its threshold.
template <int D, bool Cascade, class Get>
inline bool sum_trees(const std::int32_t* f, const float* thr, const float* leaf,
                      const float* cascade, int n, const Get& get, float* out) {
  constexpr int kNodes = (1 << D) - 1, kLeaves = 1 << D;
  float s = 0.0F;
  for (int t = 0; t < n; ++t) {
    s += eval_tree<D>(f + t * kNodes, thr + t * kNodes, leaf + t * kLeaves, get);
    if constexpr (Cascade) {
      if (s < cascade[t]) {
        *out = s;
        return false;
      }
    }
  }
  *out = s;
  return true;
}

template <bool Cascade, class Get>
inline bool dispatch(int depth, const std::int32_t* f, const float* thr, const float* leaf,
                     const float* cascade, int n, const Get& get, float* out) {
  switch (depth) {
    case 1: return sum_trees<1, Cascade>(f, thr, leaf, cascade, n, get, out);
    case 2: return sum_trees<2, Cascade>(f, thr, leaf, cascade, n, get, out);
    case 3: return sum_trees<3, Cascade>(f, thr, leaf, cascade, n, get, out);
    default: return sum_trees<4, Cascade>(f, thr, leaf, cascade, n, get, out);
  }
}

}  // namespace

float BoostModel::score(const float* x) const {
  float s;
  dispatch<false>(depth_, features_.data(), thresholds_.data(), leaves_.data(), nullptr,
                  num_trees_, [x](std::int32_t i) { return x[i]; }, &s);
  return s;
}

float BoostModel::score(const float* base, const std::int32_t* offsets) const {
  float s;
  dispatch<false>(depth_, features_.data(), thresholds_.data(), leaves_.data(), nullptr,
                  num_trees_, [base, offsets](std::int32_t i) { return base[offsets[i]]; }, &s);
  return s;
}

float BoostModel::partial_score(const float* x, int n) const {
  n = std::clamp(n, 0, num_trees_);
  float s;
  dispatch<false>(depth_, features_.data(), thresholds_.data(), leaves_.data(), nullptr, n,
                  [x](std::int32_t i) { return x[i]; }, &s);
  return s;
}

bool BoostModel::score_cascade(const float* x, float* score) const {
  const auto get = [x](std::int32_t i) { return x[i]; };
  if (cascade_.empty())
    return dispatch<false>(depth_, features_.data(), thresholds_.data(), leaves_.data(), nullptr,
                           num_trees_, get, score);
  return dispatch<true>(depth_, features_.data(), thresholds_.data(), leaves_.data(),
                        cascade_.data(), num_trees_, get, score);
}

bool BoostModel::score_cascade(const float* base, const std::int32_t* offsets,
                               float* score) const {
  const auto get = [base, offsets](std::int32_t i) { return base[offsets[i]]; };
  if (cascade_.empty())
    return dispatch<false>(depth_, features_.data(), thresholds_.data(), leaves_.data(), nullptr,
                           num_trees_, get, score);
  return dispatch<true>(depth_, features_.data(), thresholds_.data(), leaves_.data(),
                        cascade_.data(), num_trees_, get, score);
}

BoostScorer BoostModel::bind(std::span<const std::int32_t> offsets) const {
  OMNI_CHECK(int(offsets.size()) == num_features_)
      << "offset table has " << offsets.size() << " entries, the model " << num_features_
      << " features";
  BoostScorer s;
  s.depth_ = depth_;
  s.num_trees_ = num_trees_;
  s.offsets_.resize(features_.size());
  for (std::size_t i = 0; i < features_.size(); ++i) s.offsets_[i] = offsets[features_[i]];
  s.thresholds_ = thresholds_;
  s.leaves_ = leaves_;
  s.cascade_ = cascade_;
  return s;
}

float BoostScorer::score(const float* base) const {
  float s;
  dispatch<false>(depth_, offsets_.data(), thresholds_.data(), leaves_.data(), nullptr,
                  num_trees_, [base](std::int32_t o) { return base[o]; }, &s);
  return s;
}

bool BoostScorer::score_cascade(const float* base, float* score) const {
  const auto get = [base](std::int32_t o) { return base[o]; };
  if (cascade_.empty())
    return dispatch<false>(depth_, offsets_.data(), thresholds_.data(), leaves_.data(), nullptr,
                           num_trees_, get, score);
  return dispatch<true>(depth_, offsets_.data(), thresholds_.data(), leaves_.data(),
                        cascade_.data(), num_trees_, get, score);
}

float BoostModel::probability(float score) {
  return 1.0F / (1.0F + std::exp(-2.0F * score));
}

void BoostModel::set_cascade_thresholds(std::vector<float> thresholds) {
  OMNI_CHECK(thresholds.empty() || int(thresholds.size()) == num_trees_)
      << "cascade has " << thresholds.size() << " thresholds for " << num_trees_ << " trees";
  cascade_ = std::move(thresholds);
}

std::size_t BoostModel::calibrate_cascade(const float* positives, std::size_t count,
                                          std::size_t stride, float min_final_score,
                                          float slack) {
  OMNI_CHECK(slack >= 0.0F) << "slack " << slack;
  std::vector<float> lowest(std::size_t(num_trees_), std::numeric_limits<float>::infinity());
  std::vector<float> running(lowest.size());
  std::size_t used = 0;
  for (std::size_t i = 0; i < count; ++i) {
    const float* x = positives + i * stride;
    float s = 0.0F;
    for (int t = 0; t < num_trees_; ++t) {
      // The same arithmetic as score(): one tree at a time, added in order.
      float tree;
      dispatch<false>(depth_, features_.data() + std::size_t(t) * nodes_per_tree(),
                      thresholds_.data() + std::size_t(t) * nodes_per_tree(),
                      leaves_.data() + std::size_t(t) * leaves_per_tree(), nullptr, 1,
                      [x](std::int32_t f) { return x[f]; }, &tree);
      s += tree;
      running[std::size_t(t)] = s;
    }
    if (num_trees_ == 0 || s < min_final_score) continue;
    ++used;
    for (int t = 0; t < num_trees_; ++t)
      lowest[std::size_t(t)] = std::min(lowest[std::size_t(t)], running[std::size_t(t)]);
  }
  if (used == 0) {
    cascade_.clear();
    return 0;
  }
  for (float& v : lowest) v -= slack;
  cascade_ = std::move(lowest);
  return used;
}

}  // namespace omni
