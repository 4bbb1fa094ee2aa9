#pragma once
// Greedy non-maximum suppression of scored 2D boxes (Dollár's bbNms "max" mode): boxes are taken
// in decreasing score; each suppresses the later boxes that overlap it by more than the
// threshold. Overlap is either the intersection over the union ("iou") or the intersection over
// the smaller box's area ("min", Dollár's ovrDnm = 'min', which also removes a small box inside
// a bigger one, useful across scales). "none" keeps every box.
#include <string>
#include <vector>

#include "omni/core/options.hpp"

namespace omni {

// An axis-aligned box, px: [x0, x1] x [y0, y1] (edges, x0 <= x1, y0 <= y1), with a score.
struct ScoredBox {
  double x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  double score = 0;
  int scale_index = 0;  // which scan scale produced it (WindowDetectorOptions::scales)
  double area() const { return (x1 - x0) * (y1 - y0); }
  double cx() const { return 0.5 * (x0 + x1); }
  double cy() const { return 0.5 * (y0 + y1); }
};

struct NmsOptions {
  std::string overlap = "min";  // "iou", "min" or "none"
  double threshold = 0.65;      // (0, 1]: suppress when the overlap exceeds it

  template <class V>
  void visit(V& v) {
    v("overlap", overlap, "iou | min (intersection / smaller area) | none");
    v("threshold", threshold, "(0, 1], suppress above this overlap");
  }
  void check() const;
};

// Overlap of two boxes by the named measure ("iou" or "min"); 0 for disjoint boxes.
double box_overlap(const ScoredBox& a, const ScoredBox& b, const std::string& measure);

// Keeps the local maxima, in place, in decreasing score (ties: the earlier box first). Quadratic
// in the number of boxes that pass the detector's threshold (tens a frame).
void non_maximum_suppression(std::vector<ScoredBox>& boxes, const NmsOptions& options);

}  // namespace omni
