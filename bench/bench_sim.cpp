// Simulator micro-benchmarks: BVH build and traversal, texture evaluation, a whole small frame.
#include <benchmark/benchmark.h>

#include "omni/sim/random.hpp"
#include "omni/sim/simulator.hpp"
#include "omni/sim/texture.hpp"

namespace omni::sim {
namespace {

Scenario busy(int size) {
  Scenario s = load_scenario("warehouse-busy");
  s.rig.image_size = size;
  return s;
}

void BM_SimBvhBuild(benchmark::State& state) {
  Simulator sim(busy(64));
  SimFrame f;
  sim.render(0, f, false);
  const std::vector<Primitive> prims = sim.scene().prims;
  for (auto _ : state) {
    Bvh bvh;
    bvh.build(prims);
    benchmark::DoNotOptimize(bvh.prims().data());
  }
  state.SetItemsProcessed(state.iterations() * std::int64_t(prims.size()));
}
BENCHMARK(BM_SimBvhBuild)->Unit(benchmark::kMillisecond);

void BM_SimClosestHit(benchmark::State& state) {
  Simulator sim(busy(64));
  SimFrame f;
  sim.render(0, f, false);
  const Scene& scene = sim.scene();
  Random rng(3);
  std::vector<V3> dirs(4096);
  for (V3& d : dirs)
    d = normalize(
        V3{float(rng.uniform(-1, 1)), float(rng.uniform(-1, 1)), float(rng.uniform(-1, -0.05))});
  const Eigen::Vector3d o = scene.world_from_vehicle * Eigen::Vector3d(0, 0, 4.5);
  const V3 origin{float(o.x()), float(o.y()), float(o.z())};
  std::size_t i = 0;
  for (auto _ : state) {
    const V3 d = dirs[i++ & 4095];
    benchmark::DoNotOptimize(scene.closest(origin, d, 1e-4f, -origin.z / d.z));
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_SimClosestHit);

void BM_SimFloorTexture(benchmark::State& state) {
  FloorTexture floor;
  floor.add_lane({-10, 0, 10, 0, 0.06f, {0.8f, 0.6f, 0.05f}, false});
  float x = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(floor.albedo(x, 0.37f * x, 0.015f));
    x += 0.013f;
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_SimFloorTexture);

void BM_SimStereoFrame256(benchmark::State& state) {
  Simulator sim(busy(256));
  SimFrame f;
  int i = 0;
  for (auto _ : state) sim.render(i++, f, state.range(0) != 0);
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_SimStereoFrame256)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace omni::sim
