// The tracking stage (issue 16 target: at most 1 ms a frame with 40 obstacles). BM_TrackFrame
// feeds the tracker a scene of 40 obstacles as the DEM detector reports them: 30 people (0.5 m
// boxes whose BorderScanner contours have 10 vertices, a little of each contour changing from
// frame to frame) walking at 0.8-1.8 m/s and 10 standing boxes and pallets (1-2 m, 8 vertices),
// seen from an ego that drives at 1.5 m/s and turns; the tracks are warmed up (confirmed, ICP on
// every pair) before timing. Each iteration is one frame: predict, associate, ICP, filter, output.
#include <benchmark/benchmark.h>

#include <cmath>
#include <random>

#include "omni/track/tracker.hpp"

namespace {

struct Mover {
  Eigen::Vector2d p, v, size;
  int vertices;
};

class Scene {
 public:
  explicit Scene(int people, int boxes) {
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> x(-10, 10), y(-4, 4), speed(0.8, 1.8), angle(-3.14, 3.14),
        side(1.0, 2.0);
    for (int k = 0; k < people; ++k) {
      const double a = angle(rng), s = speed(rng);
      movers_.push_back({{x(rng), y(rng)}, {s * std::cos(a), s * std::sin(a)}, {0.5, 0.5}, 10});
    }
    for (int k = 0; k < boxes; ++k)
      movers_.push_back({{x(rng), y(rng)}, {0, 0}, {side(rng), side(rng)}, 8});
  }

  // The obstacles of frame k in the vehicle frame, the ego pose and the time.
  void frame(int k, std::vector<omni::Obstacle>& out, omni::Rigid3& pose, std::int64_t& ns) {
    const double t = k * 0.1;
    pose = omni::Rigid3::from_axis_angle(Eigen::Vector3d::UnitZ(), 0.1 * t,
                                         Eigen::Vector3d(1.5 * t, 0, 0));
    ns = std::int64_t(k) * 100'000'000;
    const omni::Rigid3 inv = pose.inverse();
    out.resize(movers_.size());
    for (std::size_t i = 0; i < movers_.size(); ++i) {
      const Mover& m = movers_[i];
      const Eigen::Vector2d w = m.p + m.v * t;
      const Eigen::Vector3d c = inv * Eigen::Vector3d(w.x(), w.y(), 0);
      omni::Obstacle& o = out[i];
      o.cuboid.center = {c.x(), c.y(), 0.9};
      o.cuboid.size = {m.size.x(), m.size.y(), 1.8};
      o.polygon.resize(m.vertices);
      o.polygon_visible.assign(m.vertices, 1);
      for (int v = 0; v < m.vertices; ++v) {
        const double a = 2 * 3.14159265 * v / m.vertices;
        // A contour that wobbles a little from frame to frame, as the BorderScanner's does.
        const double r = 0.5 * (1.0 + 0.05 * std::sin(3 * a + k));
        o.polygon[v] = {c.x() + r * m.size.x() * std::cos(a), c.y() + r * m.size.y() * std::sin(a)};
      }
    }
  }

 private:
  std::vector<Mover> movers_;
};

void BM_TrackFrame(benchmark::State& state) {
  constexpr int kWarm = 10, kFrames = 64;
  Scene scene(30, 10);
  std::vector<std::vector<omni::Obstacle>> frames(kWarm + kFrames);
  std::vector<omni::Rigid3> poses(frames.size());
  std::vector<std::int64_t> times(frames.size());
  for (std::size_t f = 0; f < frames.size(); ++f) scene.frame(int(f), frames[f], poses[f], times[f]);
  omni::Tracker tracker;
  std::vector<omni::Obstacle> list;
  const auto warm_up = [&] {
    tracker.reset();
    for (int f = 0; f < kWarm; ++f) {
      list = frames[f];
      tracker.update(times[f], &poses[f], list);
    }
  };
  warm_up();
  int f = kWarm;
  std::int64_t icp = 0, n = 0;
  for (auto _ : state) {
    // A frame's list (the pipeline copies the final list too).
    list = frames[f];
    tracker.update(times[f], &poses[f], list);
    benchmark::DoNotOptimize(list.data());
    for (const auto& o : list) icp += o.motion_source == "icp";
    n += std::int64_t(list.size());
    if (++f == int(frames.size())) {  // out of prepared frames: start over
      state.PauseTiming();
      warm_up();
      f = kWarm;
      state.ResumeTiming();
    }
  }
  state.counters["obstacles"] = benchmark::Counter(double(n) / double(state.iterations()));
  state.counters["icp_share"] = benchmark::Counter(n ? double(icp) / double(n) : 0);
}
BENCHMARK(BM_TrackFrame)->Unit(benchmark::kMicrosecond);

}  // namespace
