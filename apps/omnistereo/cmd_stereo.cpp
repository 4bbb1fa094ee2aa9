// `omnistereo stereo`: the stereo front end on fisheye images: per-channel rectified images,
// disparities (PFM + PNG) and the merged vehicle-frame cloud (PLY), for a sequence or one pair.
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "command.hpp"
#include "frame_selection.hpp"
#include "image_mask.hpp"
#include "omni/camera/rig_io.hpp"
#include "omni/core/error.hpp"
#include "omni/core/log.hpp"
#include "omni/io/sequence.hpp"
#include "omni/stereo/disparity_io.hpp"
#include "omni/stereo/frontend.hpp"

namespace omni::cli {
namespace {

namespace fs = std::filesystem;

// The Intel RealSense T265 pairs in data/t265-fisheye (calibration from data/README.md):
// forward-looking, the right camera 6.4 cm to the right of the left one, rotation identity.
Rig t265_rig(const std::string& which) {
  const bool wang = which == "wang";
  if (!wang && which != "fs" && which != "robot")
    throw UsageError("", "--t265", "fs, robot or wang", which);
  const Fisheye model = wang ? Fisheye(848, 800, 286.518, 286.602, 423.142, 393.321,
                                       {-0.00727452, 0.05200624, -0.0510574, 0.01108238}, 170.0)
                             : Fisheye(848, 800, 285.722, 286.759, 420.135, 403.394,
                                       {-0.00659769, 0.0473251, -0.0458264, 0.00897725}, 170.0);
  const Eigen::Vector3d t = wang ? Eigen::Vector3d(-0.0639505, 0.000184912, -0.0000766807)
                                 : Eigen::Vector3d(-0.0641854, -0.000218299, 0.000111253);
  // Camera (x right, y down, z forward) in the vehicle frame (x forward, y left, z up).
  Eigen::Matrix3d r;
  r.col(0) = Eigen::Vector3d(0, -1, 0);
  r.col(1) = Eigen::Vector3d(0, 0, -1);
  r.col(2) = Eigen::Vector3d(1, 0, 0);
  const Rigid3 vehicle_from_left(r, {0.0, 0.032, 1.0});
  const Rigid3 right_from_left(Eigen::Matrix3d::Identity(), t);
  const Rigid3 vehicle_from_right = vehicle_from_left * right_from_left.inverse();
  EgoBody none;
  none.size = Eigen::Vector3d::Zero();
  return Rig({"left", model, vehicle_from_left}, {"right", model, vehicle_from_right}, none);
}

struct StereoArgs {
  std::string input, out, left, right, rig, t265, mask, mask_left, mask_right, config, write_rig;
  std::string frames;
  bool no_ply = false, dump = false, force = false;
};

// Writes one frame's channel images, disparities and cloud; returns its summary.
nlohmann::json write_frame(const StereoFrontend& fe, const PointCloud& cloud,
                           const StereoFrontendTiming& t, const fs::path& dir, bool ply) {
  make_output_subdir(dir);
  nlohmann::json channels = nlohmann::json::array();
  for (std::size_t k = 0; k < fe.num_channels(); ++k) {
    const std::string p = "ch" + std::to_string(k) + "_";
    write_image_atomic(dir / (p + "left.png"), fe.rectified(k, Side::kLeft));
    write_image_atomic(dir / (p + "right.png"), fe.rectified(k, Side::kRight));
    write_file_atomic(dir / (p + "disp.pfm"), encode_pfm(fe.disparity(k)));
    write_image_atomic(dir / (p + "disp.png"),
                       colorize_disparity(fe.disparity(k), fe.options().matcher.max_disparity()));
    const MatchStats s = fe.match_stats(k);
    channels.push_back({{"angle_deg", fe.channel(k).angle_deg},
                        {"valid_fraction", valid_fraction(fe.disparity(k))},
                        {"lr_candidates", s.candidates},
                        {"lr_consistency", s.lr_consistency()}});
  }
  if (ply) {
    remove_symlink(dir / "cloud.ply");  // write_ply follows links
    write_ply((dir / "cloud.ply").string(), cloud);
  }
  return {{"points", cloud.size()},
          {"rectify_ms", t.rectify_ms},
          {"match_ms", t.match_ms},
          {"cloud_ms", t.cloud_ms},
          {"channels", channels}};
}

const RegisterCommand kStereo(
    "stereo", "Stereo front end on fisheye images: channel images, disparities, clouds",
    [](CLI::App& app) -> std::function<int()> {
      auto a = std::make_shared<StereoArgs>();
      app.add_option("--input", a->input, "Sequence folder (rig.yaml, frames.csv, left/, right/)")
          ->check(kExistingPath);
      app.add_option("--left", a->left, "One left fisheye image (instead of --input)")
          ->check(kExistingPath);
      app.add_option("--right", a->right, "One right fisheye image")->check(kExistingPath);
      app.add_option("--rig", a->rig, "rig.yaml for --left/--right")->check(kExistingPath);
      app.add_option("--t265", a->t265,
                     "Built-in rig of the T265 pairs in data/t265-fisheye: fs, robot, "
                     "wang");
      add_mask_options(app, a->mask, a->mask_left, a->mask_right);
      app.add_option("--write-rig", a->write_rig, "Also write the rig used as rig.yaml here");
      app.add_option("--out", a->out, "Output folder");
      app.add_option("--frames", a->frames,
                     "The first N frames, or frame indices A:B (B exclusive) or A: (default: all)");
      app.add_option("--config", a->config, "StereoFrontendOptions (YAML; see --dump-config)");
      app.add_flag("--no-ply", a->no_ply, "Do not write the PLY clouds");
      app.add_flag("--dump-config", a->dump, "Print the effective options and exit");
      app.add_flag("--force", a->force, "Write into a non-empty --out folder, replace --write-rig");
      return [a]() -> int {
        StereoFrontendOptions o;
        if (!a->config.empty()) load_options_file(a->config, o);
        if (a->dump) {
          std::cout << dump_options(o) << "\n";
          return 0;
        }
        if (a->out.empty()) throw UsageError("", "--out", "an output folder");
        const FrameSelection frames = parse_frame_selection(a->frames);
        const bool pair = !a->left.empty() || !a->right.empty();
        if (pair && (a->left.empty() || a->right.empty()))
          throw UsageError("", a->left.empty() ? "--left" : "--right", "both fisheye images");
        if (pair && a->rig.empty() == a->t265.empty())
          throw UsageError("", "--rig/--t265", "exactly one of --rig rig.yaml or --t265 NAME");
        if (!pair && a->input.empty())
          throw UsageError("", "--input", "a sequence folder (or --left/--right)");
        const Rig single_rig = !pair ? Rig() : a->rig.empty() ? t265_rig(a->t265) : read_rig(a->rig);
        refuse_output_is_input(a->write_rig, "--write-rig",
                               {{a->rig, "--rig"},
                                {a->input.empty() ? "" : (fs::path(a->input) / "rig.yaml").string(), "--input's rig.yaml"}});
        if (!a->write_rig.empty()) check_output_file(a->write_rig, a->force, "--write-rig");
        const OutputDir out_dir(a->out, a->force);
        const ImageMasks masks(a->mask, a->mask_left, a->mask_right);
        const auto masked = [&](cv::Mat im, int side) {
          masks.apply(side, im);
          return im;
        };
        nlohmann::json summary{{"frames", nlohmann::json::array()}};
        const auto save_rig = [&](const Rig& rig) {
          if (a->write_rig.empty()) return;
          remove_symlink(a->write_rig);  // write_rig follows links
          write_rig(rig, a->write_rig);
        };
        if (pair) {
          const Rig& rig = single_rig;
          save_rig(rig);
          StereoFrontend fe(rig, o);
          PointCloud cloud;
          StereoFrontendTiming t;
          const cv::Mat l = masked(load_gray(a->left, "--left"), 0);
          const cv::Mat r = masked(load_gray(a->right, "--right"), 1);
          fe.process(l, r, cloud);  // first call: buffers; time the second
          fe.process(l, r, cloud, &t);
          summary["frames"].push_back(write_frame(fe, cloud, t, a->out, !a->no_ply));
        } else {
          const SequenceReader seq(a->input);
          save_rig(seq.rig());
          StereoFrontend fe(seq.rig(), o);
          PointCloud cloud;
          for (const std::size_t i : select_frames(frames, seq.frames())) {
            const StereoImages im = seq.load(i);
            StereoFrontendTiming t;
            fe.process(masked(im.left, 0), masked(im.right, 1), cloud, &t);
            auto f = write_frame(
                fe, cloud, t,
                fs::path(a->out) / frame_file_name(seq.frames()[i].index).substr(0, 6), !a->no_ply);
            f["index"] = seq.frames()[i].index;
            summary["frames"].push_back(f);
            log::info("frame {}: {} points, rectify {:.1f} ms, match {:.1f} ms",
                      seq.frames()[i].index, cloud.size(), t.rectify_ms, t.match_ms);
          }
        }
        write_json_atomic(fs::path(a->out) / "summary.json", summary);
        if (summary["frames"].empty()) throw Error(a->input, "frames.csv", "at least one frame");
        std::cout << dump_json(summary["frames"].back()) << "\n";
        return 0;
      };
    });

}  // namespace
}  // namespace omni::cli
