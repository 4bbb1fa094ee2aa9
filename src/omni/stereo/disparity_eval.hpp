#pragma once
// Middlebury-style disparity scores against a ground-truth disparity image.
#include <cstddef>
#include <opencv2/core.hpp>

namespace omni {

struct DisparityScore {
  double bad_rate = 0;        // fraction of counted pixels with |error| > max_error or invalid
  double density = 0;         // fraction of counted pixels with a valid prediction
  double mean_abs_error = 0;  // px, over counted pixels with a valid prediction
  std::size_t counted = 0;    // pixels with known GT in the columns x >= min_column
};

// pred: CV_32FC1, +inf invalid. gt: 8- or 16-bit, disparity = value / gt_scale, 0 = unknown.
// Counts pixels with known GT in the columns x >= min_column (where the whole disparity range
// can match). Throws omni::Error (field "gt") when the sizes differ or gt is not a disparity image.
DisparityScore score_disparity(const cv::Mat& pred, const cv::Mat& gt, double gt_scale,
                               int min_column, double max_error);

}  // namespace omni
