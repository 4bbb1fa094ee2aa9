#include "omni/stereo/depth_check.hpp"

#include <cmath>
#include <opencv2/imgproc.hpp>

namespace omni {

double gt_range_along(const Fisheye& left_model, const cv::Mat& left_depth,
                      const Eigen::Vector3d& ray_left) {
  const Projection pr = left_model.project(ray_left);
  if (!pr.valid || !left_model.in_image(pr.pixel)) return 0.0;
  return double(
      left_depth.at<float>(int(std::lround(pr.pixel.y())), int(std::lround(pr.pixel.x()))));
}

TexturedCoverage textured_coverage(const StereoFrontend& fe, const cv::Mat& left_depth) {
  const Rig& rig = fe.rig();
  TexturedCoverage out;
  for (std::size_t k = 0; k < fe.num_channels(); ++k) {
    const RectifiedChannel& ch = fe.channel(k);
    cv::Mat mean, sq, img;
    fe.rectified(k, Side::kLeft).convertTo(img, CV_32F);
    cv::blur(img, mean, cv::Size(7, 7));
    cv::blur(img.mul(img), sq, cv::Size(7, 7));
    const cv::Mat& disp = fe.disparity(k);
    const Eigen::Matrix3d left_from_channel = ch.channel_from_left.transpose();
    // Columns below max_disparity cannot match the whole range: left out, as in Middlebury.
    for (int v = ch.own_row_begin; v < ch.own_row_end; ++v)
      for (int u = fe.options().matcher.max_disparity(); u < disp.cols; ++u) {
        if (!ch.valid.at<std::uint8_t>(v, u)) continue;
        const float var = sq.at<float>(v, u) - mean.at<float>(v, u) * mean.at<float>(v, u);
        if (var < 16.0f) continue;  // < 4 grey levels spread: untextured
        const Eigen::Vector3d ray =
            (left_from_channel * Eigen::Vector3d((u - ch.camera.cx()) / ch.camera.fx(),
                                                 (v - ch.camera.cy()) / ch.camera.fy(), 1))
                .normalized();
        const double t = gt_range_along(rig.left().model, left_depth, ray);
        if (!(t > 0)) continue;
        const Eigen::Vector3d pv = rig.left().vehicle_from_camera * (t * ray);
        if (pv.x() * pv.x() / 121 + pv.y() * pv.y() / 16 > 1) continue;
        ++out.textured;
        out.with_depth += std::isfinite(disp.at<float>(v, u)) ? 1 : 0;
      }
  }
  return out;
}

}  // namespace omni
