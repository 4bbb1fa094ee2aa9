#pragma once
// An obstacle as the pipeline reports it: from a detector (a hypothesis) or after fusion,
// tracking and classification. Written to obstacles.jsonl (docs/formats.md).
#include <Eigen/Core>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "omni/core/cuboid.hpp"

namespace omni {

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
  // Tracking (src/omni/track, docs/tracking.md). An empty track_state: not tracked (a detector's
  // hypothesis), the fields below are then unused. velocity above is the object's ground velocity
  // (motion over the floor) in the vehicle frame's axes; NaN while the track has no estimate yet.
  double speed = 0.0;         // m/s, |velocity| (NaN without an estimate)
  double heading = 0.0;       // rad, atan2(vy, vx) in the vehicle frame (NaN without an estimate)
  std::string track_state;    // "", "tentative", "confirmed" or "coasting"
  std::string motion_source;  // this frame's motion measurement: "icp", "centroid" or "none"
};

}  // namespace omni
