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
  ObjectClass cls = ObjectClass::kLargeObstacle;
  std::map<std::string, double> scores;               // class name -> score/probability
  std::string source = "dem";                         // "dem", "window" or "both"
  Cuboid cuboid;                                      // vehicle frame
  std::vector<Eigen::Vector2d> polygon;               // free-form contour on the ground, m
  std::vector<std::uint8_t> polygon_visible;          // per polygon vertex: 1 visible, 0 occluded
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
  std::string motion_source;  // this frame's motion measurement: "icp", "centroid" or "none"
};

}  // namespace omni
