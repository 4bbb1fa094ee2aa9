#pragma once
// Plots for reports and benchmarks, drawn with OpenCV: grouped bar charts over categories (one
// bar a series) and line plots of (x, y) series, with axes, ticks, a title and a legend.
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace omni {

struct PlotSeries {
  std::string name;
  std::vector<double> values;  // bar chart: one per category; line plot: y per x (NaN: a gap)
  cv::Scalar color;            // BGR
};

struct PlotOptions {
  std::string title, x_label, y_label;
  double y_min = 0, y_max = 1;    // value range of the y axis
  int width = 1000, height = 480;  // px
};

// One group of bars a category, one bar a series; NaN values leave the bar out and say "n/a".
cv::Mat bar_chart(const std::vector<std::string>& categories, const std::vector<PlotSeries>& series,
                  const PlotOptions& options);

// Each series' values over the shared x, joined by lines with a dot at each point.
cv::Mat line_plot(const std::vector<double>& x, const std::vector<PlotSeries>& series,
                  const PlotOptions& options, double x_min, double x_max);

// A colour for series i of a plot: distinct, readable on white.
cv::Scalar plot_color(std::size_t i);

}  // namespace omni
