#include "omni/viz/plot.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace omni {
namespace {

// The tallest bar reaches the top of the plot area in its series' colour; a NaN draws no bar.
TEST(Plot, BarsAreAsTallAsTheirValues) {
  PlotOptions o;
  o.width = 400;
  o.height = 300;
  const cv::Scalar blue(255, 0, 0), red(0, 0, 255);
  const cv::Mat img = bar_chart({"a", "b"}, {{"one", {1.0, 0.5}, blue}, {"two", {NAN, 0.0}, red}}, o);
  ASSERT_EQ(img.size(), cv::Size(400, 300));
  // Plot area: x from 70 to 380, y from 50 (value 1) to 210 (value 0). Group "a", series "one":
  // x in [70 + 15.5, 70 + 15.5 + 62), full height.
  EXPECT_EQ(img.at<cv::Vec3b>(60, 110), cv::Vec3b(255, 0, 0));
  EXPECT_EQ(img.at<cv::Vec3b>(200, 110), cv::Vec3b(255, 0, 0));
  // Group "a", series "two" is NaN: no red anywhere in its slot.
  for (int y = 52; y < 205; ++y) EXPECT_NE(img.at<cv::Vec3b>(y, 170), cv::Vec3b(0, 0, 255)) << y;
  // Group "b", series "one" at 0.5: coloured below mid-height only.
  EXPECT_EQ(img.at<cv::Vec3b>(190, 265), cv::Vec3b(255, 0, 0));
  EXPECT_NE(img.at<cv::Vec3b>(100, 265), cv::Vec3b(255, 0, 0));
}

TEST(Plot, LinesPassThroughTheirPoints) {
  PlotOptions o;
  o.width = 400;
  o.height = 300;
  const cv::Scalar green(0, 255, 0);
  const cv::Mat img = line_plot({0.0, 1.0}, {{"g", {0.0, 1.0}, green}}, o, 0.0, 1.0);
  // From the bottom-left (70, 210) to the top-right (380, 50) corner of the plot area: green at
  // the middle (225, 130), none far off the line.
  auto green_near = [&](int x, int y) {
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        const cv::Vec3b p = img.at<cv::Vec3b>(y + dy, x + dx);
        if (p[1] > 200 && p[0] < 100 && p[2] < 100) return true;
      }
    return false;
  };
  EXPECT_TRUE(green_near(225, 130));
  EXPECT_FALSE(green_near(100, 60));
}

}  // namespace
}  // namespace omni
