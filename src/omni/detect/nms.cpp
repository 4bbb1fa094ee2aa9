#include "omni/detect/nms.hpp"

#include <algorithm>
#include <cmath>

namespace omni {

void NmsOptions::check() const {
  require(overlap == "iou" || overlap == "min" || overlap == "none", "overlap", "iou, min or none");
  require(threshold > 0 && threshold <= 1, "threshold", "an overlap in (0, 1]");
}

double box_overlap(const ScoredBox& a, const ScoredBox& b, const std::string& measure) {
  const double w = std::min(a.x1, b.x1) - std::max(a.x0, b.x0);
  const double h = std::min(a.y1, b.y1) - std::max(a.y0, b.y0);
  if (w <= 0 || h <= 0) return 0;
  const double inter = w * h;
  const double denom =
      measure == "min" ? std::min(a.area(), b.area()) : a.area() + b.area() - inter;
  return denom > 0 ? inter / denom : 0;
}

void non_maximum_suppression(std::vector<ScoredBox>& boxes, const NmsOptions& options) {
  std::stable_sort(boxes.begin(), boxes.end(),
                   [](const ScoredBox& a, const ScoredBox& b) { return a.score > b.score; });
  if (options.overlap == "none") return;
  // Boxes are kept in place at the front; a candidate survives when no kept box covers it.
  std::size_t kept = 0;
  for (std::size_t i = 0; i < boxes.size(); ++i) {
    bool keep = true;
    for (std::size_t k = 0; k < kept && keep; ++k)
      keep = box_overlap(boxes[k], boxes[i], options.overlap) <= options.threshold;
    if (keep) boxes[kept++] = boxes[i];
  }
  boxes.resize(kept);
}

}  // namespace omni
