// `omnistereo bench stereo`: our SGM and OpenCV StereoSGBM on the same pair, disparity range and
// thread count, interleaved and repeated in one run (medians), so that the ratio is fair on a busy
// machine; each side's bad-2 and density from the same runs, for each named settings profile;
// then the real-time budget: rectify + match all channels of a default-rig frame.
// `omnistereo bench stereo-depth`: the front end's depth error per range band on a simulated
// sequence with ground-truth depth (`omnistereo simulate ... --out SEQ`).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <sstream>

#include "bench_clock.hpp"
#include "command.hpp"
#include "data_dir.hpp"
#include "omni/camera/rig.hpp"
#include "omni/core/error.hpp"
#include "omni/core/thread_pool.hpp"
#include "omni/io/gt_images.hpp"
#include "omni/io/sequence.hpp"
#include "omni/stereo/disparity_eval.hpp"
#include "omni/stereo/depth_check.hpp"
#include "omni/stereo/frontend.hpp"
#include "omni/stereo/matcher.hpp"

namespace omni::cli {
namespace {

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, std::size_t(q * double(v.size())))];
}

struct BenchArgs {
  std::string left, right, gt, config, frame_config, data = default_data_dir();
  double gt_scale = 1.0;
  int max_disp = 256, repeat = 7, threads = 2;
  bool json = false, no_frame = false, frame_only = false;
};

// The settings of one side, in words, for the printed table.
std::string describe(const MatcherOptions& o, bool sgm) {
  std::ostringstream s;
  if (sgm) {
    const SgmOptions& g = o.sgm;
    s << "census " << g.census << ", " << g.paths << " paths, P1 " << g.p1 << ", P2 " << g.p2
      << ", uniq " << g.uniqueness_percent << " %, L-R "
      << (g.lr_max_diff < 0 ? std::string("off") : std::to_string(g.lr_max_diff) + " px")
      << ", speckle " << g.speckle_window << ", median " << g.median;
  } else {
    const OpenCvSgbmOptions& c = o.opencv;
    s << c.mode << ", block " << c.block_size << ", P1 " << c.p1_scale << "*b^2, P2 "
      << c.p2_scale << "*b^2, uniq " << c.uniqueness_percent << " %, disp12 " << c.lr_max_diff
      << ", speckle " << c.speckle_window << ", prefilter " << c.pre_filter_cap;
  }
  return s.str();
}

struct PairSpec {
  std::string name, left, right, gt;
  double gt_scale;
  int max_disp;
};

struct Profile {
  std::string name;
  MatcherOptions options;
};

// Both matchers of one profile on one pair, interleaved; bad-2 and density of the last output.
nlohmann::json bench_pair(const PairSpec& p, const Profile& prof, int repeat) {
  const cv::Mat left = cv::imread(p.left, cv::IMREAD_GRAYSCALE);
  const cv::Mat right = cv::imread(p.right, cv::IMREAD_GRAYSCALE);
  if (left.empty()) throw Error(p.left, "--left", "a readable image");
  if (right.empty()) throw Error(p.right, "--right", "a readable image");
  MatcherOptions os = prof.options, oc = prof.options;
  os.set_max_disparity(p.max_disp);
  oc.set_max_disparity(p.max_disp);
  os.backend = "sgm";
  oc.backend = "opencv";
  auto sgm = make_matcher(os);
  auto ocv = make_matcher(oc);
  cv::Mat ds, dc;
  sgm->compute(left, right, ds);  // warm-up: buffers, page faults
  ocv->compute(left, right, dc);
  std::vector<double> ts, tc, cs, cc;
  for (int i = 0; i < repeat; ++i) {
    auto t0 = std::chrono::steady_clock::now();
    double c0 = cpu_ms();
    sgm->compute(left, right, ds);
    ts.push_back(ms_since(t0));
    cs.push_back(cpu_ms() - c0);
    t0 = std::chrono::steady_clock::now();
    c0 = cpu_ms();
    ocv->compute(left, right, dc);
    tc.push_back(ms_since(t0));
    cc.push_back(cpu_ms() - c0);
  }
  nlohmann::json side_s{{"settings", describe(os, true)},
                        {"ms", median(ts)},
                        {"cpu_ms", median(cs)}};
  nlohmann::json side_c{{"settings", describe(oc, false)},
                        {"ms", median(tc)},
                        {"cpu_ms", median(cc)}};
  if (!p.gt.empty()) {
    const cv::Mat gt = cv::imread(p.gt, cv::IMREAD_UNCHANGED);
    if (gt.empty()) throw Error(p.gt, "--gt", "a readable image");
    const DisparityScore s = score_disparity(ds, gt, p.gt_scale, p.max_disp, 2.0);
    const DisparityScore c = score_disparity(dc, gt, p.gt_scale, p.max_disp, 2.0);
    side_s["bad2"] = s.bad_rate;
    side_s["density"] = s.density;
    side_c["bad2"] = c.bad_rate;
    side_c["density"] = c.density;
  }
  return {{"profile", prof.name},
          {"sgm", side_s},
          {"opencv", side_c},
          {"speedup", median(tc) / std::max(median(ts), 1e-9)},
          {"cpu_speedup", median(cc) / std::max(median(cs), 1e-9)}};
}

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
    "stereo",
    "SGM vs OpenCV StereoSGBM (same pairs, ranges, threads): time and bad-2 per settings profile, "
    "and the 3-channel frame time",
    [](CLI::App& app) -> std::function<int()> {
      auto a = std::make_shared<BenchArgs>();
      app.add_option("--left", a->left,
                     "Left rectified image (default: the Middlebury aloe and cones pairs)");
      app.add_option("--right", a->right, "Right rectified image");
      app.add_option("--gt", a->gt, "GT disparity image for bad-2 (optional)");
      app.add_option("--data", a->data, "The data folder with middlebury/ (data/README.md)")
          ->capture_default_str();
      app.add_option("--gt-scale", a->gt_scale, "GT disparity = value / scale");
      app.add_option("--max-disp", a->max_disp, "Disparities (multiple of 16), with --left");
      app.add_option("--repeat", a->repeat, "Runs of each matcher (median reported)")
          ->check(CLI::Range(1, 1000));
      app.add_option("--bench-threads", a->threads, "Threads for both matchers")
          ->check(CLI::Range(1, 64));
      app.add_option("--config", a->config,
                     "Matcher options (YAML: sgm:, opencv:); replaces the two built-in profiles");
      app.add_option("--frame-config", a->frame_config,
                     "StereoFrontendOptions for the default-rig frame (YAML)");
      app.add_flag("--no-frame", a->no_frame, "Skip the 3-channel default-rig frame benchmark");
      app.add_flag("--frame-only", a->frame_only, "Only the 3-channel default-rig frame benchmark");
      app.add_flag("--json", a->json, "Print JSON");
      return [a]() -> int {
        ThreadPool::set_shared_size(std::size_t(a->threads));
        cv::setNumThreads(a->threads);
        std::vector<PairSpec> pairs;
        if (a->frame_only) {
          // the frame benchmark below only
        } else if (!a->left.empty() || !a->right.empty()) {
          if (a->left.empty() || a->right.empty())
            throw UsageError("", a->left.empty() ? "--left" : "--right", "both images of the pair");
          pairs.push_back({"pair", a->left, a->right, a->gt, a->gt_scale, a->max_disp});
        } else {
          const std::string mb = a->data + "/middlebury/";
          pairs.push_back({"aloe", mb + "aloe/aloeL.jpg", mb + "aloe/aloeR.jpg",
                           mb + "aloe/aloeGT.png", 1.0, 256});
          pairs.push_back({"cones", mb + "cones/im2.png", mb + "cones/im6.png",
                           mb + "cones/disp2.png", 4.0, 64});
        }
        std::vector<Profile> profiles;
        if (!a->config.empty()) {
          MatcherOptions o;
          load_options_file(a->config, o);
          profiles.push_back({a->config, o});
        } else {
          profiles.push_back({"defaults", MatcherOptions{}});
          profiles.push_back({"dense", dense_matcher_options()});
        }
        nlohmann::json j{{"threads", a->threads}, {"repeat", a->repeat}};
        j["pairs"] = nlohmann::json::array();
        for (const PairSpec& p : pairs) {
          const cv::Mat probe = cv::imread(p.left, cv::IMREAD_GRAYSCALE);
          if (probe.empty()) throw Error(p.left, "--left", "a readable image");
          nlohmann::json jp{{"name", p.name},
                            {"width", probe.cols},
                            {"height", probe.rows},
                            {"max_disp", p.max_disp}};
          jp["profiles"] = nlohmann::json::array();
          for (const Profile& prof : profiles)
            jp["profiles"].push_back(bench_pair(p, prof, a->repeat));
          j["pairs"].push_back(jp);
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
          std::vector<double> tr, tm, tt, tc;
          for (int i = 0; i < a->repeat; ++i) {
            StereoFrontendTiming t;
            const double c0 = cpu_ms();
            fe.process(fl, fr, cloud, &t);
            tc.push_back(cpu_ms() - c0);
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
                        {"rectify_match_min_ms", *std::min_element(tt.begin(), tt.end())},
                        {"process_cpu_ms", median(tc)},
                        {"points", cloud.size()}};
        }
        if (a->json) {
          std::cout << j.dump() << "\n";
          return 0;
        }
        std::printf(
            "SGM (omnistereo) vs OpenCV StereoSGBM: %d threads, median of %d interleaved runs; "
            "wall ms, cpu ms (all threads);\nbad-2: |d - GT| > 2 px or invalid, GT pixels in "
            "columns x >= max disp\n",
            a->threads, a->repeat);
        for (const auto& jp : j["pairs"]) {
          std::printf("\n%s %dx%d, %d disparities\n", jp["name"].get<std::string>().c_str(),
                      jp["width"].get<int>(), jp["height"].get<int>(), jp["max_disp"].get<int>());
          for (const auto& r : jp["profiles"]) {
            std::printf("  profile %s:\n", r["profile"].get<std::string>().c_str());
            for (const char* side : {"sgm", "opencv"}) {
              const auto& s = r[side];
              std::printf("    %-7s %8.1f ms %8.1f cpu-ms", side, s["ms"].get<double>(),
                          s["cpu_ms"].get<double>());
              if (s.contains("bad2"))
                std::printf("   bad-2 %5.2f %%  density %5.1f %%", 100 * s["bad2"].get<double>(),
                            100 * s["density"].get<double>());
              std::printf("   (%s)\n", s["settings"].get<std::string>().c_str());
            }
            std::printf("    speed-up %.2fx (cpu %.2fx)\n", r["speedup"].get<double>(),
                        r["cpu_speedup"].get<double>());
          }
        }
        if (j.contains("frame")) {
          const auto& f = j["frame"];
          std::printf("\ndefault-rig frame: %d channels of %dx%d, %d disparities\n",
                      f["channels"].get<int>(), f["channel_width"].get<int>(),
                      f["channel_height"].get<int>(), f["max_disp"].get<int>());
          std::printf(
              "  rectify %.2f ms + match %.2f ms = %.2f ms (budget 20 ms; fastest run %.2f ms), %zu "
              "points; whole process() %.1f cpu-ms\n",
              f["rectify_ms"].get<double>(), f["match_ms"].get<double>(),
              f["rectify_match_ms"].get<double>(), f["rectify_match_min_ms"].get<double>(),
              f["points"].get<std::size_t>(), f["process_cpu_ms"].get<double>());
        }
        return 0;
      };
    });

struct DepthArgs {
  std::string input, frame_config, dump;
  int frames = 0, threads = 2;
  bool json = false;
};

// Median |range error| / range per horizontal-distance band of the front end's cloud against the
// simulator's depth (range along each left-camera ray), and the share of textured area-of-interest
// pixels with a valid disparity.
const RegisterBench kBenchStereoDepth(
    "stereo-depth", "Front-end depth error per range band on a simulated sequence with GT depth",
    [](CLI::App& app) -> std::function<int()> {
      auto a = std::make_shared<DepthArgs>();
      app.add_option("--input", a->input, "Sequence with gt/depth_left (omnistereo simulate)")
          ->required();
      app.add_option("--frames", a->frames, "Frames to use (0 = all)")->check(CLI::Range(0, 100000));
      app.add_option("--frame-config", a->frame_config, "StereoFrontendOptions (YAML)");
      app.add_option("--bench-threads", a->threads, "Threads")->check(CLI::Range(1, 64));
      app.add_option("--dump-points", a->dump,
                     "CSV of every scored point: frame,channel,u,v,disparity,true_disparity,"
                     "ground_m,x,y,z,tx,ty,tz,confidence (vehicle frame: the point and the true "
                     "one on its ray; for error analysis)");
      app.add_flag("--json", a->json, "Print JSON");
      return [a]() -> int {
        ThreadPool::set_shared_size(std::size_t(a->threads));
        const SequenceReader seq(a->input);
        std::FILE* dump = nullptr;
        if (!a->dump.empty()) {
          dump = ::fdopen(open_output_fd(a->dump, false), "w");  // never through a link
          if (!dump) throw WriteError(a->dump, "--dump-points", "a writable file");
          std::fprintf(dump,
                       "frame,channel,u,v,disparity,true_disparity,ground_m,x,y,z,tx,ty,tz,"
                       "confidence\n");
        }
        const Rig& rig = seq.rig();
        StereoFrontendOptions fo;
        if (!a->frame_config.empty()) load_options_file(a->frame_config, fo);
        StereoFrontend fe(rig, fo);
        const Rigid3 left_from_vehicle = rig.left().vehicle_from_camera.inverse();
        const Fisheye& fish = rig.left().model;
        // Bands of horizontal distance from the rig centre, m.
        const std::vector<std::pair<double, double>> bands = {
            {0, 2}, {2, 4}, {4, 5}, {0, 5}, {5, 7}, {7, 9}, {9, 10}, {10, 11}};
        const std::size_t nch = fe.num_channels();
        std::vector<std::vector<double>> abs_err(bands.size()), sgn_err(bands.size());
        std::vector<std::vector<std::vector<double>>> ch_err(
            nch, std::vector<std::vector<double>>(bands.size()));
        TexturedCoverage coverage;
        std::size_t frames_used = 0;
        const std::size_t n =
            a->frames > 0 ? std::min<std::size_t>(std::size_t(a->frames), seq.frames().size())
                          : seq.frames().size();
        PointCloud cloud;
        for (std::size_t i = 0; i < n; ++i) {
          const StereoImages im = seq.load(i);
          const std::int64_t index = seq.frames()[i].index;
          const cv::Mat depth = read_depth_image(seq.dir() / "gt" / "depth_left" /
                                                 (frame_file_name(index).substr(0, 6) + ".tiff"));
          fe.process(im.left, im.right, cloud);
          ++frames_used;
          for (const CloudPoint& p : cloud.points) {
            const Eigen::Vector3d q = left_from_vehicle * p.p_vehicle.cast<double>();
            const double truth = gt_range_along(fish, depth, q);
            if (!(truth > 0)) continue;
            const double e = (q.norm() - truth) / truth;
            const double ground = std::hypot(p.p_vehicle.x(), p.p_vehicle.y());
            if (dump && p.channel < nch) {
              // Same ray: disparity is inversely proportional to the range along it.
              const double d = fe.disparity(p.channel).at<float>(p.v, p.u);
              // The true point: the same ray at the GT range.
              const Eigen::Vector3d t = rig.left().vehicle_from_camera * (q * (truth / q.norm()));
              std::fprintf(dump,
                           "%lld,%d,%d,%d,%.4f,%.4f,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f\n",
                           (long long)index, int(p.channel), int(p.u), int(p.v), d,
                           d * q.norm() / truth, ground, p.p_vehicle.x(), p.p_vehicle.y(),
                           p.p_vehicle.z(), t.x(), t.y(), t.z(), p.confidence);
            }
            for (std::size_t b = 0; b < bands.size(); ++b)
              if (ground >= bands[b].first && ground <= bands[b].second) {
                abs_err[b].push_back(std::abs(e));
                sgn_err[b].push_back(e);
                if (p.channel < nch) ch_err[p.channel][b].push_back(std::abs(e));
              }
          }
          coverage += textured_coverage(fe, depth);
        }
        if (dump) std::fclose(dump);
        nlohmann::json j{{"input", a->input}, {"frames", frames_used}};
        j["bands"] = nlohmann::json::array();
        for (std::size_t b = 0; b < bands.size(); ++b) {
          nlohmann::json per_ch = nlohmann::json::array();
          for (std::size_t k = 0; k < nch; ++k)
            per_ch.push_back({{"points", ch_err[k][b].size()},
                              {"median_rel_error", median(ch_err[k][b])}});
          j["bands"].push_back({{"from_m", bands[b].first},
                                {"to_m", bands[b].second},
                                {"points", abs_err[b].size()},
                                {"median_rel_error", median(abs_err[b])},
                                {"p90_rel_error", quantile(abs_err[b], 0.9)},
                                {"signed_median", median(sgn_err[b])},
                                {"channels", per_ch}});
        }
        j["aoi_textured_pixels"] = coverage.textured;
        j["aoi_valid_fraction"] = coverage.fraction();
        if (a->json) {
          std::cout << j.dump() << "\n";
          return 0;
        }
        std::printf("%s: %zu frames; |range error| / range of the cloud (targets: 1 %% within 5 m, "
                    "3 %% at 11 m)\n", a->input.c_str(), frames_used);
        std::printf("  %-9s %9s %9s %9s %9s   per channel (median %%)\n", "band m", "points",
                    "median %", "p90 %", "signed %");
        for (const auto& b : j["bands"]) {
          std::printf("  %4.0f-%-4.0f %9zu %9.2f %9.2f %9.2f  ", b["from_m"].get<double>(),
                      b["to_m"].get<double>(), b["points"].get<std::size_t>(),
                      100 * b["median_rel_error"].get<double>(),
                      100 * b["p90_rel_error"].get<double>(),
                      100 * b["signed_median"].get<double>());
          for (const auto& c : b["channels"])
            std::printf(" %6.2f (%zu)", 100 * c["median_rel_error"].get<double>(),
                        c["points"].get<std::size_t>());
          std::printf("\n");
        }
        std::printf("  valid disparity on %.1f %% of %zu textured area-of-interest pixels\n",
                    100 * j["aoi_valid_fraction"].get<double>(), coverage.textured);
        return 0;
      };
    });

}  // namespace
}  // namespace omni::cli
