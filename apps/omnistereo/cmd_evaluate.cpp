// `omnistereo evaluate --gt SEQ --pred OUT/obstacles.jsonl [--report FILE]`: detection recall and
// precision per source (the paper's Table II), classification (Table I), tracking and DEM cell
// accuracy (docs/evaluation.md).
// `omnistereo evaluate NAME ...` runs another evaluation registered with RegisterEvaluator.
#include <algorithm>
#include <filesystem>
#include <iostream>

#include "command.hpp"
#include "omni/core/error.hpp"
#include "omni/core/log.hpp"
#include "omni/core/options.hpp"
#include "omni/eval/classification.hpp"
#include "omni/eval/detection.hpp"
#include "omni/eval/tracking.hpp"
#include "omni/io/output_file.hpp"
#include "omni/viz/curve_plot.hpp"

namespace omni::cli {
namespace {

struct EvaluateArgs {
  std::string gt, pred, report, config, details;
  bool dump_config = false;
  bool skip_bad_lines = false;
  bool force = false;
};

int run_detection(const EvaluateArgs& a) {
  EvalOptions options;
  if (!a.config.empty()) load_options_file(a.config, options);
  if (a.dump_config) {
    std::cout << dump_options(options) << "\n";
    return 0;
  }
  // Not CLI11-required: `evaluate NAME` subcommands have options of their own instead.
  if (a.gt.empty() || a.pred.empty())
    throw UsageError("", a.gt.empty() ? "--gt" : "--pred",
                     "--gt SEQ and --pred OUT/obstacles.jsonl (or an evaluation name: evaluate --help)");
  const std::string report_path =
      a.report.empty() ? (std::filesystem::path(a.pred).parent_path() / "report.json").string()
                       : a.report;
  // Outputs never replace an input, nor each other, nor an existing file without --force.
  const std::string gt_file =
      std::filesystem::is_directory(a.gt) ? (std::filesystem::path(a.gt) / "gt" / "objects.jsonl").string() : a.gt;
  const std::string grid_file = (std::filesystem::path(a.pred).parent_path() / "dem" / "grid.json").string();
  const std::vector<std::pair<std::string, std::string>> inputs = {
      {a.pred, "--pred"}, {gt_file, "--gt"}, {a.config, "--config"}, {grid_file, "--pred's dem/grid.json"}};
  refuse_output_is_input(report_path, "--report", inputs);
  refuse_output_is_input(a.details, "--details", inputs);
  refuse_output_is_input(a.details, "--details", {{report_path, "--report"}});
  check_output_file(report_path, a.force, "--report");
  if (!a.details.empty()) check_output_file(a.details, a.force, "--details");
  // The detectors' curve pictures beside the report, named after it: report.json ->
  // report_window_curve.png (written only for sources whose results have scored windows).
  const auto curve_png = [&](const std::string& source) {
    std::filesystem::path p(report_path);
    return p.replace_extension().string() + "_" + source + "_curve.png";
  };
  for (const std::string& source : options.pedestrian_detector_sources) {
    refuse_output_is_input(curve_png(source), "--report", inputs);
    check_output_file(curve_png(source), a.force, "--report");
  }
  EvalInputs files;
  try {
    files = read_eval_inputs(a.gt, a.pred, a.skip_bad_lines);
  } catch (const Error& e) {
    // A run that crashed can leave its last line cut short; say how to keep the good ones.
    if (!a.skip_bad_lines && e.file().rfind(a.pred + ":", 0) == 0)
      log::info("--skip-bad-lines evaluates the good lines and notes the bad ones in the report");
    throw;
  }
  const EvalReport report = evaluate_inputs(files, options, !a.details.empty());
  std::cout << format_report(report) << format_curves(report);
  // Classification (Table I) of the final list's true positives, before and after the vote.
  const ClassificationReport classification = evaluate_classification(files.gt, files.pred, options);
  std::cout << format_classification(classification);
  // Tracking (docs/evaluation.md, Tracking) on the same lists.
  const TrackingReport tracking = evaluate_tracking(files.gt, files.pred, options);
  std::cout << format_tracking(tracking) << std::flush;  // the tables before any log line

  // Each file whole or not at all (written beside itself, then renamed): a failure never leaves
  // it truncated nor loses the previous one.
  nlohmann::json report_json = to_json(report);
  report_json["tracking"] = to_json(tracking);
  report_json["classification"] = to_json(classification);
  write_json_atomic(report_path, report_json);
  log::info("report written to {}", report_path);
  for (const auto& [source, curve] : report.curves) {
    const std::string label = source == "window" ? "Sliding Window" : source;
    write_image_atomic(curve_png(source), detector_curve_picture(curve, label));
    log::info("{} curve written to {}", label, curve_png(source));
  }
  if (!a.details.empty()) {
    std::string lines;
    for (const auto& d : report.details) lines += dump_json(d) + "\n";
    write_file_atomic(a.details, lines);
    log::info("per-frame details written to {}", a.details);
  }
  return 0;
}

const RegisterCommand kEvaluate(
    "evaluate", "Measure results against ground truth (detection; evaluate NAME for others)",
    [](CLI::App& app) -> std::function<int()> {
      auto args = std::make_shared<EvaluateArgs>();
      app.add_option("--gt", args->gt,
                     "Ground truth: a simulated sequence folder (uses its gt/objects.jsonl) or an "
                     "objects.jsonl")
          ->check(CLI::ExistingPath);
      app.add_option("--pred", args->pred,
                     "Predictions: obstacles.jsonl of omnistereo run (its dem/ folder, if any, "
                     "gives the DEM cells)")
          ->check(CLI::ExistingFile);
      app.add_option("--report", args->report,
                     "Report JSON to write (default: report.json beside --pred); the window detector's "
                     "recall-vs-precision picture goes beside it (report_window_curve.png)");
      app.add_option("--details", args->details,
                     "Per-frame JSON Lines of every true/false positive and miss, per source");
      app.add_option("--config", args->config, "Evaluation options (YAML)")
          ->check(CLI::ExistingFile);
      app.add_flag("--dump-config", args->dump_config, "Print the effective options and exit");
      app.add_flag("--skip-bad-lines", args->skip_bad_lines,
                   "Skip malformed prediction lines (noted in the report) instead of failing");
      app.add_flag("--force", args->force, "Replace an existing --report or --details file");

      auto& list = evaluators();
      std::sort(list.begin(), list.end(), [](auto& a, auto& b) { return a.name < b.name; });
      app.require_subcommand(0, 1);
      std::vector<std::pair<CLI::App*, std::function<int()>>> subs;
      for (const auto& e : list) {
        CLI::App* sub = app.add_subcommand(e.name, e.help);
        subs.emplace_back(sub, e.setup(*sub));
      }
      return [args, subs] {
        for (const auto& [sub, run] : subs)
          if (sub->parsed()) return run();
        return run_detection(*args);
      };
    });

}  // namespace
}  // namespace omni::cli
