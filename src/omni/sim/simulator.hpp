#pragma once
// The simulator: a scenario rendered frame by frame into stereo images with exact ground truth,
// and written as a sequence folder (docs/formats.md, "Sequences").
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>

#include "omni/io/ground_truth.hpp"
#include "omni/io/sequence.hpp"
#include "omni/sim/renderer.hpp"
#include "omni/sim/scenario.hpp"
#include "omni/sim/world.hpp"

namespace omni::sim {

struct SimFrame {
  FrameRecord record;
  StereoImages images;
  CameraFrame camera[2];  // radiance, depth, instance, image per side
  GtFrame gt;
  double world_s = 0, ground_truth_s = 0;  // wall seconds building the scene and the ground truth
};

class Simulator {
 public:
  // Throws omni::Error for a scenario that cannot be built (a rig file missing, a board that fits
  // nowhere, ...).
  explicit Simulator(const Scenario& scenario);
  ~Simulator();

  const Scenario& scenario() const { return scenario_; }
  const Rig& rig() const { return rig_; }
  const World& world() const { return *world_; }
  const Renderer& renderer() const { return *renderer_; }
  // The scene of the last rendered frame.
  const Scene& scene() const { return scene_; }
  // Primary rays from per-tile primitive lists (default) or from the BVH alone.
  void set_use_tiles(bool on) { renderer_->set_use_tiles(on); }
  double frame_time(std::int64_t index) const { return double(index) / scenario_.frame_rate_hz; }

  // Renders frame `index`; with_gt computes the objects' ground truth (visibility, boxes).
  // Buffers in `out` are reused.
  void render(std::int64_t index, SimFrame& out, bool with_gt = true);

 private:
  void ground_truth(SimFrame& out);

  Scenario scenario_;
  Rig rig_;
  std::unique_ptr<World> world_;
  std::unique_ptr<Renderer> renderer_;
  Scene scene_;
  // The trees the ground truth renders a static object alone with, by object index, built the
  // first time the object is listed: its primitives are the same in every frame.
  std::vector<std::unique_ptr<const Bvh>> static_alone_;
};

// Writes `frames` frames (scenario's frame_count() when <= 0) as a sequence into dir: rig.yaml,
// frames.csv, left/, right/, scenario.yaml, gt/objects.jsonl, gt/scene.json and the depth and
// instance images. Refuses a non-empty dir unless overwrite. on_frame runs after every frame.
void write_sequence(Simulator& sim, const std::filesystem::path& dir, int frames, bool overwrite,
                    const std::function<void()>& on_frame = {});

}  // namespace omni::sim
