#pragma once
// Mounting calibration: a camera's pose on the vehicle (vehicle_from_camera: height, tilt, yaw
// over the floor) from chessboards lying flat on the floor at measured places. The intrinsics and
// the left-right extrinsic come from the stereo calibration (calibration.hpp) and stay as they are.
//
// Each board's corners are turned into rays with the rig's own fisheye model (so lenses wider
// than 180 degrees work), an initial board pose comes from OpenCV's planar PnP (SOLVEPNP_IPPE) in
// a virtual pinhole camera looking along the board's mean ray, and one joint Levenberg-Marquardt
// (cv::LMSolver) over every corner of every board minimises the reprojection error in pixels
// through Fisheye::project, fitting each board's place too, held to its measurement by the
// placement sigmas (docs/calibration.md, "Mounting").
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "omni/camera/rig.hpp"
#include "omni/core/options.hpp"

namespace omni {

// One chessboard lying face up on the floor, seen in one image of the calibrated camera.
//
// Its place, measured on the floor in the vehicle frame: its first inner corner at (x_m, y_m),
// its first row (cols corners) running from there at yaw_deg (counter-clockwise from the
// vehicle's +x, seen from above), the board lying to the right of that row, seen from above. The
// corner list may start at any corner of the grid (MountingOptions::either_order).
struct FloorBoard {
  std::string name;                  // image file or corner-file node, for messages
  cv::Size board_size;               // inner corners, cols x rows (OpenCV patternSize)
  double square_m = 0;               // m
  std::vector<cv::Point2d> corners;  // px, row by row (cols a row), as OpenCV's detector lists them
  double x_m = 0, y_m = 0, yaw_deg = 0;
};

// vehicle_from_board of a board lying face up on the floor at (x_m, y_m, 0), its first row at
// yaw_deg: board x along the first row, y along the first column, z down into the floor (the
// frame OpenCV's detector gives a board seen from above).
Rigid3 floor_board_pose(double x_m, double y_m, double yaw_deg);
// The inner corners in the board frame, m, row by row: (col * square_m, row * square_m, 0).
std::vector<cv::Point3d> board_corner_points(cv::Size board_size, double square_m);

// A camera's mounting in words. Relative to a camera looking straight down with its image top
// towards the vehicle's +x (vehicle_from_downward_camera_rotation), the camera is turned by
// rotation = Rz(yaw) * Ry(pitch) * Rx(roll) in the vehicle frame: yaw about the vertical (positive
// turns the image top to the left), pitch about the vehicle's y axis (positive leans the optical
// axis backwards, towards -x), roll about its x axis (positive leans the optical axis to the left,
// towards +y).
struct MountingAngles {
  double x_m = 0, y_m = 0;  // the optical centre over the floor, vehicle frame
  double height_m = 0;      // the optical centre above the floor
  double tilt_deg = 0;      // the optical axis off the vertical (down)
  double tilt_heading_deg = 0;  // where the optical axis leans to, counter-clockwise from +x; 0 when straight down
  double yaw_deg = 0, pitch_deg = 0, roll_deg = 0;
};
MountingAngles mounting_angles(const Rigid3& vehicle_from_camera);
// The inverse of mounting_angles (tilt and its heading follow from pitch and roll).
Rigid3 mounting_pose(double x_m, double y_m, double height_m, double yaw_deg, double pitch_deg,
                     double roll_deg);

struct MountingOptions {
  int min_corners = 6;        // corners a board needs, [4, 10000]
  int max_iterations = 200;   // Levenberg-Marquardt iterations, [1, 10000]
  double max_rms_px = 3.0;    // px, (0, 1000]: a worse fit is an error (a mis-measured placement)
  // The detector may number a board's corners from any corner of the grid. true: of the four
  // orders (board_order_name) that fit a camera above the floor, the boards take those that fit
  // them all together best (one board alone: the one nearer the input rig's mounting); false:
  // the order as given.
  bool either_order = true;
  // How well the placements were measured (1 sigma): each board's place is fitted too, held to
  // its measurement by these; either 0 holds the places as measured. A board fitted more than
  // max_placement_sigmas from its measured place is an error (a mis-measured placement).
  double placement_sigma_m = 0.01;   // m, [0, 10]
  double placement_sigma_deg = 0.5;  // deg, [0, 90]
  double max_placement_sigmas = 5;   // (0, 1000]
  template <class V>
  void visit(V& v) {
    v("placement_sigma_m", placement_sigma_m, "m, 1 sigma of a measured board place, [0, 10]; 0 holds it");
    v("placement_sigma_deg", placement_sigma_deg, "deg, 1 sigma of a measured board yaw, [0, 90]; 0 holds it");
    v("max_placement_sigmas", max_placement_sigmas, "a board fitted further from its place is an error, (0, 1000]");
    v("min_corners", min_corners, "corners a board needs, [4, 10000]");
    v("max_iterations", max_iterations, "Levenberg-Marquardt iterations, [1, 10000]");
    v("max_rms_px", max_rms_px, "px, (0, 1000]: a worse fit is an error");
    v("either_order", either_order, "a board's corners may be numbered from either end");
  }
  void check() const;
};

// "as given", "turned round" (last corner first), "rows mirrored", "columns mirrored".
const char* board_order_name(int order);

// The inner corners of a board_size chessboard in an image (cv::findChessboardCornersSB, then the
// classic detector with cornerSubPix), row by row. Throws omni::Error naming `name` when none is
// found, or for a square board (cols == rows: its corners could be numbered along either side).
std::vector<cv::Point2d> find_floor_board(const cv::Mat& image, cv::Size board_size, const std::string& name);

// A measured placement of a board on the floor (FloorBoard's x_m, y_m, yaw_deg).
struct FloorPlacement {
  double x_m = 0, y_m = 0, yaw_deg = 0;
};

// Where in the image to look for a board lying at `place`, as camera's present mounting predicts
// it: the board's box grown by its own size (at least 150 px) on every side; the whole image when
// the board would leave the field of view.
cv::Rect predicted_board_window(const RigCamera& camera, cv::Size board_size, double square_m,
                                const FloorPlacement& place);

struct BoardFit {
  std::string name;
  int corners = 0;
  int order = 0;                  // the corner order used (board_order_name)
  double rms_px = 0, max_px = 0;  // reprojection error of this board in the joint fit
  double alone_rms_px = 0;        // of this board fitted alone at its measured place
  MountingAngles alone;           // the mounting this board alone gives
  FloorPlacement fitted;          // where the joint fit puts the board
  double shift_m = 0, turn_deg = 0;  // from its measured place
};

struct MountingResult {
  Side side = Side::kLeft;       // the camera the boards were seen by
  Rigid3 vehicle_from_camera;    // of that camera
  MountingAngles angles;         // of that camera
  Rig rig;  // the input rig, both cameras moved together (their relative pose kept)
  double rms_px = 0, max_px = 0, median_px = 0;  // per-corner reprojection error, joint fit
  int corners = 0, iterations = 0;
  double corner_sigma_px = 0;  // the corner noise estimated from the boards' own fits, px
  // 1-sigma uncertainties from the fit's covariance (corner noise and the placements' sigmas). An
  // error common to every placement (the tape's origin or x axis off: a rigid motion of the
  // floor) moves only x, y and yaw.
  double height_sigma_m = 0, tilt_sigma_deg = 0, yaw_sigma_deg = 0;
  std::vector<BoardFit> boards;
};

// Solves the side camera's vehicle_from_camera from boards seen by it and updates both cameras of
// rig. Throws omni::Error naming the board (its name) and what is wrong: a board of too few
// corners, a corner count other than cols x rows, a corner that is not finite, outside the image
// or outside the field of view, corners that fit only a camera below the floor (the board seen
// from below: face down, or its first row the other way), or a fit worse than max_rms_px.
MountingResult calibrate_mounting(const Rig& rig, Side side, const std::vector<FloorBoard>& boards,
                                  const MountingOptions& options = {});

// Synthetic boards: the corners of board_size boards (square_m) lying at each placement, seen by
// the side camera of rig, with Gaussian pixel noise (seeded). Throws omni::Error naming the
// placement ("placement 1", from 0) when a corner falls outside the image, the field of view, or
// on the ego body.
std::vector<FloorBoard> synthesize_floor_boards(const Rig& rig, Side side, cv::Size board_size,
                                                double square_m,
                                                const std::vector<FloorPlacement>& placements,
                                                double noise_px, unsigned seed);

}  // namespace omni
