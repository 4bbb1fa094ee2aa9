// `omnistereo evaluate disparity`: bad-pixel rate and density of a PFM against Middlebury GT.
#include <iostream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "command.hpp"
#include "omni/core/error.hpp"
#include "omni/stereo/disparity_eval.hpp"
#include "omni/stereo/disparity_io.hpp"

namespace omni::cli {
namespace {

struct EvalArgs {
  std::string pred, gt;
  double gt_scale = 1.0, max_err = 2.0;
  int max_disp = -1;
  bool json = false;
};

const RegisterEvaluator kEvaluateDisparity(
    "disparity", "Bad-pixel rate and density of a disparity PFM against a GT image",
    [](CLI::App& app) -> std::function<int()> {
      auto a = std::make_shared<EvalArgs>();
      app.add_option("--pred", a->pred, "Predicted disparity (.pfm)")
          ->required()
          ->check(kExistingPath);
      app.add_option("--gt", a->gt, "Ground-truth disparity image (0 = unknown)")
          ->required()
          ->check(kExistingPath);
      app.add_option("--gt-scale", a->gt_scale, "GT disparity = value / scale");
      app.add_option("--max-err", a->max_err, "Error threshold, px (bad-1, bad-2, ...)");
      app.add_option("--max-disp", a->max_disp,
                     "Only columns x >= this count (default: the GT's maximum disparity, rounded "
                     "up to a multiple of 16)");
      app.add_flag("--json", a->json, "Print JSON");
      return [a]() -> int {
        const cv::Mat pred = read_pfm(a->pred);
        const cv::Mat gt = cv::imread(a->gt, cv::IMREAD_UNCHANGED);
        if (gt.empty()) throw Error(a->gt, "--gt", "a readable image");
        if (gt.channels() != 1) throw Error(a->gt, "--gt", "a single-channel disparity image");
        if (gt.size() != pred.size())
          throw Error(a->gt, "--gt",
                      "the prediction's size " + std::to_string(pred.cols) + "x" +
                          std::to_string(pred.rows),
                      std::to_string(gt.cols) + "x" + std::to_string(gt.rows));
        int max_disp = a->max_disp;
        if (max_disp < 0) {
          double mx = 0;
          cv::minMaxLoc(gt, nullptr, &mx);
          max_disp = (int(std::ceil(mx / a->gt_scale)) + 15) / 16 * 16;
        }
        DisparityScore s;
        try {
          s = score_disparity(pred, gt, a->gt_scale, max_disp, a->max_err);
        } catch (const Error& e) {
          throw Error(a->gt, e.field(), e.expected());
        }
        if (a->json) {
          std::cout << nlohmann::json{{"bad_rate", s.bad_rate},
                                      {"density", s.density},
                                      {"mean_abs_error", s.mean_abs_error},
                                      {"counted", s.counted},
                                      {"max_err", a->max_err},
                                      {"min_column", max_disp}}
                           .dump()
                    << "\n";
        } else {
          std::cout << "bad-" << a->max_err << ": " << 100 * s.bad_rate
                    << " %  density: " << 100 * s.density << " %  mean |err|: " << s.mean_abs_error
                    << " px  (" << s.counted << " pixels with GT in columns x >= " << max_disp
                    << ")\n";
        }
        return 0;
      };
    });

}  // namespace
}  // namespace omni::cli
