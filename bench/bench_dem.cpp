// DEM and DEM-obstacle stages (issue 5 target: DEM + clustering + polygons together at most 3 ms a
// frame). Two clouds:
// - synthetic (BM_DemBuild ... BM_DemFrameWithout): ~300k points of a flat floor with 20 objects
//   (dem/synthetic_cloud.hpp), none touching;
// - real (BM_DemRealFrame, BM_VirtualScanRealFrame): frame 100 of warehouse-busy rendered by the
//   simulator and run through the stereo front end with the pipeline's options (PipelineOptions):
//   the ego drives between racks on both sides among people and forklifts, with stereo noise;
//   the pipeline's confidence bar keeps part of the front end's points and the rest are weak
//   evidence (counters "points", "weak_points"), ~25 obstacles. It is built once, on first use
//   (a few seconds).
//   BM_DemRealFrame times what Pipeline::process does after the cloud for the "dem" and "detect"
//   stages: build_dem with dem_options_for_rig, the weak ground evidence (as the pipeline uses
//   it), then DemObstacleDetector::detect (clusters, cuboids, polygons); BM_VirtualScanRealFrame
//   the "scan" stage apart. For callgrind, the timed body is real_frame_stages:
//   --toggle-collect='*real_frame_stages*' leaves the setup out.
#include <benchmark/benchmark.h>

#include <cmath>

#include "omni/dem/dem.hpp"
#include "omni/dem/ground_evidence.hpp"
#include "omni/dem/synthetic_cloud.hpp"
#include "omni/detect/dem_obstacles.hpp"
#include "omni/detect/virtual_scan.hpp"
#include "omni/pipeline/pipeline.hpp"
#include "omni/sim/simulator.hpp"
#include "omni/stereo/frontend.hpp"

namespace {

// 12 pedestrians and 8 boxes/pallets spread over the area of interest, none touching.
omni::SyntheticScene realistic_scene() {
  omni::SyntheticScene scene;
  scene.grid_half_size = 440;  // about 300k points inside the area
  scene.noise_base_m = 0.01;
  scene.noise_quad_per_m = 0.001;
  const double people[12][2] = {{2.5, 1.5},  {3.5, -1.8}, {6.0, 2.5},  {7.0, -0.5},
                                {9.0, 1.5},  {-2.5, 1.8}, {-3.5, -2.2}, {-6.0, 1.5},
                                {-8.0, -1.0}, {0.5, 2.6}, {0.0, -2.5}, {10.0, -0.5}};
  for (int k = 0; k < 12; ++k)
    scene.cylinders.push_back({{people[k][0], people[k][1], 0.0}, 0.25, 1.6 + 0.03 * k});
  const double boxes[8][2] = {{4.5, 0.2}, {5.0, -3.0}, {-4.8, 0.0}, {-1.5, -2.8},
                              {-7.0, -2.5}, {8.0, -2.2}, {-2.0, 3.0}, {-9.5, 0.8}};
  for (int k = 0; k < 8; ++k) {
    omni::Cuboid b;
    b.size = {1.2, 0.8, 0.3 + 0.2 * k};
    b.center = {boxes[k][0], boxes[k][1], b.size.z() / 2};
    b.yaw = 0.3 * k;
    scene.boxes.push_back(b);
  }
  return scene;
}

const omni::PointCloud& realistic_cloud() {
  static const omni::PointCloud cloud = omni::make_synthetic_cloud(realistic_scene());
  return cloud;
}

// Arg: DemOptions::bin_parts (1 = serial, 2 = both cores). Real time: the binning threads' CPU
// time is not the calling thread's.
void BM_DemBuild(benchmark::State& state) {
  const omni::PointCloud& cloud = realistic_cloud();
  omni::DemOptions options;
  options.bin_parts = static_cast<int>(state.range(0));
  omni::Dem dem;
  for (auto _ : state) {
    omni::build_dem(cloud, options, dem);
    benchmark::DoNotOptimize(dem.ground());
  }
  state.counters["points"] = static_cast<double>(cloud.size());
}
BENCHMARK(BM_DemBuild)->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);

void BM_DemObstacles(benchmark::State& state) {
  omni::Dem dem;
  omni::build_dem(realistic_cloud(), omni::DemOptions{}, dem);
  omni::DemObstacleDetector detector;
  std::vector<omni::Obstacle> obstacles;
  for (auto _ : state) {
    detector.detect(dem, omni::DetectOptions{}, obstacles);
    benchmark::DoNotOptimize(obstacles.data());
  }
  state.counters["obstacles"] = static_cast<double>(obstacles.size());
}
BENCHMARK(BM_DemObstacles)->Unit(benchmark::kMillisecond);

void BM_VirtualScan(benchmark::State& state) {
  omni::Dem dem;
  omni::build_dem(realistic_cloud(), omni::DemOptions{}, dem);
  omni::VirtualScan scan;
  for (auto _ : state) {
    omni::virtual_scan(dem, omni::ScanOptions{}, scan);
    benchmark::DoNotOptimize(scan.range_m.data());
  }
}
BENCHMARK(BM_VirtualScan)->Unit(benchmark::kMillisecond);

// The figure: DEM + clustering + cuboids + polygons for one frame.
void BM_DemFrame(benchmark::State& state) {
  const omni::PointCloud& cloud = realistic_cloud();
  omni::DemOptions options;
  options.bin_parts = static_cast<int>(state.range(0));
  omni::Dem dem;
  omni::DemObstacleDetector detector;
  std::vector<omni::Obstacle> obstacles;
  for (auto _ : state) {
    omni::build_dem(cloud, options, dem);
    detector.detect(dem, omni::DetectOptions{}, obstacles);
    benchmark::DoNotOptimize(obstacles.data());
  }
  state.counters["points"] = static_cast<double>(cloud.size());
  state.counters["obstacles"] = static_cast<double>(obstacles.size());
}
BENCHMARK(BM_DemFrame)->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);

// The frame on each instruction set of the DEM's point loops (1 scalar, 2 SSE4.1, 3 AVX2; the
// others use the widest the CPU has): what a CPU without AVX2 gets.
void BM_DemFrameSimd(benchmark::State& state) {
  const omni::PointCloud& cloud = realistic_cloud();
  omni::set_dem_simd(static_cast<omni::DemSimd>(state.range(0)));
  omni::Dem dem;
  omni::DemObstacleDetector detector;
  std::vector<omni::Obstacle> obstacles;
  for (auto _ : state) {
    omni::build_dem(cloud, omni::DemOptions{}, dem);
    detector.detect(dem, omni::DetectOptions{}, obstacles);
    benchmark::DoNotOptimize(obstacles.data());
  }
  omni::set_dem_simd(omni::DemSimd::kBest);
}
BENCHMARK(BM_DemFrameSimd)->DenseRange(1, 3)->Unit(benchmark::kMillisecond);

// What each refinement costs: DEM + clustering + polygons with one of them off.
// Arg: 0 all on (the defaults), 1 no context margin, 2 no occlusion check, 3 no summit split,
// 4 no sliver merge.
void BM_DemFrameWithout(benchmark::State& state) {
  const omni::PointCloud& cloud = realistic_cloud();
  omni::DemOptions options;
  omni::DetectOptions detect;
  switch (state.range(0)) {
    case 1: options.context_margin_m = 0.0; break;
    case 2: options.occlusion_check = false; break;
    case 3: detect.cluster.split_prominence_m = 0.0; break;
    case 4: detect.cluster.sliver_contact_fraction = 0.0; break;
    default: break;
  }
  omni::Dem dem;
  omni::DemObstacleDetector detector;
  std::vector<omni::Obstacle> obstacles;
  for (auto _ : state) {
    omni::build_dem(cloud, options, dem);
    detector.detect(dem, detect, obstacles);
    benchmark::DoNotOptimize(obstacles.data());
  }
  state.counters["obstacles"] = static_cast<double>(obstacles.size());
}
BENCHMARK(BM_DemFrameWithout)->DenseRange(0, 4)->Unit(benchmark::kMillisecond);

// The real frame's cloud and the options the pipeline runs its DEM stages with.
struct RealFrame {
  omni::PipelineOptions options;
  omni::PointCloud cloud, weak;  // weak: the weak ground evidence, when the options use it
};

const RealFrame& real_frame() {
  static const RealFrame frame = [] {
    constexpr int kFrameIndex = 100;
    omni::sim::Simulator sim(omni::sim::load_scenario("warehouse-busy"));
    omni::sim::SimFrame sim_frame;
    sim.render(kFrameIndex, sim_frame, false);
    RealFrame out;
    out.options.dem = omni::dem_options_for_rig(sim.rig(), out.options.dem);
    omni::StereoFrontend frontend(sim.rig(), out.options.stereo);
    const bool weak = out.options.weak_ground_confidence > 0;
    frontend.process(sim_frame.images.left, sim_frame.images.right, out.cloud, nullptr,
                     weak ? &out.weak : nullptr, out.options.weak_ground_confidence);
    return out;
  }();
  return frame;
}

// Not inlined: callgrind's --toggle-collect names it.
[[gnu::noinline]] void real_frame_stages(const RealFrame& frame, bool weak, omni::Dem& dem,
                                         omni::DemObstacleDetector& detector,
                                         std::vector<omni::Obstacle>& obstacles,
                                         std::vector<std::int32_t>& evidence_scratch) {
  omni::build_dem(frame.cloud, frame.options.dem, dem);
  if (weak) omni::add_ground_evidence(frame.weak, dem, evidence_scratch);
  detector.detect(dem, frame.options.detect, obstacles);
}

void BM_DemRealFrame(benchmark::State& state) {
  const RealFrame& frame = real_frame();
  omni::Dem dem;
  omni::DemObstacleDetector detector;
  std::vector<omni::Obstacle> obstacles;
  std::vector<std::int32_t> evidence_scratch;
  const bool weak = state.range(0) != 0 && !frame.weak.points.empty();
  // Once untimed, as the pipeline's first frame: the grid's geometry is set up, buffers sized.
  real_frame_stages(frame, weak, dem, detector, obstacles, evidence_scratch);
  for (auto _ : state) {
    real_frame_stages(frame, weak, dem, detector, obstacles, evidence_scratch);
    benchmark::DoNotOptimize(obstacles.data());
  }
  state.counters["points"] = static_cast<double>(frame.cloud.size());
  state.counters["weak_points"] = weak ? static_cast<double>(frame.weak.size()) : 0.0;
  state.counters["obstacles"] = static_cast<double>(obstacles.size());
}
// Arg: 1 with the weak ground evidence (as the pipeline runs), 0 the DEM, clusters and polygons
// alone (the 3 ms).
BENCHMARK(BM_DemRealFrame)->Arg(1)->Arg(0)->Unit(benchmark::kMillisecond);

void BM_VirtualScanRealFrame(benchmark::State& state) {
  const RealFrame& frame = real_frame();
  omni::Dem dem;
  omni::build_dem(frame.cloud, frame.options.dem, dem);
  omni::VirtualScan scan;
  for (auto _ : state) {
    omni::virtual_scan(dem, frame.options.scan, scan);
    benchmark::DoNotOptimize(scan.range_m.data());
  }
}
BENCHMARK(BM_VirtualScanRealFrame)->Unit(benchmark::kMillisecond);

}  // namespace
