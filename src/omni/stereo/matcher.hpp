#pragma once
// Dense stereo matching on a rectified pair: the backend interface and its options. Two
// backends: our SGM (sgm.hpp) and OpenCV's StereoSGBM (the matcher most users would pick instead).
#include <memory>
#include <opencv2/core.hpp>
#include <string>

#include "omni/core/options.hpp"

namespace omni {

// Disparity maps are CV_32FC1, in pixels (x_left - x_right); invalid pixels hold +infinity.
bool is_valid_disparity(float d);

struct SgmOptions {
  int max_disparity = 64;      // px, disparities [0, max_disparity), multiple of 16 in [16, 1024]
  std::string census = "5x5";  // census window: "5x5" (24 bits) or "cs9x7" (centre-symmetric, 31)
  // Directions: 3 (L-R, R-L, T-B), 4 (+ top-left diagonal), 5 (+ both top diagonals; one
  // top-down pass) or 8 (two passes over a stored cost sum).
  int paths = 4;
  int p1 = 8;   // penalty for a disparity change of 1, in census bits, [1, 100]
  int p2 = 72;  // penalty for a larger change, in census bits, (p1, 220]
  // Intensity-adaptive P2: p2 / (1 + |I(p) - I(p - r)| / p2_gamma), never below p1 + 1;
  // 0 disables adaptation. Grey levels.
  double p2_gamma = 24.0;
  int uniqueness_percent = 5;  // best cost must beat all others (d beyond +-1) by this %, [0, 100)
  int lr_max_diff = 1;         // px, left-right consistency tolerance; -1 disables the check
  int speckle_window = 100;    // px, blobs smaller than this are removed; 0 disables
  double speckle_range = 2.0;  // px, disparity step that separates blobs, > 0
  bool subpixel = true;        // sub-pixel refinement on the aggregated costs
  std::string subpixel_fit = "equiangular";  // "equiangular" (V-shaped) or "parabola"
  // Costs the sub-pixel fit uses: "all" (the sum over all paths) or "rows" (L-R + R-L only,
  // unskewed by the top-down paths on surfaces slanted across the rows; not with 8 paths).
  std::string subpixel_costs = "all";
  int median = 3;                            // median filter on the disparity: 0 (off), 3 or 5
  // Gaussian smoothing of both images before the census, against sensor noise: 0 (off) or 3
  // (3x3, sigma 0.8).
  int prefilter = 0;
  // AD-census: the two pixels' absolute grey-level difference (after the prefilter), less
  // ad_dead_zone, divided by 2^ad_shift and capped at ad_cap, is added to the census cost (0 =
  // census only). The census keeps only the signs of grey-level differences over its window,
  // which are noise on a surface nearly flat in grey (a jacket, a carton's side); the size of the
  // pixels' difference still says where they match (docs/stereo.md).
  int ad_cap = 0;        // cost units (census bits), [0, 32]
  int ad_shift = 2;      // [0, 4]
  int ad_dead_zone = 0;  // grey levels, [0, 32]: differences up to this (noise) add nothing

  template <class V>
  void visit(V& v) {
    v("max_disparity", max_disparity, "px, multiple of 16 in [16, 1024]");
    v("census", census, "cs9x7 or 5x5");
    v("paths", paths, "3, 4, 5 or 8");
    v("p1", p1, "census bits, [1, 100]");
    v("p2", p2, "census bits, (p1, 220]");
    v("p2_gamma", p2_gamma, "grey levels, intensity adaptation of p2, 0 = off");
    v("uniqueness_percent", uniqueness_percent, "%, [0, 100)");
    v("lr_max_diff", lr_max_diff, "px, -1 = no left-right check");
    v("speckle_window", speckle_window, "px, 0 = no speckle filter");
    v("speckle_range", speckle_range, "px");
    v("subpixel", subpixel, "sub-pixel refinement");
    v("subpixel_fit", subpixel_fit, "equiangular or parabola");
    v("subpixel_costs", subpixel_costs, "all or rows (row paths only)");
    v("median", median, "median filter size, 0, 3 or 5");
    v("prefilter", prefilter, "Gaussian before the census: 0 (off) or 3 (3x3)");
    v("ad_cap", ad_cap, "census bits, [0, 32], AD term's cap, 0 = census only");
    v("ad_shift", ad_shift, "[0, 4], AD term = |difference| / 2^ad_shift");
    v("ad_dead_zone", ad_dead_zone, "grey levels, [0, 32], subtracted from |difference| first");
  }
  // The largest matching cost of one pixel and disparity: census bits plus the AD term.
  int max_cost() const { return (census == "cs9x7" ? 31 : 24) + ad_cap; }
  void check() const;
};

// OpenCV cv::StereoSGBM; P1/P2 = p1_scale/p2_scale * block_size^2 as in OpenCV's samples.
struct OpenCvSgbmOptions {
  int max_disparity = 64;       // px, multiple of 16
  int block_size = 5;           // px, odd, [1, 11]
  int p1_scale = 8;             // P1 = p1_scale * block_size^2
  int p2_scale = 32;            // P2 = p2_scale * block_size^2, > p1_scale
  int uniqueness_percent = 10;  // %
  int lr_max_diff = 1;          // px, -1 disables
  int speckle_window = 100;     // px, 0 disables
  int speckle_range = 2;        // px
  int pre_filter_cap = 63;      // [1, 63]
  std::string mode = "3way";    // "3way", "sgbm" (5 paths) or "hh" (8 paths, full-size buffers)

  template <class V>
  void visit(V& v) {
    v("max_disparity", max_disparity, "px, multiple of 16");
    v("block_size", block_size, "px, odd in [1, 11]");
    v("p1_scale", p1_scale, "P1 = p1_scale * block_size^2");
    v("p2_scale", p2_scale, "P2 = p2_scale * block_size^2");
    v("uniqueness_percent", uniqueness_percent, "%");
    v("lr_max_diff", lr_max_diff, "px, -1 = off");
    v("speckle_window", speckle_window, "px, 0 = off");
    v("speckle_range", speckle_range, "px");
    v("pre_filter_cap", pre_filter_cap, "[1, 63]");
    v("mode", mode, "3way, sgbm or hh");
  }
  void check() const;
};

struct MatcherOptions {
  std::string backend = "sgm";  // "sgm" or "opencv"
  SgmOptions sgm;
  OpenCvSgbmOptions opencv;

  template <class V>
  void visit(V& v) {
    v("backend", backend, "sgm or opencv");
    v("sgm", sgm);
    v("opencv", opencv);
  }
  void check() const;
  int max_disparity() const {
    return backend == "opencv" ? opencv.max_disparity : sgm.max_disparity;
  }
  void set_max_disparity(int d) { sgm.max_disparity = opencv.max_disparity = d; }
};

// The "dense" profile: each backend's best bad-2 on the Middlebury pairs (which count invalid
// pixels as bad, so every matcher scores best with its invalidation filters off): SGM without
// uniqueness test, left-right check and speckle filter; OpenCV with the best of a grid over block
// size, P1/P2 scales, uniqueness, speckle filter and pre-filter cap (docs/stereo.md).
inline MatcherOptions dense_matcher_options() {
  MatcherOptions o;
  o.sgm.uniqueness_percent = 0;
  o.sgm.lr_max_diff = -1;
  o.sgm.speckle_window = 0;
  o.opencv.block_size = 3;
  o.opencv.p1_scale = 8;
  o.opencv.p2_scale = 64;
  o.opencv.uniqueness_percent = 0;
  o.opencv.speckle_window = 0;
  o.opencv.pre_filter_cap = 15;
  return o;
}

// What the last compute() decided, for reports (e.g. the left-right consistency rate).
struct MatchStats {
  std::size_t candidates = 0;     // pixels with a winning disparity before the left-right check
  std::size_t lr_consistent = 0;  // of those, the ones the left-right check kept
  double lr_consistency() const {
    return candidates ? double(lr_consistent) / double(candidates) : 0.0;
  }
};

class StereoMatcher {
 public:
  virtual ~StereoMatcher() = default;
  virtual std::string name() const = 0;
  virtual int max_disparity() const = 0;
  // left/right: rectified CV_8UC1 images of the same size (else omni::Error naming
  // "left_image"/"right_image"). disparity: CV_32FC1, +inf where invalid. confidence (optional):
  // CV_32FC1 in [0, 1], 0 where invalid. Buffers are reused across calls of the same size.
  virtual void compute(const cv::Mat& left, const cv::Mat& right, cv::Mat& disparity,
                       cv::Mat* confidence = nullptr) = 0;
  // Of the last compute(); zeros where a backend does not report them.
  virtual MatchStats stats() const { return {}; }
};

std::unique_ptr<StereoMatcher> make_matcher(const MatcherOptions& options);

// Checks a rectified pair for compute(): non-empty, 8-bit single channel, same size, at least
// max_disparity + 1 columns.
void check_stereo_pair(const cv::Mat& left, const cv::Mat& right, int max_disparity);

}  // namespace omni
