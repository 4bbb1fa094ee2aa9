#include "omni/boost/model.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>

#include "omni/boost/test_data.hpp"
#include "omni/boost/train.hpp"
#include "omni/core/error.hpp"
#include "omni/core/testing.hpp"

namespace omni {
namespace {

const nlohmann::json kLayout = {{"kind", "synthetic"}, {"window_cells", {4, 2}}, {"channels", 1}};
constexpr int kF = 8;

std::uint32_t bits(float v) {
  std::uint32_t b;
  std::memcpy(&b, &v, sizeof b);
  return b;
}

// A small trained model and held-out data (shared by the tests: training is the slow part).
struct Fixture {
  testing::SyntheticSet train = testing::make_synthetic(2000, kF, 0.05, 31);
  testing::SyntheticSet test = testing::make_synthetic(2000, kF, 0.05, 32);
  BoostModel model;
  Fixture() {
    ThreadPool pool(2);
    BoostTrainOptions o;
    o.num_trees = 64;
    model = train_boost(train.positives(), train.negatives(), kF, kLayout, o, pool);
  }
};
const Fixture& fixture() {
  static const Fixture f;
  return f;
}

void write(const std::filesystem::path& p, const std::string& text) {
  std::ofstream(p, std::ios::binary) << text;
}

TEST(BoostModel, HandBuiltTreeScores) {
  BoostModel m(BoostVariant::kReal, 2, 3, kLayout);
  const std::int32_t f[] = {0, 1, 2};
  const float thr[] = {0.5F, 0.25F, std::numeric_limits<float>::infinity()};
  const float leaf[] = {-1.0F, -0.5F, 2.0F, 2.0F};
  m.add_tree(f, thr, leaf);
  const float a[] = {0.1F, 0.1F, 9.0F}, b[] = {0.1F, 0.3F, 0.0F}, c[] = {0.5F, 0.0F, 100.0F};
  EXPECT_EQ(m.score(a), -1.0F);
  EXPECT_EQ(m.score(b), -0.5F);
  EXPECT_EQ(m.score(c), 2.0F);  // x >= threshold goes right; +inf never splits
  const float nan[] = {std::numeric_limits<float>::quiet_NaN(), 0.0F, 0.0F};
  EXPECT_EQ(m.score(nan), -1.0F);  // NaN goes left
  EXPECT_NEAR(BoostModel::probability(0.0F), 0.5F, 1e-7);
  EXPECT_NEAR(BoostModel::probability(1.0F), 1.0 / (1.0 + std::exp(-2.0)), 1e-6);
  EXPECT_THROW(m.add_tree(std::vector<std::int32_t>{0, 1, 3}, thr, leaf), CheckFailure);
}

TEST(BoostModel, OffsetScoringEqualsContiguous) {
  const BoostModel& m = fixture().model;
  const auto& t = fixture().test;
  // The features laid out in a bigger "channel image", feature f at base[offsets[f]].
  std::vector<std::int32_t> offsets(kF);
  for (int f = 0; f < kF; ++f) offsets[std::size_t(f)] = (f % 4) + 37 * (f / 4);
  const BoostScorer scorer = m.bind(offsets);
  std::vector<float> image(200, -7.0F);
  for (std::size_t i = 0; i < t.neg.size() / kF; ++i) {
    const float* x = t.neg.data() + i * kF;
    for (int f = 0; f < kF; ++f) image[std::size_t(offsets[std::size_t(f)]) + 5] = x[f];
    const float full = m.score(x);
    EXPECT_EQ(bits(m.score(image.data() + 5, offsets.data())), bits(full));
    EXPECT_EQ(bits(scorer.score(image.data() + 5)), bits(full));
    EXPECT_EQ(bits(m.partial_score(x, m.num_trees())), bits(full));
    float a, b;
    const bool ka = m.score_cascade(image.data() + 5, offsets.data(), &a);
    const bool kb = scorer.score_cascade(image.data() + 5, &b);
    EXPECT_EQ(ka, kb);
    EXPECT_EQ(bits(a), bits(b));
  }
}

TEST(BoostModel, CascadeKeepsTrainingPositivesAndAgreesWithFullSum) {
  const BoostModel& m = fixture().model;
  ASSERT_TRUE(m.has_cascade());
  ASSERT_EQ(int(m.cascade_thresholds().size()), m.num_trees());
  // The trainer calibrated on quantised positives; the float scores must agree with it: no
  // training positive with a full score >= 0 is rejected.
  const auto& tr = fixture().train;
  for (std::size_t i = 0; i < tr.pos.size() / kF; ++i) {
    const float* x = tr.pos.data() + i * kF;
    float s;
    const bool kept = m.score_cascade(x, &s);
    if (m.score(x) >= 0.0F) {
      EXPECT_TRUE(kept) << i;
    }
  }
  // On held-out data: whatever the cascade keeps has exactly the full score; what it rejects
  // was below a threshold after some tree; it rejects some negatives.
  std::size_t rejected = 0, total = 0;
  for (const auto* set : {&fixture().test.pos, &fixture().test.neg}) {
    for (std::size_t i = 0; i < set->size() / kF; ++i, ++total) {
      const float* x = set->data() + i * kF;
      float s;
      const float full = m.score(x);
      if (m.score_cascade(x, &s)) {
        EXPECT_EQ(bits(s), bits(full));
      } else {
        ++rejected;
        bool below = false;
        for (int t = 0; t < m.num_trees() && !below; ++t)
          below = m.partial_score(x, t + 1) < m.cascade_thresholds()[std::size_t(t)];
        EXPECT_TRUE(below);
      }
    }
  }
  EXPECT_GT(rejected, total / 10);
}

TEST(BoostModel, CalibrateCascadeOnFloats) {
  BoostModel m = fixture().model;
  const auto& tr = fixture().train;
  const std::size_t n = tr.pos.size() / kF;
  const std::size_t used = m.calibrate_cascade(tr.pos.data(), n, kF, 0.0F, 0.0F);
  EXPECT_GT(used, n / 2);
  // The same thresholds the trainer derived from the bins.
  EXPECT_EQ(m.cascade_thresholds(), fixture().model.cascade_thresholds());
  // Slack lowers every threshold by itself.
  m.calibrate_cascade(tr.pos.data(), n, kF, 0.0F, 1.0F);
  for (std::size_t t = 0; t < m.cascade_thresholds().size(); ++t)
    EXPECT_EQ(m.cascade_thresholds()[t], fixture().model.cascade_thresholds()[t] - 1.0F);
  // Calibrated on the positives scoring >= 0.5 only: none of those is rejected.
  m.calibrate_cascade(tr.pos.data(), n, kF, 0.5F, 0.0F);
  for (std::size_t i = 0; i < n; ++i) {
    float s;
    if (m.score(tr.pos.data() + i * kF) >= 0.5F) {
      EXPECT_TRUE(m.score_cascade(tr.pos.data() + i * kF, &s));
    }
  }
  EXPECT_EQ(m.calibrate_cascade(tr.pos.data(), n, kF, 1e9F, 0.0F), 0u);
  EXPECT_FALSE(m.has_cascade());
}

TEST(BoostModel, TruncateKeepsPrefix) {
  BoostModel m = fixture().model;
  const float* x = fixture().test.pos.data();
  const float p = m.partial_score(x, 10);
  m.truncate(10);
  EXPECT_EQ(m.num_trees(), 10);
  EXPECT_EQ(bits(m.score(x)), bits(p));
  EXPECT_EQ(m.cascade_thresholds().size(), 10u);
}

TEST(BoostModel, SaveLoadBitIdentical) {
  const auto dir = testing::fresh_temp_dir("boost_io");
  BoostModel m = fixture().model;
  m.set_info({{"command", "test"}});
  for (BoostVariant v : {BoostVariant::kReal, BoostVariant::kDiscrete}) {
    const std::string path = (dir / "m.json").string();
    if (v == BoostVariant::kDiscrete) {
      ThreadPool pool(1);
      BoostTrainOptions o;
      o.variant = "discrete";
      o.num_trees = 16;
      o.depth = 3;
      m = train_boost(fixture().train.positives(), fixture().train.negatives(), kF, kLayout, o,
                      pool);
    }
    m.save(path);
    const BoostModel r = BoostModel::load(path, kLayout);
    EXPECT_EQ(r.variant(), v);
    EXPECT_EQ(r.depth(), m.depth());
    EXPECT_EQ(r.num_trees(), m.num_trees());
    EXPECT_EQ(r.info(), m.info());
    EXPECT_EQ(r.cascade_thresholds(), m.cascade_thresholds());
    for (const auto* set : {&fixture().test.pos, &fixture().test.neg})
      for (std::size_t i = 0; i < set->size() / kF; ++i) {
        const float* x = set->data() + i * kF;
        float a, b;
        ASSERT_EQ(bits(r.score(x)), bits(m.score(x)));
        ASSERT_EQ(r.score_cascade(x, &a), m.score_cascade(x, &b));
        ASSERT_EQ(bits(a), bits(b));
      }
    EXPECT_EQ(r.to_json().dump(), m.to_json().dump());
  }
}

TEST(BoostModel, LayoutMismatchNamesBoth) {
  const auto dir = testing::fresh_temp_dir("boost_layout");
  const std::string path = (dir / "m.json").string();
  fixture().model.save(path);
  nlohmann::json other = kLayout;
  other["channels"] = 10;
  try {
    BoostModel::load(path, other);
    FAIL() << "no error";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_EQ(e.file(), path);
    EXPECT_EQ(e.field(), "layout");
    EXPECT_NE(what.find("\"channels\":10"), std::string::npos) << what;
    EXPECT_NE(what.find("\"channels\":1"), std::string::npos) << what;
  }
  EXPECT_NO_THROW(BoostModel::load_any(path));
}

TEST(BoostModel, BadFilesGiveErrorsNamingFileAndField) {
  const auto dir = testing::fresh_temp_dir("boost_bad");
  const std::string path = (dir / "bad.json").string();
  const nlohmann::json good = fixture().model.to_json();
  const auto expect_error = [&](const std::string& text, const std::string& field) {
    write(path, text);
    try {
      BoostModel::load_any(path);
      ADD_FAILURE() << "no error for field " << field;
    } catch (const Error& e) {
      EXPECT_EQ(e.file(), path);
      EXPECT_EQ(e.field(), field) << e.what();
    }
  };
  const auto edit = [&](auto fn) {
    nlohmann::json d = good;
    fn(d);
    return d.dump();
  };
  expect_error("", "");
  expect_error("{\"format\": ", "");
  expect_error("[1, 2]", "");
  expect_error(edit([](auto& d) { d.erase("format"); }), "format");
  expect_error(edit([](auto& d) { d["format_version"] = 2; }), "format_version");
  expect_error(edit([](auto& d) { d["variant"] = "gentle"; }), "variant");
  expect_error(edit([](auto& d) { d["depth"] = 7; }), "depth");
  expect_error(edit([](auto& d) { d["depth"] = "2"; }), "depth");
  expect_error(edit([](auto& d) { d["num_trees"] = 1000000; }), "num_trees");  // > file size
  expect_error(edit([](auto& d) { d["num_trees"] = 65; }), "trees.feature");
  expect_error(edit([](auto& d) { d["num_trees"] = -1; }), "num_trees");
  expect_error(edit([](auto& d) { d["trees"]["feature"][4] = 8; }), "trees.feature[4]");
  expect_error(edit([](auto& d) { d["trees"]["feature"][4] = 1.5; }), "trees.feature[4]");
  expect_error(edit([](auto& d) { d["trees"]["threshold"][2] = "x"; }), "trees.threshold[2]");
  expect_error(edit([](auto& d) { d["trees"]["leaf"][3] = nullptr; }), "trees.leaf[3]");
  expect_error(edit([](auto& d) { d["trees"]["leaf"][3] = 1e300; }), "trees.leaf[3]");
  expect_error(edit([](auto& d) { d["trees"]["leaf"].erase(0); }), "trees.leaf");
  expect_error(edit([](auto& d) { d["cascade"] = {1.0, 2.0}; }), "cascade");
  expect_error(edit([](auto& d) { d["layout"] = 3; }), "layout");
  expect_error(edit([](auto& d) {
                 d["num_trees"] = 0;
                 d["trees"] = 5;
               }),
               "trees");
  try {
    BoostModel::load_any((dir / "missing.json").string());
    ADD_FAILURE() << "no error for a missing file";
  } catch (const Error& e) {
    EXPECT_EQ(e.file(), (dir / "missing.json").string());
  }
  // Every truncation of a good file is an error, never a crash.
  const std::string text = good.dump();
  for (std::size_t cut = 0; cut < text.size(); cut += 397) {
    write(path, text.substr(0, cut));
    EXPECT_THROW(BoostModel::load_any(path), Error) << cut;
  }
}

}  // namespace
}  // namespace omni
