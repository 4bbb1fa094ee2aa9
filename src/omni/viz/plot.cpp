#include "omni/viz/plot.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <opencv2/imgproc.hpp>

namespace omni {
namespace {

constexpr int kLeft = 70, kRight = 20, kTop = 50, kBottom = 90;  // margins, px
const cv::Scalar kInk(40, 40, 40), kGrid(225, 225, 225), kWhite(255, 255, 255);

void text(cv::Mat& img, const std::string& s, cv::Point at, double scale, const cv::Scalar& c,
          int anchor = 0) {  // anchor: 0 left, 1 centre, 2 right
  int base = 0;
  const cv::Size sz = cv::getTextSize(s, cv::FONT_HERSHEY_SIMPLEX, scale, 1, &base);
  at.x -= anchor * sz.width / 2;
  cv::putText(img, s, at, cv::FONT_HERSHEY_SIMPLEX, scale, c, 1, cv::LINE_AA);
}

// The frame, the y grid and labels, the title; returns the plot area.
cv::Rect axes(cv::Mat& img, const PlotOptions& o) {
  img = cv::Mat(o.height, o.width, CV_8UC3, kWhite);
  const cv::Rect area(kLeft, kTop, o.width - kLeft - kRight, o.height - kTop - kBottom);
  for (int i = 0; i <= 5; ++i) {
    const double v = o.y_min + (o.y_max - o.y_min) * i / 5;
    const int y = area.y + area.height - int(std::lround(area.height * double(i) / 5));
    cv::line(img, {area.x, y}, {area.x + area.width, y}, kGrid, 1);
    text(img, fmt::format("{:.2f}", v), {area.x - 8, y + 5}, 0.45, kInk, 2);
  }
  cv::rectangle(img, area, kInk, 1);
  text(img, o.title, {o.width / 2, 30}, 0.65, kInk, 1);
  if (!o.y_label.empty()) text(img, o.y_label, {8, kTop - 12}, 0.45, kInk);
  if (!o.x_label.empty()) text(img, o.x_label, {area.x + area.width / 2, o.height - 38}, 0.5, kInk, 1);
  return area;
}

void legend(cv::Mat& img, const std::vector<PlotSeries>& series, int y) {
  int x = kLeft;
  for (const PlotSeries& s : series) {
    cv::rectangle(img, cv::Rect(x, y - 10, 14, 12), s.color, cv::FILLED);
    text(img, s.name, {x + 20, y}, 0.45, kInk);
    int base = 0;
    x += 40 + cv::getTextSize(s.name, cv::FONT_HERSHEY_SIMPLEX, 0.45, 1, &base).width;
  }
}

int y_px(const cv::Rect& area, const PlotOptions& o, double v) {
  const double t = std::clamp((v - o.y_min) / (o.y_max - o.y_min), 0.0, 1.0);
  return area.y + area.height - int(std::lround(t * area.height));
}

}  // namespace

cv::Scalar plot_color(std::size_t i) {
  static const cv::Scalar kColors[] = {{180, 119, 31}, {14, 127, 255}, {44, 160, 44},
                                       {40, 39, 214},  {189, 103, 148}, {75, 86, 140},
                                       {194, 119, 227}, {127, 127, 127}};
  return kColors[i % (sizeof(kColors) / sizeof(kColors[0]))];
}

cv::Mat bar_chart(const std::vector<std::string>& categories, const std::vector<PlotSeries>& series,
                  const PlotOptions& o) {
  cv::Mat img;
  const cv::Rect area = axes(img, o);
  const int groups = std::max<int>(1, int(categories.size()));
  const double group_w = double(area.width) / groups;
  const double bar_w = 0.8 * group_w / double(std::max<std::size_t>(1, series.size()));
  for (int g = 0; g < int(categories.size()); ++g) {
    const double x0 = area.x + g * group_w + 0.1 * group_w;
    for (std::size_t s = 0; s < series.size(); ++s) {
      const double v = g < int(series[s].values.size()) ? series[s].values[std::size_t(g)] : NAN;
      const int xa = int(std::lround(x0 + double(s) * bar_w)), xb = int(std::lround(x0 + double(s + 1) * bar_w)) - 1;
      if (std::isnan(v)) {
        text(img, "n/a", {(xa + xb) / 2, area.y + area.height - 4}, 0.3, kInk, 1);
        continue;
      }
      // At least 2 px, so a zero shows as a bar rather than as nothing.
      const int top = std::min(y_px(area, o, v), area.y + area.height - 2);
      cv::rectangle(img, cv::Point(xa, top), cv::Point(xb, area.y + area.height), series[s].color, cv::FILLED);
    }
    text(img, categories[std::size_t(g)], {int(area.x + (g + 0.5) * group_w), area.y + area.height + 18}, 0.42,
         kInk, 1);
  }
  legend(img, series, o.height - 12);
  return img;
}

cv::Mat line_plot(const std::vector<double>& x, const std::vector<PlotSeries>& series,
                  const PlotOptions& o, double x_min, double x_max) {
  cv::Mat img;
  const cv::Rect area = axes(img, o);
  auto x_px = [&](double v) {
    const double t = std::clamp((v - x_min) / (x_max - x_min), 0.0, 1.0);
    return area.x + int(std::lround(t * area.width));
  };
  for (int i = 0; i <= 5; ++i) {
    const double v = x_min + (x_max - x_min) * i / 5;
    text(img, fmt::format("{:.2f}", v), {x_px(v), area.y + area.height + 18}, 0.42, kInk, 1);
  }
  for (const PlotSeries& s : series) {
    cv::Point prev(-1, -1);
    for (std::size_t i = 0; i < x.size() && i < s.values.size(); ++i) {
      if (std::isnan(s.values[i]) || std::isnan(x[i])) {
        prev = {-1, -1};
        continue;
      }
      const cv::Point p(x_px(x[i]), y_px(area, o, s.values[i]));
      if (prev.x >= 0) cv::line(img, prev, p, s.color, 2, cv::LINE_AA);
      cv::circle(img, p, 3, s.color, cv::FILLED, cv::LINE_AA);
      prev = p;
    }
  }
  legend(img, series, o.height - 12);
  return img;
}

}  // namespace omni
