#pragma once
// The cloud a perfect matcher would give: ground-truth depth (a simulated sequence's
// gt/depth_left) sampled at the channels' pixels and turned into points by the same
// disparity_to_points as the matcher's output, so the sampling, masks and channel ownership are
// the front end's. It isolates the stages after stereo: `omnistereo run --oracle-depth` measures
// what the DEM and the detector do with exact depth.
#include <opencv2/core.hpp>

#include "omni/rectify/rectifier.hpp"
#include "omni/stereo/frontend.hpp"
#include "omni/stereo/point_cloud.hpp"

namespace omni {

// depth_left_m: CV_32FC1 of the rig's image size, metres along the left fisheye camera's rays
// (0, negative or not finite where unknown). Fills cloud (cleared first); throws omni::Error for a
// wrong type or size.
void cloud_from_depth(const MultiChannelRectifier& rectifier, const cv::Mat& depth_left_m,
                      const CloudOptions& options, PointCloud& cloud);

}  // namespace omni
