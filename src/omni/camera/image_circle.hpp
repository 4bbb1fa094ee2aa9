#pragma once
// The image circle of a fisheye camera: the disc of the frame that the lens lights, found from
// the images it took. Its rim is the largest ray angle the images reach, which a calibration
// writes into the rig as the field of view (camera/field_of_view.hpp).
#include <opencv2/core.hpp>
#include <vector>

namespace omni {

struct ImageCircle {
  bool found = false;    // false: no lit disc could be told from the frame (too few images, none dark)
  bool cropped = false;  // the disc reaches past the frame's border: the frame corners bound the view
  cv::Point2d centre;    // px
  double radius_px = 0;  // px
};

struct ImageCircleOptions {
  // A pixel is lit when its brightest value over the images exceeds this fraction of the median
  // brightest value in the frame's central quarter (and at least min_level).
  double lit_fraction = 0.08;
  double min_level = 6;  // 8-bit grey levels
  // The disc counts as cropped when more than this fraction of its rim rays end on the frame border.
  double cropped_fraction = 0.2;
};

// Accumulates the per-pixel maximum of 8-bit grey images of one camera, then finds the lit disc:
// the rim along 360 rays from the lit region's centroid, and a least-squares circle through the
// rim points that lie inside the frame.
class ImageCircleFinder {
 public:
  explicit ImageCircleFinder(const ImageCircleOptions& options = {}) : options_(options) {}
  void add(const cv::Mat& gray8);
  int images() const { return images_; }
  ImageCircle find() const;

 private:
  ImageCircleOptions options_;
  cv::Mat max_;
  int images_ = 0;
};

}  // namespace omni
