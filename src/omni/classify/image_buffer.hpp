#pragma once
// Per-image scratch buffers that stop allocating once the largest image has been seen.
#include <algorithm>
#include <opencv2/core.hpp>

namespace omni {

// The size view (top-left) of buffer, which grows (is reallocated) only when it is too small or
// of another type. OpenCV writes into a view of the right size and type without reallocating.
inline cv::Mat image_view(cv::Mat& buffer, const cv::Size& size, int type) {
  if (buffer.type() != type || buffer.cols < size.width || buffer.rows < size.height) {
    const bool same = buffer.type() == type;
    buffer.create(std::max(size.height, same ? buffer.rows : 0),
                  std::max(size.width, same ? buffer.cols : 0), type);
  }
  return buffer(cv::Rect(0, 0, size.width, size.height));
}

}  // namespace omni
