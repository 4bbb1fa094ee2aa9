#pragma once
// Whole-image versions of project/unproject, for the simulator and remap tables.
#include <opencv2/core.hpp>
#include <vector>

#include "omni/camera/fisheye.hpp"

namespace omni {

struct RayImage {
  cv::Mat rays;   // CV_32FC3, unit ray per pixel in the camera frame; zero where invalid
  cv::Mat valid;  // CV_8U, 255 where the pixel is inside the field of view
};

// Unprojects the centre of every pixel, rows in parallel on the shared thread pool.
RayImage unproject_image(const Fisheye& camera);

// Projects many camera-frame points; valid[i] is 1 inside the field of view.
void project_points(const Fisheye& camera, const std::vector<Eigen::Vector3d>& points,
                    std::vector<Eigen::Vector2d>& pixels, std::vector<unsigned char>& valid);

}  // namespace omni
