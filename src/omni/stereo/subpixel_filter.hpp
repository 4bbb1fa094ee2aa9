#pragma once
// Edge-aware smoothing of a disparity map's sub-pixel noise, after the median.
//
// Why: on the weakly textured floor the matcher's sub-pixel estimates scatter by ~0.15 px around
// the true disparity without a bias (docs/stereo.md); at the 14 px the floor has under the rig
// that alone is ~1 % of range. Each valid pixel becomes a mean over its (2r+1)^2 window, in two
// separable passes: along each row, the neighbours within `tolerance_px` of that row's pixel in
// the centre's column; then, over the rows, those row means (weighted by their counts) whose
// pixel in the centre's column is within the tolerance of the centre. The mean of a plane's
// disparities over a symmetric window is its centre's, so planes (slanted ones too) keep their
// place, and pixels across a depth edge (a larger step than the tolerance) are not mixed in; the
// two passes cost 2 (2r+1) comparisons a pixel instead of (2r+1)^2 for the exact window (same
// depth figures on three clips, docs/stereo.md). Invalid pixels (+inf) stay invalid and never
// enter a mean; the set of valid pixels is unchanged.
#include <opencv2/core.hpp>

#include "omni/core/options.hpp"

namespace omni {

struct SubpixelFilterOptions {
  int radius = 2;             // px, window (2 radius + 1)^2: 0 (off), 1 (3x3) or 2 (5x5)
  double tolerance_px = 1.0;  // px, neighbours within this of the centre's disparity, (0, 8]

  template <class V>
  void visit(V& v) {
    v("radius", radius, "px, 0 (off), 1 (3x3) or 2 (5x5)");
    v("tolerance_px", tolerance_px, "px, (0, 8], neighbours nearer the centre's disparity count");
  }
  void check() const {
    require(radius >= 0 && radius <= 2, "radius", "0, 1 or 2");
    require(tolerance_px > 0 && tolerance_px <= 8, "tolerance_px", "a disparity in (0, 8] px");
  }
};

// Buffers of one call, kept by the caller so that frames reuse them (one per parallel task).
struct SubpixelFilterScratch {
  cv::Mat row_sum, row_count;  // each row's horizontal pass
};

// Rows [row_begin, row_end) of `out` from `in` (CV_32FC1, +inf invalid; out must be another
// buffer of the same size, allocated by the caller). Row blocks may run in parallel, each with
// its own scratch; the result does not depend on the blocks. Windows are clipped at the image
// borders.
void smooth_subpixel_rows(const cv::Mat& in, cv::Mat& out, int row_begin, int row_end,
                          const SubpixelFilterOptions& options, SubpixelFilterScratch& scratch);

namespace subpixel_detail {
// The passes run with AVX2 where the CPU has it (the same bits as SSE); false forces SSE (tests).
void set_use_avx2(bool on);
}  // namespace subpixel_detail

}  // namespace omni
