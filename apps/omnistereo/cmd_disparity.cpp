// `omnistereo disparity`: dense disparity of one already-rectified pair (Middlebury-style data).
#include <chrono>
#include <iostream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "command.hpp"
#include "omni/core/error.hpp"
#include "omni/core/log.hpp"
#include "omni/stereo/disparity_io.hpp"
#include "omni/stereo/matcher.hpp"

namespace omni::cli {
namespace {

cv::Mat load_gray(const std::string& path, const char* field) {
  cv::Mat im = cv::imread(path, cv::IMREAD_GRAYSCALE);
  if (im.empty()) throw Error(path, field, "a readable image file");
  return im;
}

struct DisparityArgs {
  std::string left, right, out, png, config;
  std::string backend = "sgm";
  int max_disp = 64;
  bool json = false, dump = false;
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
      return [a]() -> int {
        MatcherOptions o;
        if (!a->config.empty()) load_options_file(a->config, o);
        o.backend = a->backend;
        o.set_max_disparity(a->max_disp);
        check_options(o);
        if (a->dump) {
          std::cout << dump_options(o) << "\n";
          return 0;
        }
        if (a->left.empty() || a->right.empty())
          throw Error("", "--left/--right", "both rectified images");
        const cv::Mat left = load_gray(a->left, "--left");
        const cv::Mat right = load_gray(a->right, "--right");
        auto matcher = make_matcher(o);
        cv::Mat disp;
        const auto t0 = std::chrono::steady_clock::now();
        matcher->compute(left, right, disp);
        const double ms =
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0)
                .count();
        if (!a->out.empty()) write_pfm(a->out, disp);
        if (!a->png.empty() && !cv::imwrite(a->png, colorize_disparity(disp, a->max_disp)))
          throw Error(a->png, "--png", "a writable .png path");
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
