#pragma once
// A boosted ensemble of small decision trees (AdaBoost, Dollár's ACF style): inference on raw
// float features, a soft cascade, a probability estimate and the versioned model file
// (docs/formats.md, "Boosted model"). Training is in boost/train.hpp.
//
// Trees are complete binary trees of depth d (1-4): 2^d - 1 split nodes in breadth-first order
// (node k has children 2k+1 and 2k+2) and 2^d leaves. A split node sends a sample to its right
// child when x[feature] >= threshold, else to its left child (NaN goes left). A node that was
// not split during training has threshold +inf and identical subtrees, so every tree has the
// same shape and scoring is branch-free. A tree's leaves hold its contribution to the score
// (real AdaBoost: half the log-odds of the leaf; discrete AdaBoost: +-alpha).
//
// Scoring sums the trees in order, in float; a cascaded score sums in the same order and
// compares the running sum with the tree's rejection threshold after each tree, so when a
// sample is not rejected its cascaded score is bit for bit the full score.
#include <nlohmann/json.hpp>

#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace omni {

enum class BoostVariant { kReal, kDiscrete };

// "real" / "discrete"; parse throws omni::Error(field "variant") on anything else.
const char* to_string(BoostVariant variant);
BoostVariant parse_boost_variant(const std::string& text, const std::string& file = "");

class BoostScorer;

class BoostModel {
 public:
  static constexpr int kFormatVersion = 1;
  static constexpr int kMaxDepth = 4;

  BoostModel() = default;
  // An empty ensemble of the given shape (training fills it with add_tree); num_features is the
  // length of the feature vectors it scores; layout is the caller's description of those features
  // (a JSON object, e.g. {"kind":"acf","window_cells":[20,20],"channels":8,"shrink":4}).
  BoostModel(BoostVariant variant, int depth, int num_features, nlohmann::json layout);

  BoostVariant variant() const { return variant_; }
  int depth() const { return depth_; }
  int num_trees() const { return num_trees_; }
  int num_features() const { return num_features_; }
  int nodes_per_tree() const { return (1 << depth_) - 1; }
  int leaves_per_tree() const { return 1 << depth_; }
  const nlohmann::json& layout() const { return layout_; }

  // Tree t's split nodes and leaves (nodes_per_tree() / leaves_per_tree() entries each).
  std::span<const std::int32_t> features(int t) const;
  std::span<const float> thresholds(int t) const;
  std::span<const float> leaves(int t) const;

  // Appends a tree: features in [0, num_features), thresholds (+inf for a node that does not
  // split), leaves. Clears the cascade (its thresholds no longer fit).
  void add_tree(std::span<const std::int32_t> features, std::span<const float> thresholds,
                std::span<const float> leaves);
  // Keeps the first n trees (n <= num_trees) and the cascade thresholds of those.
  void truncate(int n);

  // --- scoring (no allocation, no throw; x must hold num_features() values) ---

  // The full score of a contiguous feature vector: sum over all trees.
  float score(const float* x) const;
  // The full score of a sample whose feature f is base[offsets[f]] (offsets: num_features()
  // entries): a detection window scored in place in its channel image.
  float score(const float* base, const std::int32_t* offsets) const;
  // The score after the first n trees (n <= num_trees()).
  float partial_score(const float* x, int n) const;

  // Soft cascade: sums the trees in order and stops at the first tree t whose running sum is
  // below cascade_thresholds()[t]. Returns false when rejected (*score then holds the running sum
  // at rejection); true when not rejected, with *score equal to score(x) bit for bit. Without a
  // cascade (has_cascade() false) it is score() and returns true.
  bool score_cascade(const float* x, float* score) const;
  bool score_cascade(const float* base, const std::int32_t* offsets, float* score) const;

  // A scorer with the offsets resolved into each node once (faster than score(base, offsets)):
  // offsets has num_features() entries; the scorer holds its own copy of the trees.
  BoostScorer bind(std::span<const std::int32_t> offsets) const;

  // Probability that the sample is positive, from its (full) score s: p = 1 / (1 + exp(-2 s)).
  // Real AdaBoost's score estimates half the log-odds (Friedman, Hastie, Tibshirani 2000), so
  // this is its natural calibration; for discrete AdaBoost it is the same monotone map (a ranking,
  // less well calibrated).
  static float probability(float score);

  // --- soft cascade ---

  bool has_cascade() const { return !cascade_.empty(); }
  // One threshold per tree (num_trees() entries) or empty.
  const std::vector<float>& cascade_thresholds() const { return cascade_; }
  void set_cascade_thresholds(std::vector<float> thresholds);  // size num_trees() or 0
  // Calibrates the cascade on positives (rows of num_features() floats, row stride `stride`
  // floats): among the positives whose full score is >= min_final_score, threshold t is the
  // smallest running score after t+1 trees, minus slack (>= 0, score units). No positive with a
  // full score >= min_final_score is then rejected. With no such positive the cascade is cleared.
  // Returns the number of positives used.
  std::size_t calibrate_cascade(const float* positives, std::size_t count, std::size_t stride,
                                float min_final_score = 0.0F, float slack = 0.0F);

  // --- file ---

  // Writes the model file (JSON, docs/formats.md "Boosted model"). Throws omni::Error naming the
  // file when it cannot be written.
  void save(const std::string& path) const;
  // Reads a model file and checks it against the caller's expected feature layout: a model whose
  // layout differs from expected_layout (any key or value) is an omni::Error naming the file and
  // both layouts. Malformed files throw omni::Error naming the file and field; sizes are checked
  // against the file size before anything is allocated.
  static BoostModel load(const std::string& path, const nlohmann::json& expected_layout);
  // The same without the layout check (tools that inspect models).
  static BoostModel load_any(const std::string& path);
  // The model as a JSON document / from one (file names the source in errors).
  nlohmann::json to_json() const;
  static BoostModel from_json(const nlohmann::json& doc, const std::string& file = "");

  // Provenance the trainer records in the file (free-form JSON object; not used for scoring).
  const nlohmann::json& info() const { return info_; }
  void set_info(nlohmann::json info) { info_ = std::move(info); }

 private:
  friend class BoostScorer;
  BoostVariant variant_ = BoostVariant::kReal;
  int depth_ = 2, num_trees_ = 0, num_features_ = 0;
  nlohmann::json layout_ = nlohmann::json::object();
  nlohmann::json info_ = nlohmann::json::object();
  std::vector<std::int32_t> features_;  // num_trees * nodes_per_tree
  std::vector<float> thresholds_;       // num_trees * nodes_per_tree
  std::vector<float> leaves_;           // num_trees * leaves_per_tree
  std::vector<float> cascade_;          // num_trees or empty
};

// A model bound to a feature offset table: feature f of a sample is base[offsets[f]]. Scores are
// bit for bit those of BoostModel::score(base, offsets) / score_cascade(base, offsets, ...).
class BoostScorer {
 public:
  BoostScorer() = default;
  float score(const float* base) const;
  bool score_cascade(const float* base, float* score) const;
  int num_trees() const { return num_trees_; }
  bool has_cascade() const { return !cascade_.empty(); }

 private:
  friend class BoostModel;
  int depth_ = 2, num_trees_ = 0;
  std::vector<std::int32_t> offsets_;  // per node: offsets[feature]
  std::vector<float> thresholds_, leaves_, cascade_;
};

}  // namespace omni
