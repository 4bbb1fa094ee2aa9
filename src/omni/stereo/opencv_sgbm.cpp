#include "omni/stereo/opencv_sgbm.hpp"

#include <limits>

#include "omni/core/error.hpp"
#include "omni/stereo/sgm.hpp"

namespace omni {

void OpenCvSgbmOptions::check() const {
  require(max_disparity >= 16 && max_disparity <= 1024 && max_disparity % 16 == 0, "max_disparity",
          "a multiple of 16 in [16, 1024]");
  require(block_size >= 1 && block_size <= 11 && block_size % 2 == 1, "block_size",
          "an odd size in [1, 11]");
  require(p1_scale >= 0 && p2_scale > p1_scale, "p2_scale", "p2_scale > p1_scale >= 0");
  require(uniqueness_percent >= 0 && uniqueness_percent < 100, "uniqueness_percent",
          "a percentage in [0, 100)");
  require(lr_max_diff >= -1, "lr_max_diff", "-1 (off) or >= 0");
  require(speckle_window >= 0, "speckle_window", ">= 0");
  require(speckle_range >= 0, "speckle_range", ">= 0");
  require(pre_filter_cap >= 1 && pre_filter_cap <= 63, "pre_filter_cap", "[1, 63]");
  require(mode == "3way" || mode == "sgbm" || mode == "hh", "mode", "3way, sgbm or hh");
}

void MatcherOptions::check() const {
  require(backend == "sgm" || backend == "opencv", "backend", "sgm or opencv");
}

OpenCvSgbmMatcher::OpenCvSgbmMatcher(const OpenCvSgbmOptions& options) : options_(options) {
  check_options(options_);
  const int area = options_.block_size * options_.block_size;
  const int mode = options_.mode == "3way" ? cv::StereoSGBM::MODE_SGBM_3WAY
                   : options_.mode == "hh" ? cv::StereoSGBM::MODE_HH
                                           : cv::StereoSGBM::MODE_SGBM;
  sgbm_ = cv::StereoSGBM::create(
      0, options_.max_disparity, options_.block_size, options_.p1_scale * area,
      options_.p2_scale * area, options_.lr_max_diff, options_.pre_filter_cap,
      options_.uniqueness_percent, options_.speckle_window, options_.speckle_range, mode);
}

void OpenCvSgbmMatcher::compute(const cv::Mat& left, const cv::Mat& right, cv::Mat& disparity,
                                cv::Mat* confidence) {
  check_stereo_pair(left, right, options_.max_disparity);
  sgbm_->compute(left, right, disp16_);
  disparity.create(left.rows, left.cols, CV_32FC1);
  const float inf = std::numeric_limits<float>::infinity();
  for (int y = 0; y < left.rows; ++y) {
    const std::int16_t* s = disp16_.ptr<std::int16_t>(y);
    float* d = disparity.ptr<float>(y);
    for (int x = 0; x < left.cols; ++x) d[x] = s[x] < 0 ? inf : s[x] * (1.0f / 16.0f);
  }
  if (confidence) {
    confidence->create(left.rows, left.cols, CV_32FC1);
    for (int y = 0; y < left.rows; ++y) {
      const float* d = disparity.ptr<float>(y);
      float* c = confidence->ptr<float>(y);
      for (int x = 0; x < left.cols; ++x) c[x] = std::isfinite(d[x]) ? 1.0f : 0.0f;
    }
  }
}

std::unique_ptr<StereoMatcher> make_matcher(const MatcherOptions& options) {
  MatcherOptions o = options;
  check_options(o);
  if (o.backend == "opencv") return std::make_unique<OpenCvSgbmMatcher>(o.opencv);
  return std::make_unique<SgmMatcher>(o.sgm);
}

}  // namespace omni
