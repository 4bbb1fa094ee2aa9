// `omnistereo bench stereo`: our SGM and OpenCV StereoSGBM on the same pair, disparity range and
// thread count, interleaved and repeated in one run (medians), so that the ratio is fair on a busy
// machine; then the real-time budget: rectify + match all channels of a default-rig frame.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "command.hpp"
#include "omni/camera/rig.hpp"
#include "omni/core/error.hpp"
#include "omni/core/thread_pool.hpp"
#include "omni/stereo/disparity_eval.hpp"
#include "omni/stereo/frontend.hpp"
#include "omni/stereo/matcher.hpp"

namespace omni::cli {
namespace {

double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v[v.size() / 2];
}

struct BenchArgs {
  std::string left, right, gt, config, frame_config;
  double gt_scale = 1.0;
  int max_disp = 256, repeat = 7, threads = 2;
  bool json = false, no_frame = false;
};

// A textured fisheye pair of the default rig: a random-texture ground plane seen through both
// cameras (enough texture for the matcher to do its normal amount of work).
void synthetic_rig_pair(const Rig& rig, cv::Mat& left, cv::Mat& right) {
  cv::Mat texture(1024, 1024, CV_8UC1);
  cv::RNG rng(7);
  rng.fill(texture, cv::RNG::UNIFORM, 0, 255);
  cv::GaussianBlur(texture, texture, cv::Size(5, 5), 1.2);
  for (int s = 0; s < 2; ++s) {
    const RigCamera& cam = rig.camera(Side(s));
    cv::Mat& out = s == 0 ? left : right;
    out.create(cam.model.height(), cam.model.width(), CV_8UC1);
    for (int v = 0; v < out.rows; ++v) {
      for (int u = 0; u < out.cols; ++u) {
        const Unprojection un = cam.model.unproject({double(u), double(v)});
        std::uint8_t g = 0;
        if (un.valid) {
          const Eigen::Vector3d dir = cam.vehicle_from_camera.rotate(un.ray);
          const Eigen::Vector3d o = cam.vehicle_from_camera.translation();
          if (dir.z() < -1e-3) {
            const Eigen::Vector3d p = o - dir * (o.z() / dir.z());
            const int tx = int(std::floor(p.x() * 40.0)) & 1023,
                      ty = int(std::floor(p.y() * 40.0)) & 1023;
            g = texture.at<std::uint8_t>(ty, tx);
          }
        }
        out.at<std::uint8_t>(v, u) = g;
      }
    }
  }
}

const RegisterBench kBenchStereo(
    "stereo", "SGM vs OpenCV StereoSGBM (same pair, range, threads) and the 3-channel frame time",
    [](CLI::App& app) -> std::function<int()> {
      auto a = std::make_shared<BenchArgs>();
      // Relative to the project root, where the shared data sits beside it (README).
      const std::string mb = "../shared/data/middlebury/aloe/";
      a->left = mb + "aloeL.jpg";
      a->right = mb + "aloeR.jpg";
      a->gt = mb + "aloeGT.png";
      app.add_option("--left", a->left, "Left rectified image (default: Middlebury aloe)");
      app.add_option("--right", a->right, "Right rectified image");
      app.add_option("--gt", a->gt, "GT disparity image for bad-2 (optional, '' = none)");
      app.add_option("--gt-scale", a->gt_scale, "GT disparity = value / scale");
      app.add_option("--max-disp", a->max_disp, "Disparities (multiple of 16)");
      app.add_option("--repeat", a->repeat, "Runs of each matcher (median reported)")
          ->check(CLI::Range(1, 1000));
      app.add_option("--bench-threads", a->threads, "Threads for both matchers")
          ->check(CLI::Range(1, 64));
      app.add_option("--config", a->config, "Matcher options (YAML: sgm:, opencv:)");
      app.add_option("--frame-config", a->frame_config,
                     "StereoFrontendOptions for the default-rig frame (YAML)");
      app.add_flag("--no-frame", a->no_frame, "Skip the 3-channel default-rig frame benchmark");
      app.add_flag("--json", a->json, "Print JSON");
      return [a]() -> int {
        ThreadPool::set_shared_size(std::size_t(a->threads));
        cv::setNumThreads(a->threads);
        const cv::Mat left = cv::imread(a->left, cv::IMREAD_GRAYSCALE);
        const cv::Mat right = cv::imread(a->right, cv::IMREAD_GRAYSCALE);
        if (left.empty()) throw Error(a->left, "--left", "a readable image");
        if (right.empty()) throw Error(a->right, "--right", "a readable image");
        MatcherOptions o;
        if (!a->config.empty()) load_options_file(a->config, o);
        o.set_max_disparity(a->max_disp);
        MatcherOptions os = o, oc = o;
        os.backend = "sgm";
        oc.backend = "opencv";
        auto sgm = make_matcher(os);
        auto ocv = make_matcher(oc);
        cv::Mat ds, dc;
        sgm->compute(left, right, ds);  // warm-up: buffers, page faults
        ocv->compute(left, right, dc);
        std::vector<double> ts, tc;
        for (int i = 0; i < a->repeat; ++i) {
          auto t0 = std::chrono::steady_clock::now();
          sgm->compute(left, right, ds);
          ts.push_back(ms_since(t0));
          t0 = std::chrono::steady_clock::now();
          ocv->compute(left, right, dc);
          tc.push_back(ms_since(t0));
        }
        const double ms_sgm = median(ts), ms_cv = median(tc);
        nlohmann::json j{{"width", left.cols},      {"height", left.rows},
                         {"max_disp", a->max_disp}, {"threads", a->threads},
                         {"repeat", a->repeat},     {"sgm_ms", ms_sgm},
                         {"opencv_ms", ms_cv},      {"speedup", ms_cv / std::max(ms_sgm, 1e-9)}};
        if (!a->gt.empty()) {
          const cv::Mat gt = cv::imread(a->gt, cv::IMREAD_UNCHANGED);
          if (gt.empty()) throw Error(a->gt, "--gt", "a readable image");
          j["sgm_bad2"] = score_disparity(ds, gt, a->gt_scale, a->max_disp, 2.0).bad_rate;
          j["opencv_bad2"] = score_disparity(dc, gt, a->gt_scale, a->max_disp, 2.0).bad_rate;
        }
        if (!a->no_frame) {
          const Rig rig = default_forklift_rig();
          StereoFrontendOptions fo;
          if (!a->frame_config.empty()) load_options_file(a->frame_config, fo);
          StereoFrontend fe(rig, fo);
          cv::Mat fl, fr;
          synthetic_rig_pair(rig, fl, fr);
          PointCloud cloud;
          fe.process(fl, fr, cloud);
          std::vector<double> tr, tm, tt;
          for (int i = 0; i < a->repeat; ++i) {
            StereoFrontendTiming t;
            fe.process(fl, fr, cloud, &t);
            tr.push_back(t.rectify_ms);
            tm.push_back(t.match_ms);
            tt.push_back(t.rectify_ms + t.match_ms);
          }
          const RectifiedChannel& ch = fe.channel(0);
          j["frame"] = {{"channels", fe.num_channels()},
                        {"channel_width", ch.camera.width()},
                        {"channel_height", ch.camera.height()},
                        {"max_disp", fo.matcher.max_disparity()},
                        {"rectify_ms", median(tr)},
                        {"match_ms", median(tm)},
                        {"rectify_match_ms", median(tt)},
                        {"points", cloud.size()}};
        }
        if (a->json) {
          std::cout << j.dump() << "\n";
          return 0;
        }
        std::printf("stereo pair %dx%d, %d disparities, %d threads, median of %d runs\n", left.cols,
                    left.rows, a->max_disp, a->threads, a->repeat);
        std::printf("  %-28s %9.1f ms", "sgm (omnistereo)", ms_sgm);
        if (j.contains("sgm_bad2"))
          std::printf("   bad-2 %5.2f %%", 100 * j["sgm_bad2"].get<double>());
        std::printf("\n  %-28s %9.1f ms", "opencv StereoSGBM", ms_cv);
        if (j.contains("opencv_bad2"))
          std::printf("   bad-2 %5.2f %%", 100 * j["opencv_bad2"].get<double>());
        std::printf("\n  speed-up %.2fx\n", ms_cv / std::max(ms_sgm, 1e-9));
        if (j.contains("frame")) {
          const auto& f = j["frame"];
          std::printf("default-rig frame: %d channels of %dx%d, %d disparities\n",
                      f["channels"].get<int>(), f["channel_width"].get<int>(),
                      f["channel_height"].get<int>(), f["max_disp"].get<int>());
          std::printf("  rectify %.2f ms + match %.2f ms = %.2f ms (budget 20 ms), %zu points\n",
                      f["rectify_ms"].get<double>(), f["match_ms"].get<double>(),
                      f["rectify_match_ms"].get<double>(), f["points"].get<std::size_t>());
        }
        return 0;
      };
    });

}  // namespace
}  // namespace omni::cli
