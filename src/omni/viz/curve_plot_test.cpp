#include "omni/viz/curve_plot.hpp"

#include <gtest/gtest.h>

#include "omni/viz/plot.hpp"

namespace omni {
namespace {

CurvePoint point(double t, std::int64_t tp, std::int64_t fp, std::int64_t fn) {
  CurvePoint c;
  c.threshold = t;
  c.counts.tp = tp;
  c.counts.fp = fp;
  c.counts.fn = fn;
  return c;
}

cv::Vec3b bgr(const cv::Scalar& s) { return cv::Vec3b(uchar(s[0]), uchar(s[1]), uchar(s[2])); }

// Each panel's dot sits where its recall and precision put it: the plot area of a 640 x 480
// panel runs x 70-620 and y 50 (1) - 390 (0).
TEST(CurvePlot, PointsSitAtTheirRecallAndPrecision) {
  // Threshold 10: recall 0.5, precision 0.5; threshold 20: recall 0.25, precision 1.
  const cv::Mat img =
      detector_curve_picture({point(10, 2, 2, 2), point(20, 1, 0, 3)}, "Sliding Window");
  ASSERT_EQ(img.size(), cv::Size(1280, 480));
  // Left panel: (recall 0.5, precision 0.5) and (0.25, 1.0).
  EXPECT_EQ(img.at<cv::Vec3b>(220, 70 + 275), bgr(plot_color(0)));
  EXPECT_EQ(img.at<cv::Vec3b>(52, 70 + 137), bgr(plot_color(0)));
  // Right panel (x from 640): the thresholds span the x axis, 10 at its left, 20 at its right;
  // precision (colour 1) at 1.0 at threshold 20, recall (colour 0) at 0.25 there; at threshold 10
  // both are 0.5, precision drawn last.
  EXPECT_EQ(img.at<cv::Vec3b>(52, 640 + 618), bgr(plot_color(1)));
  EXPECT_EQ(img.at<cv::Vec3b>(305, 640 + 618), bgr(plot_color(0)));
  EXPECT_EQ(img.at<cv::Vec3b>(220, 640 + 72), bgr(plot_color(1)));
}

TEST(CurvePlot, AnEmptyCurveDrawsTheAxes) {
  const cv::Mat img = detector_curve_picture({}, "Sliding Window", 320, 240);
  EXPECT_EQ(img.size(), cv::Size(640, 240));
}

}  // namespace
}  // namespace omni
