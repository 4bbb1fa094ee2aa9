#pragma once
// The obstacle image (the paper, Fig. 7): an obstacle's cuboid projected into the left fisheye
// image, cut out upright and scaled so that its longer side is `size_px`.
//
// With the cameras looking down, a standing object points radially away from the image centre;
// its "up" in the image is the direction from its cuboid's bottom centre to its top centre, both
// projected. The crop is the bounding box of the 8 projected corners in a frame rotated so that
// this direction points to the image top (the obstacle as seen straight ahead), scaled to
// size_px along its longer side, the aspect ratio kept. Rotating first and bounding second gives
// the tightest upright box; it is the paper's "crop the box, rotate it" without the empty corners
// a rotated axis-aligned box would bring.
#include <opencv2/core.hpp>

#include "omni/camera/rig.hpp"
#include "omni/core/cuboid.hpp"

namespace omni {

struct ObstacleImageOptions {
  int size_px = 100;  // px, the longer side of the obstacle image (the paper: 100)
  // Extra context around the projected box, as a fraction of each side (0: the box alone).
  double margin = 0.0;

  template <class V>
  void visit(V& v) {
    v("size_px", size_px, "px in [16, 256], the longer side of the obstacle image");
    v("margin", margin, "[0, 1], context added to each side as a fraction of it");
  }
  void check() const;
};

// Where an obstacle image comes from: output pixel (x, y) samples the source image at
// source_from_output * (x, y, 1) (pixel centres at integers in both).
struct ObstacleImageGeometry {
  bool valid = false;  // every corner projects into the lens's field of view
  cv::Size size;       // the obstacle image's size, px (longer side size_px)
  cv::Matx23d source_from_output;
  double up_angle_rad = 0;  // the obstacle's image "up" direction, atan2(dx, -dy): 0 = image top,
                            // positive clockwise (to the right)
  double scale = 1;         // output px per source px
  cv::Rect2d source_box;    // the source pixels the image samples (axis-aligned bound)
};

// The geometry of an obstacle's image in `camera`'s image (cuboid in the vehicle frame).
ObstacleImageGeometry obstacle_image_geometry(const RigCamera& camera, const Cuboid& cuboid,
                                              const ObstacleImageOptions& options);

// Cuts the obstacle image (8-bit gray, geometry.size) from `image` (8-bit gray, the camera's
// size): area-averaged first where the image shrinks by more than 2x, then bilinear; pixels off
// the image replicate its border. `scratch` holds the shrunk source (reused between calls).
// Returns false (out untouched) for an invalid geometry.
bool cut_obstacle_image(const cv::Mat& image, const ObstacleImageGeometry& geometry, cv::Mat& out,
                        cv::Mat* scratch = nullptr);

}  // namespace omni
