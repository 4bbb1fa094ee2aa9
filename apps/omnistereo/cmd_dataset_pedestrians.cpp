// `omnistereo dataset pedestrians`: renders simulated scenes and writes the pedestrian window
// detector's training data (docs/formats.md "Pedestrian window dataset", docs/detector.md):
// positive windows centred on each visible pedestrian in the left fisheye frame resized to
// 512 x 512, rotated copies of them, random negative windows away from every pedestrian, and
// the frames themselves (the trainer mines hard negatives on them).
#include <fmt/format.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "cmd_dataset_files.hpp"
#include "command.hpp"
#include "omni/core/error.hpp"
#include "omni/core/log.hpp"
#include "omni/core/progress.hpp"
#include "omni/core/random.hpp"
#include "omni/core/version.hpp"
#include "omni/sim/simulator.hpp"

namespace omni::cli {
namespace {

namespace fs = std::filesystem;

struct DatasetArgs {
  std::string out, seeds = "1000:1040";
  std::vector<std::string> scenarios;
  int frames_per_seed = 8;
  double min_visible = 0.5;
  double max_range_m = 12.0;
  std::vector<double> angles{60, 120, 180, 240, 300};
  int negatives_per_frame = 30;
  int image_px = 512, window_px = 80, crop_px = 128;
  int render_size = 0;
  std::int64_t seed = 1;
  int generator = sim::kRandomGeneratorLatest;
  bool allow_held_out = false, force = false;
};

// A crop_px x crop_px crop of `frame` centred on pixel (cu, cv), rotated by angle_deg
// (counter-clockwise as displayed) about that centre; the border replicated. Angle 0 copies
// pixels exactly.
cv::Mat crop_window(const cv::Mat& frame, int cu, int cv_, double angle_deg, int crop_px) {
  // Continuous centre of the crop and of the source square (pixel centres at integers).
  const double c = 0.5 * crop_px - 0.5;
  const cv::Point2f src(float(cu) - 0.5F, float(cv_) - 0.5F);
  cv::Mat m = cv::getRotationMatrix2D(src, angle_deg, 1.0);
  m.at<double>(0, 2) += c - src.x;
  m.at<double>(1, 2) += c - src.y;
  cv::Mat out;
  cv::warpAffine(frame, out, m, cv::Size(crop_px, crop_px), cv::INTER_LINEAR,
                 cv::BORDER_REPLICATE);
  return out;
}

void write_png(const fs::path& path, const cv::Mat& img) {
  if (!cv::imwrite(path.string(), img)) throw Error(path.string(), "", "a writable PNG path");
}

const RegisterCommand kDatasetPedestrians(
    "pedestrians",
    "Render random scenes and write pedestrian windows (positives, rotated copies, negatives) "
    "and frames for training the window detector",
    [](CLI::App& app) -> std::function<int()> {
      auto a = std::make_shared<DatasetArgs>();
      app.add_option("--out", a->out, "Output dataset folder")->required();
      app.add_option("--seeds", a->seeds,
                     "--random scene seeds: A:B (B excluded) and single seeds, comma-separated, or "
                     "none; training seeds are 1000-1999")
          ->capture_default_str();
      app.add_option("--scenario", a->scenarios,
                     "Also a built-in scenario or scenario file (evaluation only: needs "
                     "--allow-held-out)");
      app.add_option("--frames-per-seed", a->frames_per_seed,
                     "Frames a scene, spread evenly over its duration")
          ->check(CLI::Range(1, 1000))
          ->capture_default_str();
      app.add_option("--min-visible", a->min_visible,
                     "Positives: the pedestrian's visible fraction in the left camera at least")
          ->check(CLI::Range(0.0, 1.0))
          ->capture_default_str();
      app.add_option("--max-range", a->max_range_m, "Positives: at most this far from the vehicle, m")
          ->check(CLI::Range(0.5, 100.0))
          ->capture_default_str();
      app.add_option("--angles", a->angles,
                     "Rotated copies of every positive, degrees about the window centre")
          ->delimiter(',')
          ->capture_default_str();
      app.add_option("--negatives-per-frame", a->negatives_per_frame,
                     "Random negative windows a frame (IoU < 0.1 with every pedestrian's window)")
          ->check(CLI::Range(0, 10000))
          ->capture_default_str();
      app.add_option("--image-size", a->image_px,
                     "The detector's image side, px: the left frame is resized to it")
          ->check(CLI::Range(64, 4096))
          ->capture_default_str();
      app.add_option("--window", a->window_px, "Window side, px")
          ->check(CLI::Range(8, 1024))
          ->capture_default_str();
      app.add_option("--crop", a->crop_px,
                     "Side of each sample's PNG, px: the window plus a margin for the channels' "
                     "filters")
          ->check(CLI::Range(8, 2048))
          ->capture_default_str();
      app.add_option("--render-size", a->render_size,
                     "Render at this image side instead of the scenario's (0: the scenario's)")
          ->check(CLI::Range(0, 4096));
      app.add_option("--seed", a->seed, "Seed of the negative windows' positions")
          ->capture_default_str();
      app.add_option("--generator", a->generator,
                     "Random scene generator version of --seeds (docs/scenarios.md)")
          ->check(CLI::Range(1, sim::kRandomGeneratorLatest))
          ->capture_default_str();
      app.add_flag("--allow-held-out", a->allow_held_out,
                   "Allow seeds outside 1000-1999 and built-in scenarios (evaluation sets)");
      app.add_flag("--force", a->force, "Write into a non-empty --out folder");
      return [a]() -> int {
        // The effective command, for the dataset's provenance.
        std::string angle_list;
        for (double v : a->angles) angle_list += (angle_list.empty() ? "" : ",") + fmt::format("{:g}", v);
        std::string argv_text = fmt::format(
            "omnistereo dataset pedestrians --out {} --seeds {} --frames-per-seed {} "
            "--min-visible {:g} --max-range {:g} --angles {} --negatives-per-frame {} "
            "--image-size {} --window {} --crop {} --seed {} --generator {}",
            a->out, a->seeds, a->frames_per_seed, a->min_visible, a->max_range_m, angle_list,
            a->negatives_per_frame, a->image_px, a->window_px, a->crop_px, a->seed, a->generator);
        for (const std::string& n : a->scenarios) argv_text += " --scenario " + n;
        if (a->render_size > 0) argv_text += fmt::format(" --render-size {}", a->render_size);
        if (a->allow_held_out) argv_text += " --allow-held-out";
        const std::vector<std::int64_t> seeds =
            checked_dataset_seeds(a->seeds, a->scenarios, a->allow_held_out);
        if (a->crop_px < a->window_px || a->window_px > a->image_px)
          throw Error("", "--crop", "--window <= --crop and --window <= --image-size");
        const fs::path out = a->out;
        if (fs::exists(out) && !fs::is_directory(out))
          throw Error(a->out, "--out", "a folder", "a file");
        if (fs::exists(out) && !fs::is_empty(out) && !a->force)
          throw Error(a->out, "--out", "an empty or new folder (use --force to overwrite)",
                      "a non-empty folder");
        // Every scene is built (and checked) before anything is written.
        const std::vector<sim::Scenario> scenes =
            dataset_scenes(seeds, a->scenarios, a->generator, a->render_size);
        fs::remove_all(out / "pos");
        fs::remove_all(out / "neg");
        fs::remove_all(out / "frames");
        fs::remove_all(out / "masks");
        for (const char* sub : {"pos", "neg", "frames", "masks"}) fs::create_directories(out / sub);
        std::ofstream csv(out / "samples.csv"), frames_jl(out / "frames.jsonl");
        if (!csv || !frames_jl) throw Error(a->out, "--out", "a writable folder");
        csv << dataset_sample_header() << "\n";

        const int image_px = a->image_px, win = a->window_px, half = win / 2;
        std::size_t n_pos = 0, n_rot = 0, n_neg = 0, n_frames = 0, n_skipped = 0;
        Progress progress("dataset", scenes.size() * std::size_t(a->frames_per_seed),
                          globals().quiet);
        sim::SimFrame frame;
        cv::Mat gray, img, valid;
        for (const sim::Scenario& s : scenes) {
          sim::Simulator simulator(s);
          const bool random_scene = s.name.rfind("random", 0) == 0;
          // The usable pixels (inside the image circle, off the body) at the detector's size.
          cv::resize(simulator.rig().valid_mask(Side::kLeft), valid, cv::Size(image_px, image_px),
                     0, 0, cv::INTER_AREA);
          const std::string mask_file = fmt::format("masks/{:04d}.png", &s - scenes.data());
          write_png(out / mask_file, cv::Mat(valid > 127));
          cv::Mat valid01 = (valid > 127) / 255, integral;
          cv::integral(valid01, integral, CV_32S);
          const auto valid_fraction = [&](int u, int v) {
            const int x0 = u - half, y0 = v - half;
            const int sum = integral.at<int>(y0 + win, x0 + win) - integral.at<int>(y0, x0 + win) -
                            integral.at<int>(y0 + win, x0) + integral.at<int>(y0, x0);
            return double(sum) / double(win * win);
          };
          const int nframes = s.frame_count();
          for (int k = 0; k < a->frames_per_seed; ++k) {
            const std::int64_t fi =
                std::min<std::int64_t>(nframes - 1, (2 * k + 1) * std::int64_t(nframes) /
                                                        (2 * a->frames_per_seed));
            simulator.render(fi, frame, true);
            const cv::Mat& left = frame.images.left;
            if (left.channels() == 1)
              gray = left;
            else
              cv::cvtColor(left, gray, cv::COLOR_BGR2GRAY);
            // As the detector resizes (acf_input_image): area averaging when shrinking.
            cv::resize(gray, img, cv::Size(image_px, image_px), 0, 0,
                       image_px < gray.cols ? cv::INTER_AREA : cv::INTER_LINEAR);
            const double scale = double(image_px) / double(gray.cols);
            DatasetFrame df;
            df.file = fmt::format("frames/{:06d}.png", n_frames);
            df.mask = mask_file;
            df.scene = s.name;
            df.seed = s.seed;
            df.frame = fi;
            for (const GtObject& o : frame.gt.objects) {
              if (o.cls != ObjectClass::kPedestrian || !o.image_box_left) continue;
              DatasetPedestrian p;
              p.id = o.id;
              p.u = (o.image_box_left->center.x() + 0.5) * scale - 0.5;
              p.v = (o.image_box_left->center.y() + 0.5) * scale - 0.5;
              p.visible = o.visible_left;
              p.distance_m = o.cuboid.center.head<2>().norm();
              df.pedestrians.push_back(p);
            }
            write_png(out / df.file, img);
            frames_jl << to_json(df).dump() << "\n";
            ++n_frames;
            // Positives and their rotated copies.
            for (const DatasetPedestrian& p : df.pedestrians) {
              const int cu = int(std::lround(p.u)), cv_ = int(std::lround(p.v));
              const bool fits = cu - half >= 0 && cv_ - half >= 0 && cu + half <= image_px &&
                                cv_ + half <= image_px;
              if (p.visible < a->min_visible || p.distance_m > a->max_range_m || !fits ||
                  valid_fraction(cu, cv_) < 0.5) {
                ++n_skipped;
                continue;
              }
              std::vector<double> angles{0.0};
              angles.insert(angles.end(), a->angles.begin(), a->angles.end());
              for (double angle : angles) {
                DatasetSample smp;
                smp.file = fmt::format("pos/{:06d}.png", n_pos + n_rot);
                smp.positive = true;
                smp.scene = s.name;
                smp.seed = s.seed;
                smp.frame = fi;
                smp.object_id = p.id;
                smp.u = p.u;
                smp.v = p.v;
                smp.angle_deg = angle;
                smp.visible = p.visible;
                smp.distance_m = p.distance_m;
                write_png(out / smp.file, crop_window(img, cu, cv_, angle, a->crop_px));
                csv << dataset_sample_line(smp) << "\n";
                (angle == 0.0 ? n_pos : n_rot) += 1;
              }
            }
            // Random negatives: inside the usable image, away from every pedestrian.
            SplitMix64 rng{mix64(std::uint64_t(a->seed) ^ mix64(std::uint64_t(s.seed)) ^
                                 mix64(std::uint64_t(fi) + 0x6e6567ULL) ^
                                 (random_scene ? 0 : std::hash<std::string>{}(s.name)))};
            for (int j = 0, tries = 0; j < a->negatives_per_frame && tries < 50 * a->negatives_per_frame;
                 ++tries) {
              const int u = half + int(rng.below(std::size_t(image_px - win + 1)));
              const int v = half + int(rng.below(std::size_t(image_px - win + 1)));
              if (valid.at<std::uint8_t>(v, u) < 128 || valid_fraction(u, v) < 0.5) continue;
              bool clear = true;
              for (const DatasetPedestrian& p : df.pedestrians)
                clear = clear && window_iou(u - 0.5, v - 0.5, p.u, p.v, win) < 0.1;
              if (!clear) continue;
              DatasetSample smp;
              smp.file = fmt::format("neg/{:06d}.png", n_neg++);
              smp.scene = s.name;
              smp.seed = s.seed;
              smp.frame = fi;
              smp.u = u - 0.5;
              smp.v = v - 0.5;
              write_png(out / smp.file, crop_window(img, u, v, 0.0, a->crop_px));
              csv << dataset_sample_line(smp) << "\n";
              ++j;
            }
            progress.step();
          }
        }
        progress.finish();
        nlohmann::json meta;
        meta["format"] = "omnistereo-pedestrian-dataset";
        meta["format_version"] = 1;
        meta["omnistereo_version"] = kVersion;
        meta["command"] = argv_text;
        meta["seeds"] = seeds;
        meta["scenarios"] = a->scenarios;
        meta["frames_per_seed"] = a->frames_per_seed;
        meta["image_px"] = image_px;
        meta["window_px"] = win;
        meta["crop_px"] = a->crop_px;
        meta["render_size"] = a->render_size;
        meta["min_visible"] = a->min_visible;
        meta["max_range_m"] = a->max_range_m;
        meta["angles_deg"] = a->angles;
        meta["negatives_per_frame"] = a->negatives_per_frame;
        meta["sample_seed"] = a->seed;
        meta["counts"] = {{"positives", n_pos}, {"rotated_positives", n_rot},
                          {"negatives", n_neg}, {"frames", n_frames},
                          {"pedestrians_skipped", n_skipped}};
        std::ofstream(out / "dataset.json") << meta.dump(2) << "\n";
        log::info("dataset: {} positives (+{} rotated), {} negatives, {} frames from {} scenes -> {}",
                  n_pos, n_rot, n_neg, n_frames, scenes.size(), a->out);
        return 0;
      };
    },
    "dataset");

}  // namespace
}  // namespace omni::cli
