// `omnistereo track --input SEQ --results OUT/obstacles.jsonl --out DIR`: tracks a run's
// hypotheses of one source again (default `dem`) with the ego poses of the sequence's frames.csv,
// without running stereo and detection again: writes DIR/obstacles.jsonl with the tracked list as
// `obstacles` and the run's hypotheses unchanged, to tune or compare tracker options.
#include <filesystem>
#include <iostream>

#include "command.hpp"
#include "omni/core/error.hpp"
#include "omni/core/log.hpp"
#include "omni/io/results.hpp"
#include "omni/io/sequence.hpp"
#include "omni/track/tracker.hpp"

namespace omni::cli {
namespace {

namespace fs = std::filesystem;

struct TrackArgs {
  std::string input, results, out, config, source = "dem";
  bool dump_config = false, force = false;
};

int run_track(const TrackArgs& a) {
  TrackerOptions options;
  if (!a.config.empty()) load_options_file(a.config, options);
  if (a.dump_config) {
    std::cout << dump_options(options) << "\n";
    return 0;
  }
  if (a.input.empty() || a.results.empty() || a.out.empty())
    throw UsageError("", "--input/--results/--out", "a sequence, a run's obstacles.jsonl and an output folder");
  if (fs::exists(a.out) && !fs::is_empty(a.out) && !a.force)
    throw Error(a.out, "--out", "an empty or new folder (or --force)", "a non-empty folder");
  const SequenceReader seq(a.input);
  std::map<std::int64_t, const FrameRecord*> poses;
  for (const FrameRecord& f : seq.frames()) poses[f.index] = &f;
  std::vector<ResultFrame> frames = read_obstacles(a.results);
  fs::create_directories(a.out);
  ObstaclesWriter writer(fs::path(a.out) / "obstacles.jsonl");
  Tracker tracker(options);
  std::int64_t missing = 0;
  for (ResultFrame& f : frames) {
    const auto h = f.hypotheses.find(a.source);
    f.obstacles = h == f.hypotheses.end() ? std::vector<Obstacle>{} : h->second;
    const auto p = poses.find(f.frame);
    const bool pose = p != poses.end() && p->second->has_pose;
    missing += !pose;
    const PoseEvent e = tracker.update(f.timestamp_ns, pose ? &p->second->world_from_vehicle : nullptr, f.obstacles);
    if (e == PoseEvent::kPoseJump || e == PoseEvent::kTimeGap || e == PoseEvent::kPoseLost)
      log::warn("frame {}: tracks reset", f.frame);
    apply_class_vote(tracker, options.vote, f.obstacles);
    writer.write(f);
  }
  std::printf("%zu frames tracked (%lld without a pose, %lld resets) -> %s\n", frames.size(),
              static_cast<long long>(missing), static_cast<long long>(tracker.resets()),
              writer.path().c_str());
  return 0;
}

const RegisterCommand kTrack(
    "track", "Track a run's hypotheses again with other tracker options (no stereo, no detection)",
    [](CLI::App& app) -> std::function<int()> {
      auto a = std::make_shared<TrackArgs>();
      app.add_option("--input", a->input, "The sequence the run read (its frames.csv gives the poses)");
      app.add_option("--results", a->results, "The run's obstacles.jsonl");
      app.add_option("--out", a->out, "Output folder (obstacles.jsonl)");
      app.add_option("--source", a->source, "The hypotheses source to track (default dem)");
      app.add_option("--config", a->config, "Tracker options YAML (the run config's track: part)");
      app.add_flag("--dump-config", a->dump_config, "Print the effective options and exit");
      app.add_flag("--force", a->force, "Write into a non-empty output folder");
      return [a] { return run_track(*a); };
    });

}  // namespace
}  // namespace omni::cli
