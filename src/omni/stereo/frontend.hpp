#pragma once
// The stereo front end of one frame: fisheye pair -> multi-channel rectification -> disparity per
// channel -> one merged vehicle-frame point cloud (what the DEM and the detectors consume).
#include <functional>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "omni/camera/rig.hpp"
#include "omni/core/options.hpp"
#include "omni/rectify/rectifier.hpp"
#include "omni/stereo/matcher.hpp"
#include "omni/stereo/photometric_refine.hpp"
#include "omni/stereo/point_cloud.hpp"
#include "omni/stereo/subpixel_filter.hpp"

namespace omni {

struct CloudOptions {
  double min_disparity_px = 1.0;  // px, smaller disparities (far, uncertain points) are dropped
  double max_range_m = 25.0;      // m, from the left camera; 0 = no limit
  double min_confidence = 0.0;    // [0, 1], matcher confidence below this is dropped
  int step_px = 1;                // px, take every step-th pixel in u and v, [1, 16]
  // Points within this of the ego body's box are the body itself (its edges, mismatched at the
  // mask's border), not obstacles beside it.
  double body_margin_m = 0.15;    // m, [0, 1]

  template <class V>
  void visit(V& v) {
    v("min_disparity_px", min_disparity_px, "px, > 0");
    v("max_range_m", max_range_m, "m, 0 = no limit");
    v("min_confidence", min_confidence, "[0, 1]");
    v("step_px", step_px, "px, [1, 16]");
    v("body_margin_m", body_margin_m, "m, [0, 1], around the ego body's box");
  }
  void check() const {
    require(min_disparity_px > 0, "min_disparity_px", "a positive disparity");
    require(max_range_m >= 0, "max_range_m", ">= 0 (0 = no limit)");
    require(min_confidence >= 0 && min_confidence <= 1, "min_confidence", "[0, 1]");
    require(step_px >= 1 && step_px <= 16, "step_px", "an integer in [1, 16]");
    require(body_margin_m >= 0 && body_margin_m <= 1, "body_margin_m", "metres in [0, 1]");
  }
};

// The matcher defaults for rectified fisheye channels (warehouse-basic, 12 frames, `omnistereo
// bench stereo-depth`; docs/stereo.md): the 9x7 centre-symmetric census copes better with the
// weakly textured, noisy floor than the Middlebury-tuned 5x5 default; a 3x3 Gaussian before the
// census and a 5x5 median after matching take out sensor noise; the sub-pixel fit on the row
// paths only is not skewed by the top-down paths where the floor's disparity changes from row to
// row (the tilted channels). Median depth error within 5 m / at 10-11 m: 1.40 % / 4.49 % with the
// previous defaults (P1 5, no prefilter, 3x3 median, fit on all paths), 1.24 % / 2.90 % with these.
// AD-census (the grey-level difference beyond 4 levels of noise, halved, up to 16, added to the
// census cost) places people and boxes better: 12 frames, 0.98 % / 2.46 % -> 0.94 % / 2.43 % with
// all post-filters; on warehouse-busy's first 60 frames the DEM's pedestrian recall / precision
// 0.883 / 0.815 -> 0.918 / 0.840 (docs/stereo.md).
inline MatcherOptions frontend_matcher_defaults() {
  MatcherOptions m;
  m.sgm.census = "cs9x7";
  m.sgm.p1 = 8;
  m.sgm.prefilter = 3;
  m.sgm.median = 5;
  m.sgm.subpixel_costs = "rows";
  m.sgm.ad_cap = 16;
  m.sgm.ad_shift = 1;
  m.sgm.ad_dead_zone = 4;
  return m;
}

// The SGM backend's search range per channel row. The floor is the farthest surface a channel
// row sees (all rows look below the horizon on the forklift rig), and its disparity is the same
// along a row (the floor is parallel to the baseline): row v searches size_px disparities from
// the floor's, less floor_margin_px, instead of all of [0, max_disparity). 32 of 64 halve the
// aggregation's work; the nearest surface then found in the nadir channel is 1.61 m from the
// cameras (2.9 m high objects under a 4.5 m rig; docs/stereo.md has the GT disparities of three
// simulated clips: all within the floor's + 24 px, which every window covers). The margin, 6 px,
// also keeps candidates below the floor (impossible, so a pixel that matches them about as well
// is ambiguous and fails the uniqueness and left-right checks): with 2 px, more of the far
// band's ambiguous pixels passed (warehouse-basic 10-11 m: 2.50 % instead of 2.46 %, 2.49 % with
// 6 px). The OpenCV backend ignores it.
struct DisparityWindowOptions {
  // px, disparities a row, a multiple of 16 (of 32 for the AVX2 kernels); 0 or max_disparity and
  // more: the whole range
  int size_px = 32;
  double floor_margin_px = 6.0;  // px, [0, 16], the window starts this far below the floor's
  // px, [0, floor_margin_px]: disparities this far below the floor's or more (farther than the
  // floor: mismatches, drawn to the window's lowest candidates) are made invalid.
  double below_floor_px = 2.0;

  template <class V>
  void visit(V& v) {
    v("size_px", size_px, "px, multiple of 16; 0 or >= max_disparity: the whole range");
    v("floor_margin_px", floor_margin_px, "px, [0, 16], window start below the floor's disparity");
    v("below_floor_px", below_floor_px, "px, [0, floor_margin_px], invalid this far below the floor");
  }
  void check() const {
    require(size_px >= 0 && size_px % 16 == 0, "size_px", "0 or a multiple of 16");
    require(floor_margin_px >= 0 && floor_margin_px <= 16, "floor_margin_px", "[0, 16] px");
    require(below_floor_px >= 0 && below_floor_px <= floor_margin_px, "below_floor_px",
            "[0, floor_margin_px] px");
  }
};

// First disparity of each row's search window (DisparityWindowOptions) for one channel: the
// floor's smallest disparity on the row less the margin, rounded down, clamped to [0,
// max_disparity - size]; 0 on rows with a ray at or above the horizon.
std::vector<int> floor_disparity_windows(const RectifiedChannel& channel,
                                         const DisparityWindowOptions& options, int max_disparity);
// The floor's smallest disparity on each row of a channel (0 on rows with a ray at or above the
// horizon).
std::vector<double> floor_row_disparities(const RectifiedChannel& channel);

struct StereoFrontendOptions {
  RectifyOptions rectify;
  MatcherOptions matcher = frontend_matcher_defaults();
  DisparityWindowOptions disparity_window;
  // Sub-pixel post-filters, in this order after the matcher's own filters: the edge-aware 5x5
  // mean takes out matching noise, the photometric step the census fit's lock towards whole
  // pixels (warehouse-basic, 12 frames: 1.24 % median depth error within 5 m without either,
  // 1.16 % with the mean, 1.10 % with the step, 0.98 % with both; docs/stereo.md).
  SubpixelFilterOptions subpixel_filter;
  PhotometricRefineOptions photometric_refine;
  CloudOptions cloud;

  template <class V>
  void visit(V& v) {
    v("rectify", rectify);
    v("matcher", matcher);
    v("disparity_window", disparity_window);
    v("subpixel_filter", subpixel_filter);
    v("photometric_refine", photometric_refine);
    v("cloud", cloud);
  }
  void check() const {}
};

struct StereoFrontendTiming {
  double rectify_ms = 0, match_ms = 0, cloud_ms = 0;
};

class StereoFrontend {
 public:
  // Precomputes the remap tables (throws omni::Error for bad options).
  StereoFrontend(const Rig& rig, const StereoFrontendOptions& options = {});
  ~StereoFrontend();

  // Rectifies all channels, matches each, and fills the merged vehicle-frame cloud: pixels that
  // see the ego body or fall outside either fisheye are dropped, and each point comes from the
  // one channel that owns its viewing direction (no double counting where channels overlap).
  // Images: CV_8UC1 of the rig's image size (else omni::Error).
  // With weak, the matches below cloud.min_confidence (down to weak_min_confidence) go there
  // instead of being dropped.
  void process(const cv::Mat& left_fisheye, const cv::Mat& right_fisheye, PointCloud& cloud,
               StereoFrontendTiming* timing = nullptr, PointCloud* weak = nullptr,
               double weak_min_confidence = 0.0);

  const StereoFrontendOptions& options() const { return options_; }
  const Rig& rig() const { return rectifier_.rig(); }
  const MultiChannelRectifier& rectifier() const { return rectifier_; }
  std::size_t num_channels() const { return rectifier_.size(); }
  const RectifiedChannel& channel(std::size_t k) const { return rectifier_.channels().at(k); }
  // Of the last processed frame: rectified images, disparities (CV_32FC1, +inf invalid) and
  // confidences (CV_32FC1) per channel.
  const cv::Mat& rectified(std::size_t k, Side side) const {
    return side == Side::kLeft ? left_rect_.at(k) : right_rect_.at(k);
  }
  const cv::Mat& disparity(std::size_t k) const { return disparity_.at(k); }
  const cv::Mat& confidence(std::size_t k) const { return confidence_.at(k); }
  MatchStats match_stats(std::size_t k) const { return matchers_.at(k)->stats(); }

 private:
  void finish_sgm();
  // fn(k, row_begin, row_end, block) for every row block of every channel, in parallel.
  void for_each_row_block(const std::function<void(std::size_t, int, int, std::size_t)>& fn) const;
  void post_filter();  // the sub-pixel post-filters
  void invalidate_below_floor();  // with disparity windows: farther than the floor
  // Where the matcher writes channel k's disparities: straight into disparity_ without a
  // sub-pixel filter, else into matched_ for the filter to read.
  cv::Mat& matcher_output(std::size_t k) {
    return options_.subpixel_filter.radius > 0 ? matched_[k] : disparity_[k];
  }
  void build_cloud(std::size_t k, std::vector<CloudPoint>& out, std::vector<CloudPoint>* weak,
                   double weak_min_confidence) const;

  StereoFrontendOptions options_;
  MultiChannelRectifier rectifier_;
  std::vector<std::unique_ptr<StereoMatcher>> matchers_;
  std::vector<cv::Mat> left_rect_, right_rect_, matched_, disparity_, confidence_;
  std::vector<SubpixelFilterScratch> filter_scratch_;  // one per row block
  std::vector<PhotometricRefiner> refiners_;
  std::vector<std::vector<CloudPoint>> channel_points_, channel_weak_points_;
  std::vector<std::vector<float>> below_floor_;  // per channel and row: the gate, empty = none
};

// Disparity map of one channel -> vehicle-frame points (rows outside the channel's own range and
// invalid-mask pixels skipped). Appends to out; with weak, the points whose confidence lies in
// [weak_min_confidence, options.min_confidence) are appended there instead of being dropped.
void disparity_to_points(const RectifiedChannel& channel, std::uint8_t channel_index,
                         const cv::Mat& disparity, const cv::Mat& confidence,
                         const CloudOptions& options, const EgoBody& body,
                         std::vector<CloudPoint>& out, std::vector<CloudPoint>* weak = nullptr,
                         double weak_min_confidence = 0.0);

// Binary little-endian PLY with x y z (float, m), confidence (float), channel (uchar), u v
// (ushort). Throws omni::Error naming the path when it cannot be written.
void write_ply(const std::string& path, const PointCloud& cloud);

}  // namespace omni
