#pragma once
// OpenCV's cv::StereoSGBM as a StereoMatcher: the reference the SGM backend is measured against.
#include <opencv2/calib3d.hpp>

#include "omni/stereo/matcher.hpp"

namespace omni {

class OpenCvSgbmMatcher final : public StereoMatcher {
 public:
  explicit OpenCvSgbmMatcher(const OpenCvSgbmOptions& options = {});
  std::string name() const override { return "opencv"; }
  int max_disparity() const override { return options_.max_disparity; }
  void compute(const cv::Mat& left, const cv::Mat& right, cv::Mat& disparity,
               cv::Mat* confidence = nullptr) override;

 private:
  OpenCvSgbmOptions options_;
  cv::Ptr<cv::StereoSGBM> sgbm_;
  cv::Mat disp16_;
};

}  // namespace omni
