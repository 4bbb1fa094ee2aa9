#include "omni/stereo/depth_cloud.hpp"

#include <cmath>
#include <limits>
#include <string>
#include <opencv2/imgproc.hpp>

#include "omni/core/error.hpp"

namespace omni {

void cloud_from_depth(const MultiChannelRectifier& rectifier, const cv::Mat& depth_left_m,
                      const CloudOptions& options, PointCloud& cloud) {
  const Rig& rig = rectifier.rig();
  if (depth_left_m.type() != CV_32FC1)
    throw Error("", "depth_left", "a CV_32F depth image (metres along the rays)");
  const Fisheye& model = rig.left().model;
  if (depth_left_m.cols != model.width() || depth_left_m.rows != model.height())
    throw Error("", "depth_left",
                "the rig's image size " + std::to_string(model.width()) + "x" +
                    std::to_string(model.height()),
                std::to_string(depth_left_m.cols) + "x" + std::to_string(depth_left_m.rows));
  cloud.clear();
  cv::Mat map_x, map_y, range, disparity;
  for (std::size_t k = 0; k < rectifier.size(); ++k) {
    const RectifiedChannel& ch = rectifier.channels()[k];
    // Nearest sample (interpolating across a depth edge would invent points between surfaces),
    // rounded: the fixed-point table alone holds the coordinates' integer parts.
    cv::convertMaps(ch.map_left_xy, ch.map_left_frac, map_x, map_y, CV_32FC1);
    cv::remap(depth_left_m, range, map_x, map_y, cv::INTER_NEAREST, cv::BORDER_CONSTANT,
              cv::Scalar(0));
    const double f = ch.camera.fx(), cx = ch.camera.cx(), cy = ch.camera.cy();
    const double fb = f * ch.baseline_m;
    disparity.create(range.size(), CV_32FC1);
    for (int v = 0; v < range.rows; ++v) {
      const float* r = range.ptr<float>(v);
      float* d = disparity.ptr<float>(v);
      const double dy = (v - cy) / f;
      for (int u = 0; u < range.cols; ++u) {
        const double dx = (u - cx) / f;
        // Range along the ray -> depth along the channel's axis -> disparity.
        const double z = r[u] / std::sqrt(1.0 + dx * dx + dy * dy);
        d[u] = std::isfinite(z) && z > 0 ? float(fb / z) : std::numeric_limits<float>::infinity();
      }
    }
    disparity_to_points(ch, std::uint8_t(k), disparity, cv::Mat(), options, rig.body(), cloud.points);
  }
}

}  // namespace omni
