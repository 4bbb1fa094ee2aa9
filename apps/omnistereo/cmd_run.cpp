// `omnistereo run`: the per-frame pipeline over a sequence, writing obstacles, the virtual scan,
// DEM cells, timings and (with --viz) overlay pictures and a video.
#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <future>
#include <iostream>
#include <nlohmann/json.hpp>
#include <numbers>
#include <opencv2/imgcodecs.hpp>
#include <regex>

#include "command.hpp"
#include "frame_selection.hpp"
#include "image_mask.hpp"
#include "omni/camera/rig.hpp"
#include "omni/camera/rig_io.hpp"
#include "omni/core/error.hpp"
#include "omni/core/log.hpp"
#include "omni/core/progress.hpp"
#include "omni/io/ground_truth.hpp"
#include "omni/io/gt_images.hpp"
#include "omni/io/output_file.hpp"
#include "omni/pipeline/pipeline.hpp"
#include "omni/viz/dem_picture.hpp"
#include "omni/viz/draw.hpp"

namespace omni::cli {
namespace {

namespace fs = std::filesystem;

struct Args {
  std::string input, out, config, frames, mask, mask_left, mask_right;
  bool viz = false, force = false, dump_config = false, oracle_depth = false, tracks = false;
  bool world = false;
};

// One tracks.jsonl line (docs/formats.md): every live track after this frame, in the world frame
// and in the vehicle frame.
nlohmann::json tracks_json(const FrameRecord& f, const Tracker& tracker) {
  const Rigid3 vehicle_from_world = tracker.world_from_vehicle().inverse();
  const auto xy = [](const Eigen::Vector2d& v) { return nlohmann::json::array({v.x(), v.y()}); };
  nlohmann::json list = nlohmann::json::array();
  for (const Track& t : tracker.tracks()) {
    const Eigen::Vector2d p = t.filter.position(), v = t.filter.velocity();
    const Eigen::Vector2d pv = (vehicle_from_world * Eigen::Vector3d(p.x(), p.y(), 0)).head<2>();
    const Eigen::Vector2d vv = vehicle_from_world.rotate(Eigen::Vector3d(v.x(), v.y(), 0)).head<2>();
    nlohmann::json classes = nlohmann::json::array();
    for (ObjectClass c : t.class_history) classes.push_back(std::string(class_name(c)));
    const bool has_v = t.has_velocity && v.allFinite();
    nlohmann::json j = {{"id", t.id},
                        {"state", std::string(track_state_name(t.state))},
                        {"age", t.age},
                        {"hits", t.hits},
                        {"misses", t.misses},
                        {"motion", std::string(motion_source_name(t.motion))},
                        {"world_xy", p.allFinite() ? xy(p) : nlohmann::json(nullptr)},
                        {"world_velocity", has_v ? xy(v) : nlohmann::json(nullptr)},
                        {"xy", pv.allFinite() ? xy(pv) : nlohmann::json(nullptr)},
                        {"velocity", has_v ? xy(vv) : nlohmann::json(nullptr)},
                        {"classes", std::move(classes)}};
    list.push_back(std::move(j));
  }
  return {{"frame", f.index}, {"timestamp_ns", f.timestamp_ns}, {"pose", f.has_pose}, {"tracks", std::move(list)}};
}

// The tracks' trails in the vehicle frame of the current frame, for the top view.
std::vector<TrackTrail> track_trails(const Tracker& tracker) {
  const Rigid3 vehicle_from_world = tracker.world_from_vehicle().inverse();
  std::vector<TrackTrail> out;
  for (const Track& t : tracker.tracks()) {
    if (t.state == TrackState::kTentative) continue;
    TrackTrail trail{t.id, {}};
    for (const TrailPoint& p : t.trail)
      trail.points.push_back((vehicle_from_world * Eigen::Vector3d(p.world.x(), p.world.y(), 0)).head<2>());
    out.push_back(std::move(trail));
  }
  return out;
}

// The final list's obstacles in the world frame of the frame's ego pose (world_from_vehicle):
// each line obstacle i (to_json of obstacles[i]) gets "world": {"center" [x, y, z] m, "yaw" rad,
// "velocity" [vx, vy] m/s, "heading" rad}. The vehicle-frame fields stay as they are.
void add_world_placement(nlohmann::json& line, const std::vector<Obstacle>& obstacles, const FrameRecord& f) {
  const Eigen::Matrix3d& r = f.world_from_vehicle.rotation();
  const double ego_yaw = std::atan2(r(1, 0), r(0, 0));
  nlohmann::json& out = line["obstacles"];
  for (std::size_t i = 0; i < obstacles.size(); ++i) {
    const Obstacle& o = obstacles[i];
    const Eigen::Vector3d w = f.world_from_vehicle * o.cuboid.center;
    const Eigen::Vector3d v = r * Eigen::Vector3d(o.velocity.x(), o.velocity.y(), 0);  // NaN stays NaN
    nlohmann::json world = {{"center", {w.x(), w.y(), w.z()}},
                            {"yaw", std::remainder(o.cuboid.yaw + ego_yaw, 2 * std::numbers::pi)},
                            {"velocity", {v.x(), v.y()}}};
    if (!o.track_state.empty() && std::isfinite(o.heading))
      world["heading"] = std::remainder(o.heading + ego_yaw, 2 * std::numbers::pi);
    out[i]["world"] = std::move(world);
  }
}

// One frame's inputs, read from disk.
struct FrameInputs {
  StereoImages images;
  cv::Mat depth;  // GT depth, with --oracle-depth only
};

FrameInputs load_inputs(const SequenceReader& seq, const Args& a, const ImageMasks& masks,
                        std::size_t i) {
  FrameInputs in;
  in.images = seq.load(i);
  masks.apply(0, in.images.left);
  masks.apply(1, in.images.right);
  if (a.oracle_depth) {
    const fs::path p = fs::path(a.input) / gt_depth_path(Side::kLeft, seq.frames()[i].index);
    std::error_code ec;  // a link loop is this frame's fault, not the run's
    if (!fs::exists(p, ec))
      throw Error(p.string(), "--oracle-depth", "the frame's GT depth image", ec ? ec.message() : "");
    in.depth = read_depth_image(p);
  }
  return in;
}

// What the rig, not the options, sets (dem_options_for_rig), as YAML comments so that a dump
// still loads as a --config: the cameras' height and the ego body's box and shadow.
void print_rig_derived(const std::string& input) {
  const bool own = !input.empty();
  const Rig rig = own ? read_rig((fs::path(input) / "rig.yaml").string()) : default_forklift_rig();
  const DemOptions d = dem_options_for_rig(rig);
  const auto box = [](const std::array<double, 4>& b) {
    return fmt::format("[{:.3g}, {:.3g}, {:.3g}, {:.3g}]", b[0], b[1], b[2], b[3]);
  };
  std::cout << "# Set by the rig (" << (own ? (fs::path(input) / "rig.yaml").string() : "the built-in forklift rig")
            << "), not by options:\n#   edit its vehicle_from_camera and ego_body to change them.\n"
            << fmt::format("#   camera height: {:.3f} m (mean of the two cameras)\n", d.camera_height_m)
            << "#   ego box: " << box(d.ego_box_m) << " m (x_min, x_max, y_min, y_max)\n"
            << "#   ego shadow: " << box(d.ego_shadow_m) << " m (the floor the body hides)\n";
}

int run(const Args& a) {
  PipelineOptions options;
  if (!a.config.empty()) load_options_file(a.config, options);
  if (a.dump_config) {
    std::cout << dump_options(options) << "\n";
    print_rig_derived(a.input);
    return 0;
  }
  if (a.input.empty() || a.out.empty())
    throw UsageError("", a.input.empty() ? "--input" : "--out", "both --input SEQ and --out DIR");
  const FrameSelection frames = parse_frame_selection(a.frames);
  SequenceReader seq(a.input);
  const ImageMasks masks(a.mask, a.mask_left, a.mask_right);
  for (const Side side : {Side::kLeft, Side::kRight}) {
    const Fisheye& cam = seq.rig().camera(side).model;
    masks.check_size(static_cast<int>(side), cv::Size(cam.width(), cam.height()));
  }
  for (const auto& bad : seq.bad_lines()) log::warn("{}: {} (line skipped)", a.input, bad);

  // Ground truth, when the sequence has it, is only drawn (thin white) in the pictures.
  std::map<std::int64_t, GtFrame> gt;
  if (a.viz && fs::exists(fs::path(a.input) / "gt/objects.jsonl")) {
    try {
      for (auto& f : read_gt_objects((fs::path(a.input) / "gt/objects.jsonl").string())) gt[f.frame] = std::move(f);
    } catch (const Error& e) {
      log::warn("ground truth not drawn: {}", e.what());
    }
  }

  Pipeline pipeline(seq.rig(), options);
  const std::vector<std::size_t> todo = select_frames(frames, seq.frames());
  if (todo.empty()) throw Error(a.input, "--frames", "a range containing frames of the sequence", "'" + a.frames + "'");
  if (a.world && std::none_of(seq.frames().begin(), seq.frames().end(), [](const FrameRecord& f) { return f.has_pose; }))
    throw Error((fs::path(a.input) / "frames.csv").string(), "--world", "ego poses (frames.csv without them has no world frame)");

  // Locked for the run: a second run on the same folder fails at once instead of mixing lines.
  const OutputDir out_dir(a.out, a.force);
  const fs::path out(a.out);
  JsonlWriter obstacles_out(out / "obstacles.jsonl"), scan_out(out / "scan.jsonl");
  std::unique_ptr<JsonlWriter> tracks_out;
  if (a.tracks) tracks_out = std::make_unique<JsonlWriter>(out / "tracks.jsonl");
  std::int64_t pose_warnings = 0;
  DemCellsWriter cells_out(out / "dem");
  std::unique_ptr<VideoSink> video;
  if (a.viz) {
    make_output_subdir(out / "viz");  // each level: neither may be a link
    make_output_subdir(out / "viz" / "top");
    remove_symlink(out / "overlay.mp4");  // VideoWriter follows links
    const double dt = seq.frames().size() > 1
                          ? (seq.frames().back().timestamp_ns - seq.frames().front().timestamp_ns) * 1e-9 /
                                (seq.frames().size() - 1)
                          : 0.1;
    video = std::make_unique<VideoSink>((out / "overlay.mp4").string(), dt > 0 ? 1.0 / dt : 10.0);
  }

  StageTimer timer;
  FusionStats fusion_total;  // what fusion's steps did over the run
  FrameOutput fo;
  int done = 0, skipped = 0;
  std::int64_t last_written = -1;  // index of the last frame with all its lines written
  Progress progress("run", todo.size(), globals().quiet);
  // The next frame is read and decoded on a thread of its own while this one is processed, as a
  // camera driver would deliver it; "load" is the time spent waiting for it.
  const auto read_async = [&](std::size_t k) {
    return std::async(std::launch::async,
                      [&seq, &a, &masks, i = todo[k]] { return load_inputs(seq, a, masks, i); });
  };
  std::future<FrameInputs> next = read_async(0);
  for (std::size_t k = 0; k < todo.size(); ++k) {
    const std::size_t i = todo[k];
    const FrameRecord& f = seq.frames()[i];
    try {
      Stopwatch sw;
      std::future<FrameInputs> current = std::move(next);
      if (k + 1 < todo.size()) next = read_async(k + 1);
      const FrameInputs inputs = current.get();  // rethrows a reading error
      const StereoImages& images = inputs.images;
      const double load_ms = sw.ms();
      pipeline.process(f, images, fo, &timer, a.oracle_depth ? &inputs.depth : nullptr);
      timer.add("load", load_ms);
      timer.add_frame(sw.ms());
      fusion_total.agv_absorbed += pipeline.last_fusion().agv_absorbed;
      fusion_total.track_absorbed += pipeline.last_fusion().track_absorbed;
      fusion_total.iou_fused += pipeline.last_fusion().iou_fused;
      fusion_total.people_merged += pipeline.last_fusion().people_merged;
      // Tracking resets are worth a warning each (the first few); frames without a pose once.
      const PoseEvent pe = pipeline.last_pose_event();
      if (pe == PoseEvent::kNoPose && pipeline.tracker().frames_without_pose() == 1)
        log::warn("frame {}: no ego pose in frames.csv: tracking takes the vehicle as standing still", f.index);
      if ((pe == PoseEvent::kPoseJump || pe == PoseEvent::kTimeGap || pe == PoseEvent::kPoseLost) &&
          pose_warnings++ < 10)
        log::warn("frame {}: tracks reset: {}", f.index,
                  pe == PoseEvent::kPoseJump ? "the ego pose jumped"
                  : pe == PoseEvent::kTimeGap ? "the time stamps jumped or went back"
                                              : "the ego pose appeared or vanished");
      // obstacles.jsonl last: a frame whose line is there has its tracks, scan line and DEM cells.
      if (tracks_out) tracks_out->write(tracks_json(f, pipeline.tracker()));
      cells_out.write(f.index, fo.cells);
      if (a.viz)  // a picture beside the raw states (dem/raw/)
        write_image_atomic(out / "dem" / frame_file_name(f.index), draw_dem_picture(fo.cells, f.index, f.timestamp_ns));
      scan_out.write(to_json(fo.scan));
      if (a.world && f.has_pose) {
        nlohmann::json line = to_json(fo.result);
        add_world_placement(line, fo.result.obstacles, f);
        obstacles_out.write(line);
      } else {
        obstacles_out.write(to_json(fo.result));
      }
      last_written = f.index;
      if (a.viz) {
        const auto g = gt.find(f.index);
        const std::vector<GtObject>* gto = g == gt.end() ? nullptr : &g->second.objects;
        // The window detector's hypotheses (when it runs) as boxes in their own colour; tracks
        // by id colour with velocity arrows, and their trails in the top view.
        const auto win = fo.result.hypotheses.find("window");
        const std::vector<Obstacle>* windows = win == fo.result.hypotheses.end() ? nullptr : &win->second;
        cv::Mat overlay = draw_fisheye_overlay(images.left, seq.rig(), Side::kLeft, fo.result.obstacles, gto, windows);
        draw_tracks_fisheye(overlay, seq.rig(), Side::kLeft, fo.result.obstacles);
        const std::vector<TrackTrail> trails = track_trails(pipeline.tracker());
        cv::Mat top = draw_top_view(&fo.cells, fo.result.obstacles, &fo.scan, gto, seq.rig());
        draw_tracks_top_view(top, fo.result.obstacles, trails);
        const std::string caption = fmt::format("frame {}  t {:.2f} s", f.index, f.timestamp_ns * 1e-9);
        draw_caption(overlay, caption);
        draw_caption(top, caption);
        const cv::Mat both = hstack({overlay, top}, 720);
        write_image_atomic(out / "viz" / frame_file_name(f.index), both);
        // The top view at full scale (10 cm cells as 6 px), to read single cells.
        cv::Mat top_full = draw_top_view(&fo.cells, fo.result.obstacles, &fo.scan, gto, seq.rig(), {.pixels_per_m = 60.0});
        draw_tracks_top_view(top_full, fo.result.obstacles, trails, {.pixels_per_m = 60.0});
        draw_caption(top_full, caption);
        write_image_atomic(out / "viz" / "top" / frame_file_name(f.index), top_full);
        video->write(both);
      }
      ++done;
    } catch (const WriteError& e) {
      // Disk full or the like: no later frame could be written either. Stop, and say what is
      // there and what is missing.
      progress.finish();
      log::error("{}", e.what());
      log::error("run stopped at frame {}: {} frames written to {}{}; frame {} and later missing, "
                 "timing.json not written",
                 f.index, done, a.out,
                 last_written >= 0 ? " (the last one frame " + std::to_string(last_written) + ")" : "",
                 f.index);
      return 1;
    } catch (const Error& e) {
      ++skipped;
      log::warn("frame {} skipped: {}", f.index, e.what());
    }
    progress.step();
  }
  progress.finish();
  const RunTiming t = timer.summary();
  write_timing((out / "timing.json").string(), t);

  std::printf("%d frames processed, %d skipped -> %s\n", done, skipped, a.out.c_str());
  std::printf("%-10s %9s %9s %9s\n", "stage", "median", "p95", "max ms");
  for (const auto& [stage, s] : t.stages)
    std::printf("%-10s %9.2f %9.2f %9.2f\n", stage.c_str(), s.median_ms, s.p95_ms, s.max_ms);
  std::printf("%.1f frames/s (including waiting for image loading)\n", t.fps);
  std::printf("classifier: %s\n", pipeline.classifier().empty()
                                       ? "off (classes from the detectors)"
                                       : pipeline.classifier().model_path().c_str());
  std::printf("fusion: %d DEM-window pairs fused, %d DEM pieces merged into classified AGVs, %d "
              "into AGV tracks, %d pedestrians dropped as another's duplicate\n",
              fusion_total.iou_fused, fusion_total.agv_absorbed, fusion_total.track_absorbed,
              fusion_total.people_merged);
  const Tracker& tracker = pipeline.tracker();
  if (tracker.frames_without_pose() > 0)
    std::printf("tracking: %lld frames without an ego pose (vehicle taken as standing still)\n",
                static_cast<long long>(tracker.frames_without_pose()));
  if (tracker.resets() > 0)
    std::printf("tracking: reset %lld times (pose or time jumps)\n", static_cast<long long>(tracker.resets()));
  if (tracks_out) std::printf("tracks: %s\n", tracks_out->path().c_str());
  if (video && !video->path().empty()) std::printf("video: %s (%d frames)\n", video->path().c_str(), video->frames());
  return done > 0 ? 0 : 1;
}

const RegisterCommand kRun(
    "run", "Run the perception pipeline on a sequence: obstacles, virtual scan, DEM, timings",
    [](CLI::App& app) -> std::function<int()> {
      auto a = std::make_shared<Args>();
      app.add_option("--input", a->input, "Sequence folder (rig.yaml, frames.csv, left/, right/)");
      app.add_option("--out", a->out, "Output folder");
      app.add_option("--config", a->config, "Pipeline options YAML (see --dump-config)");
      app.add_option("--frames", a->frames,
                     "The first N frames, or frame indices A:B (B exclusive) or A: (default: all)");
      add_mask_options(app, a->mask, a->mask_left, a->mask_right);
      app.add_flag("--viz", a->viz, "Write overlay pictures (viz/) and overlay.mp4");
      app.add_flag("--oracle-depth", a->oracle_depth,
                   "Take the cloud from the sequence's GT depth (gt/depth_left) instead of stereo: "
                   "the DEM and detection stages on exact depth");
      app.add_flag("--tracks", a->tracks,
                   "Write every frame's live tracks (trajectories, world and vehicle frame) to "
                   "tracks.jsonl");
      app.add_flag("--world", a->world,
                   "Also give each final obstacle's place and velocity in the world frame of the "
                   "ego poses (obstacles.jsonl \"world\"; needs poses in frames.csv)");
      app.add_flag("--force", a->force, "Write into a non-empty output folder");
      app.add_flag("--dump-config", a->dump_config, "Print the effective options as YAML and exit; with --input, also what that "
                   "sequence's rig sets (camera height, ego box)");
      return [a] { return run(*a); };
    });

}  // namespace
}  // namespace omni::cli
