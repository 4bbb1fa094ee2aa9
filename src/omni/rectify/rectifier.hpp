#pragma once
// Multi-channel rectification of a fisheye stereo pair (Costea et al. 2015, after Li's
// multi-channel method): N virtual pinhole stereo pairs, all sharing the rectified baseline axis
// as their image x axis, each pair rotated about that axis by its own angle. Every channel's image
// rows are epipolar lines, so a standard pinhole matcher runs on each pair.
//
// The rectified frame is built like cv::stereoRectify from the actual right_from_left (any
// calibrated rig, not only perfectly aligned cameras): x along the baseline (left -> right
// camera), z the mean optical axis made orthogonal to x, y = z cross x. Channel k looks along z
// rotated by angles_deg[k] about x; positive angles tilt towards the left image's top (-y), which
// on the default forklift rig is the driving direction: {-50, 0, 50} = backward-down, down,
// forward-down.
#include <opencv2/core.hpp>
#include <vector>

#include "omni/camera/pinhole.hpp"
#include "omni/camera/rig.hpp"
#include "omni/core/options.hpp"
#include "omni/core/rigid3.hpp"

namespace omni {

struct RectifyOptions {
  std::vector<double> angles_deg{-50.0, 0.0, 50.0};  // deg, strictly increasing, within (-90, 90)
  double along_fov_deg = 56.0;    // deg, per channel, across the image rows, in (0, 170)
  double across_fov_deg = 100.0;  // deg, along the baseline (image columns), in (0, 170)
  int width_px = 512;             // px, channel image width, multiple of 16 in [64, 4096]
  // The height follows from the fields of view with square pixels, rounded up to a multiple of 8.

  template <class V>
  void visit(V& v) {
    v("angles_deg", angles_deg, "deg, channel tilts about the baseline, strictly increasing");
    v("along_fov_deg", along_fov_deg, "deg, per channel, across rows, (0, 170)");
    v("across_fov_deg", across_fov_deg, "deg, along the baseline, (0, 170)");
    v("width_px", width_px, "px, channel image width, multiple of 16 in [64, 4096]");
  }
  void check() const;
};

// One virtual pinhole stereo pair.
struct RectifiedChannel {
  double angle_deg = 0;
  Pinhole camera;                     // the same intrinsics for left and right
  double baseline_m = 0;              // right camera at +baseline_m on the channel's x axis
  Eigen::Matrix3d channel_from_left;  // rotation, left fisheye camera frame -> channel frame
  Eigen::Matrix3d channel_from_right;
  Rigid3 vehicle_from_channel;  // the left channel camera in the vehicle frame
  // Fixed-point remap tables (cv::convertMaps: CV_16SC2 + CV_16UC1), channel pixel -> fisheye.
  cv::Mat map_left_xy, map_left_frac, map_right_xy, map_right_frac;
  // CV_8U, 255 where the channel's left pixel sees inside both fisheye fields of view and not the
  // ego body in either camera; 0 elsewhere.
  cv::Mat valid;
  // Rows [own_row_begin, own_row_end) are the rows whose viewing tilt is nearer this channel's
  // angle than any other channel's: points from other rows belong to a neighbour (no double
  // counting where channels overlap).
  int own_row_begin = 0, own_row_end = 0;
};

class MultiChannelRectifier {
 public:
  MultiChannelRectifier() = default;
  // Precomputes the remap tables and masks (tens of ms for 3 channels).
  MultiChannelRectifier(const Rig& rig, const RectifyOptions& options = {});

  const Rig& rig() const { return rig_; }
  const RectifyOptions& options() const { return options_; }
  const std::vector<RectifiedChannel>& channels() const { return channels_; }
  std::size_t size() const { return channels_.size(); }

  // Remaps both fisheye images (CV_8UC1, the rig's image size; otherwise omni::Error naming
  // "left_image"/"right_image") into every channel, channels in parallel on the shared pool.
  // left_out/right_out are resized to size() and their images reused across calls.
  void rectify(const cv::Mat& left_fisheye, const cv::Mat& right_fisheye,
               std::vector<cv::Mat>& left_out, std::vector<cv::Mat>& right_out) const;
  // One image of one channel (for tests and tools); side selects the camera.
  void rectify_one(const cv::Mat& fisheye, std::size_t channel, Side side, cv::Mat& out) const;

  // Pixel of a fisheye-camera-frame point in a channel's image (the channel camera of side),
  // nullopt-like: valid = false behind the channel camera.
  Projection project(std::size_t channel, Side side, const Eigen::Vector3d& p_in_camera) const;

 private:
  Rig rig_;
  RectifyOptions options_;
  std::vector<RectifiedChannel> channels_;
};

// cv::remap(src, dst, xy, frac, INTER_LINEAR, BORDER_CONSTANT, 0) for 8-bit images and
// fixed-point tables (xy CV_16SC2, frac CV_16UC1: fy * 32 + fx), bit for bit: weights
// (32 - fx | fx) x (32 - fy | fy) x 32, rounded to nearest (15 bits), taps outside the image 0.
// Ours because cv::remap costs ~34 instructions a pixel here (its border bookkeeping per block)
// and this ~12 (SSE4.1, 4 pixels at a time); remap_linear_u8_scalar is the reference.
void remap_linear_u8(const cv::Mat& src, const cv::Mat& xy, const cv::Mat& frac, cv::Mat& dst);
void remap_linear_u8_scalar(const cv::Mat& src, const cv::Mat& xy, const cv::Mat& frac,
                            cv::Mat& dst);

}  // namespace omni
