#include "omni/stereo/subpixel_filter.hpp"

#include <array>
#include <cmath>

#include "omni/core/error.hpp"

namespace omni {

namespace {

// The mean of the window's disparities within `tol` of the centre's (the centre among them), or
// the centre itself when it is invalid: |v - inf| is inf or NaN, never <= tol, so invalid
// centres and neighbours drop out of the comparisons without a branch. kClip: the window may
// leave the image (rows outside are null, columns outside [0, width) are skipped); the interior
// runs without the checks, which lets the compiler vectorise the loop over x.
template <int R, bool kClip>
inline float smooth_pixel(const std::array<const float*, 2 * R + 1>& rows, int x, int width,
                          float tol) {
  const float c = rows[R][x];
  float sum = 0.0f, n = 0.0f;
  for (int dy = 0; dy <= 2 * R; ++dy) {
    if (kClip && !rows[std::size_t(dy)]) continue;
    for (int dx = -R; dx <= R; ++dx) {
      if (kClip && (x + dx < 0 || x + dx >= width)) continue;
      const float v = rows[std::size_t(dy)][x + dx];
      const bool near = std::abs(v - c) <= tol;
      sum += near ? v : 0.0f;
      n += near ? 1.0f : 0.0f;
    }
  }
  return n > 0.0f ? sum / n : c;
}

template <int R>
void smooth_rows(const cv::Mat& in, cv::Mat& out, int row_begin, int row_end, float tol) {
  const int width = in.cols, height = in.rows;
  for (int y = row_begin; y < row_end; ++y) {
    std::array<const float*, 2 * R + 1> rows;
    bool inside = true;
    for (int dy = -R; dy <= R; ++dy) {
      const bool in_image = y + dy >= 0 && y + dy < height;
      rows[std::size_t(dy + R)] = in_image ? in.ptr<float>(y + dy) : nullptr;
      inside = inside && in_image;
    }
    float* o = out.ptr<float>(y);
    const int x0 = inside ? std::min(R, width) : width;
    const int x1 = inside ? std::max(x0, width - R) : width;
    for (int x = 0; x < x0; ++x) o[x] = smooth_pixel<R, true>(rows, x, width, tol);
    for (int x = x0; x < x1; ++x) o[x] = smooth_pixel<R, false>(rows, x, width, tol);
    for (int x = x1; x < width; ++x) o[x] = smooth_pixel<R, true>(rows, x, width, tol);
  }
}

}  // namespace

void smooth_subpixel_rows(const cv::Mat& in, cv::Mat& out, int row_begin, int row_end,
                          const SubpixelFilterOptions& options) {
  OMNI_CHECK(in.type() == CV_32FC1 && out.type() == CV_32FC1 && in.size() == out.size() &&
             in.data != out.data)
      << "two float disparity maps of one size";
  OMNI_CHECK(row_begin >= 0 && row_begin <= row_end && row_end <= in.rows) << "rows in the map";
  const float tol = float(options.tolerance_px);
  switch (options.radius) {
    case 0:
      in.rowRange(row_begin, row_end).copyTo(out.rowRange(row_begin, row_end));
      break;
    case 1:
      smooth_rows<1>(in, out, row_begin, row_end, tol);
      break;
    case 2:
      smooth_rows<2>(in, out, row_begin, row_end, tol);
      break;
    default:
      OMNI_CHECK(false) << "radius " << options.radius;
  }
}

}  // namespace omni
