#pragma once
// Checks of the stereo front end against exact ground truth (the simulator's per-pixel depth), for
// the simulator depth test and `omnistereo bench stereo-depth`.
#include <Eigen/Core>
#include <cstddef>
#include <opencv2/core.hpp>

#include "omni/camera/rig.hpp"
#include "omni/stereo/frontend.hpp"

namespace omni {

// The true range (m) along a ray of the left camera (camera frame) from its GT depth image
// (metres along the ray, float): the pixel the ray projects to, 0 when it leaves the image.
double gt_range_along(const Fisheye& left_model, const cv::Mat& left_depth,
                      const Eigen::Vector3d& ray_left);

// Of the front end's last frame: the left rectified pixels that are textured (a 7x7 grey-level
// spread of at least 4 levels) and whose true surface lies inside the area of interest (the 11 x
// 4 m ellipse), and how many of them got a disparity.
struct TexturedCoverage {
  std::size_t textured = 0, with_depth = 0;
  double fraction() const { return textured ? double(with_depth) / double(textured) : 0.0; }
  TexturedCoverage& operator+=(const TexturedCoverage& o) {
    textured += o.textured;
    with_depth += o.with_depth;
    return *this;
  }
};
TexturedCoverage textured_coverage(const StereoFrontend& fe, const cv::Mat& left_depth);

}  // namespace omni
