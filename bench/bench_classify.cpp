// classify layer: the dense descriptors of one 100 x 70 obstacle image, the word assignment of
// its descriptors (the SSE fixed-point kernel against the plain float loop it replaces), and the
// 25-region histograms.
#include <benchmark/benchmark.h>

#include <vector>

#include "omni/classify/bow_features.hpp"
#include "omni/core/random.hpp"

namespace {

cv::Mat obstacle_image() {
  cv::Mat img(100, 70, CV_8UC1);
  omni::SplitMix64 rng{1};
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x) img.at<std::uint8_t>(y, x) = std::uint8_t(rng.below(256));
  return img;
}

omni::Codebook codebook() {
  omni::SplitMix64 rng{2};
  std::vector<float> c(100 * std::size_t(omni::Codebook::kDims));
  for (float& v : c) v = float(rng.uniform() * 0.4);
  return omni::Codebook(c);
}

void BM_ClassifyDescriptors(benchmark::State& state) {
  omni::DescriptorOptions o;
  o.stride_px = int(state.range(0));
  omni::DenseDescriptor dd(o);
  omni::DescriptorGrid g;
  const cv::Mat img = obstacle_image();
  for (auto _ : state) {
    dd.compute(img, g);
    benchmark::DoNotOptimize(g.data.data());
  }
  state.counters["positions"] = double(g.size());
}
BENCHMARK(BM_ClassifyDescriptors)->Arg(1)->Arg(2)->Arg(3);

void BM_ClassifyAssign(benchmark::State& state) {
  const omni::Codebook cb = codebook();
  omni::DescriptorOptions o;
  o.stride_px = 1;
  omni::DenseDescriptor dd(o);
  omni::DescriptorGrid g;
  dd.compute(obstacle_image(), g);
  std::vector<std::uint16_t> w(g.size());
  for (auto _ : state) {
    cb.assign(g.data.data(), g.size(), w.data());
    benchmark::DoNotOptimize(w.data());
  }
  state.SetItemsProcessed(std::int64_t(state.iterations()) * std::int64_t(g.size()));
}
BENCHMARK(BM_ClassifyAssign);

// The plain float argmin over the centres, for comparison.
void BM_ClassifyAssignReference(benchmark::State& state) {
  const omni::Codebook cb = codebook();
  omni::DescriptorOptions o;
  o.stride_px = 1;
  omni::DenseDescriptor dd(o);
  omni::DescriptorGrid g;
  dd.compute(obstacle_image(), g);
  std::vector<std::uint16_t> w(g.size());
  for (auto _ : state) {
    for (std::size_t i = 0; i < g.size(); ++i) {
      const float* x = g.data.data() + i * omni::Codebook::kDims;
      float best = 1e30F;
      int bk = 0;
      for (int k = 0; k < cb.words(); ++k) {
        float d = 0;
        for (int j = 0; j < omni::Codebook::kDims; ++j) {
          const float e = x[j] - cb.center(k)[j];
          d += e * e;
        }
        if (d < best) best = d, bk = k;
      }
      w[i] = std::uint16_t(bk);
    }
    benchmark::DoNotOptimize(w.data());
  }
  state.SetItemsProcessed(std::int64_t(state.iterations()) * std::int64_t(g.size()));
}
BENCHMARK(BM_ClassifyAssignReference);

void BM_ClassifyHistograms(benchmark::State& state) {
  std::vector<std::uint16_t> words(100 * 70);
  omni::SplitMix64 rng{4};
  for (auto& v : words) v = std::uint16_t(rng.below(100));
  std::vector<float> out(2500);
  std::vector<int> counts(1600);
  for (auto _ : state) {
    omni::word_histograms(words.data(), 70, 100, 100, out.data(), counts.data());
    benchmark::DoNotOptimize(out.data());
  }
}
BENCHMARK(BM_ClassifyHistograms);

}  // namespace
