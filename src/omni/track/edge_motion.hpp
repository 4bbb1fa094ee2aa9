#pragma once
// Motion of an extended object (an AGV, a pallet row) from the edges of its footprint that face
// the sensor, for the frames in which ICP between its contours fails.
//
// A DEM cluster on a long object changes its extent from frame to frame: the part seen grows as
// the object comes into view, stereo splits it into pieces of changing length, the classified
// region's edge cuts it (Obstacle::clipped). Its centre then moves by half the extent change on
// top of the object's motion (an AGV driving towards the vehicle while its cluster grows
// backwards shows a centre that stands still or moves the wrong way). The edge facing the sensor
// is the object's real boundary: the far part is what is hidden behind the object itself, cut or
// not yet seen. Per axis of the detection's footprint (its length and width directions), when
// the sensor lies beyond one end of both contours' projections on it, that end's displacement is
// the motion along the axis. When the sensor lies within the projections' span (it looks at the
// object from the side along that axis), both ends are side boundaries: the span's midpoint
// displacement is used, or nothing when a side may be cut (a clipped detection: its far end may
// be the region's edge, which moves with the vehicle).
#include <Eigen/Core>
#include <array>
#include <vector>

#include "omni/core/options.hpp"

namespace omni {

struct EdgeMotionOptions {
  // Measure the motion of long footprints from their near edges when ICP fails (off: the
  // centroid motion, and no motion from a clipped detection).
  bool enabled = true;
  // m, >= 0: a footprint (the detection's or the track's last) at least this long (cuboid length)
  // is an extended object. People (about 0.5 m) keep the centroid.
  double min_length_m = 1.0;
  // m, >= 0: the sensor must lie this far beyond a contour's end along an axis for that end to
  // count as the near one (closer, the view along the axis is ambiguous).
  double margin_m = 0.3;
  // m/s, > 0: the noise of an edge velocity (per axis).
  double velocity_sigma_mps = 0.4;
  // Clipped detections too: their near edges give the motion along the axes on which the sensor
  // lies beyond an end (the cut is on the far side); the other axes get no measurement.
  bool clipped = true;
  // Detections of (single-frame) class pedestrian too. Off: two people walking side by side form
  // one cluster over a metre wide, whose edges are no rigid body's.
  bool pedestrians = false;
  // Only when the detection's (single-frame) class or the track's voted class is agv. The
  // clusters of racks and walls, whose pieces the DEM cuts differently from frame to frame, have
  // near ends that jump too, and their tracks then coast away at the speed measured; but the
  // tracker must work on a list without classes, and off did as well on the training seeds.
  bool agv_only = false;
  template <class V>
  void visit(V& v) {
    v("enabled", enabled, "long footprints' motion from their near edges when ICP fails");
    v("min_length_m", min_length_m, "m, >= 0, footprint length from which the edge motion is used");
    v("margin_m", margin_m, "m, >= 0, the sensor this far beyond an end makes it the near end");
    v("velocity_sigma_mps", velocity_sigma_mps, "m/s, > 0, an edge velocity's noise per axis");
    v("clipped", clipped, "clipped detections too (near-edge axes only)");
    v("pedestrians", pedestrians, "pedestrian detections too");
    v("agv_only", agv_only, "only for a detection or track of class agv");
  }
  void check() const;
};

// The motion measured along each of two orthogonal unit axes (m); measured[k] false: none.
struct EdgeMotion {
  std::array<Eigen::Vector2d, 2> axis{Eigen::Vector2d::UnitX(), Eigen::Vector2d::UnitY()};
  std::array<double, 2> motion{0, 0};
  std::array<bool, 2> measured{false, false};
  std::array<bool, 2> from_edge{false, false};  // from a near edge (not the span's midpoint)
  int count() const { return int(measured[0]) + int(measured[1]); }
};

// previous, current: the contours (closed polygons, m, one frame, the world) of the object in
// two frames; yaw: rad, the direction of the first axis (the footprint's length); sensor: the
// sensor's position in that frame (m). midpoint_fallback: axes along which the sensor lies
// within the span take the midpoint's displacement (false: no measurement). No allocation; never
// throws (an empty contour measures nothing).
EdgeMotion edge_motion(const std::vector<Eigen::Vector2d>& previous,
                       const std::vector<Eigen::Vector2d>& current, double yaw,
                       const Eigen::Vector2d& sensor, double margin_m, bool midpoint_fallback);

}  // namespace omni
