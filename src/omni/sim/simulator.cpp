#include "omni/sim/simulator.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>
#include <fstream>

#include "omni/core/error.hpp"
#include "omni/core/thread_pool.hpp"
#include "omni/io/gt_images.hpp"
#include "omni/sim/random.hpp"

namespace omni::sim {

namespace fs = std::filesystem;

Simulator::Simulator(const Scenario& scenario) : scenario_(scenario), rig_(scenario_rig(scenario)) {
  world_ = std::make_unique<World>(scenario_, rig_);
  renderer_ = std::make_unique<Renderer>(*world_, rig_);
}

Simulator::~Simulator() = default;

namespace {
double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}
}  // namespace

void Simulator::render(std::int64_t index, SimFrame& out, bool with_gt) {
  const double t = frame_time(index);
  auto t0 = std::chrono::steady_clock::now();
  world_->build(t, scene_);
  out.world_s = seconds_since(t0);
  out.record.index = index;
  out.record.timestamp_ns = std::int64_t(std::llround(t * 1e9));
  out.record.world_from_vehicle = scene_.world_from_vehicle;
  for (Side side : {Side::kLeft, Side::kRight}) {
    const std::uint64_t noise_seed = mix64(std::uint64_t(scenario_.seed) * 1000003ull +
                                           std::uint64_t(index) * 2 + std::uint64_t(side));
    renderer_->render(scene_, side, t, noise_seed, out.camera[int(side)]);
  }
  out.images.left = out.camera[0].image;
  out.images.right = out.camera[1].image;
  t0 = std::chrono::steady_clock::now();
  if (with_gt) ground_truth(out);
  out.ground_truth_s = with_gt ? seconds_since(t0) : 0.0;
}

namespace {

// Pixel bounds of a world cuboid in a camera: its edges sampled densely (fisheye images bend
// them), padded; empty when nothing projects into the image.
cv::Rect projected_bounds(const Cuboid& c, const RigCamera& cam, const Rigid3& camera_from_world) {
  const auto corners = c.corners();
  static constexpr int kEdges[12][2] = {{0, 1}, {1, 2}, {2, 3}, {3, 0}, {4, 5}, {5, 6},
                                        {6, 7}, {7, 4}, {0, 4}, {1, 5}, {2, 6}, {3, 7}};
  double x0 = 1e9, y0 = 1e9, x1 = -1e9, y1 = -1e9;
  int n = 0;
  for (const auto& e : kEdges)
    for (int k = 0; k <= 8; ++k) {
      const Eigen::Vector3d p = corners[e[0]] + (corners[e[1]] - corners[e[0]]) * (k / 8.0);
      const Projection pr = cam.model.project(camera_from_world * p);
      if (!pr.valid) continue;
      x0 = std::min(x0, pr.pixel.x());
      y0 = std::min(y0, pr.pixel.y());
      x1 = std::max(x1, pr.pixel.x());
      y1 = std::max(y1, pr.pixel.y());
      ++n;
    }
  if (n == 0) return {};
  const int w = cam.model.width(), h = cam.model.height();
  const int ix0 = std::clamp(int(std::floor(x0)) - 3, 0, w),
            iy0 = std::clamp(int(std::floor(y0)) - 3, 0, h);
  const int ix1 = std::clamp(int(std::ceil(x1)) + 4, 0, w),
            iy1 = std::clamp(int(std::ceil(y1)) + 4, 0, h);
  return {ix0, iy0, std::max(0, ix1 - ix0), std::max(0, iy1 - iy0)};
}

// The pedestrian's box in the fisheye image, aligned with the radial direction (people stand
// along the radius from the nadir in a downward fisheye image): width across, height along it.
RotatedBox radial_box(const Cuboid& c, const RigCamera& cam, const Rigid3& camera_from_world) {
  const Eigen::Vector2d centre(cam.model.cx(), cam.model.cy());
  const auto corners = c.corners();
  // Direction of the radius through the projected foot point.
  const Projection foot =
      cam.model.project(camera_from_world * Eigen::Vector3d(c.center.x(), c.center.y(), 0));
  Eigen::Vector2d radial = foot.pixel - centre;
  if (radial.norm() < 1e-6) radial = {0, -1};
  radial.normalize();
  const Eigen::Vector2d across(-radial.y(), radial.x());
  double a0 = 1e9, a1 = -1e9, r0 = 1e9, r1 = -1e9;
  for (const auto& p : corners) {
    const Projection pr = cam.model.project(camera_from_world * p);
    if (!pr.valid) continue;
    const Eigen::Vector2d q = pr.pixel - centre;
    a0 = std::min(a0, q.dot(across));
    a1 = std::max(a1, q.dot(across));
    r0 = std::min(r0, q.dot(radial));
    r1 = std::max(r1, q.dot(radial));
  }
  RotatedBox box;
  if (a1 < a0) return box;
  box.center = centre + across * (0.5 * (a0 + a1)) + radial * (0.5 * (r0 + r1));
  box.size = {a1 - a0, r1 - r0};
  // cv::RotatedRect's angle: the width axis's direction, clockwise in the image (y down).
  box.angle_deg = std::atan2(across.y(), across.x()) * 180.0 / std::numbers::pi;
  return box;
}

}  // namespace

void Simulator::ground_truth(SimFrame& out) {
  const Scene& sc = scene_;
  GtFrame& gt = out.gt;
  gt = GtFrame{};
  gt.frame = out.record.index;
  gt.timestamp_ns = out.record.timestamp_ns;
  const Rigid3& wv = sc.world_from_vehicle;
  const Rigid3 vehicle_from_world = wv.inverse();
  const double ego_yaw = std::atan2(wv.rotation()(1, 0), wv.rotation()(0, 0));
  gt.ego.position = wv.translation();
  gt.ego.yaw = ego_yaw;
  gt.ego.velocity = world_->ego_velocity(frame_time(gt.frame));

  // Visible pixels per instance and camera, a camera a task.
  std::vector<std::int64_t> visible[2];
  ThreadPool::shared().parallel_for(
      0, 2,
      [&](std::size_t s0, std::size_t s1) {
        for (std::size_t s = s0; s < s1; ++s) {
          visible[s].assign(65536, 0);
          const cv::Mat& ins = out.camera[s].instance;
          for (int y = 0; y < ins.rows; ++y) {
            const std::uint16_t* row = ins.ptr<std::uint16_t>(y);
            for (int x = 0; x < ins.cols; ++x) ++visible[s][row[x]];
          }
        }
      },
      2);
  struct Pending {
    std::uint32_t object;
    GtObject gt;
  };
  std::vector<Pending> pending;
  const Eigen::Matrix3d vr = vehicle_from_world.rotation();
  for (std::uint32_t i = 0; i < sc.objects.size(); ++i) {
    const SceneObject& o = sc.objects[i];
    if (!o.ground_truth) continue;
    Cuboid c = o.cuboid;
    c.center = vehicle_from_world * o.cuboid.center;
    c.yaw = std::remainder(o.cuboid.yaw - ego_yaw, 2 * std::numbers::pi);
    // Distance from the vehicle to the cuboid's footprint (big structure counts when near).
    const Eigen::Vector2d rel = c.center.head<2>();
    const double reach = 0.5 * std::hypot(c.size.x(), c.size.y());
    if (rel.norm() - reach > scenario_.ground_truth.max_range_m) continue;
    if (o.cls == ObjectClass::kStructure && visible[0][o.id] + visible[1][o.id] == 0) continue;
    // Geometry is float inside the renderer: round to 10 um so the files show clean numbers.
    auto round5 = [](double v) { return std::round(v * 1e5) / 1e5; };
    for (int k = 0; k < 3; ++k) {
      c.center[k] = round5(c.center[k]);
      c.size[k] = round5(c.size[k]);
    }
    c.yaw = round5(c.yaw);
    GtObject g;
    g.id = o.id;
    g.cls = o.cls;
    g.cuboid = c;
    g.velocity = (vr * Eigen::Vector3d(o.velocity.x(), o.velocity.y(), 0)).head<2>();
    g.velocity = {round5(g.velocity.x()), round5(g.velocity.y())};
    pending.push_back({i, g});
  }
  // Each listed object's own primitives, for rendering it alone; static objects (their
  // primitives come first, in the static tree) keep the tree built the first time.
  std::vector<std::int32_t> slot(sc.objects.size(), -1);
  for (std::size_t k = 0; k < pending.size(); ++k) slot[pending[k].object] = std::int32_t(k);
  std::vector<std::uint8_t> moves(sc.objects.size(), 0);
  for (std::size_t i = sc.static_count(); i < sc.prims.size(); ++i) moves[sc.prims[i].object] = 1;
  if (static_alone_.size() < sc.objects.size()) static_alone_.resize(sc.objects.size());
  std::vector<std::vector<Primitive>> own(pending.size());
  for (const Primitive& prim : sc.prims) {
    const std::uint32_t obj = prim.object;
    if (slot[obj] >= 0 && (moves[obj] || !static_alone_[obj]))
      own[std::size_t(slot[obj])].push_back(prim);
  }
  // Visible fractions: visible pixels over the pixels the object would cover alone.
  // One object a chunk: their costs differ by orders of magnitude (a rack against a carton).
  ThreadPool::shared().parallel_for(
      0, pending.size(),
      [&](std::size_t b, std::size_t e) {
        for (std::size_t k = b; k < e; ++k) {
          Pending& p = pending[k];
          const SceneObject& o = sc.objects[p.object];
          Bvh moving;  // this frame's tree of a moving object
          const Bvh* alone = moves[p.object] ? nullptr : static_alone_[p.object].get();
          for (Side side : {Side::kLeft, Side::kRight}) {
            const int s = int(side);
            const std::int64_t vis = visible[s][o.id];
            double fraction = 0;
            if (vis > 0) {
              const RigCamera& cam = rig_.camera(side);
              const Rigid3 camera_from_world = (wv * cam.vehicle_from_camera).inverse();
              const cv::Rect r = projected_bounds(o.cuboid, cam, camera_from_world);
              if (!alone && moves[p.object]) {
                moving.build(std::move(own[k]));
                alone = &moving;
              } else if (!alone) {  // one object a task: no other task writes this slot
                auto tree = std::make_unique<Bvh>();
                tree->build(std::move(own[k]));
                alone = tree.get();
                static_alone_[p.object] = std::move(tree);
              }
              // Large objects are sampled sparsely: the fraction needs no more precision.
              const int stride = std::max(1, int(std::sqrt(double(r.area()) / 2000.0)));
              const double alone_px = renderer_->unoccluded_pixels(sc, side, *alone, r, stride);
              fraction = alone_px > 0 ? std::min(1.0, double(vis) / alone_px) : 1.0;
            }
            (s == 0 ? p.gt.visible_left : p.gt.visible_right) = fraction;
          }
          if (o.cls == ObjectClass::kPedestrian) {
            const RigCamera& cam = rig_.camera(Side::kLeft);
            const Rigid3 camera_from_world = (wv * cam.vehicle_from_camera).inverse();
            const Projection pc = cam.model.project(camera_from_world * o.cuboid.center);
            if (pc.valid && cam.model.in_image(pc.pixel))
              p.gt.image_box_left = radial_box(o.cuboid, cam, camera_from_world);
          }
        }
      },
      pending.size());
  for (Pending& p : pending) gt.objects.push_back(p.gt);
  std::sort(gt.objects.begin(), gt.objects.end(), [](auto& a, auto& b) { return a.id < b.id; });
}

void write_sequence(Simulator& sim, const fs::path& dir, int frames, bool overwrite,
                    const std::function<void()>& on_frame) {
  const Scenario& s = sim.scenario();
  if (frames <= 0) frames = s.frame_count();
  SequenceWriter writer(dir, sim.rig(), overwrite);
  {
    std::ofstream yaml(dir / "scenario.yaml");
    yaml << "# The scenario this sequence was rendered from (omnistereo simulate).\n"
         << scenario_to_yaml(s) << "\n";
    if (!yaml) throw Error((dir / "scenario.yaml").string(), "", "a writable file");
  }
  fs::create_directories(dir / "gt");
  std::ofstream jsonl(dir / "gt" / "objects.jsonl");
  if (!jsonl) throw Error((dir / "gt" / "objects.jsonl").string(), "", "a writable file");
  SimFrame frame;
  for (int i = 0; i < frames; ++i) {
    sim.render(i, frame, true);
    if (i == 0) {
      // What every instance id is, for reading the instance images.
      nlohmann::json scene = nlohmann::json::object();
      nlohmann::json objs = nlohmann::json::array();
      for (const SceneObject& o : sim.scene().objects)
        objs.push_back({{"id", o.id}, {"class", class_name(o.cls)}, {"kind", o.kind}});
      scene["objects"] = objs;
      scene["instance_floor"] = 0;
      scene["instance_ego"] = kEgoInstance;
      std::ofstream js(dir / "gt" / "scene.json");
      js << scene.dump(1) << "\n";
    }
    writer.write(frame.record, frame.images);
    for (Side side : {Side::kLeft, Side::kRight}) {
      if (s.ground_truth.depth)
        write_depth_image(dir / gt_depth_path(side, i), frame.camera[int(side)].depth);
      if (s.ground_truth.instance)
        write_instance_image(dir / gt_instance_path(side, i), frame.camera[int(side)].instance);
    }
    jsonl << to_json(frame.gt).dump() << "\n";
    jsonl.flush();
    if (on_frame) on_frame();
  }
}

}  // namespace omni::sim
