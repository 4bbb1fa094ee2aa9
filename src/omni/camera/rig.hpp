#pragma once
// The stereo rig: two fisheye cameras with their mounting on the vehicle, and the vehicle's own
// body, which the cameras see below them and which must be masked out.
//
// Vehicle frame (REP 103): x forward, y left, z up, origin on the ground under the rig centre.
#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <string>

#include "omni/camera/fisheye.hpp"
#include "omni/core/rigid3.hpp"

namespace omni {

struct RigCamera {
  std::string name;
  Fisheye model;
  Rigid3 vehicle_from_camera;
};

// The ego vehicle's body as a box in the vehicle frame (what the cameras see of their own forklift).
struct EgoBody {
  Eigen::Vector3d center{-0.4, 0.0, 1.1};  // m
  Eigen::Vector3d size{2.4, 1.2, 2.2};     // m, length (x), width (y), height (z); zero = no body
};

enum class Side { kLeft = 0, kRight = 1 };

class Rig {
 public:
  Rig() = default;
  Rig(RigCamera left, RigCamera right, EgoBody body = {});

  const RigCamera& left() const { return left_; }
  const RigCamera& right() const { return right_; }
  const RigCamera& camera(Side s) const { return s == Side::kLeft ? left_ : right_; }
  const EgoBody& body() const { return body_; }

  // OpenCV's stereoCalibrate convention: p_in_right = right_from_left * p_in_left.
  Rigid3 right_from_left() const;
  // Distance between the optical centres, m.
  double baseline() const;

  // CV_8U image of the camera's size: 255 where the pixel sees the ego body, else 0.
  cv::Mat body_mask(Side side) const;
  // 255 where a pixel is usable for perception: inside the field of view and not the body.
  cv::Mat valid_mask(Side side) const;

 private:
  RigCamera left_, right_;
  EgoBody body_;
};

// Throws omni::Error(file "", field as in rig.yaml: "image_size", "fx", ..., "distortion",
// "vehicle_from_camera") unless every intrinsic and extrinsic of the camera is finite and
// physically plausible (docs/formats.md, rig.yaml): image sides in [1, limits::kMaxImageSide] px,
// focal lengths in [0.01, 100] times the longer image side, the principal point inside the image,
// |k_i| <= 10, the camera within 100 m of the vehicle origin.
void check_rig_camera(const RigCamera& cam);
// check_rig_camera for both cameras (fields prefixed "cameras[0]." / "cameras[1].") and the ego
// body (finite, sizes in [0, 100] m), then two distinct camera positions.
void check_rig(const Rig& rig);

// The built-in forklift rig: both cameras `height_m` above the ground looking straight down, image
// top towards the driving direction (+x), the left camera at +baseline/2 on y.
struct DefaultRigOptions {
  int image_size = 1024;     // px, square images
  double fov_deg = 190.0;    // full field of view
  double height_m = 4.5;     // above the ground
  double baseline_m = 0.30;  // along the vehicle y axis
  // Equidistant-like lens mapping theta_max to the image border: f = (size/2) / theta_max.
  std::array<double, 4> k{0.0, 0.0, 0.0, 0.0};
};
Rig default_forklift_rig(const DefaultRigOptions& options = {});

// Rotation of a camera looking straight down with image up = vehicle +x (camera axes in the vehicle).
Eigen::Matrix3d vehicle_from_downward_camera_rotation();

}  // namespace omni
