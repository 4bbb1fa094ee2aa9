// Stereo micro-benchmarks: SGM and OpenCV SGBM on Middlebury pairs, rectification and the whole
// 3-channel front end on a default-rig frame. `omnistereo bench stereo` is the side-by-side
// comparison; these are for profiling one piece at a time.
#include <benchmark/benchmark.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "omni/camera/rig.hpp"
#include "omni/core/thread_pool.hpp"
#include "omni/rectify/rectifier.hpp"
#include "omni/stereo/frontend.hpp"
#include "omni/stereo/matcher.hpp"

namespace {

const std::string kMiddlebury = std::string(OMNI_DATA_DIR) + "/middlebury/";

struct Pair {
  cv::Mat left, right;
};

const Pair& aloe() {
  static const Pair p{cv::imread(kMiddlebury + "aloe/aloeL.jpg", cv::IMREAD_GRAYSCALE),
                      cv::imread(kMiddlebury + "aloe/aloeR.jpg", cv::IMREAD_GRAYSCALE)};
  return p;
}
const Pair& cones() {
  static const Pair p{cv::imread(kMiddlebury + "cones/im2.png", cv::IMREAD_GRAYSCALE),
                      cv::imread(kMiddlebury + "cones/im6.png", cv::IMREAD_GRAYSCALE)};
  return p;
}

// A random-texture fisheye pair of the default rig (a flat textured ground seen by both).
const Pair& rig_frame() {
  static const Pair p = [] {
    const omni::Rig rig = omni::default_forklift_rig();
    cv::Mat tex(1024, 1024, CV_8UC1);
    cv::RNG rng(7);
    rng.fill(tex, cv::RNG::UNIFORM, 0, 255);
    cv::GaussianBlur(tex, tex, cv::Size(5, 5), 1.2);
    Pair out;
    for (int s = 0; s < 2; ++s) {
      const omni::RigCamera& cam = rig.camera(omni::Side(s));
      cv::Mat img(cam.model.height(), cam.model.width(), CV_8UC1, cv::Scalar(0));
      for (int v = 0; v < img.rows; ++v)
        for (int u = 0; u < img.cols; ++u) {
          const omni::Unprojection un = cam.model.unproject({double(u), double(v)});
          if (!un.valid) continue;
          const Eigen::Vector3d d = cam.vehicle_from_camera.rotate(un.ray);
          const Eigen::Vector3d o = cam.vehicle_from_camera.translation();
          if (d.z() > -1e-3) continue;
          const Eigen::Vector3d g = o - d * (o.z() / d.z());
          img.at<std::uint8_t>(v, u) = tex.at<std::uint8_t>(int(std::floor(g.y() * 40)) & 1023,
                                                            int(std::floor(g.x() * 40)) & 1023);
        }
      (s == 0 ? out.left : out.right) = img;
    }
    return out;
  }();
  return p;
}

void set_threads(int n) {
  static bool once = false;
  if (!once) omni::ThreadPool::set_shared_size(std::size_t(n));
  once = true;
  cv::setNumThreads(n);
}

void run_matcher(benchmark::State& state, const Pair& p, int max_disp, const std::string& backend) {
  set_threads(2);
  omni::MatcherOptions o;
  o.backend = backend;
  o.set_max_disparity(max_disp);
  auto m = omni::make_matcher(o);
  cv::Mat d;
  for (auto _ : state) m->compute(p.left, p.right, d);
  state.counters["Mcells/s"] = benchmark::Counter(double(p.left.total()) * max_disp * 1e-6,
                                                  benchmark::Counter::kIsIterationInvariantRate);
}

void BM_SgmAloe256(benchmark::State& s) { run_matcher(s, aloe(), 256, "sgm"); }
void BM_OpenCvAloe256(benchmark::State& s) { run_matcher(s, aloe(), 256, "opencv"); }
void BM_SgmCones64(benchmark::State& s) { run_matcher(s, cones(), 64, "sgm"); }
void BM_OpenCvCones64(benchmark::State& s) { run_matcher(s, cones(), 64, "opencv"); }
BENCHMARK(BM_SgmAloe256)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_OpenCvAloe256)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_SgmCones64)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_OpenCvCones64)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_Rectify3Channels(benchmark::State& state) {
  set_threads(2);
  const omni::MultiChannelRectifier rect(omni::default_forklift_rig());
  std::vector<cv::Mat> l, r;
  for (auto _ : state) rect.rectify(rig_frame().left, rig_frame().right, l, r);
}
BENCHMARK(BM_Rectify3Channels)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_Frontend3Channels(benchmark::State& state) {
  set_threads(2);
  const omni::Rig rig = omni::default_forklift_rig();
  const omni::StereoFrontendOptions options;
  omni::StereoFrontend fe(rig, options);
  omni::PointCloud cloud;
  for (auto _ : state) fe.process(rig_frame().left, rig_frame().right, cloud);
  state.counters["points"] = double(cloud.size());
}
BENCHMARK(BM_Frontend3Channels)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
