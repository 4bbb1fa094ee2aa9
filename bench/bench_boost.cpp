// boost layer: scoring 2048 depth-2 trees a window (the pedestrian detector's per-window cost)
// and training speed per tree on 3200 features x 20k samples (the detector's training set size).
#include <benchmark/benchmark.h>

#include <cmath>
#include <vector>

#include "omni/boost/model.hpp"
#include "omni/boost/train.hpp"
#include "omni/core/random.hpp"

namespace {

constexpr int kChannels = 8, kSide = 128, kWin = 20;  // 128 x 128 x 8 channels, 20 x 20 windows
constexpr int kFeatures = kWin * kWin * kChannels;    // 3200

// Channel images, channel-major, values in [0, 1).
std::vector<float> channel_image() {
  std::vector<float> img(std::size_t(kChannels) * kSide * kSide);
  omni::SplitMix64 rng{3};
  for (float& v : img) v = float(rng.uniform());
  return img;
}

// Feature f = (channel c, row y, column x) of a window at base: base[c * side^2 + y * side + x].
std::vector<std::int32_t> window_offsets() {
  std::vector<std::int32_t> off;
  for (int c = 0; c < kChannels; ++c)
    for (int y = 0; y < kWin; ++y)
      for (int x = 0; x < kWin; ++x) off.push_back(c * kSide * kSide + y * kSide + x);
  return off;
}

omni::BoostModel random_model(int trees) {
  omni::BoostModel m(omni::BoostVariant::kReal, 2, kFeatures, nlohmann::json::object());
  omni::SplitMix64 rng{5};
  for (int t = 0; t < trees; ++t) {
    const std::int32_t f[3] = {std::int32_t(rng.below(kFeatures)), std::int32_t(rng.below(kFeatures)),
                               std::int32_t(rng.below(kFeatures))};
    const float thr[3] = {float(rng.uniform()), float(rng.uniform()), float(rng.uniform())};
    const float leaf[4] = {float(rng.gauss() * 0.1), float(rng.gauss() * 0.1),
                           float(rng.gauss() * 0.1), float(rng.gauss() * 0.1)};
    m.add_tree(f, thr, leaf);
  }
  return m;
}

// All 109 x 109 window positions of the 128 x 128 cells, one scored per iteration.
void BM_BoostScoreWindow2048Bound(benchmark::State& state) {
  const auto img = channel_image();
  const auto off = window_offsets();
  const omni::BoostScorer scorer = random_model(2048).bind(off);
  int pos = 0;
  for (auto _ : state) {
    const int y = pos / (kSide - kWin + 1), x = pos % (kSide - kWin + 1);
    benchmark::DoNotOptimize(scorer.score(img.data() + y * kSide + x));
    pos = (pos + 1) % ((kSide - kWin + 1) * (kSide - kWin + 1));
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_BoostScoreWindow2048Bound);

void BM_BoostScoreWindow2048Offsets(benchmark::State& state) {
  const auto img = channel_image();
  const auto off = window_offsets();
  const omni::BoostModel model = random_model(2048);
  int pos = 0;
  for (auto _ : state) {
    const int y = pos / (kSide - kWin + 1), x = pos % (kSide - kWin + 1);
    benchmark::DoNotOptimize(model.score(img.data() + y * kSide + x, off.data()));
    pos = (pos + 1) % ((kSide - kWin + 1) * (kSide - kWin + 1));
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_BoostScoreWindow2048Offsets);

void BM_BoostScoreContiguous2048(benchmark::State& state) {
  std::vector<float> x(kFeatures);
  omni::SplitMix64 rng{7};
  for (float& v : x) v = float(rng.uniform());
  const omni::BoostModel model = random_model(2048);
  for (auto _ : state) benchmark::DoNotOptimize(model.score(x.data()));
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_BoostScoreContiguous2048);

// Training: 20k samples (5k positives) x 3200 features on 2 threads; time per tree (the
// iteration trains 4 trees after the quantised set is built once).
void BM_BoostTrainTree3200x20k(benchmark::State& state) {
  constexpr std::size_t kSamples = 20000, kChunk = 1000;
  omni::ThreadPool pool(2);
  std::vector<float> rows(kChunk * kFeatures);
  omni::SplitMix64 rng{11};
  const auto fill = [&](std::size_t first) {
    for (std::size_t i = 0; i < kChunk; ++i) {
      const bool pos = (first + i) % 4 == 0;
      for (int f = 0; f < kFeatures; ++f) {
        // A weak planted signal on a few hundred features.
        const double shift = pos && f % 11 == 0 ? 0.15 : 0.0;
        rows[i * kFeatures + std::size_t(f)] = float(rng.uniform() + shift);
      }
    }
  };
  fill(0);
  omni::TrainingSet set(omni::FeatureQuantizer::fit(
      {omni::FeatureRows{rows.data(), kChunk, kFeatures}}, kFeatures, "quantile", 1, 20000, &pool));
  set.reserve(kSamples);
  for (std::size_t first = 0; first < kSamples; first += kChunk) {
    if (first) fill(first);
    std::vector<float> pos, neg;
    for (std::size_t i = 0; i < kChunk; ++i) {
      auto& out = (first + i) % 4 == 0 ? pos : neg;
      out.insert(out.end(), rows.begin() + std::ptrdiff_t(i * kFeatures),
                 rows.begin() + std::ptrdiff_t((i + 1) * kFeatures));
    }
    set.add_rows({pos.data(), pos.size() / kFeatures, kFeatures}, true, pool);
    set.add_rows({neg.data(), neg.size() / kFeatures, kFeatures}, false, pool);
  }
  omni::BoostTrainOptions o;
  o.num_trees = 4;
  for (auto _ : state)
    benchmark::DoNotOptimize(omni::train_boost(set, nlohmann::json::object(), o, pool));
  state.SetItemsProcessed(state.iterations() * o.num_trees);  // items/s = trees/s
}
BENCHMARK(BM_BoostTrainTree3200x20k)->Unit(benchmark::kMillisecond)->Iterations(2);

}  // namespace
