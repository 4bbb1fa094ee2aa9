#include "omni/detect/window_to_3d.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include "omni/core/error.hpp"
#include "omni/core/thread_pool.hpp"

namespace omni {
namespace {

// What stereo would see of a standing person (a 0.3 x 0.3 x 1.75 m box at ground position xy):
// every second pixel of the fisheye image around it cast as a ray, the nearest hit of the box
// or the ground kept (so hidden surfaces have no points, as in a real cloud).
PointCloud person_cloud(const RigCamera& cam, const Eigen::Vector2d& xy);

// The rays through the fisheye pixels (every second one) within 120 px of the image of ground
// position xy's point 0.875 m up, each ending where range(o, d) says (m along the unit ray d
// from the camera centre o; 1e9 or more: no point).
template <class Range>
PointCloud cast_cloud(const RigCamera& cam, const Eigen::Vector2d& xy, Range range) {
  PointCloud cloud;
  const Eigen::Vector3d o = cam.vehicle_from_camera.translation();
  const Projection c =
      cam.model.project(cam.vehicle_from_camera.inverse() * Eigen::Vector3d(xy.x(), xy.y(), 0.875));
  for (int v = int(c.pixel.y()) - 120; v <= int(c.pixel.y()) + 120; v += 2)
    for (int u = int(c.pixel.x()) - 120; u <= int(c.pixel.x()) + 120; u += 2) {
      const Unprojection r = cam.model.unproject({double(u), double(v)});
      if (!r.valid) continue;
      const Eigen::Vector3d d = cam.vehicle_from_camera.rotation() * r.ray;
      const double t = range(o, d);
      if (t >= 1e9) continue;
      CloudPoint p;
      p.p_vehicle = (o + t * d).cast<float>();
      cloud.points.push_back(p);
    }
  return cloud;
}

PointCloud person_cloud(const RigCamera& cam, const Eigen::Vector2d& xy) {
  const double h = 0.15, top = 1.75;
  const Eigen::Vector3d lo(xy.x() - h, xy.y() - h, 0.0), hi(xy.x() + h, xy.y() + h, top);
  return cast_cloud(cam, xy, [&](const Eigen::Vector3d& o, const Eigen::Vector3d& d) {
    double t_near = 0, t_far = 1e9;  // slab test against the box
    for (int k = 0; k < 3; ++k) {
      const double t0 = (lo[k] - o[k]) / d[k], t1 = (hi[k] - o[k]) / d[k];
      t_near = std::max(t_near, std::min(t0, t1));
      t_far = std::min(t_far, std::max(t0, t1));
    }
    double t = t_near <= t_far ? t_near : 1e9;
    if (d.z() < 0) t = std::min(t, -o.z() / d.z());
    return t;
  });
}

// What stereo would see of a horizontal plane z_m high filling the view around ground position
// xy (the floor: 0; a shelf above head height).
PointCloud plane_cloud(const RigCamera& cam, const Eigen::Vector2d& xy, double z_m) {
  return cast_cloud(cam, xy, [&](const Eigen::Vector3d& o, const Eigen::Vector3d& d) {
    return d.z() < 0 ? (z_m - o.z()) / d.z() : 1e9;
  });
}

// The 80-px (scan image) window centred on the person's middle (0.875 m up), as a detector
// trained on centred people reports it, in the fisheye image's pixels.
WindowHit window_on(const RigCamera& cam, const Eigen::Vector2d& xy) {
  const Projection p =
      cam.model.project(cam.vehicle_from_camera.inverse() * Eigen::Vector3d(xy.x(), xy.y(), 0.875));
  EXPECT_TRUE(p.valid);
  const double half = 40.0 * cam.model.width() / 512.0;
  WindowHit h;
  h.box = {p.pixel.x() - half, p.pixel.y() - half, p.pixel.x() + half, p.pixel.y() + half, 1.5, 0};
  h.window_px = 80;
  return h;
}

const std::vector<Eigen::Vector2d> kPlaces = {
    {2.0, 0.5}, {-1.5, 2.0}, {3.5, -3.0}, {0.3, -5.0}, {-4.0, -1.0}};

TEST(WindowTo3d, StereoPointsPlaceTheCuboidOnThePerson) {
  const Rig rig = default_forklift_rig();
  WindowTo3d lifter(rig.left(), {});
  for (const Eigen::Vector2d& xy : kPlaces) {
    std::vector<Obstacle> out;
    lifter.lift({window_on(rig.left(), xy)}, person_cloud(rig.left(), xy), out, 7);
    ASSERT_EQ(out.size(), 1u) << xy.transpose();
    const Obstacle& o = out[0];
    // Within one DEM cell (0.1 m) of where the person stands.
    EXPECT_LT((o.cuboid.center.head<2>() - xy).norm(), 0.1) << xy.transpose();
    EXPECT_FALSE(o.ground_fallback);
    EXPECT_EQ(o.id, 7);
    EXPECT_EQ(o.cls, ObjectClass::kPedestrian);
    EXPECT_EQ(o.source, "window");
    EXPECT_DOUBLE_EQ(o.cuboid.center.z(), 1.0);
    EXPECT_EQ(o.cuboid.size, Eigen::Vector3d(0.5, 0.5, 2.0));
    ASSERT_TRUE(o.window.has_value());
    EXPECT_EQ(o.window->score, 1.5);
    EXPECT_NEAR(o.scores.at("pedestrian"), 1 / (1 + std::exp(-3.0)), 1e-6);
    EXPECT_EQ(o.polygon.size(), 4u);
  }
}

TEST(WindowTo3d, WindowsOnTheFloorOrAShelfAreNotPeople) {
  const Rig rig = default_forklift_rig();
  WindowTo3d lifter(rig.left(), {});
  WindowTo3dOptions unchecked;
  unchecked.person_check = false;
  WindowTo3d keep_all(rig.left(), unchecked);
  for (const Eigen::Vector2d& xy : kPlaces) {
    SCOPED_TRACE(xy.transpose());
    const WindowHit h = window_on(rig.left(), xy);
    // Bare floor under the window; a shelf 2.4 m up filling the window's centre.
    const PointCloud floor = plane_cloud(rig.left(), xy, 0.0);
    const PointCloud shelf = plane_cloud(rig.left(), xy, 2.4);
    for (const PointCloud* cloud : {&floor, &shelf}) {
      std::vector<Obstacle> out;
      lifter.lift({h}, *cloud, out);
      EXPECT_TRUE(out.empty());
      keep_all.lift({h}, *cloud, out);
      EXPECT_EQ(out.size(), 1u);  // kept without the check, placed from its points
      EXPECT_FALSE(out.empty() || out[0].ground_fallback);
    }
    // A person passes (StereoPointsPlaceTheCuboidOnThePerson), and so does a window without
    // points: it cannot be checked.
    std::vector<Obstacle> out;
    lifter.lift({h}, person_cloud(rig.left(), xy), out);
    lifter.lift({h}, PointCloud{}, out);
    ASSERT_EQ(out.size(), 2u);
    EXPECT_FALSE(out[0].ground_fallback);
    EXPECT_TRUE(out[1].ground_fallback);
  }
  WindowTo3dOptions bad;
  bad.max_height_m = 0.2;
  EXPECT_THROW(WindowTo3d(rig.left(), bad), Error);
}

TEST(WindowTo3d, ThePoolPlacesTheSameHitsInTheSameOrder) {
  const Rig rig = default_forklift_rig();
  WindowTo3d lifter(rig.left(), {});
  // Every place's person in one cloud, a window on each, plus one on bare floor (dropped by the
  // person check) in the middle of the list.
  PointCloud cloud;
  std::vector<WindowHit> hits;
  for (const Eigen::Vector2d& xy : kPlaces) {
    const PointCloud one = person_cloud(rig.left(), xy);
    cloud.points.insert(cloud.points.end(), one.points.begin(), one.points.end());
    hits.push_back(window_on(rig.left(), xy));
  }
  const Eigen::Vector2d floor_xy(-3.0, -3.0);
  const PointCloud floor = plane_cloud(rig.left(), floor_xy, 0.0);
  cloud.points.insert(cloud.points.end(), floor.points.begin(), floor.points.end());
  hits.insert(hits.begin() + 2, window_on(rig.left(), floor_xy));
  std::vector<Obstacle> alone, pooled;
  lifter.lift(hits, cloud, alone, 7);
  ThreadPool pool(2);
  lifter.lift(hits, cloud, pooled, 7, &pool);
  ASSERT_EQ(alone.size(), hits.size() - 1);
  ASSERT_EQ(pooled.size(), alone.size());
  for (std::size_t i = 0; i < alone.size(); ++i) {
    EXPECT_EQ(pooled[i].id, std::int64_t(7 + i));
    EXPECT_EQ(pooled[i].id, alone[i].id);
    EXPECT_EQ(pooled[i].cuboid.center, alone[i].cuboid.center);
    EXPECT_EQ(pooled[i].ground_fallback, alone[i].ground_fallback);
    EXPECT_DOUBLE_EQ(pooled[i].window->x0, alone[i].window->x0);
  }
}

// The plain reference of the centre-region lift: every point of the cloud projected into the
// image, those in the hit's centre region kept, their component-wise median (the lifter bins the
// cloud by direction and projects only the points near the hit's cone).
struct Reference {
  bool placed = false, fallback = true;
  Eigen::Vector2d xy = Eigen::Vector2d::Zero();
};
Reference reference_lift(const RigCamera& cam, const WindowHit& h, const PointCloud& cloud) {
  const WindowTo3dOptions o;
  const double half_x = 0.5 * (h.box.x1 - h.box.x0) * o.center_px / h.window_px;
  const double half_y = 0.5 * (h.box.y1 - h.box.y0) * o.center_px / h.window_px;
  std::vector<float> xs, ys, zs;
  // In float, as the lifter transforms the cloud, so that points on the region's edge agree.
  const Rigid3 camera_from_vehicle = cam.vehicle_from_camera.inverse();
  const Eigen::Matrix3f R = camera_from_vehicle.rotation().cast<float>();
  const Eigen::Vector3f t = camera_from_vehicle.translation().cast<float>();
  for (const CloudPoint& p : cloud.points) {
    const Eigen::Vector3f c = R * p.p_vehicle + t;
    const Projection q = cam.model.project(c.cast<double>());
    if (!q.valid || std::abs(q.pixel.x() - h.box.cx()) > half_x ||
        std::abs(q.pixel.y() - h.box.cy()) > half_y)
      continue;
    xs.push_back(p.p_vehicle.x());
    ys.push_back(p.p_vehicle.y());
    zs.push_back(p.p_vehicle.z());
  }
  Reference r;
  if (int(xs.size()) < o.min_points) return r;  // the ground fallback: not compared here
  const auto median = [](std::vector<float> v) {
    std::sort(v.begin(), v.end());
    const std::size_t m = v.size() / 2;
    return v.size() % 2 ? v[m] : 0.5f * (v[m - 1] + v[m]);
  };
  const float z = median(zs);
  r.fallback = false;
  r.placed = z >= o.min_height_m && z <= o.max_height_m;
  r.xy = {median(xs), median(ys)};
  const Eigen::Vector2d away = r.xy - cam.vehicle_from_camera.translation().head<2>();
  r.xy += o.behind_m * away.normalized();
  return r;
}

TEST(WindowTo3d, TheDirectionBinsFindWhatProjectingEveryPointFinds) {
  const Rig rig = default_forklift_rig();
  const RigCamera& cam = rig.left();
  // A cloud all round the vehicle: people, the floor, and scattered points up to 2.5 m high.
  PointCloud cloud;
  for (const Eigen::Vector2d& xy : {kPlaces[0], kPlaces[2]}) {
    const PointCloud one = person_cloud(cam, xy);
    cloud.points.insert(cloud.points.end(), one.points.begin(), one.points.end());
  }
  std::uint32_t seed = 12345;
  const auto uniform = [&seed](double lo, double hi) {
    seed = seed * 1664525u + 1013904223u;
    return lo + (hi - lo) * double(seed >> 8) / double(1u << 24);
  };
  for (int i = 0; i < 30000; ++i) {
    CloudPoint p;
    p.p_vehicle = Eigen::Vector3f(float(uniform(-6, 6)), float(uniform(-6, 6)),
                                  float(uniform(0, 2.5)));
    cloud.points.push_back(p);
  }
  // Points a broken cloud may hold: none of them is placed, none breaks the binning.
  for (const float bad : {std::numeric_limits<float>::quiet_NaN(),
                          std::numeric_limits<float>::infinity()}) {
    CloudPoint p;
    p.p_vehicle = Eigen::Vector3f(bad, 1.0f, 1.0f);
    cloud.points.push_back(p);
  }
  // Windows of three sizes on a grid over the whole image, and one on each person.
  std::vector<WindowHit> hits;
  for (const Eigen::Vector2d& xy : kPlaces) hits.push_back(window_on(cam, xy));
  for (const double half : {20.0, 40.0, 80.0})
    for (double v = half; v < cam.model.height() - half; v += 61)
      for (double u = half; u < cam.model.width() - half; u += 61) {
        WindowHit h;
        h.box = {u - half, v - half, u + half, v + half, 1.0, 0};
        h.window_px = 80;
        hits.push_back(h);
      }
  std::vector<Obstacle> out;
  WindowTo3d lifter(cam, {});
  lifter.lift(hits, cloud, out);
  std::size_t next = 0, compared = 0;
  for (const WindowHit& h : hits) {
    const Reference r = reference_lift(cam, h, cloud);
    // The lifter's output is in hit order; find this hit's entry by its box.
    const bool found = next < out.size() && out[next].window->x0 == h.box.x0 &&
                       out[next].window->y0 == h.box.y0 && out[next].window->x1 == h.box.x1;
    if (r.fallback) {  // placed by the feet ray, or dropped when it misses the ground
      if (found) {
        EXPECT_TRUE(out[next++].ground_fallback);
      }
      continue;
    }
    ASSERT_EQ(found, r.placed) << h.box.cx() << ", " << h.box.cy();
    if (!found) continue;
    const Obstacle& o = out[next++];
    EXPECT_FALSE(o.ground_fallback);
    EXPECT_LT((o.cuboid.center.head<2>() - r.xy).norm(), 1e-5) << h.box.cx() << ", " << h.box.cy();
    ++compared;
  }
  EXPECT_EQ(next, out.size());
  EXPECT_GT(compared, 100u);  // windows placed by their points, compared
}

TEST(WindowTo3d, WithoutStereoPointsTheFeetRayMeetsTheGround) {
  const Rig rig = default_forklift_rig();
  WindowTo3d lifter(rig.left(), {});
  PointCloud empty;
  for (const Eigen::Vector2d& xy : kPlaces) {
    std::vector<Obstacle> out;
    lifter.lift({window_on(rig.left(), xy)}, empty, out);
    ASSERT_EQ(out.size(), 1u);
    EXPECT_TRUE(out[0].ground_fallback);
    // The feet ray of a window centred on a person's middle: within 0.5 m of the person, and
    // along the bearing from the camera (the error is in range, not in direction).
    const Eigen::Vector2d got = out[0].cuboid.center.head<2>();
    const Eigen::Vector2d cam = rig.left().vehicle_from_camera.translation().head<2>();
    // The feet's true place in the window, as a fraction of the way to its edge (for tuning
    // feet_fraction): printed on failure.
    const WindowHit h = window_on(rig.left(), xy);
    const Eigen::Vector2d feet_px =
        rig.left()
            .model
            .project(rig.left().vehicle_from_camera.inverse() * Eigen::Vector3d(xy.x(), xy.y(), 0))
            .pixel;
    const double ideal =
        (feet_px - Eigen::Vector2d(h.box.cx(), h.box.cy())).norm() / (0.5 * (h.box.x1 - h.box.x0));
    EXPECT_LT((got - xy).norm(), 0.3) << xy.transpose() << " -> " << got.transpose() << ", feet at "
                                      << ideal << " of the half window (not counting diagonals)";
    const double bearing = std::atan2((xy - cam).y(), (xy - cam).x());
    const double got_bearing = std::atan2((got - cam).y(), (got - cam).x());
    EXPECT_LT(std::abs(std::remainder(bearing - got_bearing, 2 * M_PI)), 0.05);
  }
}

TEST(WindowTo3d, FeetLieTowardTheImageCentre) {
  // With the cameras looking down, a person's feet project nearer the image centre than the
  // head: the premise of the feet ray.
  const Rig rig = default_forklift_rig();
  const RigCamera& cam = rig.left();
  const Rigid3 c = cam.vehicle_from_camera.inverse();
  const Eigen::Vector2d centre(cam.model.cx(), cam.model.cy());
  for (const Eigen::Vector2d& xy : kPlaces) {
    const auto feet = cam.model.project(c * Eigen::Vector3d(xy.x(), xy.y(), 0.0));
    const auto head = cam.model.project(c * Eigen::Vector3d(xy.x(), xy.y(), 1.75));
    EXPECT_LT((feet.pixel - centre).norm(), (head.pixel - centre).norm());
  }
}

TEST(WindowTo3d, GroundPointRoundTrips) {
  const Rig rig = default_forklift_rig();
  WindowTo3d lifter(rig.left(), {});
  const Rigid3 c = rig.left().vehicle_from_camera.inverse();
  for (const Eigen::Vector2d& xy : kPlaces) {
    const auto px = rig.left().model.project(c * Eigen::Vector3d(xy.x(), xy.y(), 0.0));
    Eigen::Vector3d g;
    ASSERT_TRUE(lifter.ground_point(px.pixel, g));
    EXPECT_LT((g.head<2>() - xy).norm(), 1e-6);
  }
  WindowTo3dOptions bad;
  bad.feet_fraction = 2;
  EXPECT_THROW(WindowTo3d(rig.left(), bad), Error);
}

}  // namespace
}  // namespace omni
