#pragma once
// Simulator ground truth, gt/objects.jsonl (docs/formats.md): one JSON line a frame.
//
// {"frame": 3, "timestamp_ns": 100000000,
//  "ego": {"position": [x, y, z], "yaw": rad, "velocity": [vx, vy]},        (world frame)
//  "objects": [{"id": 7, "class": "pedestrian",
//               "cuboid": {"center": [x, y, z], "size": [l, w, h], "yaw": rad},  (vehicle frame)
//               "velocity": [vx, vy],                                            (vehicle frame, m/s)
//               "visible": {"left": 0.93, "right": 0.88},
//               "image_box_left": {"center": [u, v], "size": [w, h], "angle_deg": a}}]}
// image_box_left (the rotated box of a pedestrian in the left fisheye image) is optional.
#include <Eigen/Core>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "omni/core/cuboid.hpp"

namespace omni {

struct RotatedBox {
  Eigen::Vector2d center = Eigen::Vector2d::Zero();  // px
  Eigen::Vector2d size = Eigen::Vector2d::Zero();    // px, width and height before rotation
  double angle_deg = 0.0;                            // clockwise in the image, as cv::RotatedRect
};

struct GtObject {
  std::int64_t id = 0;
  ObjectClass cls = ObjectClass::kLargeObstacle;
  Cuboid cuboid;                                        // vehicle frame
  Eigen::Vector2d velocity = Eigen::Vector2d::Zero();   // m/s, vehicle frame
  double visible_left = 0.0, visible_right = 0.0;       // visible fraction in each camera, [0, 1]
  std::optional<RotatedBox> image_box_left;
};

struct EgoState {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // m, world frame
  double yaw = 0.0;                                    // rad
  Eigen::Vector2d velocity = Eigen::Vector2d::Zero();  // m/s, world frame
};

struct GtFrame {
  std::int64_t frame = 0;
  std::int64_t timestamp_ns = 0;
  EgoState ego;
  std::vector<GtObject> objects;
};

nlohmann::json to_json(const GtFrame& f);
// Throws omni::Error naming `where` (file:line) and the field on malformed input.
GtFrame gt_frame_from_json(const nlohmann::json& j, const std::string& where);

// Reads a whole gt/objects.jsonl.
std::vector<GtFrame> read_gt_objects(const std::string& path);

// JSON helpers shared with the other result files.
nlohmann::json to_json(const Cuboid& c);
Cuboid cuboid_from_json(const nlohmann::json& j, const std::string& where, const std::string& field);

}  // namespace omni
