// `omnistereo report --run OUT [--gt SEQ]`: one self-contained HTML page about a run
// (viz/html_report.hpp): the evaluation's tables when the ground truth is given, the stage times,
// recall by distance and by class, a strip of overlay frames and the video.
#include <algorithm>
#include <filesystem>
#include <fmt/format.h>
#include <fstream>
#include <iostream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "command.hpp"
#include "omni/core/error.hpp"
#include "omni/core/log.hpp"
#include "omni/eval/classification.hpp"
#include "omni/eval/detection.hpp"
#include "omni/eval/tracking.hpp"
#include "omni/io/output_file.hpp"
#include "omni/io/results.hpp"
#include "omni/viz/html_report.hpp"

namespace omni::cli {
namespace {

namespace fs = std::filesystem;

struct ReportArgs {
  std::string run, gt, out;
  int strip = 6;
  double max_video_mb = 40;
  bool force = false;
};

std::string read_bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

int run_report(const ReportArgs& a) {
  if (a.run.empty()) throw UsageError("", "--run", "a run's output folder (omnistereo run --out)");
  const fs::path run(a.run);
  std::error_code ec;
  if (!fs::is_directory(run, ec)) throw Error(a.run, "--run", "a run's output folder", "no such folder");
  const fs::path obstacles = run / "obstacles.jsonl";
  if (!fs::is_regular_file(obstacles, ec)) throw Error(obstacles.string(), "--run", "a run's obstacles.jsonl", "no such file");
  const std::string out = a.out.empty() ? (run / "report.html").string() : a.out;
  refuse_output_is_input(out, "--out", {{obstacles.string(), "--run's obstacles.jsonl"}});
  check_output_file(out, a.force, "--out");

  HtmlReportInput in;
  in.title = fs::absolute(run).lexically_normal().string();
  if (fs::is_regular_file(run / "timing.json", ec)) {
    in.timing = read_timing((run / "timing.json").string());
    in.facts.push_back(fmt::format("frames: {}", in.timing->frames));
    in.facts.push_back(fmt::format("frames per second (whole pipeline): {:.1f}", in.timing->fps));
  }
  if (!a.gt.empty()) {
    const EvalInputs files = read_eval_inputs(a.gt, obstacles.string());
    const EvalOptions options;
    EvalReport detection = evaluate_inputs(files, options);
    in.tables = format_report(detection) + format_classification(evaluate_classification(files.gt, files.pred, options)) +
                format_tracking(evaluate_tracking(files.gt, files.pred, options));
    in.facts.push_back("ground truth: " + a.gt);
    in.detection = std::move(detection);
  }

  // A strip of evenly spaced overlay frames (viz/NNNNNN.png of run --viz), as small JPEGs.
  std::vector<fs::path> frames;
  if (fs::is_directory(run / "viz", ec))
    for (const auto& e : fs::directory_iterator(run / "viz"))
      if (e.is_regular_file() && e.path().extension() == ".png") frames.push_back(e.path());
  std::sort(frames.begin(), frames.end());
  const std::size_t n = std::min<std::size_t>(frames.size(), static_cast<std::size_t>(std::max(0, a.strip)));
  for (std::size_t i = 0; i < n; ++i) {
    const fs::path& p = frames[n == 1 ? 0 : i * (frames.size() - 1) / (n - 1)];
    cv::Mat img = cv::imread(p.string(), cv::IMREAD_COLOR);
    if (img.empty()) throw Error(p.string(), "--run", "a readable overlay picture");
    cv::resize(img, img, {680, std::max(1, img.rows * 680 / img.cols)}, 0, 0, cv::INTER_AREA);
    std::vector<unsigned char> buf;
    cv::imencode(".jpg", img, buf, {cv::IMWRITE_JPEG_QUALITY, 85});
    in.strip_jpegs.emplace_back(buf.begin(), buf.end());
    in.strip_captions.push_back("frame " + p.stem().string());
  }
  const fs::path video = run / "overlay.mp4";
  if (fs::is_regular_file(video, ec)) {
    const double mb = fs::file_size(video) / 1e6;
    if (mb <= a.max_video_mb) {
      in.video_mp4 = read_bytes(video);
    } else {
      in.video_note = fmt::format("The video ({:.0f} MB, over --max-video-mb {}) is not embedded: {}", mb,
                                  a.max_video_mb, video.string());
    }
  } else {
    in.video_note = "No overlay.mp4 in the run (omnistereo run --viz writes it).";
  }
  write_file_atomic(out, html_report(in));
  std::cout << fmt::format("report: {} ({} frames pictured{}{})\n", out, in.strip_jpegs.size(),
                           in.video_mp4.empty() ? "" : ", video embedded", in.detection ? ", evaluated" : "");
  return 0;
}

const RegisterCommand kReport(
    "report", "One self-contained HTML page about a run: tables, timing and recall plots, frames, video",
    [](CLI::App& app) -> std::function<int()> {
      auto a = std::make_shared<ReportArgs>();
      app.add_option("--run", a->run, "A run's output folder (omnistereo run --out, best with --viz)");
      app.add_option("--gt", a->gt, "The sequence (or its gt/objects.jsonl): evaluate the run");
      app.add_option("--out", a->out, "HTML file to write (default: RUN/report.html)");
      app.add_option("--strip", a->strip, "Overlay frames in the strip")->check(CLI::Range(0, 100));
      app.add_option("--max-video-mb", a->max_video_mb, "Embed overlay.mp4 up to this size, MB")
          ->check(CLI::Range(0.0, 1000.0));
      app.add_flag("--force", a->force, "Replace an existing --out file");
      return [a] { return run_report(*a); };
    });

}  // namespace
}  // namespace omni::cli
