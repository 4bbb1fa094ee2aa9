#pragma once
// The picture of a detector's recall-vs-precision curve over its threshold (eval/detection.hpp,
// EvalReport::curves), drawn with the plot layer's line plot: precision against recall on the
// left, recall and precision against the threshold on the right.
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "omni/eval/detection.hpp"

namespace omni {

// Two panels side by side, each width x height px; title names the detector. An empty curve
// gives the two empty axes.
cv::Mat detector_curve_picture(const std::vector<CurvePoint>& curve, const std::string& title,
                               int width = 640, int height = 480);

}  // namespace omni
