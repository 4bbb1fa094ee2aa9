// Window pedestrian detector stages (issue 15 target: at most 5 ms per 512 x 512 frame on 2
// cores, channels included; `omnistereo bench detect` times the whole detector against OpenCV
// HOG). Input: a textured 512 x 512 image (blurred noise with bars), one thread and two.
#include <benchmark/benchmark.h>

#include <opencv2/imgproc.hpp>
#include <random>

#include "omni/core/thread_pool.hpp"
#include "omni/detect/acf_channels.hpp"
#include "omni/detect/nms.hpp"

namespace {

cv::Mat textured(int size) {
  cv::Mat img(size, size, CV_8U);
  cv::theRNG().state = 5;
  cv::randu(img, 0, 255);
  cv::GaussianBlur(img, img, {0, 0}, 1.5);
  std::mt19937 rng(5);
  for (int i = 0; i < 40; ++i)
    cv::line(img, {int(rng() % size), int(rng() % size)}, {int(rng() % size), int(rng() % size)},
             cv::Scalar(double(rng() % 256)), 3);
  return img;
}

// The channels of a 512 x 512 gray image (resize excluded), on 1 or 2 pool threads.
void BM_AcfChannels512(benchmark::State& state) {
  const cv::Mat img = textured(512);
  omni::ThreadPool pool(std::size_t(state.range(0)));
  omni::AcfChannelComputer computer;
  omni::AcfChannels ch;
  for (auto _ : state) {
    computer.compute(img, ch, &pool);
    benchmark::DoNotOptimize(ch.data.data());
  }
}
BENCHMARK(BM_AcfChannels512)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

// 1024 x 1024 fisheye frame -> the 512 x 512 gray scan image (INTER_AREA).
void BM_AcfInputResize(benchmark::State& state) {
  const cv::Mat img = textured(1024);
  cv::Mat out;
  for (auto _ : state) {
    omni::acf_input_image(img, 512, out);
    benchmark::DoNotOptimize(out.data);
  }
}
BENCHMARK(BM_AcfInputResize)->Unit(benchmark::kMillisecond);

// NMS of 2000 overlapping 80-px windows (a busy frame's candidates above threshold).
void BM_Nms2000(benchmark::State& state) {
  std::mt19937 rng(3);
  std::vector<omni::ScoredBox> boxes(2000);
  for (auto& b : boxes) {
    b.x0 = 4.0 * (rng() % 109);
    b.y0 = 4.0 * (rng() % 109);
    b.x1 = b.x0 + 80;
    b.y1 = b.y0 + 80;
    b.score = double(rng() % 10000) / 1000;
  }
  std::vector<omni::ScoredBox> work;
  for (auto _ : state) {
    work = boxes;
    omni::non_maximum_suppression(work, {});
    benchmark::DoNotOptimize(work.data());
  }
}
BENCHMARK(BM_Nms2000)->Unit(benchmark::kMicrosecond);

}  // namespace
