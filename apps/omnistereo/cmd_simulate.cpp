// `omnistereo simulate`: renders a scenario into a sequence folder with ground truth.
#include <filesystem>
#include <fmt/format.h>
#include <iostream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "command.hpp"
#include "omni/core/error.hpp"
#include "omni/core/log.hpp"
#include "omni/core/progress.hpp"
#include "omni/core/thread_pool.hpp"
#include "omni/sim/simulator.hpp"

namespace omni::cli {
namespace {

namespace fs = std::filesystem;

struct SimulateArgs {
  std::string scenario = "warehouse-basic", out;
  int frames = 0;
  std::int64_t seed = 0;
  std::string contact_sheet;
  bool seed_given = false, random = false, force = false, dump = false, list = false;
  int threads = 0;
  int generator = sim::kRandomGeneratorLatest;
};

const RegisterCommand kSimulate(
    "simulate", "Render a warehouse scenario into a fisheye stereo sequence with ground truth",
    [](CLI::App& app) -> std::function<int()> {
      auto a = std::make_shared<SimulateArgs>();
      app.add_option("--scenario", a->scenario,
                     "Built-in scenario name (see --list) or a scenario YAML file")
          ->capture_default_str();
      app.add_option("--frames", a->frames, "Frames to render (default: the scenario's duration)")
          ->check(CLI::Range(1, 1000000));
      app.add_option("--out", a->out, "Output sequence folder");
      app.add_option("--seed", a->seed, "Seed for every random choice (default: the scenario's)")
          ->each([a](const std::string&) { a->seed_given = true; });
      app.add_flag("--random", a->random, "Generate a new warehouse and traffic from --seed");
      app.add_option("--generator", a->generator,
                     "Random scene generator version (docs/scenarios.md, \"Random scenes\")")
          ->check(CLI::Range(1, sim::kRandomGeneratorLatest))
          ->capture_default_str();
      app.add_option("--threads", a->threads, "Worker threads (0 = all cores)")
          ->check(CLI::Range(0, 256));
      app.add_flag("--force", a->force, "Write into a non-empty --out folder");
      app.add_flag("--dump-config", a->dump, "Print the effective scenario as YAML and exit");
      app.add_flag("--list", a->list, "List the built-in scenarios and exit");
      app.add_option("--contact-sheet", a->contact_sheet,
                     "Also write a PNG of up to 8 frames (left and right) of the run, to look at");
      return [a]() -> int {
        if (a->list) {
          // One line a scenario: its name and its one-line description.
          for (const auto& n : sim::builtin_scenarios())
            std::cout << fmt::format("{:<20} {}\n", n, sim::load_scenario(n).description);
          return 0;
        }
        if (a->threads > 0) ThreadPool::set_shared_size(std::size_t(a->threads));
        // Everything is loaded and checked before anything is written.
        sim::Scenario s = a->random ? sim::random_scenario(a->seed_given ? a->seed : 1, a->generator)
                                    : sim::load_scenario(a->scenario);
        if (a->seed_given) s.seed = a->seed;
        if (a->dump) {
          std::cout << sim::scenario_to_yaml(s) << "\n";
          return 0;
        }
        if (a->out.empty()) throw UsageError("", "--out", "an output folder");
        const fs::path out = a->out;
        if (!a->contact_sheet.empty()) check_output_file(a->contact_sheet, a->force, "--contact-sheet");
        sim::Simulator simulator(s);
        // Checked (a file, a non-empty folder without --force) and locked for the run.
        const OutputDir out_dir(out, a->force);
        const int frames = a->frames > 0 ? a->frames : s.frame_count();
        log::info("simulate: scenario '{}' ({} frames, {}x{} px, seed {}) -> {}", s.name, frames,
                  simulator.rig().left().model.width(), simulator.rig().left().model.height(),
                  s.seed, a->out);
        Progress progress("simulate", std::size_t(frames), globals().quiet);
        // Frames picked for the contact sheet: up to 8, evenly spread.
        const int picks = std::min(frames, 8);
        std::vector<cv::Mat> tiles;
        int done = 0;
        sim::write_sequence(simulator, out, frames, /*overwrite=*/true, [&] {
          progress.step();
          const int i = done++;
          if (a->contact_sheet.empty() || (i * picks) / frames == ((i + 1) * picks) / frames)
            return;
          for (const char* sub : {"left", "right"}) {
            cv::Mat img = cv::imread((out / sub / frame_file_name(i)).string(), cv::IMREAD_COLOR);
            const int tile = std::min(img.cols, 512);
            cv::resize(img, img, cv::Size(tile, tile), 0, 0, cv::INTER_AREA);
            cv::putText(img, s.name + " #" + std::to_string(i) + " " + sub, {8, 22},
                        cv::FONT_HERSHEY_SIMPLEX, 0.6, {0, 255, 255}, 1, cv::LINE_AA);
            tiles.push_back(img);
          }
        });
        progress.finish();
        if (!a->contact_sheet.empty() && !tiles.empty()) {
          // Two tiles (left, right) a frame, four frames a row.
          const int cols = std::min<int>(8, int(tiles.size()));
          const int rows = (int(tiles.size()) + cols - 1) / cols;
          const int tile = tiles[0].cols;
          cv::Mat sheet(rows * tile, cols * tile, CV_8UC3, cv::Scalar(0, 0, 0));
          for (std::size_t k = 0; k < tiles.size(); ++k)
            tiles[k].copyTo(
                sheet(cv::Rect(int(k % cols) * tile, int(k / cols) * tile, tile, tile)));
          write_image_atomic(a->contact_sheet, sheet);
          log::info("simulate: contact sheet {}", a->contact_sheet);
        }
        log::info("simulate: wrote {} frames to {}", frames, a->out);
        return 0;
      };
    });

}  // namespace
}  // namespace omni::cli
