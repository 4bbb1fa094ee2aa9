#pragma once
// The field of view a calibration writes into a fisheye model: the largest ray angle off the
// optical axis that the images reach (the image circle's rim, or the frame's corners when the
// lens lights the whole frame or no images are known), capped below the angle where the
// distortion polynomial stops increasing (past it the model cannot be inverted).
#include <array>
#include <opencv2/core.hpp>
#include <string>

#include "omni/camera/image_circle.hpp"

namespace omni {

struct FieldOfViewChoice {
  double fov_deg = 0;    // the full field of view chosen, deg
  double reach_deg = 0;  // twice the largest ray angle the images reach, deg
  double turn_deg = 0;   // twice the angle where theta_d(theta) stops increasing, deg (360: never)
  double cap_deg = 0;    // the largest full field of view the polynomial allows, deg
  std::string rim;       // where the reach was measured: "image circle" or "image corners"
  std::string bound;     // what set fov_deg: the rim, or "polynomial"
  std::string explain() const;  // one line for the user
};

// The full angle (deg) at which d theta_d / d theta first reaches 0 for k1..k4 (360: never).
double distortion_turn_deg(const std::array<double, 4>& k);

// Chooses the field of view of the model (fx, fy, cx, cy, k) for frames of frame_size: the image
// circle's rim when it was found inside the frame, else the frame's border, each point's angle
// from the polynomial's inverse; capped at 99 % of the turn angle.
FieldOfViewChoice choose_field_of_view(double fx, double fy, double cx, double cy,
                                       const std::array<double, 4>& k, cv::Size frame_size,
                                       const ImageCircle& circle);

}  // namespace omni
