#include "omni/camera/image_circle.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <opencv2/imgproc.hpp>

#include "omni/core/error.hpp"

namespace omni {

void ImageCircleFinder::add(const cv::Mat& gray8) {
  OMNI_CHECK(gray8.type() == CV_8UC1);
  if (max_.empty()) max_ = gray8.clone();
  else if (gray8.size() == max_.size()) cv::max(max_, gray8, max_);
  else return;  // the caller checks image sizes; a stray size is not part of this camera
  ++images_;
}

ImageCircle ImageCircleFinder::find() const {
  ImageCircle c;
  if (max_.empty()) return c;
  const int w = max_.cols, h = max_.rows;
  // Median brightest value in the central quarter: what "lit" means for this lens and scene.
  const cv::Mat centre = max_(cv::Rect(w * 3 / 8, h * 3 / 8, std::max(1, w / 4), std::max(1, h / 4)));
  std::vector<std::uint8_t> v(centre.begin<std::uint8_t>(), centre.end<std::uint8_t>());
  std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(v.size() / 2), v.end());
  const double level = std::max(options_.min_level, options_.lit_fraction * v[v.size() / 2]);
  cv::Mat lit;
  cv::threshold(max_, lit, level, 255, cv::THRESH_BINARY);
  // Sensor noise and specks in the dark ring: a 5x5 opening, then the largest lit component.
  cv::morphologyEx(lit, lit, cv::MORPH_OPEN, cv::getStructuringElement(cv::MORPH_ELLIPSE, {5, 5}));
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(lit, labels, stats, centroids, 8, CV_32S);
  int best = 0;
  for (int i = 1; i < n; ++i)
    if (best == 0 || stats.at<int>(i, cv::CC_STAT_AREA) > stats.at<int>(best, cv::CC_STAT_AREA)) best = i;
  if (best == 0) return c;
  // Nothing dark around the disc: the lens lights the whole frame.
  if (stats.at<int>(best, cv::CC_STAT_AREA) > 0.97 * double(w) * h) {
    c.found = true;
    c.cropped = true;
    c.centre = {centroids.at<double>(best, 0), centroids.at<double>(best, 1)};
    c.radius_px = std::hypot(w, h);
    return c;
  }
  const cv::Point2d o(centroids.at<double>(best, 0), centroids.at<double>(best, 1));
  // The rim along each ray: the last lit pixel of the component walking outwards.
  constexpr int kRays = 360;
  std::vector<cv::Point2d> rim;
  int on_border = 0;
  const double max_r = std::hypot(w, h);
  for (int k = 0; k < kRays; ++k) {
    const double a = 2 * std::numbers::pi * k / kRays, dx = std::cos(a), dy = std::sin(a);
    double last = -1;
    bool border = false;
    for (double r = 0; r < max_r; r += 0.5) {
      const int x = int(std::lround(o.x + r * dx)), y = int(std::lround(o.y + r * dy));
      if (x < 0 || y < 0 || x >= w || y >= h) {
        border = last >= r - 1.5;  // lit up to the frame's edge
        break;
      }
      if (labels.at<int>(y, x) == best) last = r;
    }
    if (last < 0) continue;
    if (border) ++on_border;
    else rim.emplace_back(o.x + last * dx, o.y + last * dy);
  }
  c.found = true;
  c.cropped = on_border > options_.cropped_fraction * kRays;
  if (rim.size() < 8) {  // the frame crops nearly all of the disc
    c.cropped = true;
    c.centre = o;
    c.radius_px = max_r;
    return c;
  }
  // Algebraic (Kasa) circle fit: x^2 + y^2 + D x + E y + F = 0, least squares.
  cv::Mat A(int(rim.size()), 3, CV_64F), b(int(rim.size()), 1, CV_64F), s;
  for (int i = 0; i < int(rim.size()); ++i) {
    A.at<double>(i, 0) = rim[std::size_t(i)].x;
    A.at<double>(i, 1) = rim[std::size_t(i)].y;
    A.at<double>(i, 2) = 1;
    b.at<double>(i) = -(rim[std::size_t(i)].x * rim[std::size_t(i)].x + rim[std::size_t(i)].y * rim[std::size_t(i)].y);
  }
  cv::solve(A, b, s, cv::DECOMP_SVD);
  c.centre = {-s.at<double>(0) / 2, -s.at<double>(1) / 2};
  c.radius_px = std::sqrt(std::max(0.0, c.centre.x * c.centre.x + c.centre.y * c.centre.y - s.at<double>(2)));
  return c;
}

}  // namespace omni
