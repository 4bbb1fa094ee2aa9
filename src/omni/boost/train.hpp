#pragma once
// AdaBoost training over small decision trees on quantised features, after Dollár's toolbox
// (adaBoostTrain / binaryTreeTrain): each feature is quantised to 256 bins (uint8); a node's best
// split comes from per-feature weighted class histograms over the bins; features are searched in
// parallel on the core thread pool. Deterministic given the seed, for any number of threads.
//
// Typical use (a detector with hard-negative mining):
//   FeatureQuantizer q = FeatureQuantizer::fit({pos_rows, neg_rows}, num_features, "quantile", 1);
//   TrainingSet set(q);
//   set.add_rows(pos_rows, true, pool);  set.add_rows(neg_rows, false, pool);
//   BoostModel model = train_boost(set, layout, options, pool, &report);
//   ... mine false positives, set.add_rows(hard_rows, false, pool), train again ...
#include <nlohmann/json.hpp>

#include <cstddef>
#include <cstdint>
#include <functional>
#include <initializer_list>
#include <span>
#include <string>
#include <vector>

#include "omni/boost/model.hpp"
#include "omni/core/options.hpp"
#include "omni/core/thread_pool.hpp"

namespace omni {

// A view of row-major float samples: row i is data[i * stride .. i * stride + num_features).
struct FeatureRows {
  const float* data = nullptr;
  std::size_t count = 0;   // rows
  std::size_t stride = 0;  // floats between rows (>= the number of features)
};

// Per-feature quantisation to 256 bins. Each feature has 255 non-decreasing bin edges; the bin
// of x is the number of edges <= x (0..255), so bin(f, x) >= b exactly when x >= edge(f, b) for
// b in 1..255. That makes a split "bin >= b" the float split "x >= edge(f, b)": a model trained on
// bins scores the training samples' float features exactly as it scored their bins.
class FeatureQuantizer {
 public:
  static constexpr int kBins = 256;

  FeatureQuantizer() = default;
  // Fits the edges on the given sets (all rows of all sets, or a seeded subsample of at most
  // max_rows rows). binning: "quantile" (edges at the 1/256 quantiles of each feature: bins hold
  // equal counts, good for heavy-tailed features such as gradients) or "uniform" (equal-width
  // bins between each feature's min and max, Dollár's choice).
  // pool: features are fitted in parallel on it (nullptr: on the calling thread). Rows with
  // NaN or infinite values take part, but only finite values place edges. Throws omni::Error
  // (field "binning") for an unknown binning.
  static FeatureQuantizer fit(std::initializer_list<FeatureRows> sets, int num_features,
                              const std::string& binning = "quantile", std::uint64_t seed = 1,
                              std::size_t max_rows = 20000, ThreadPool* pool = nullptr);
  static FeatureQuantizer fit(std::span<const FeatureRows> sets, int num_features,
                              const std::string& binning = "quantile", std::uint64_t seed = 1,
                              std::size_t max_rows = 20000, ThreadPool* pool = nullptr);

  int num_features() const { return num_features_; }
  // NaN falls in bin 0 (a split sends it left, as float scoring does).
  std::uint8_t bin(int feature, float x) const;
  // Edge b (1..255) of a feature: the smallest float value of bin b and above.
  float edge(int feature, int b) const { return edges_[std::size_t(feature) * 255 + b - 1]; }
  std::span<const float> edges(int feature) const;
  // Quantises num_features floats of one sample into out[0 .. num_features).
  void quantize(const float* x, std::uint8_t* out) const;

 private:
  int num_features_ = 0;
  std::vector<float> edges_;  // num_features * 255, non-decreasing per feature
};

// Quantised training samples (positives and negatives), grown by rows; training reads it.
class TrainingSet {
 public:
  TrainingSet() = default;
  explicit TrainingSet(FeatureQuantizer quantizer);

  // Quantises and appends rows (in parallel over rows on the pool).
  void add_rows(const FeatureRows& rows, bool positive, ThreadPool& pool);
  void add_row(const float* x, bool positive);
  void reserve(std::size_t rows);
  // Drops the negatives from index keep on (in the order they were added).
  void truncate_negatives(std::size_t keep);

  const FeatureQuantizer& quantizer() const { return quantizer_; }
  int num_features() const { return quantizer_.num_features(); }
  std::size_t size() const { return labels_.size(); }
  std::size_t num_positives() const { return num_pos_; }
  std::size_t num_negatives() const { return labels_.size() - num_pos_; }
  // Sample i's bins (num_features bytes) and label (1 positive, 0 negative), in insertion order.
  const std::uint8_t* row(std::size_t i) const { return rows_.data() + i * num_features(); }
  std::uint8_t label(std::size_t i) const { return labels_[i]; }

 private:
  FeatureQuantizer quantizer_;
  std::vector<std::uint8_t> rows_;    // sample-major, size() * num_features
  std::vector<std::uint8_t> labels_;  // 1 = positive
  std::size_t num_pos_ = 0;
  std::vector<std::size_t> neg_index_;  // row index of each negative, in insertion order
};

struct BoostTrainOptions {
  std::string variant = "real";   // "real" (ACF's) or "discrete"
  int depth = 2;                  // tree depth, [1, 4]
  int num_trees = 2048;           // weak learners, [1, 65536]
  // Fraction of the features each tree may split on, drawn per tree from the seed, (0, 1].
  double feature_fraction = 1.0;
  // A node is split only when it holds at least this share of the total sample weight, [0, 1)
  // (Dollár's minWeight).
  double min_weight = 0.01;
  // Weight trimming: each tree's split search skips the lightest samples that together hold
  // less than this share of the weight (leaf values still use every sample), [0, 0.5). Late
  // trees concentrate the weight on few samples, so this speeds training several times.
  double weight_trim = 0.01;
  // Positives and negatives are each given half the initial weight (as Dollár's toolbox does).
  // Stop as soon as the ensemble classifies every training sample correctly (score >= 0 for
  // positives, < 0 for negatives). Training also stops when a tree is no better than chance.
  bool stop_at_zero_error = false;
  // Real AdaBoost's leaf values are clamped to [-max_leaf, max_leaf] (half log-odds units).
  double max_leaf = 4.0;          // (0, 20]
  std::uint64_t seed = 1;         // feature subsampling, quantiser subsampling
  // Soft cascade (BoostModel::calibrate_cascade) on the training positives after training:
  // threshold t is the smallest running score after t+1 trees among the positives whose full
  // score is >= cascade_min_score, minus cascade_slack.
  bool cascade = true;
  double cascade_min_score = 0.0;  // score units
  double cascade_slack = 0.0;      // score units, >= 0

  template <class V>
  void visit(V& v) {
    v("variant", variant, "real | discrete");
    v("depth", depth, "[1, 4]");
    v("num_trees", num_trees, "[1, 65536]");
    v("feature_fraction", feature_fraction, "(0, 1]");
    v("min_weight", min_weight, "[0, 1): share of the total weight a node needs to split");
    v("weight_trim", weight_trim, "[0, 0.5): weight share the split search may skip");
    v("stop_at_zero_error", stop_at_zero_error, "stop when the training error is 0");
    v("max_leaf", max_leaf, "(0, 20], real AdaBoost leaf clamp");
    v("seed", seed, "random seed");
    v("cascade", cascade, "calibrate a soft cascade on the training positives");
    v("cascade_min_score", cascade_min_score, "score of the positives the cascade keeps");
    v("cascade_slack", cascade_slack, ">= 0, score units below the positives' minimum");
  }
  void check() const;
};

// What training did, tree by tree.
struct BoostTrainReport {
  std::vector<double> tree_error;      // weighted error of each tree (its own classification)
  std::vector<double> training_error;  // ensemble error on the training set after each tree
  std::vector<double> loss;            // sum of the (normalised-at-start) weights after each tree
  std::string stop_reason;             // "num_trees", "zero_error", "chance", "no_split"
  double seconds = 0.0;                // wall time of training
};

// Called after each tree with the number of trees trained so far (progress bars). May not throw.
using BoostProgress = std::function<void(int trees_done)>;

// Trains on a quantised set (needs at least one positive and one negative; throws omni::Error
// otherwise). layout: the feature layout the model expects (stored in the file, checked at load).
BoostModel train_boost(const TrainingSet& set, const nlohmann::json& layout,
                       const BoostTrainOptions& options, ThreadPool& pool,
                       BoostTrainReport* report = nullptr, const BoostProgress& progress = {});

// Convenience: fits a quantiser on both sets, quantises them and trains.
BoostModel train_boost(const FeatureRows& positives, const FeatureRows& negatives,
                       int num_features, const nlohmann::json& layout,
                       const BoostTrainOptions& options, ThreadPool& pool,
                       BoostTrainReport* report = nullptr, const BoostProgress& progress = {},
                       const std::string& binning = "quantile");

}  // namespace omni
