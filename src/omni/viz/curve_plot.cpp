#include "omni/viz/curve_plot.hpp"

#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>

#include "omni/viz/plot.hpp"

namespace omni {

cv::Mat detector_curve_picture(const std::vector<CurvePoint>& curve, const std::string& title,
                               int width, int height) {
  std::vector<double> thresholds, recall, precision;
  for (const CurvePoint& c : curve) {
    thresholds.push_back(c.threshold);
    recall.push_back(c.counts.recall());
    precision.push_back(c.counts.precision());
  }
  PlotOptions o;
  o.width = width;
  o.height = height;
  o.y_min = 0;
  o.y_max = 1;
  o.title = title + ": precision against recall";
  o.x_label = "recall";
  o.y_label = "precision";
  const cv::Mat pr = line_plot(recall, {{"one point a threshold", precision, plot_color(0)}}, o, 0, 1);
  o.title = title + ": over the detector threshold";
  o.x_label = "threshold (model score)";
  o.y_label = "fraction";
  double lo = 0, hi = 1;
  if (!thresholds.empty()) {
    lo = thresholds.front();
    hi = std::max(thresholds.back(), lo + 1);
  }
  const cv::Mat over = line_plot(
      thresholds, {{"recall", recall, plot_color(0)}, {"precision", precision, plot_color(1)}}, o,
      lo, hi);
  cv::Mat out;
  cv::hconcat(pr, over, out);
  return out;
}

}  // namespace omni
