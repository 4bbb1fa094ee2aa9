#include <benchmark/benchmark.h>

#include "omni/camera/batch.hpp"
#include "omni/camera/rig.hpp"

namespace {

void BM_FisheyeProject(benchmark::State& state) {
  const omni::Rig rig = omni::default_forklift_rig();
  const Eigen::Vector3d p(0.4, -1.2, 3.0);
  for (auto _ : state) benchmark::DoNotOptimize(rig.left().model.project(p));
}
BENCHMARK(BM_FisheyeProject);

void BM_FisheyeUnprojectImage1024(benchmark::State& state) {
  const omni::Rig rig = omni::default_forklift_rig();
  for (auto _ : state) benchmark::DoNotOptimize(omni::unproject_image(rig.left().model));
}
BENCHMARK(BM_FisheyeUnprojectImage1024)->Unit(benchmark::kMillisecond);

}  // namespace
