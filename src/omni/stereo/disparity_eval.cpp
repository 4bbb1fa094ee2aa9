#include "omni/stereo/disparity_eval.hpp"

#include <cmath>

#include "omni/core/error.hpp"

namespace omni {

DisparityScore score_disparity(const cv::Mat& pred, const cv::Mat& gt, double gt_scale,
                               int min_column, double max_error) {
  if (pred.empty() || pred.type() != CV_32FC1)
    throw Error("", "pred", "a non-empty single-channel float disparity map");
  if (gt.empty() || gt.channels() != 1 || (gt.depth() != CV_8U && gt.depth() != CV_16U))
    throw Error("", "gt", "a non-empty 8- or 16-bit single-channel disparity image");
  if (gt.size() != pred.size())
    throw Error(
        "", "gt",
        "the prediction's size " + std::to_string(pred.cols) + "x" + std::to_string(pred.rows),
        std::to_string(gt.cols) + "x" + std::to_string(gt.rows));
  if (!(gt_scale > 0)) throw Error("", "gt_scale", "a positive scale");
  if (!(max_error > 0)) throw Error("", "max_error", "a positive error threshold");
  cv::Mat g;
  gt.convertTo(g, CV_32F, 1.0 / gt_scale);
  DisparityScore s;
  std::size_t bad = 0, valid = 0;
  double abs_sum = 0;
  for (int y = 0; y < pred.rows; ++y) {
    const float* p = pred.ptr<float>(y);
    const float* t = g.ptr<float>(y);
    for (int x = std::max(0, min_column); x < pred.cols; ++x) {
      if (!(t[x] > 0)) continue;
      ++s.counted;
      if (!std::isfinite(p[x])) {
        ++bad;
        continue;
      }
      ++valid;
      const double e = std::abs(double(p[x]) - t[x]);
      abs_sum += e;
      if (e > max_error) ++bad;
    }
  }
  if (s.counted) {
    s.bad_rate = double(bad) / double(s.counted);
    s.density = double(valid) / double(s.counted);
  }
  if (valid) s.mean_abs_error = abs_sum / double(valid);
  return s;
}

}  // namespace omni
