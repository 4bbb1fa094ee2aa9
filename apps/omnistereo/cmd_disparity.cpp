// `omnistereo disparity`: dense disparity of one already-rectified pair (Middlebury-style data).
#include <chrono>
#include <iostream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include <fmt/format.h>

#include "command.hpp"
#include "image_mask.hpp"
#include "omni/core/error.hpp"
#include "omni/core/log.hpp"
#include "omni/stereo/disparity_io.hpp"
#include "omni/stereo/matcher.hpp"

namespace omni::cli {
namespace {

struct DisparityArgs {
  std::string left, right, out, png, config;
  std::string backend = "sgm";
  int max_disp = 64;
  bool json = false, dump = false, force = false;
};

const RegisterCommand kDisparity(
    "disparity", "Disparity of an already-rectified pair (PFM in pixels, +inf = invalid)",
    [](CLI::App& app) -> std::function<int()> {
      auto a = std::make_shared<DisparityArgs>();
      app.add_option("--left", a->left, "Left rectified image")->check(kExistingPath);
      app.add_option("--right", a->right, "Right rectified image")->check(kExistingPath);
      app.add_option("--max-disp", a->max_disp, "Number of disparities (multiple of 16)");
      app.add_option("--backend", a->backend, "sgm or opencv")
          ->check(CLI::IsMember({"sgm", "opencv"}));
      app.add_option("--out", a->out, "Output disparity (.pfm)");
      app.add_option("--png", a->png, "Output colour picture (.png)");
      app.add_option("--config", a->config, "Matcher options (YAML, see --dump-config)");
      app.add_flag("--json", a->json, "Print {ms, width, height, max_disp, valid_fraction}");
      app.add_flag("--dump-config", a->dump, "Print the effective matcher options and exit");
      app.add_flag("--force", a->force, "Replace an existing --out or --png file");
      return [a]() -> int {
        MatcherOptions o;
        if (!a->config.empty()) load_options_file(a->config, o);
        check_options(o);  // the file's values (bad input)
        o.backend = a->backend;
        try {
          o.set_max_disparity(a->max_disp);
          check_options(o);
        } catch (const Error& e) {  // what the flags set (bad usage)
          throw UsageError("", "--max-disp", e.expected(), std::to_string(a->max_disp));
        }
        if (a->dump) {
          std::cout << dump_options(o) << "\n";
          return 0;
        }
        if (a->left.empty() || a->right.empty())
          throw UsageError("", a->left.empty() ? "--left" : "--right", "both --left and --right rectified images");
        const std::vector<std::pair<std::string, std::string>> inputs = {
            {a->left, "--left"}, {a->right, "--right"}, {a->config, "--config"}};
        refuse_output_is_input(a->out, "--out", inputs);
        refuse_output_is_input(a->png, "--png", inputs);
        refuse_output_is_input(a->png, "--png", {{a->out, "--out"}});
        if (!a->out.empty()) check_output_file(a->out, a->force, "--out");
        if (!a->png.empty()) check_output_file(a->png, a->force, "--png");
        const cv::Mat left = load_gray(a->left, "--left");
        const cv::Mat right = load_gray(a->right, "--right");
        if (right.size() != left.size())
          throw Error(a->right, "--right", fmt::format("the size of --left ({}x{})", left.cols, left.rows),
                      fmt::format("{}x{}", right.cols, right.rows));
        auto matcher = make_matcher(o);
        cv::Mat disp;
        const auto t0 = std::chrono::steady_clock::now();
        matcher->compute(left, right, disp);
        const double ms =
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0)
                .count();
        if (!a->out.empty()) write_file_atomic(a->out, encode_pfm(disp));
        if (!a->png.empty()) write_image_atomic(a->png, colorize_disparity(disp, a->max_disp));
        const double vf = valid_fraction(disp);
        if (a->json) {
          nlohmann::json j{{"ms", ms},
                           {"width", disp.cols},
                           {"height", disp.rows},
                           {"max_disp", a->max_disp},
                           {"valid_fraction", vf}};
          std::cout << j.dump() << "\n";
        } else {
          log::info("{}: {}x{}, {} disparities, {:.1f} ms, {:.1f} % valid", matcher->name(),
                    disp.cols, disp.rows, a->max_disp, ms, 100 * vf);
        }
        return 0;
      };
    });

}  // namespace
}  // namespace omni::cli
