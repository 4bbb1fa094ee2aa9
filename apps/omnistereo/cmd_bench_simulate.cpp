// `omnistereo bench simulate`: stereo frames per second of the simulator on a scenario (default
// warehouse-busy at 1024x1024), rendering alone and with ground truth, and the peak memory.
#include <sys/resource.h>

#include <chrono>
#include <cstdio>

#include "command.hpp"
#include "omni/core/thread_pool.hpp"
#include "omni/sim/simulator.hpp"

namespace omni::cli {
namespace {

struct BenchSimArgs {
  std::string scenario = "warehouse-busy";
  int frames = 20, size = 1024, threads = 0;
  bool gt_only = false;
};

double cpu_seconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * double(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

double peak_rss_mib() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_maxrss) / 1024.0;  // ru_maxrss is in KiB on Linux
}

const RegisterBench kBenchSimulate(
    "simulate", "Simulator speed: stereo frames/s on a scenario, and peak memory",
    [](CLI::App& app) -> std::function<int()> {
      auto a = std::make_shared<BenchSimArgs>();
      app.add_option("--scenario", a->scenario, "Built-in name or scenario file")
          ->capture_default_str();
      app.add_option("--frames", a->frames, "Frames to time")
          ->check(CLI::Range(1, 10000))
          ->capture_default_str();
      app.add_option("--size", a->size, "Image size, px")
          ->check(CLI::Range(32, 4096))
          ->capture_default_str();
      app.add_option("--threads", a->threads, "Worker threads (0 = all cores)")
          ->check(CLI::Range(0, 256));
      app.add_flag("--gt-only", a->gt_only, "Time only the full run (render + ground truth)");
      return [a]() -> int {
        if (a->threads > 0) ThreadPool::set_shared_size(std::size_t(a->threads));
        sim::Scenario s = sim::load_scenario(a->scenario);
        s.rig.image_size = a->size;
        const auto t0 = std::chrono::steady_clock::now();
        sim::Simulator simulator(s);
        const double setup =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        sim::SimFrame frame;
        simulator.render(0, frame, true);  // warm-up
        std::printf(
            "simulate bench: scenario %s, %dx%d px, %zu threads, %zu primitives, setup %.2f s\n",
            s.name.c_str(), a->size, a->size, ThreadPool::shared().size(),
            simulator.scene().prims.size(), setup);
        struct Run {
          const char* name;
          bool gt, tiles;
        };
        for (const Run& run : {Run{"render (BVH only):", false, false}, Run{"render:", false, true},
                               Run{"render + ground truth:", true, true}}) {
          if (a->gt_only && !run.gt) continue;
          simulator.set_use_tiles(run.tiles);
          const bool gt = run.gt;
          const auto start = std::chrono::steady_clock::now();
          const double cpu0 = cpu_seconds();
          // Wall ms a frame in each part: scene, bins, primary rays, anti-aliasing, sensor, GT.
          double part[6] = {};
          std::int64_t edge_px = 0;
          for (int i = 1; i <= a->frames; ++i) {
            simulator.render(i, frame, gt);
            part[0] += frame.world_s;
            for (const sim::CameraFrame& c : frame.camera) {
              part[1] += c.stats.bin_s;
              part[2] += c.stats.primary_s;
              part[3] += c.stats.antialias_s;
              part[4] += c.stats.sensor_s;
              edge_px += c.stats.edge_pixels;
            }
            part[5] += frame.ground_truth_s;
          }
          const double sec =
              std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
          const double cpu = cpu_seconds() - cpu0;
          // CPU time tells the speed on a busy machine too: frames/s if every thread had a core.
          std::printf(
              "  %-24s %6.2f stereo frames/s wall (%.0f ms a frame), CPU %.0f ms a frame "
              "= %.2f frames/s on %zu free cores\n",
              run.name, a->frames / sec, 1000.0 * sec / a->frames, 1000.0 * cpu / a->frames,
              a->frames / cpu * double(ThreadPool::shared().size()), ThreadPool::shared().size());
          const double k = 1000.0 / a->frames;
          std::printf(
              "    wall ms a frame: scene %.1f, bins %.1f, primary %.1f, anti-aliasing %.1f "
              "(%.1f%% of pixels), sensor %.1f, ground truth %.1f\n",
              part[0] * k, part[1] * k, part[2] * k, part[3] * k,
              100.0 * double(edge_px) /
                  (double(a->frames) * 2.0 * double(a->size) * double(a->size)),
              part[4] * k, part[5] * k);
        }
        std::printf("  peak memory: %.0f MiB\n", peak_rss_mib());
        return 0;
      };
    });

}  // namespace
}  // namespace omni::cli
