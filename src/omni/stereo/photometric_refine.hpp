#pragma once
// Sub-pixel refinement of a disparity map on the images' grey levels (Lucas-Kanade steps along
// the rows), after the matcher.
//
// Why: census costs keep only the signs of grey-level differences, and the matcher's sub-pixel
// fit on them scatters by ~0.15 px on the weakly textured floor and locks towards whole pixels
// (-0.1 px at the 14.3 px the floor has under the rig; docs/stereo.md). The grey levels hold the
// rest: each pixel samples both images (3x3 Gaussian first, against sensor noise) at its own
// disparity, and one Gauss-Newton step over a window finds the disparity correction that best
// explains the residuals, with a grey-level offset between the cameras as a second unknown (gain
// and exposure differ). The correction is
// fitted per window, but the samples follow each pixel's own disparity, so slanted surfaces and
// depth edges keep their shape. Corrections larger than `max_step_px` (mismatches, occlusions)
// are not applied.
#include <opencv2/core.hpp>

#include "omni/core/options.hpp"

namespace omni {

struct PhotometricRefineOptions {
  int window_px = 13;        // px, odd, the fit's window: 0 (off) or 3 to 15
  double max_step_px = 0.5;  // px, (0, 2], larger corrections are not applied
  // Windows whose row gradient varies less than this (variance, grey levels^2 / px^2) are left as
  // they are: the correction would be noise.
  double min_gradient_var = 1.0;

  template <class V>
  void visit(V& v) {
    v("window_px", window_px, "px, 0 (off) or odd in [3, 15]");
    v("max_step_px", max_step_px, "px, (0, 2], larger corrections are dropped");
    v("min_gradient_var", min_gradient_var, "grey levels^2/px^2, least texture a fit needs");
  }
  void check() const {
    require(window_px == 0 || (window_px >= 3 && window_px <= 15 && window_px % 2 == 1),
            "window_px", "0 or an odd size in [3, 15]");
    require(max_step_px > 0 && max_step_px <= 2, "max_step_px", "(0, 2] px");
    require(min_gradient_var >= 0, "min_gradient_var", ">= 0");
  }
};

// One channel's refinement in two steps over row blocks; the blocks of one step may run in
// parallel (the result depends on the number of blocks only through the rounding of the window
// sums): begin, then terms(rows) for every block, then apply(rows) for every block.
class PhotometricRefiner {
 public:
  // left, right: CV_8UC1 rectified images; disparity: CV_32FC1 (+inf invalid), refined in place
  // by apply(). All three must stay alive until the last apply().
  void begin(const cv::Mat& left, const cv::Mat& right, cv::Mat& disparity,
             const PhotometricRefineOptions& options);
  // Each pixel's terms of the fit: both images smoothed, sampled at the pixel's disparity.
  void terms(int row_begin, int row_end);
  // The window sums (running sums over the rows and along each row) and the fit.
  void apply(int row_begin, int row_end);

 private:
  PhotometricRefineOptions options_;
  const cv::Mat *left_ = nullptr, *right_ = nullptr;
  cv::Mat* disparity_ = nullptr;
  // Per pixel: the fit's terms (G, G^2, e, e G; G the row gradient, e the residual) and its
  // weight (1 where the pixel has terms, else 0).
  cv::Mat terms4_, weight_;
};

namespace photometric_detail {
// One row of one image, smoothed with [1 2 1] / 4 both ways (borders replicated) and packed for
// linear interpolation: packed[4 x ..] = {g(x), g(x + 1) - g(x), G(x), G(x + 1) - G(x)}, g the
// smoothed grey level, G its central-difference row gradient (0 in the first and last column).
// scratch: 3 w floats.
void pack_row(const cv::Mat& image, int y, float* scratch, float* packed);
// The fit's terms of one row (4 floats a pixel: G, G^2, e, eG) and their weight from both packed
// rows and the row's disparities: the SSE kernel and its scalar reference (the same bits).
void terms_row(const float* left, const float* right, const float* d, int w, float* terms4,
               float* weight);
void terms_row_scalar(const float* left, const float* right, const float* d, int w,
                      float* terms4, float* weight);
}  // namespace photometric_detail

}  // namespace omni
