#include "omni/boost/train.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <set>

#include "omni/boost/test_data.hpp"
#include "omni/core/error.hpp"

namespace omni {
namespace {

const nlohmann::json kLayout = {{"kind", "synthetic"}, {"features", 8}};

double error_rate(const BoostModel& m, const testing::SyntheticSet& s) {
  std::size_t wrong = 0, total = 0;
  const FeatureRows rows[2] = {s.positives(), s.negatives()};
  for (int c = 0; c < 2; ++c)
    for (std::size_t i = 0; i < rows[c].count; ++i, ++total)
      wrong += (m.score(rows[c].data + i * rows[c].stride) >= 0.0F) != (c == 0);
  return double(wrong) / double(total);
}

TEST(Quantizer, BinsAndEdgesAgree) {
  for (const char* binning : {"quantile", "uniform"}) {
    const auto s = testing::make_synthetic(3000, 8, 0.0, 5);
    const FeatureQuantizer q =
        FeatureQuantizer::fit({s.positives(), s.negatives()}, 8, binning, 1, 1000);
    SplitMix64 rng{9};
    for (int f = 0; f < 8; ++f) {
      const auto e = q.edges(f);
      ASSERT_EQ(e.size(), 255u);
      for (std::size_t b = 1; b < e.size(); ++b) EXPECT_LE(e[b - 1], e[b]);
      for (int k = 0; k < 2000; ++k) {
        // Values around and on the edges: bin(x) >= b exactly when x >= edge(b).
        float x = float(rng.uniform() * 1.2 - 0.1);
        if (k % 4 == 0) x = q.edge(f, 1 + int(rng.below(255)));
        const int bin = q.bin(f, x);
        for (int b = 1; b <= 255; ++b) ASSERT_EQ(bin >= b, x >= q.edge(f, b)) << binning;
      }
      EXPECT_EQ(q.bin(f, std::numeric_limits<float>::quiet_NaN()), 0);
      EXPECT_EQ(q.bin(f, std::numeric_limits<float>::infinity()), 255);
      EXPECT_EQ(q.bin(f, -1e30F), 0);
    }
    // Quantile bins of a uniform feature hold about equal counts.
    if (std::string(binning) == "quantile") {
      std::vector<int> count(256, 0);
      for (std::size_t i = 0; i < s.pos.size() / 8; ++i) ++count[q.bin(0, s.pos[i * 8])];
      for (std::size_t i = 0; i < s.neg.size() / 8; ++i) ++count[q.bin(0, s.neg[i * 8])];
      for (int b = 0; b < 256; ++b) EXPECT_LT(count[b], 40) << b;
    }
  }
  EXPECT_THROW(FeatureQuantizer::fit({}, 3, "log"), Error);
}

TEST(Quantizer, ConstantAndNonFiniteFeatures) {
  std::vector<float> rows = {1.0F, std::numeric_limits<float>::quiet_NaN(), 2.0F,
                             1.0F, std::numeric_limits<float>::infinity(), 3.0F};
  const FeatureQuantizer q = FeatureQuantizer::fit({FeatureRows{rows.data(), 2, 3}}, 3);
  for (float e : q.edges(1)) EXPECT_TRUE(std::isfinite(e));
  EXPECT_EQ(q.bin(0, 1.0F), 255);  // every edge is 1
  EXPECT_EQ(q.bin(0, 0.5F), 0);
}

TEST(TrainingSet, TruncateNegativesKeepsOrder) {
  const auto s = testing::make_synthetic(200, 8, 0.0, 3);
  ThreadPool pool(2);
  TrainingSet set(FeatureQuantizer::fit({s.positives(), s.negatives()}, 8));
  set.add_rows(s.negatives(), false, pool);
  set.add_rows(s.positives(), true, pool);
  set.add_row(s.neg.data(), false);
  const std::size_t np = set.num_positives(), nn = set.num_negatives();
  ASSERT_EQ(nn, s.negatives().count + 1);
  set.truncate_negatives(10);
  EXPECT_EQ(set.num_positives(), np);
  EXPECT_EQ(set.num_negatives(), 10u);
  std::vector<std::uint8_t> want(8);
  set.quantizer().quantize(s.neg.data() + 9 * 8, want.data());
  EXPECT_EQ(std::memcmp(set.row(9), want.data(), 8), 0);
  EXPECT_EQ(set.label(10), 1);
}

TEST(Train, SeparableErrorFallsAndGeneralises) {
  const auto train = testing::make_synthetic(3000, 8, 0.0, 1);
  const auto test = testing::make_synthetic(3000, 8, 0.0, 2);
  ThreadPool pool(2);
  for (const char* variant : {"real", "discrete"}) {
    BoostTrainOptions o;
    o.variant = variant;
    o.num_trees = 120;
    BoostTrainReport rep;
    const BoostModel m =
        train_boost(train.positives(), train.negatives(), 8, kLayout, o, pool, &rep);
    ASSERT_GE(m.num_trees(), 20) << variant << " " << rep.stop_reason;
    ASSERT_EQ(rep.training_error.size(), std::size_t(m.num_trees()));
    EXPECT_GT(rep.training_error.front(), 0.05) << variant;
    EXPECT_LT(rep.training_error.back(), 0.5 * rep.training_error.front()) << variant;
    EXPECT_LT(rep.training_error.back(), 0.02) << variant;
    EXPECT_LT(rep.loss.back(), rep.loss.front()) << variant;
    EXPECT_NEAR(error_rate(m, train), rep.training_error.back(), 1e-12) << variant;
    EXPECT_LT(error_rate(m, test), 0.05) << variant;
  }
}

TEST(Train, NoisyLabels) {
  const auto train = testing::make_synthetic(4000, 8, 0.1, 11);
  const auto clean_test = testing::make_synthetic(3000, 8, 0.0, 12);
  ThreadPool pool(2);
  BoostTrainOptions o;
  o.num_trees = 60;
  BoostTrainReport rep;
  const BoostModel m = train_boost(train.positives(), train.negatives(), 8, kLayout, o, pool, &rep);
  // The training error falls towards the 10 % noise floor; the error on clean held-out labels
  // stays near it (AdaBoost starts fitting the flipped labels: about 0.07 after 5 trees, 0.10
  // after 60).
  EXPECT_LT(rep.training_error.back(), 0.6 * rep.training_error.front());
  EXPECT_GT(rep.training_error.back(), 0.05);
  EXPECT_LT(error_rate(m, clean_test), 0.12);
}

TEST(Train, StopsAtZeroError) {
  // Separable by one threshold: a stump fits it, and real AdaBoost stops at once.
  const auto s = testing::make_synthetic(1000, 8, 0.0, 4);
  std::vector<float> pos, neg;
  for (std::size_t i = 0; i < s.pos.size() / 8; ++i)
    for (int f = 0; f < 8; ++f) pos.push_back(f == 5 ? 2.0F + s.pos[i * 8] : s.pos[i * 8 + f]);
  ThreadPool pool(1);
  BoostTrainOptions o;
  o.num_trees = 50;
  o.stop_at_zero_error = true;
  BoostTrainReport rep;
  const BoostModel m = train_boost(FeatureRows{pos.data(), pos.size() / 8, 8}, s.negatives(), 8,
                                   kLayout, o, pool, &rep);
  EXPECT_EQ(rep.stop_reason, "zero_error");
  EXPECT_EQ(m.num_trees(), 1);
  EXPECT_EQ(m.features(0)[0], 5);
  EXPECT_EQ(rep.training_error.back(), 0.0);
}

TEST(Train, DeterministicForAnyThreadCount) {
  const auto s = testing::make_synthetic(1500, 8, 0.05, 21);
  BoostTrainOptions o;
  o.num_trees = 40;
  o.feature_fraction = 0.5;
  o.depth = 3;
  o.seed = 77;
  ThreadPool one(1), three(3);
  const BoostModel a = train_boost(s.positives(), s.negatives(), 8, kLayout, o, one);
  const BoostModel b = train_boost(s.positives(), s.negatives(), 8, kLayout, o, three);
  EXPECT_EQ(a.to_json().dump(), b.to_json().dump());
  o.seed = 78;  // another seed picks other feature subsets
  const BoostModel c = train_boost(s.positives(), s.negatives(), 8, kLayout, o, three);
  EXPECT_NE(a.to_json().dump(), c.to_json().dump());
}

TEST(Train, FeatureFractionLimitsEachTree) {
  const auto s = testing::make_synthetic(800, 8, 0.0, 6);
  ThreadPool pool(2);
  BoostTrainOptions o;
  o.num_trees = 30;
  o.feature_fraction = 0.125;  // one feature a tree: every node of a tree splits on it
  o.depth = 2;
  const BoostModel m = train_boost(s.positives(), s.negatives(), 8, kLayout, o, pool);
  std::set<int> used;
  for (int t = 0; t < m.num_trees(); ++t) {
    const auto f = m.features(t);
    const auto thr = m.thresholds(t);
    for (int k = 1; k < 3; ++k)
      if (std::isfinite(thr[k])) {
        EXPECT_EQ(f[k], f[0]);
      }
    used.insert(f[0]);
  }
  EXPECT_GT(used.size(), 2u);
}

TEST(Train, DepthsAndTreeShape) {
  const auto s = testing::make_synthetic(1000, 8, 0.0, 8);
  ThreadPool pool(2);
  for (int depth = 1; depth <= 4; ++depth) {
    BoostTrainOptions o;
    o.num_trees = 10;
    o.depth = depth;
    const BoostModel m = train_boost(s.positives(), s.negatives(), 8, kLayout, o, pool);
    EXPECT_EQ(m.depth(), depth);
    EXPECT_EQ(m.num_trees(), 10);
    EXPECT_EQ(int(m.leaves(0).size()), 1 << depth);
    for (float v : m.leaves(3)) EXPECT_LE(std::fabs(v), 4.0F);
  }
}

TEST(Train, MinWeightStopsSplitting) {
  const auto s = testing::make_synthetic(1000, 8, 0.0, 8);
  ThreadPool pool(1);
  BoostTrainOptions o;
  o.num_trees = 20;
  o.min_weight = 0.99;  // only the root holds that much weight
  const BoostModel m = train_boost(s.positives(), s.negatives(), 8, kLayout, o, pool);
  for (int t = 0; t < m.num_trees(); ++t) {
    EXPECT_TRUE(std::isfinite(m.thresholds(t)[0]));
    EXPECT_TRUE(std::isinf(m.thresholds(t)[1]));
    EXPECT_TRUE(std::isinf(m.thresholds(t)[2]));
    EXPECT_EQ(m.leaves(t)[0], m.leaves(t)[1]);  // a node that does not split: equal leaves
  }
}

TEST(Train, BadInput) {
  ThreadPool pool(1);
  const auto s = testing::make_synthetic(100, 8, 0.0, 8);
  BoostTrainOptions o;
  EXPECT_THROW(train_boost(s.positives(), FeatureRows{}, 8, kLayout, o, pool), Error);
  o.depth = 5;
  EXPECT_THROW(train_boost(s.positives(), s.negatives(), 8, kLayout, o, pool), Error);
  o = {};
  o.variant = "gentle";
  EXPECT_THROW(check_options(o), Error);
  o = {};
  EXPECT_THROW(train_boost(s.positives(), s.negatives(), 8, nlohmann::json::array(), o, pool),
               Error);
}

TEST(Train, OptionsLoadFromYaml) {
  BoostTrainOptions o;
  load_options(YAML::Load("{variant: discrete, depth: 3, num_trees: 64, cascade_slack: 0.5}"), o);
  EXPECT_EQ(o.variant, "discrete");
  EXPECT_EQ(o.depth, 3);
  EXPECT_THROW(load_options(YAML::Load("{depht: 3}"), o), Error);
  EXPECT_THROW(load_options(YAML::Load("{feature_fraction: 0}"), o), Error);
}

}  // namespace
}  // namespace omni
