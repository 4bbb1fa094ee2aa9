#pragma once
// 2D window detections -> 3D pedestrian hypotheses (the paper's Fig. 4): the frame's stereo
// points (vehicle frame) are projected into the left fisheye image; the component-wise median
// of those falling in the window's centre region (10 x 10 px of the 512 x 512 scan image, scaled
// to the fisheye image) is projected onto the ground, and a 0.5 x 0.5 x 2.0 m cuboid stands on
// it. With fewer than min_points points there, the feet are found in the image instead: the ray
// through the feet pixel meets the ground plane (z = 0) and the hypothesis is marked
// ground_fallback. With cameras looking down, a standing person's feet are the part of the body
// nearest the image centre (higher points are nearer the camera, so further off-axis): the feet
// pixel lies on the line from the window centre toward the image centre, feet_fraction of the
// way to the window's edge (1 = the window's point nearest the image centre along that line).
// The stereo points lie on the body's surface facing the camera, so the cuboid is centred
// behind_m further from the camera than their median, along the bearing from the camera.
// The points also check that the window holds a standing person: when their median height lies
// below min_height_m (the floor, a pallet's top) or above max_height_m (a shelf, a rack's top),
// the window is dropped. A ground-fallback window (too few points) cannot be checked and stays.
#include <array>
#include <cstdint>
#include <vector>

#include "omni/camera/rig.hpp"
#include "omni/core/options.hpp"
#include "omni/detect/nms.hpp"
#include "omni/detect/obstacle.hpp"
#include "omni/stereo/point_cloud.hpp"

namespace omni {

class ThreadPool;

struct WindowTo3dOptions {
  double center_px = 10;       // side of the centre region, px of the scan image, [1, 80]
  int min_points = 3;          // stereo points needed there, else the ground fallback, >= 1
  double feet_fraction = 0.4;  // [0, 1], see above
  double behind_m = 0.1;       // m, [0, 1]: body axis behind the visible surface
  std::array<double, 3> size_m{0.5, 0.5, 2.0};  // cuboid length, width, height
  // The person check: the median height of the centre region's stereo points must lie in
  // [min_height_m, max_height_m] (m; a standing person's middle), else the window is not a
  // standing person and is dropped. Off: every window is placed.
  bool person_check = true;
  double min_height_m = 0.3;
  double max_height_m = 2.0;

  template <class V>
  void visit(V& v) {
    v("center_px", center_px, "px of the scan image, [1, 80]");
    v("min_points", min_points, ">= 1, else the feet ray meets the ground");
    v("feet_fraction", feet_fraction,
      "[0, 1], window centre (0) to its point nearest the "
      "image centre (1)");
    v("behind_m", behind_m, "m, [0, 1], the body's axis behind its stereo points");
    v("size_m", size_m, "m, cuboid length, width, height, each > 0");
    v("person_check", person_check, "drop windows whose centre points are not a person's height");
    v("min_height_m", min_height_m,
      "m, [0, 3], centre points' median height below this: not a person, dropped");
    v("max_height_m", max_height_m,
      "m, > min_height_m, centre points' median height above this: not a person, dropped");
  }
  void check() const;
};

// One window detection with its scan geometry: box in the fisheye image's pixels (edges), and
// the box side in scan-image pixels (window_px) so that centre_px scales with it.
struct WindowHit {
  ScoredBox box;
  double window_px = 80;
};

class WindowTo3d {
 public:
  WindowTo3d() = default;
  // camera: the left camera (its model's image is the one the boxes are in).
  WindowTo3d(const RigCamera& camera, const WindowTo3dOptions& options);

  // Appends one Obstacle per hit that can be placed (a hit whose feet ray never meets the
  // ground ahead of the camera, and which has no stereo points, is dropped) and holds a standing
  // person (the centre points' median height in [min_height_m, max_height_m]): source "window",
  // class pedestrian, scores["pedestrian"] = the model probability of the score, window = the
  // box and score, ground_fallback when no stereo point was used. ids: first_id, first_id + 1...
  // With a pool the hits are placed in parallel; the output is the same, in hit order.
  void lift(const std::vector<WindowHit>& hits, const PointCloud& cloud, std::vector<Obstacle>& out,
            std::int64_t first_id = 0, ThreadPool* pool = nullptr);

  // The ground point (vehicle frame, z = 0) the ray through a fisheye pixel meets; false when
  // the ray does not go down.
  bool ground_point(const Eigen::Vector2d& pixel, Eigen::Vector3d& out) const;

 private:
  RigCamera camera_;
  Rigid3 camera_from_vehicle_;
  WindowTo3dOptions options_;
  // One hit: the cuboid from the centre region's points (xs, ys, zs: the caller's buffers), or
  // false when it cannot be placed or is not a standing person.
  bool lift_one(const WindowHit& h, const PointCloud& cloud, std::vector<float>& xs,
                std::vector<float>& ys, std::vector<float>& zs, Obstacle& o) const;

  std::vector<Eigen::Vector3f> cam_points_;  // the cloud in the camera frame (per frame)
  // The cloud's points binned by direction from the camera (a square grid over the unit ray's x
  // and y components, window_to_3d.cpp), so that a hit visits only the points near its cone
  // instead of the whole cloud: bin b's points are dir_index_[dir_start_[b] .. dir_start_[b + 1]).
  std::vector<std::int32_t> dir_start_;  // kDirBins^2 + 1 offsets
  std::vector<std::int32_t> dir_index_;  // point indices, bin by bin
  std::vector<std::int32_t> dir_bin_;    // per point, its bin
  std::vector<std::int32_t> dir_fill_;   // counting sort's write positions
  std::vector<Obstacle> slots_;              // per hit, this frame
  std::vector<char> placed_;
};

}  // namespace omni
