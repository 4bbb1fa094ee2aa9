// AdaBoost over complete decision trees of depth 1-4 on 256-bin quantised features (train.hpp).
//
// Each tree is grown level by level. One pass per level over every candidate feature (in parallel
// on the pool, features split into chunks) builds that feature's weighted class histograms over
// the 256 bins for every node of the level; a scan of the cumulative histograms gives the
// feature's best bin threshold per node. Criteria:
// - real AdaBoost: the Schapire-Singer normaliser Z = sqrt(wp_l wn_l) + sqrt(wp_r wn_r), the
//   exponential loss the split leaves once its leaves take their optimal values;
// - discrete AdaBoost: the weighted classification error of the split, either polarity (as
//   Dollár's binaryTreeTrain does).
// Every feature's result depends only on that feature's pass, and results merge in feature order
// (ties: the lowest feature, then the lowest bin), so the model does not depend on the thread
// count. Sample weights are recomputed from the running scores after each tree (log-domain, so
// they never underflow); running scores are float sums in tree order, exactly the model's float
// scoring.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>

#include "omni/boost/train.hpp"
#include "omni/core/error.hpp"
#include "omni/core/random.hpp"

namespace omni {

void BoostTrainOptions::check() const {
  require(variant == "real" || variant == "discrete", "variant", "real or discrete");
  require(depth >= 1 && depth <= BoostModel::kMaxDepth, "depth", "an integer in [1, 4]");
  require(num_trees >= 1 && num_trees <= 65536, "num_trees", "an integer in [1, 65536]");
  require(feature_fraction > 0.0 && feature_fraction <= 1.0, "feature_fraction",
          "a number in (0, 1]");
  require(min_weight >= 0.0 && min_weight < 1.0, "min_weight", "a number in [0, 1)");
  require(max_leaf > 0.0 && max_leaf <= 20.0, "max_leaf", "a number in (0, 20]");
  require(weight_trim >= 0.0 && weight_trim < 0.5, "weight_trim", "a number in [0, 0.5)");
  require(std::isfinite(cascade_min_score), "cascade_min_score", "a finite number");
  require(cascade_slack >= 0.0 && std::isfinite(cascade_slack), "cascade_slack",
          "a finite number >= 0");
}

namespace {

constexpr int kBins = FeatureQuantizer::kBins;
constexpr std::uint16_t kNoSplit = kBins;  // a bin threshold no sample reaches

// Split choice for one node: criterion (lower is better), feature, bin threshold.
struct Split {
  double crit = std::numeric_limits<double>::infinity();
  std::int32_t feature = 0;
  int bin = kNoSplit;
};

// The training samples feature-major: bins[f * n + i].
std::vector<std::uint8_t> transpose(const TrainingSet& set, ThreadPool& pool) {
  const std::size_t n = set.size(), nf = std::size_t(set.num_features());
  std::vector<std::uint8_t> out(n * nf);
  constexpr std::size_t kBlock = 64;
  pool.parallel_for(
      0, (nf + kBlock - 1) / kBlock,
      [&](std::size_t b0, std::size_t b1) {
        for (std::size_t fb = b0 * kBlock; fb < std::min(nf, b1 * kBlock); fb += kBlock) {
          const std::size_t fe = std::min(nf, fb + kBlock);
          for (std::size_t i = 0; i < n; ++i) {
            const std::uint8_t* r = set.row(i);
            for (std::size_t f = fb; f < fe; ++f) out[f * n + i] = r[f];
          }
        }
      },
      pool.size() * 4);
  return out;
}

// The criterion of a node split into (left, right) sums, given the node's totals.
inline double criterion(bool real, double lp, double ln, double wp, double wn) {
  const double rp = wp - lp, rn = wn - ln;
  if (real) return std::sqrt(std::max(0.0, lp * ln)) + std::sqrt(std::max(0.0, rp * rn));
  return std::min(lp + rn, ln + rp);
}

class TreeTrainer {
 public:
  TreeTrainer(const std::vector<std::uint8_t>& xt, const std::vector<std::uint8_t>& labels,
              std::size_t n, const BoostTrainOptions& o, ThreadPool& pool)
      : xt_(xt), labels_(labels), n_(n), o_(o), pool_(pool), real_(o.variant == "real"),
        depth_(o.depth) {
    node_.resize(n);
    order_.resize(n);
  }

  // Grows one tree on the normalised weights w over the given features. Fills the per-node
  // feature / bin threshold (kNoSplit: not split) and per-sample leaf index. Returns false when
  // the root could not be split.
  bool grow(const std::vector<float>& w, const std::vector<std::int32_t>& features) {
    const int nodes = (1 << depth_) - 1;
    feature_.assign(std::size_t(nodes), 0);
    bin_.assign(std::size_t(nodes), kNoSplit);
    std::fill(node_.begin(), node_.end(), std::uint8_t(0));
    // Node state: 0 live (may split), 1 not split (all its samples go left), 2 empty.
    std::vector<std::uint8_t> state(std::size_t(2 * nodes + 1), 0);
    sums_.assign(std::size_t(2 * nodes + 1) * 2, 0.0);
    trim_sums_.assign(sums_.size(), 0.0);
    double total = 0.0;
    for (std::size_t i = 0; i < n_; ++i) total += w[i];
    select_samples(w, total);
    for (int level = 0; level < depth_; ++level) {
      const int first = (1 << level) - 1, count = 1 << level;
      // Class sums of this level's nodes, over all samples (the min_weight test) and over the
      // samples the split search sees (its criterion).
      for (std::size_t i = 0; i < n_; ++i) sums_[std::size_t(node_[i]) * 2 + labels_[i]] += w[i];
      for (std::uint32_t i : used_)
        trim_sums_[std::size_t(node_[i]) * 2 + labels_[i]] += w[i];
      std::vector<int> active;  // level-local indices of nodes that try to split
      for (int j = 0; j < count; ++j) {
        const std::size_t k = std::size_t(first + j);
        const double wn = sums_[k * 2], wp = sums_[k * 2 + 1];
        if (state[k] == 0) {
          if (wp + wn < o_.min_weight * total || wp <= 0.0 || wn <= 0.0 ||
              trim_sums_[k * 2] <= 0.0 || trim_sums_[k * 2 + 1] <= 0.0)
            state[k] = 1;
          else
            active.push_back(j);
        }
      }
      if (!active.empty()) search_level(w, features, first, count, active);
      // Apply: split nodes route by bin, others send everything left.
      for (int j = 0; j < count; ++j) {
        const std::size_t k = std::size_t(first + j);
        if (state[k] == 0 && bin_[k] == kNoSplit) state[k] = 1;
        if (state[k] == 0) continue;
        state[2 * k + 1] = state[k] == 1 ? 1 : 2;  // not split (its samples) or empty
        state[2 * k + 2] = 2;
      }
      for (std::size_t i = 0; i < n_; ++i) {
        const std::size_t k = node_[i];
        const std::uint16_t b = bin_[k];
        const int go_right = b != kNoSplit && xt_[std::size_t(feature_[k]) * n_ + i] >= b;
        node_[i] = std::uint8_t(2 * k + 1 + go_right);
      }
    }
    for (std::size_t i = 0; i < n_; ++i) sums_[std::size_t(node_[i]) * 2 + labels_[i]] += w[i];
    state_ = std::move(state);
    return bin_[0] != kNoSplit;
  }

  // Class sums (negative, positive) of node k; an empty node takes its nearest non-empty
  // ancestor's (all leaves below a node that did not split get the same value).
  std::pair<double, double> sums_of(int k) const {
    while (k > 0 && state_[std::size_t(k)] == 2) k = (k - 1) / 2;
    return {sums_[std::size_t(k) * 2], sums_[std::size_t(k) * 2 + 1]};
  }

  const std::vector<std::int32_t>& features() const { return feature_; }
  const std::vector<std::uint16_t>& bins() const { return bin_; }
  // Leaf index (0 .. 2^depth - 1) of sample i after grow().
  int leaf_of(std::size_t i) const { return node_[i] - ((1 << depth_) - 1); }
  // Samples the split search used for the last tree.
  std::size_t samples_used() const { return used_.size(); }

 private:
  // Weight trimming (Friedman, Hastie, Tibshirani 2000): the split search skips the lightest
  // samples that together hold less than weight_trim of the weight; leaves use every sample.
  void select_samples(const std::vector<float>& w, double total) {
    used_.clear();
    if (o_.weight_trim <= 0.0) {
      for (std::size_t i = 0; i < n_; ++i) used_.push_back(std::uint32_t(i));
      return;
    }
    std::iota(order_.begin(), order_.end(), std::uint32_t(0));
    std::sort(order_.begin(), order_.end(), [&](std::uint32_t a, std::uint32_t b) {
      return w[a] != w[b] ? w[a] < w[b] : a < b;
    });
    double dropped = 0.0;
    std::size_t cut = 0;
    while (cut < n_ && dropped + w[order_[cut]] < o_.weight_trim * total) dropped += w[order_[cut++]];
    std::vector<std::uint8_t> keep(n_, 1);
    for (std::size_t j = 0; j < cut; ++j) keep[order_[j]] = 0;
    for (std::size_t i = 0; i < n_; ++i)
      if (keep[i]) used_.push_back(std::uint32_t(i));
  }

  void search_level(const std::vector<float>& w, const std::vector<std::int32_t>& features,
                    int first, int count, const std::vector<int>& active) {
    // The samples of the active nodes among those used, with their histogram slot (level-local
    // node * 2 + label) and weight, contiguous for the per-feature passes.
    std::vector<std::uint8_t> is_active(std::size_t(count), 0);
    for (int j : active) is_active[std::size_t(j)] = 1;
    idx_.clear();
    slot_.clear();
    wt_.clear();
    for (std::uint32_t i : used_) {
      const int j = node_[i] - first;
      if (!is_active[std::size_t(j)]) continue;
      idx_.push_back(i);
      slot_.push_back(std::uint16_t((j * 2 + labels_[i]) * kBins));
      wt_.push_back(w[i]);
    }
    const std::size_t na = active.size(), m = idx_.size();
    results_.assign(features.size() * na, Split{});
    pool_.parallel_for(
        0, features.size(),
        [&](std::size_t c0, std::size_t c1) {
          std::vector<float> hist(std::size_t(count) * 2 * kBins);
          for (std::size_t c = c0; c < c1; ++c) {
            const std::int32_t f = features[c];
            std::fill(hist.begin(), hist.end(), 0.0F);
            const std::uint8_t* x = xt_.data() + std::size_t(f) * n_;
            for (std::size_t j = 0; j < m; ++j) hist[slot_[j] + x[idx_[j]]] += wt_[j];
            for (std::size_t a = 0; a < na; ++a) {
              const std::size_t k = std::size_t(first + active[a]);
              const double wn = trim_sums_[k * 2], wp = trim_sums_[k * 2 + 1];
              const float* hn = hist.data() + std::size_t(active[a] * 2) * kBins;
              const float* hp = hn + kBins;
              double ln = 0.0, lp = 0.0;
              Split best;
              for (int b = 1; b < kBins; ++b) {  // left: bins < b
                ln += hn[b - 1];
                lp += hp[b - 1];
                const double c2 = criterion(real_, lp, ln, wp, wn);
                if (c2 < best.crit) best = {c2, f, b};
              }
              results_[c * na + a] = best;
            }
          }
        },
        pool_.size() * 8);
    for (std::size_t a = 0; a < na; ++a) {
      const std::size_t k = std::size_t(first + active[a]);
      const double wn = trim_sums_[k * 2], wp = trim_sums_[k * 2 + 1];
      // Not splitting: Z = sqrt(wp wn) (real) or the minority weight (discrete).
      const double unsplit = real_ ? std::sqrt(wp * wn) : std::min(wp, wn);
      Split best;
      for (std::size_t c = 0; c < features.size(); ++c)
        if (results_[c * na + a].crit < best.crit) best = results_[c * na + a];
      if (best.bin != kNoSplit && best.crit < unsplit * (1.0 - 1e-9)) {
        feature_[k] = best.feature;
        bin_[k] = std::uint16_t(best.bin);
      }
    }
  }

  const std::vector<std::uint8_t>& xt_;
  const std::vector<std::uint8_t>& labels_;
  std::size_t n_;
  const BoostTrainOptions& o_;
  ThreadPool& pool_;
  bool real_;
  int depth_;
  std::vector<std::uint8_t> node_, state_;
  std::vector<std::uint32_t> order_, used_, idx_;
  std::vector<std::uint16_t> slot_;
  std::vector<float> wt_;
  std::vector<double> sums_, trim_sums_;
  std::vector<std::int32_t> feature_;
  std::vector<std::uint16_t> bin_;
  std::vector<Split> results_;
};

}  // namespace

BoostModel train_boost(const TrainingSet& set, const nlohmann::json& layout,
                       const BoostTrainOptions& options, ThreadPool& pool,
                       BoostTrainReport* report, const BoostProgress& progress) {
  BoostTrainOptions o = options;
  check_options(o);
  if (set.num_positives() == 0 || set.num_negatives() == 0)
    throw Error("", "training set", "at least one positive and one negative sample",
                std::to_string(set.num_positives()) + " positives, " +
                    std::to_string(set.num_negatives()) + " negatives");
  if (!layout.is_object()) throw Error("", "layout", "a JSON object", layout.type_name());
  const auto start = std::chrono::steady_clock::now();
  const bool real = o.variant == "real";
  const std::size_t n = set.size();
  const int nf = set.num_features();
  const FeatureQuantizer& q = set.quantizer();
  std::vector<std::uint8_t> labels(n);
  for (std::size_t i = 0; i < n; ++i) labels[i] = set.label(i);
  const std::vector<std::uint8_t> xt = transpose(set, pool);

  BoostModel model(real ? BoostVariant::kReal : BoostVariant::kDiscrete, o.depth, nf, layout);
  BoostTrainReport rep;
  const int nodes = (1 << o.depth) - 1, nleaves = 1 << o.depth;
  // Initial weights: half to the positives, half to the negatives; log-domain.
  const double log_init_pos = std::log(0.5 / double(set.num_positives()));
  const double log_init_neg = std::log(0.5 / double(set.num_negatives()));
  std::vector<float> running(n, 0.0F), w(n);
  std::vector<double> logw(n);
  const auto update_weights = [&]() -> double {
    double top = -std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < n; ++i) {
      logw[i] = labels[i] ? log_init_pos - double(running[i]) : log_init_neg + double(running[i]);
      top = std::max(top, logw[i]);
    }
    double sum = 0.0;
    for (std::size_t i = 0; i < n; ++i) sum += std::exp(logw[i] - top);
    for (std::size_t i = 0; i < n; ++i) w[i] = float(std::exp(logw[i] - top) / sum);
    return std::exp(top) * sum;  // the exponential loss (may underflow to 0)
  };
  update_weights();

  TreeTrainer trainer(xt, labels, n, o, pool);
  std::vector<std::int32_t> all(static_cast<std::size_t>(nf));
  std::iota(all.begin(), all.end(), 0);
  const std::size_t subset = std::max<std::size_t>(
      1, std::size_t(std::llround(o.feature_fraction * double(nf))));
  std::vector<std::vector<std::uint16_t>> tree_bins;  // for the cascade's quantised replay
  std::vector<float> thr(static_cast<std::size_t>(nodes)), leaf(static_cast<std::size_t>(nleaves));
  std::vector<std::int32_t> feat(static_cast<std::size_t>(nodes));
  rep.stop_reason = "num_trees";
  for (int t = 0; t < o.num_trees; ++t) {
    std::vector<std::int32_t> features = all;
    if (subset < std::size_t(nf)) {
      SplitMix64 rng{mix64(o.seed + 0x9e3779b97f4a7c15ULL * std::uint64_t(t + 1))};
      for (std::size_t i = 0; i < subset; ++i)
        std::swap(features[i], features[i + rng.below(features.size() - i)]);
      features.resize(subset);
      std::sort(features.begin(), features.end());
    }
    if (!trainer.grow(w, features)) {
      rep.stop_reason = "no_split";
      break;
    }
    // Leaf values.
    for (int j = 0; j < nleaves; ++j) {
      const auto [wn, wp] = trainer.sums_of(nodes + j);
      if (real) {
        constexpr double kEps = 1e-12;
        leaf[std::size_t(j)] = float(std::clamp(0.5 * std::log((wp + kEps) / (wn + kEps)),
                                                -o.max_leaf, o.max_leaf));
      } else {
        leaf[std::size_t(j)] = wp > wn ? 1.0F : -1.0F;
      }
    }
    double err = 0.0;  // weighted error of the tree's own sign
    for (std::size_t i = 0; i < n; ++i) {
      const bool pos = leaf[std::size_t(trainer.leaf_of(i))] > 0.0F;
      if (pos != bool(labels[i])) err += w[i];
    }
    if (!real) {
      if (err >= 0.5 - 1e-12) {
        rep.stop_reason = "chance";
        break;
      }
      const double alpha =
          std::min(o.max_leaf, 0.5 * std::log((1.0 - err) / std::max(err, 1e-300)));
      for (float& v : leaf) v *= float(alpha);
    }
    for (int k = 0; k < nodes; ++k) {
      const std::uint16_t b = trainer.bins()[std::size_t(k)];
      feat[std::size_t(k)] = b == kNoSplit ? 0 : trainer.features()[std::size_t(k)];
      thr[std::size_t(k)] =
          b == kNoSplit ? std::numeric_limits<float>::infinity() : q.edge(feat[std::size_t(k)], b);
    }
    model.add_tree(feat, thr, leaf);
    tree_bins.push_back(trainer.bins());
    std::size_t wrong = 0;
    for (std::size_t i = 0; i < n; ++i) {
      running[i] += leaf[std::size_t(trainer.leaf_of(i))];
      wrong += labels[i] ? running[i] < 0.0F : running[i] >= 0.0F;
    }
    rep.tree_error.push_back(err);
    rep.training_error.push_back(double(wrong) / double(n));
    rep.loss.push_back(update_weights());
    if (progress) progress(t + 1);
    if (o.stop_at_zero_error && wrong == 0) {
      rep.stop_reason = "zero_error";
      break;
    }
  }

  // Soft cascade on the training positives, replaying the trees on their bins: a node sends a
  // sample right when bin >= b, which is x >= edge(f, b) on its float features, so these running
  // sums are the float model's on the samples the bins came from.
  if (o.cascade && model.num_trees() > 0) {
    const int nt = model.num_trees();
    std::vector<float> lowest(std::size_t(nt), std::numeric_limits<float>::infinity());
    std::vector<float> sums(lowest.size());
    std::size_t used = 0;
    for (std::size_t i = 0; i < n; ++i) {
      if (!labels[i]) continue;
      const std::uint8_t* r = set.row(i);
      float s = 0.0F;
      for (int t = 0; t < nt; ++t) {
        const auto f = model.features(t);
        const auto& b = tree_bins[std::size_t(t)];
        int k = 0;
        for (int l = 0; l < o.depth; ++l)
          k = 2 * k + 1 + int(b[std::size_t(k)] != kNoSplit && r[f[std::size_t(k)]] >= b[std::size_t(k)]);
        s += model.leaves(t)[std::size_t(k - nodes)];
        sums[std::size_t(t)] = s;
      }
      if (s < float(o.cascade_min_score)) continue;
      ++used;
      for (int t = 0; t < nt; ++t)
        lowest[std::size_t(t)] = std::min(lowest[std::size_t(t)], sums[std::size_t(t)]);
    }
    if (used > 0) {
      for (float& v : lowest) v -= float(o.cascade_slack);
      model.set_cascade_thresholds(std::move(lowest));
    }
  }
  rep.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (report) *report = std::move(rep);
  return model;
}

BoostModel train_boost(const FeatureRows& positives, const FeatureRows& negatives,
                       int num_features, const nlohmann::json& layout,
                       const BoostTrainOptions& options, ThreadPool& pool,
                       BoostTrainReport* report, const BoostProgress& progress,
                       const std::string& binning) {
  const FeatureRows sets[] = {positives, negatives};
  TrainingSet set(FeatureQuantizer::fit(sets, num_features, binning, options.seed, 20000, &pool));
  set.reserve(positives.count + negatives.count);
  set.add_rows(positives, true, pool);
  set.add_rows(negatives, false, pool);
  return train_boost(set, layout, options, pool, report, progress);
}

}  // namespace omni
