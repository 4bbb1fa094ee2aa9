#pragma once
// An obstacle as the pipeline reports it: from a detector (a hypothesis) or after fusion,
// tracking and classification. Written to obstacles.jsonl (docs/formats.md).
#include <Eigen/Core>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "omni/core/cuboid.hpp"

namespace omni {

// A window detector hypothesis's 2D detection (detect/window_detector.hpp).
struct WindowBox {
  double x0 = 0, y0 = 0, x1 = 0, y1 = 0;  // px, left fisheye image, box edges (pixel centres at
                                          // integer coordinates)
  double score = 0;                       // the boosted model's score (half log-odds)
};

struct Obstacle {
  std::int64_t id = -1;                               // per frame until tracking, then track id
  // The class: a hypothesis's own (single-frame) class; in the final list the track's voted class
  // (track/class_vote.hpp), the single-frame one then in frame_class.
  ObjectClass cls = ObjectClass::kLargeObstacle;
  // class name -> score/probability: with a classifier "pedestrian" and "agv", probabilities in
  // [0, 1] of this frame's classification (classify/obstacle_classifier.hpp).
  std::map<std::string, double> scores;
  std::string source = "dem";                         // "dem", "window" or "both"
  Cuboid cuboid;                                      // vehicle frame
  std::vector<Eigen::Vector2d> polygon;               // free-form contour on the ground, m
  std::vector<std::uint8_t> polygon_visible;          // per polygon vertex: 1 visible, 0 occluded
  // The footprint reaches the edge of the region the detector sees (a DEM cluster with a cell on
  // the classified region's outer edge, Dem::at_outer_edge): the object may extend beyond it, so
  // the cuboid and contour are its visible part and their centre is not the object's. The region
  // moves with the vehicle: the tracker takes no motion from such a detection, a pedestrian's
  // aside (docs/tracking.md).
  bool clipped = false;
  // Final list only: a piece of a detection over several objects, which the tracker split among
  // the tracks whose predictions it held (track/footprint_split.hpp, docs/tracking.md "Merges").
  // Its cuboid and contour are the piece's; its scores and single-frame class the detection's.
  bool split = false;
  Eigen::Vector2d velocity = Eigen::Vector2d::Zero(); // m/s, vehicle frame
  int track_age = 0;                                  // frames the track has existed
  // Window detector hypotheses (source "window") only: the 2D window in the left fisheye image,
  // and whether the cuboid was placed from the feet ray on the ground (no stereo point in the
  // window's centre) rather than from the stereo points.
  std::optional<WindowBox> window;
  bool ground_fallback = false;
  // Tracking (src/omni/track, docs/tracking.md). An empty track_state: not tracked (a detector's
  // hypothesis), the fields below are then unused. velocity above is the object's ground velocity
  // (motion over the floor) in the vehicle frame's axes; NaN while the track has no estimate yet.
  double speed = 0.0;         // m/s, |velocity| (NaN without an estimate)
  double heading = 0.0;       // rad, atan2(vy, vx) in the vehicle frame (NaN without an estimate)
  std::string track_state;    // "", "tentative", "confirmed" or "coasting"
  std::string motion_source;  // this frame's motion measurement: "icp", "centroid", "edge" or "none"
  // Class vote (final list only): this frame's single-frame class (unset on hypotheses, whose cls
  // is the single-frame class) and the last single-frame classes of the track, oldest first.
  std::optional<ObjectClass> frame_class;
  std::vector<ObjectClass> class_history;
};

// The single-frame class: frame_class where the vote set it, else cls.
inline ObjectClass single_frame_class(const Obstacle& o) { return o.frame_class.value_or(o.cls); }

}  // namespace omni
