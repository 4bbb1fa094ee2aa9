#pragma once
// Fisheye stereo calibration on top of OpenCV's cv::fisheye (the well-kept implementation; we only
// add input handling, view rejection, per-view errors and the rig around it).
#include <array>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "omni/camera/field_of_view.hpp"
#include "omni/camera/image_circle.hpp"
#include "omni/camera/rig.hpp"

namespace omni {

// Board corners of the views of one calibration, both cameras and the board's own 3D points.
struct CornerViews {
  cv::Size image_size;
  std::vector<std::string> names;                       // a view's name (image file or node)
  std::vector<std::vector<cv::Point3d>> object_points;  // m, board frame
  std::vector<std::vector<cv::Point2d>> left, right;    // px
  std::vector<std::string> rejected;                    // "name: why" for views not used
  // Image pairs looked at, and those whose board was found in the left image, the right one and
  // both (corner files: every view counts as found in both).
  int pairs = 0, found_left = 0, found_right = 0, found_both = 0;
  // Each camera's image circle, from the images (corner files: not found).
  std::array<ImageCircle, 2> circles;
  std::size_t size() const { return names.size(); }
};

// The largest chessboard detect_chessboard_views and synthesize_board_views take: inner corners
// per side and in all.
inline constexpr int kMaxBoardSide = 200;
inline constexpr int kMaxBoardCorners = 10000;
// Throws omni::Error naming option unless board_size is within those limits.
void check_board_size(cv::Size board_size, const std::string& option);

// Corner files in the format of OpenCV's fisheye test data: FileStorage nodes image_0, image_1,
// ... each a flat list of 2D (object points: 3D) coordinates, or a matrix of them.
CornerViews read_corner_files(const std::string& left_path, const std::string& right_path,
                              const std::string& object_path, cv::Size image_size);
void write_corner_files(const CornerViews& views, const std::string& left_path,
                        const std::string& right_path, const std::string& object_path);
// One corner file of that format alone: its nodes image_0, image_1, ... in order (px).
std::vector<std::vector<cv::Point2d>> read_corner_file(const std::string& path);
void write_corner_file(const std::vector<std::vector<cv::Point2d>>& corners, const std::string& path);

// Finds an inner-corner chessboard of board_size (cols x rows) with square_m squares in image
// pairs (sorted globs); pairs where either image lacks the board are listed in rejected, and the
// board is looked for in both images of every pair so that found_left/right/both count each.
CornerViews detect_chessboard_views(const std::vector<std::string>& left_images,
                                    const std::vector<std::string>& right_images,
                                    cv::Size board_size, double square_m);

// Expands a shell glob ("dir/left_*.png") to sorted paths; throws if nothing matches.
std::vector<std::string> expand_glob(const std::string& pattern, const std::string& option);

struct CalibrationOptions {
  // Field of view written into the rig, deg; 0 = each camera's own, from the calibration and its
  // image circle (choose_field_of_view).
  double fov_deg = 0;
  int max_iterations = 200;
  double epsilon = 1e-10;
  // Mounting of the left camera on the vehicle and the ego body (calibration gives only the
  // cameras' relative pose): taken from this rig's left camera.
  Rig mounting = default_forklift_rig();
};

struct ViewError {
  std::string name;
  double left_rms_px = 0, right_rms_px = 0;
};

struct CameraCalibration {
  cv::Matx33d K;
  cv::Vec4d D;
  double rms_px = 0;        // over every corner of the used views, with the final K and D
  double alone_rms_px = 0;  // of this camera's own calibration, before the joint stereo step
  FieldOfViewChoice fov;    // the field of view written into the rig, and why
};

struct CalibrationResult {
  CameraCalibration left, right;
  cv::Matx33d R;  // right_from_left rotation (OpenCV stereoCalibrate convention)
  cv::Vec3d T;    // right_from_left translation, m
  double stereo_rms_px = 0;
  std::vector<ViewError> per_view;
  std::vector<std::string> rejected;
  int views_used = 0;
  Rig rig;
};

// Calibrates each camera (cv::fisheye::calibrate), then the pair: cv::fisheye::stereoCalibrate
// refines both cameras' intrinsics jointly with their relative pose (flags RECOMPUTE_EXTRINSIC,
// CHECK_COND, FIX_SKEW, starting from each camera's own result). Views with non-finite,
// coinciding or collapsed corners, and views OpenCV finds ill-conditioned, are rejected by name.
// Throws omni::Error with fewer than 3 usable views.
CalibrationResult calibrate_stereo(const CornerViews& views, const CalibrationOptions& options = {});

// Synthetic views: a board_size chessboard (square_m) seen by both cameras of `rig` at `count`
// random poses within max_angle_deg of the left camera's axis, corners with Gaussian pixel noise.
CornerViews synthesize_board_views(const Rig& rig, cv::Size board_size, double square_m, int count,
                                   double noise_px, unsigned seed, double max_angle_deg = 60.0);

}  // namespace omni
