#include "omni/sim/simulator.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include "omni/camera/calibration.hpp"
#include "omni/core/error.hpp"
#include "omni/io/gt_images.hpp"
#include "omni/sim/random.hpp"

namespace omni::sim {
namespace {

namespace fs = std::filesystem;

fs::path temp_dir(const std::string& name) {
  const char* root = std::getenv("OMNI_TEST_TMP");
  const fs::path p =
      (root && *root ? fs::path(root) : fs::temp_directory_path()) / ("omni_sim_test_" + name);
  fs::remove_all(p);
  return p;
}

// A small scene with isolated objects around a standing ego, rendered at `size` px.
Scenario test_scenario(int size) {
  Scenario s = parse_scenario(R"(
name: test
seed: 3
floor: {size: [24, 24]}
lighting: {offset: [3, 3]}
racks:
  - {start: [-8, 5], length: 5.4, height: 3.0, levels: 3}
obstacles:
  - {type: box, at: [2.5, -2.0], yaw_deg: 20}
  - {type: boxes, at: [-3.0, -2.5], stack: 2}
  - {type: barrel, at: [3.0, 3.0]}
  - {type: loaded_pallet, at: [-2.5, 3.5], yaw_deg: 90}
  - {type: cone, at: [5.0, 0.5]}
  - {type: crate, at: [1.5, 3.5], yaw_deg: -30}
  - {type: pallet, at: [-1.5, -3.5], yaw_deg: 60, stack: 2}
pedestrians:
  - {waypoints: [[3.5, -4], [3.5, 4]], speed: 1.3}
  - {waypoints: [[-4.5, 0.5]], yaw_deg: 30, clothing: vest, helmet: yes}
agvs:
  - {type: forklift, waypoints: [[-6, -6], [6, -6]], speed: 1.0}
ego: {waypoints: [[0, 0]]}
)",
                              "test.yaml");
  s.rig.image_size = size;
  return s;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

const SceneObject* find_object(const Scene& scene, std::int64_t id) {
  for (const SceneObject& o : scene.objects)
    if (o.id == id) return &o;
  return nullptr;
}

class SimulatorFrame : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    sim_ = new Simulator(test_scenario(256));
    frame_ = new SimFrame;
    sim_->render(5, *frame_);
  }
  static void TearDownTestSuite() {
    delete frame_;
    delete sim_;
  }
  static Simulator* sim_;
  static SimFrame* frame_;
};
Simulator* SimulatorFrame::sim_ = nullptr;
SimFrame* SimulatorFrame::frame_ = nullptr;

TEST_F(SimulatorFrame, ImagesHaveTheRigSizeAndContent) {
  const Fisheye& m = sim_->rig().left().model;
  for (const cv::Mat* img : {&frame_->images.left, &frame_->images.right}) {
    ASSERT_EQ(img->type(), CV_8U);
    EXPECT_EQ(img->cols, m.width());
    EXPECT_EQ(img->rows, m.height());
    cv::Scalar mean, stddev;
    cv::meanStdDev(*img, mean, stddev, sim_->renderer().valid(Side::kLeft));
    EXPECT_GT(mean[0], 40);   // not black
    EXPECT_LT(mean[0], 220);  // not blown out
    EXPECT_GT(stddev[0], 8);  // texture
  }
  EXPECT_EQ(frame_->camera[0].depth.type(), CV_32F);
  EXPECT_EQ(frame_->camera[0].instance.type(), CV_16U);
}

TEST_F(SimulatorFrame, ProjectedCuboidCentresAndTopCornersLandOnTheirInstance) {
  const Rig& rig = sim_->rig();
  int checked = 0;
  for (const GtObject& g : frame_->gt.objects) {
    if (g.cls == ObjectClass::kStructure) continue;
    for (Side side : {Side::kLeft, Side::kRight}) {
      const RigCamera& cam = rig.camera(side);
      const cv::Mat& ins = frame_->camera[int(side)].instance;
      const Rigid3 camera_from_vehicle = cam.vehicle_from_camera.inverse();
      std::vector<Eigen::Vector3d> points{g.cuboid.center};
      // Top corners of box-shaped objects (a barrel's cuboid corners are in the air), a quarter
      // of the way to the top's centre: these objects are a few pixels wide at this size.
      const SceneObject* obj = find_object(sim_->scene(), g.id);
      ASSERT_NE(obj, nullptr);
      if (obj->kind == "box" || obj->kind == "crate" || obj->kind == "pallet") {
        const auto corners = g.cuboid.corners();
        const Eigen::Vector3d top =
            g.cuboid.center + Eigen::Vector3d(0, 0, g.cuboid.size.z() / 2 - 0.002);
        for (int i = 4; i < 8; ++i) points.push_back(corners[i] + 0.25 * (top - corners[i]));
      }
      for (const Eigen::Vector3d& p : points) {
        const Projection pr = cam.model.project(camera_from_vehicle * p);
        ASSERT_TRUE(pr.valid);
        const int u = int(std::lround(pr.pixel.x())), v = int(std::lround(pr.pixel.y()));
        ASSERT_TRUE(u >= 0 && v >= 0 && u < ins.cols && v < ins.rows);
        EXPECT_EQ(ins.at<std::uint16_t>(v, u), g.id)
            << class_name(g.cls) << " id " << g.id << " point " << (&p - points.data());
        ++checked;
      }
    }
  }
  EXPECT_GT(checked, 40);
}

TEST_F(SimulatorFrame, DepthIsTheAnalyticRayDistance) {
  const Renderer& r = sim_->renderer();
  const Rig& rig = sim_->rig();
  const Scene& scene = sim_->scene();
  for (Side side : {Side::kLeft, Side::kRight}) {
    const cv::Mat& depth = frame_->camera[int(side)].depth;
    const cv::Mat& ins = frame_->camera[int(side)].instance;
    const cv::Mat& rays = r.rays(side);
    const Rigid3 world_from_camera =
        scene.world_from_vehicle * rig.camera(side).vehicle_from_camera;
    const Eigen::Vector3d o = world_from_camera.translation();
    int floor_px = 0, box_px = 0;
    for (int y = 0; y < depth.rows; ++y)
      for (int x = 0; x < depth.cols; ++x) {
        if (!r.valid(side).at<unsigned char>(y, x)) {
          EXPECT_EQ(depth.at<float>(y, x), 0.0f);
          continue;
        }
        const cv::Vec3f rc = rays.at<cv::Vec3f>(y, x);
        const Eigen::Vector3d d =
            world_from_camera.rotation() * Eigen::Vector3d(rc[0], rc[1], rc[2]);
        const double t = depth.at<float>(y, x);
        const std::uint16_t id = ins.at<std::uint16_t>(y, x);
        if (id == 0 && d.z() < -0.05) {  // the floor: the ray meets z = 0
          EXPECT_NEAR(t, -o.z() / d.z(), 1e-4 * t);
          ++floor_px;
        }
        const SceneObject* obj = find_object(scene, id);
        if (obj && obj->kind == "box") {  // a single carton: the point lies on its surface
          const Cuboid& c = obj->cuboid;
          const Eigen::Vector3d p = o + t * d - c.center;
          const double ca = std::cos(c.yaw), sa = std::sin(c.yaw);
          const Eigen::Vector3d q(ca * p.x() + sa * p.y(), -sa * p.x() + ca * p.y(), p.z());
          const Eigen::Vector3d excess = q.cwiseAbs() - c.size / 2;
          EXPECT_NEAR(excess.maxCoeff(), 0.0, 1e-3);
          ++box_px;
        }
      }
    EXPECT_GT(floor_px, 5000);
    EXPECT_GT(box_px, 3);
  }
}

TEST_F(SimulatorFrame, LeftPixelsReprojectIntoTheRightOnTheSameInstanceAndDepth) {
  const Rig& rig = sim_->rig();
  const Renderer& r = sim_->renderer();
  const cv::Mat& dl = frame_->camera[0].depth;
  const cv::Mat& il = frame_->camera[0].instance;
  const cv::Mat& dr = frame_->camera[1].depth;
  const cv::Mat& ir = frame_->camera[1].instance;
  const Rigid3 right_from_left = rig.right_from_left();
  int checked = 0, agree = 0, depth_ok = 0;
  for (int y = 2; y < dl.rows - 2; y += 2)
    for (int x = 2; x < dl.cols - 2; x += 2) {
      const float t = dl.at<float>(y, x);
      if (t <= 0) continue;
      const std::uint16_t id = il.at<std::uint16_t>(y, x);
      if (id == kEgoInstance) continue;
      const cv::Vec3f rc = r.rays(Side::kLeft).at<cv::Vec3f>(y, x);
      const Eigen::Vector3d p_right =
          right_from_left * (double(t) * Eigen::Vector3d(rc[0], rc[1], rc[2]));
      const Projection pr = rig.right().model.project(p_right);
      if (!pr.valid || !rig.right().model.in_image(pr.pixel)) continue;
      const int u = int(std::lround(pr.pixel.x())), v = int(std::lround(pr.pixel.y()));
      if (u < 1 || v < 1 || u >= ir.cols - 1 || v >= ir.rows - 1) continue;
      // Only where the right pixel is inside one surface (edges are a pixel's rounding away).
      const std::uint16_t id_right = ir.at<std::uint16_t>(v, u);
      bool interior = true;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx)
          interior = interior && ir.at<std::uint16_t>(v + dy, u + dx) == id_right;
      if (!interior) continue;
      ++checked;
      if (id_right != id) continue;  // occluded in the right view: rare with a 0.3 m baseline
      ++agree;
      if (std::fabs(dr.at<float>(v, u) - p_right.norm()) < 0.02 * p_right.norm()) ++depth_ok;
    }
  ASSERT_GT(checked, 3000);
  EXPECT_GT(double(agree) / checked, 0.98);
  EXPECT_GT(double(depth_ok) / agree, 0.97);
}

TEST_F(SimulatorFrame, GroundTruthIsComplete) {
  int peds = 0, agvs = 0, small = 0, large = 0;
  for (const GtObject& g : frame_->gt.objects) {
    EXPECT_GE(g.visible_left, 0.0);
    EXPECT_LE(g.visible_left, 1.0);
    EXPECT_GE(g.visible_right, 0.0);
    EXPECT_LE(g.visible_right, 1.0);
    EXPECT_GT(g.cuboid.size.minCoeff(), 0.0);
    if (g.cls == ObjectClass::kPedestrian) {
      ++peds;
      EXPECT_GT(g.cuboid.size.z(), 1.45);
      EXPECT_LT(g.cuboid.size.z(), 2.0);
      EXPECT_NEAR(g.cuboid.center.z(), g.cuboid.size.z() / 2, 0.05);  // standing on the floor
      ASSERT_TRUE(g.image_box_left.has_value());
      EXPECT_GT(g.image_box_left->size.x(), 1.0);
      EXPECT_GT(g.image_box_left->size.y(), g.image_box_left->size.x() * 0.5);
      EXPECT_GT(g.visible_left, 0.8);  // nothing stands in front of them here
    }
    if (g.cls == ObjectClass::kAgv) ++agvs;
    if (g.cls == ObjectClass::kSmallObstacle) ++small;
    if (g.cls == ObjectClass::kLargeObstacle) ++large;
  }
  EXPECT_EQ(peds, 2);
  EXPECT_EQ(agvs, 1);
  EXPECT_GE(small, 2);  // box, cone
  EXPECT_GE(large, 2);  // barrel, loaded pallet
  // The walking pedestrian moves at 1.3 m/s along +-y in the world; the ego stands.
  for (const GtObject& g : frame_->gt.objects)
    if (g.cls == ObjectClass::kPedestrian && g.velocity.norm() > 0) {
      EXPECT_NEAR(g.velocity.norm(), 1.3, 0.01);
    }
}

TEST(Simulator, PedestriansWalkWithTheirFeetOnTheGround) {
  Simulator sim(test_scenario(64));
  SimFrame f;
  double min_len = 1e9, max_len = 0;
  for (int i = 0; i < 12; ++i) {
    sim.render(i, f, false);
    const Scene& scene = sim.scene();
    for (std::uint32_t k = 0; k < scene.objects.size(); ++k) {
      const SceneObject& o = scene.objects[k];
      if (o.kind != "pedestrian" || o.velocity.norm() == 0) continue;
      float lowest = 1e9f;
      for (const Primitive& p : scene.prims)
        if (p.object == k) lowest = std::min(lowest, bounds(p).lo.z);
      EXPECT_NEAR(lowest, 0.0f, 0.03f);
      min_len = std::min(min_len, o.cuboid.size.x());
      max_len = std::max(max_len, o.cuboid.size.x());
    }
  }
  EXPECT_GT(max_len - min_len, 0.25) << "legs and arms swing";
}

TEST(Simulator, SameSeedWritesByteIdenticalFiles) {
  const Scenario s = test_scenario(96);
  const fs::path a = temp_dir("det_a"), b = temp_dir("det_b");
  {
    Simulator sim(s);
    write_sequence(sim, a, 2, false);
  }
  {
    Simulator sim(s);
    write_sequence(sim, b, 2, false);
  }
  int files = 0;
  for (const auto& e : fs::recursive_directory_iterator(a)) {
    if (!e.is_regular_file()) continue;
    const fs::path rel = fs::relative(e.path(), a);
    ASSERT_TRUE(fs::exists(b / rel)) << rel;
    EXPECT_EQ(slurp(e.path()), slurp(b / rel)) << rel;
    ++files;
  }
  // rig, frames, scenario, 2x(left, right), objects, scene, 2x2 depth, 2x2 instance
  EXPECT_EQ(files, 3 + 4 + 2 + 8);
  EXPECT_EQ(read_depth_image(a / gt_depth_path(Side::kLeft, 1)).cols, 96);
  EXPECT_EQ(read_instance_image(a / gt_instance_path(Side::kRight, 0)).type(), CV_16U);
  EXPECT_EQ(read_gt_objects((a / "gt" / "objects.jsonl").string()).size(), 2u);
  // Another seed changes the images.
  Scenario s2 = s;
  s2.seed = 4;
  const fs::path c = temp_dir("det_c");
  Simulator sim2(s2);
  write_sequence(sim2, c, 1, false);
  EXPECT_NE(slurp(a / "left" / "000000.png"), slurp(c / "left" / "000000.png"));
}

TEST(Simulator, RefusesANonEmptyFolderWithoutOverwrite) {
  const fs::path dir = temp_dir("nonempty");
  fs::create_directories(dir);
  std::ofstream(dir / "keep.txt") << "mine";
  Simulator sim(test_scenario(48));
  EXPECT_THROW(write_sequence(sim, dir, 1, false), Error);
  EXPECT_FALSE(fs::exists(dir / "frames.csv"));
  EXPECT_EQ(slurp(dir / "keep.txt"), "mine");
  EXPECT_NO_THROW(write_sequence(sim, dir, 1, true));
  EXPECT_TRUE(fs::exists(dir / "frames.csv"));
}

TEST(Renderer, TileBinsGiveTheSameHitsAsTheBvh) {
  for (const char* name : {"warehouse-busy", "occlusion"}) {
    Scenario s = load_scenario(name);
    s.rig.image_size = 160;
    const Rig rig = scenario_rig(s);
    World world(s, rig);
    Renderer r(world, rig);
    Scene scene;
    world.build(2.0, scene);
    for (Side side : {Side::kLeft, Side::kRight}) {
      CameraFrame tiles, bvh;
      r.set_use_tiles(true);
      r.render(scene, side, 2.0, 1, tiles);
      r.set_use_tiles(false);
      r.render(scene, side, 2.0, 1, bvh);
      EXPECT_LT(cv::norm(tiles.depth, bvh.depth, cv::NORM_INF), 1e-4) << name;
      EXPECT_EQ(cv::countNonZero(tiles.instance != bvh.instance), 0) << name;
    }
  }
}

TEST(World, LampsInSightHaveNoStaticShadow) {
  // Where Scene::static_may_shadow says no, no segment to that lamp meets the static tree.
  Scenario s = load_scenario("warehouse-busy");
  s.rig.image_size = 96;
  const Rig rig = scenario_rig(s);
  World world(s, rig);
  Scene scene;
  world.build(2.0, scene);
  ASSERT_FALSE(scene.lamps_in_sight.empty());
  Random r(3);
  int skipped = 0, tried = 0;
  for (int j = 0; j < scene.moving_ny; ++j)
    for (int i = 0; i < scene.moving_nx; ++i) {
      if (!scene.moving_cells[std::size_t(j) * std::size_t(scene.moving_nx) + std::size_t(i)])
        continue;
      for (int k = 0; k < 20; ++k) {
        const V3 o{scene.cells_x0 + (float(i) + float(r.uniform(0, 1))) * Scene::kMovingCell,
                   scene.cells_y0 + (float(j) + float(r.uniform(0, 1))) * Scene::kMovingCell,
                   float(r.uniform(0, std::min(4.0, double(scene.moving_top))))};
        for (int lj = 0; lj < world.lamp_ny(); ++lj)
          for (int li = 0; li < world.lamp_nx(); ++li) {
            const V3 lamp = world.lamp_origin() + V3{float(li) * world.lamp_spacing_x(),
                                                     float(lj) * world.lamp_spacing_y(), 0};
            const V3 d = lamp - o;
            if (std::hypot(d.x, d.y) > 12) continue;
            ++tried;
            if (scene.static_may_shadow(o, d)) continue;
            ++skipped;
            EXPECT_FALSE(scene.static_bvh->any(o, d, 1e-4f, 1.0f));
          }
      }
    }
  EXPECT_GT(skipped, tried / 20);
}

TEST(Simulator, RandomWarehousesRenderWithGroundTruth) {
  for (std::int64_t seed : {5, 6}) {
    Scenario s = random_scenario(seed);
    s.rig.image_size = 96;
    Simulator sim(s);
    SimFrame f;
    sim.render(3, f);
    EXPECT_FALSE(f.gt.objects.empty());
    EXPECT_GT(cv::countNonZero(f.camera[0].instance), 100);
  }
}

TEST(Simulator, ColourImagesAndSensorOptions) {
  Scenario s = test_scenario(64);
  s.sensor.color = true;
  s.sensor.blur_sigma_px = 0.8;
  Simulator sim(s);
  SimFrame f;
  sim.render(0, f, false);
  EXPECT_EQ(f.images.left.type(), CV_8UC3);
  // Vests, lanes and skin: the channels differ somewhere.
  std::vector<cv::Mat> ch;
  cv::split(f.images.left, ch);
  EXPECT_GT(cv::norm(ch[0], ch[2], cv::NORM_L1), 1000.0);
  // Gain: a brighter exposure gives a brighter image, the depth stays.
  Scenario b = test_scenario(64);
  Scenario c = b;
  c.sensor.exposure = 2.0;
  Simulator sb(b), sc(c);
  SimFrame fb, fc;
  sb.render(0, fb, false);
  sc.render(0, fc, false);
  EXPECT_GT(cv::mean(fc.images.left)[0], cv::mean(fb.images.left)[0] + 10);
  EXPECT_EQ(cv::norm(fb.camera[0].depth, fc.camera[0].depth, cv::NORM_INF), 0.0);
}

TEST(Simulator, CalibrationBoardIsSeenWholeByBothCameras) {
  Scenario s = load_scenario("calibration-board");
  s.rig.image_size = 160;
  Simulator sim(s);
  ASSERT_EQ(sim.world().board_poses().size(), 24u);
  SimFrame f;
  for (int i = 0; i < 3; ++i) {
    sim.render(i, f, false);
    std::int64_t board_id = -1;
    for (const SceneObject& o : sim.scene().objects)
      if (o.kind == "board") board_id = o.id;
    ASSERT_GE(board_id, 0);
    for (int side = 0; side < 2; ++side)
      EXPECT_GT(cv::countNonZero(f.camera[side].instance == board_id), 150) << "frame " << i;
  }
}

// The issue's acceptance check: calibrate on calibration-board output recovers the rig it was
// rendered with (focal within 1 %, baseline within 3 mm). At 512 px to keep the test short.
TEST(Simulator, CalibrationBoardSequenceRecoversTheRig) {
  Scenario s = load_scenario("calibration-board");
  s.rig.image_size = 512;
  s.ground_truth.depth = false;
  s.ground_truth.instance = false;
  const fs::path dir = temp_dir("calibration");
  Simulator sim(s);
  write_sequence(sim, dir, 24, false);
  const CornerViews views =
      detect_chessboard_views(expand_glob((dir / "left" / "*.png").string(), "left"),
                              expand_glob((dir / "right" / "*.png").string(), "right"),
                              cv::Size(s.board.cols, s.board.rows), s.board.square_m);
  EXPECT_GE(views.left.size(), 20u) << "boards found";
  // The boards cover 65 degrees off the axis; past that the fitted polynomial is free to bend,
  // so the rig is written with the field of view the data supports.
  CalibrationOptions options;
  options.fov_deg = 140;
  const CalibrationResult r = calibrate_stereo(views, options);
  const Fisheye& truth = sim.rig().left().model;
  EXPECT_NEAR(r.left.K(0, 0), truth.fx(), 0.01 * truth.fx());
  EXPECT_NEAR(r.right.K(1, 1), truth.fy(), 0.01 * truth.fy());
  EXPECT_NEAR(cv::norm(r.T), sim.rig().baseline(), 0.003);
}

}  // namespace
}  // namespace omni::sim
