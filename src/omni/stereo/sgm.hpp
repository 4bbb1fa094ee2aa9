#pragma once
// Semi-global matching (Hirschmueller 2008) on census costs, written for two-core CPUs.
//
// Why our own and not cv::StereoSGBM: census costs are far more robust than SGBM's
// Birchfield-Tomasi block costs on real (and fisheye-resampled) images, and a cost layout made
// for SIMD makes it faster too. Pipeline per image:
//   [3x3 Gaussian] -> census (cs9x7: 31 centre-symmetric comparisons, or 5x5) -> Hamming cost row
//   (uint8, SIMD popcount) -> path aggregation, 8-bit path costs and 16-bit sums (L-R, R-L, T-B
//   and the top diagonals in one top-down pass; 8 paths add a bottom-up pass over a stored sum)
//   -> WTA with uniqueness test, equiangular sub-pixel fit (on all paths or the row paths only),
//   right disparities from the same sums, L-R check -> speckle filter (SpeckleFilter, as
//   cv::filterSpeckles) -> optional 3x3 or 5x5 median (invalid pixels stay invalid).
// The inner loops (sgm_kernels.inl) are compiled for SSE4.1 and AVX2; AVX2 is picked at run time.
// Rows are processed in a fixed number of horizontal strips in parallel on the shared thread
// pool; each strip warms its top-down paths up over kStripOverlapRows rows above it. The strip
// count is fixed (not the thread count), so the output does not depend on the number of threads.
#include <cstdint>
#include <memory>
#include <opencv2/core.hpp>
#include <vector>

#include "omni/stereo/matcher.hpp"
#include "omni/stereo/speckle.hpp"

namespace omni {

class SgmMatcher final : public StereoMatcher {
 public:
  explicit SgmMatcher(const SgmOptions& options = {});
  ~SgmMatcher() override;
  std::string name() const override { return "sgm"; }
  int max_disparity() const override { return options_.max_disparity; }
  const SgmOptions& options() const { return options_; }
  MatchStats stats() const override { return stats_; }
  void compute(const cv::Mat& left, const cv::Mat& right, cv::Mat& disparity,
               cv::Mat* confidence = nullptr) override;

  // Rows are split into this many strips (default 2), matched in parallel; each strip's top-down
  // paths are warmed up over kStripOverlapRows rows above it.
  void set_strips(int strips);
  int strips() const { return strips_; }
  static constexpr int kStripOverlapRows = 32;

  // The aggregation and WTA kernels run with AVX2 where the CPU has it (runtime dispatch; the
  // build baseline is SSE4.1) and max_disparity is a multiple of 32. Both give the same output;
  // set_use_avx2(false) forces the SSE4.1 kernels (tests compare the two).
  static bool avx2_available();
  void set_use_avx2(bool on) { use_avx2_ = on; }

  // Per-row disparity windows: row y searches [first[y], first[y] + size) instead of
  // [0, max_disparity), so the aggregation and the WTA cost size / max_disparity of their work
  // (the front end bounds each row by the floor's disparity, docs/stereo.md). size: a multiple of
  // 16 (of 32 for the AVX2 kernels) below max_disparity; first[y] >= 0, first[y] + size <=
  // max_disparity, and neighbouring rows' first disparities differ by at most kMaxWindowStep
  // (the vertical paths read the previous row's costs shifted by that difference, into the
  // pads). Empty `first` (the default): the whole range. Takes effect on the next image.
  void set_row_windows(std::vector<int> first, int size);
  static constexpr int kMaxWindowStep = 8;

  // compute() in steps, for callers that run the strips of several images in one parallel loop
  // (StereoFrontend): begin (checks, census), every match_strip, then (8 paths only) every
  // match_strip_second_pass, then finish. left must stay alive until finish.
  void begin(const cv::Mat& left, const cv::Mat& right, bool want_confidence);
  // begin() in steps, for callers that prepare several images in one parallel loop: begin_setup
  // (checks, buffers), then begin_side(0) (left census) and begin_side(1) (right census, as
  // nibble planes), in any order or in parallel, each on the calling thread alone.
  void begin_setup(const cv::Mat& left, const cv::Mat& right, bool want_confidence);
  void begin_side(int side);
  void match_strip(int strip);
  void match_strip_second_pass(int strip);
  void finish(cv::Mat& disparity, cv::Mat* confidence);

  // finish() in steps over `tasks` blocks of rows (the output does not depend on their number):
  // finish_begin, every finish_speckle(t), finish_merge, every finish_rows(t), every
  // finish_median(t), finish_end. The tasks of one step may run in parallel.
  void finish_begin(cv::Mat& disparity, cv::Mat* confidence, int tasks);
  void finish_speckle(int task);  // speckle filter, this block's components
  void finish_merge();            // speckle filter, components across blocks
  void finish_rows(int task);     // float disparities and the median's input
  void finish_median(int task);   // median and confidence
  void finish_end();

  // The finishing steps of several matchers (the front end's channels) on tasks_each row blocks
  // each, every step over all their blocks in one parallel loop: with one task per matcher, the
  // last of three finished on one thread alone. finish() is the one-matcher case.
  struct FinishJob {
    SgmMatcher* matcher;
    cv::Mat* disparity;
    cv::Mat* confidence;  // may be null
  };
  static void finish_all(const std::vector<FinishJob>& jobs, int tasks_each);

  struct Workspace;

 private:
  void prepare(int width, int height);
  void prepare_side(int side, bool parallel);
  void census(const cv::Mat& image, std::uint32_t* words, std::uint8_t* planes, cv::Mat& padded,
              bool parallel);
  void reverse_right_rows(const cv::Mat& image);
  void run_strip(int strip, bool down, bool final_pass, const cv::Mat& left);
  int task_row(int task) const { return height_ * task / finish_tasks_; }
  int search_size() const;  // disparities searched a row

  SgmOptions options_;
  int strips_ = 2;
  bool use_avx2_ = true;
  std::vector<int> window_first_;  // per row, empty = [0, max_disparity)
  int window_size_ = 0;            // disparities searched a row (max_disparity without windows)
  bool want_confidence_ = false;
  MatchStats stats_;
  cv::Mat left_, right_;
  int width_ = 0, height_ = 0;
  cv::Mat padded_[2], smooth_[2];  // per side: census input with replicated borders, prefiltered
  std::vector<std::uint32_t> census_left_;
  // The right census as nibble planes, each row reversed (see cost_row): H x 8 x plane_stride_.
  std::vector<std::uint8_t> right_planes_;
  std::vector<std::uint8_t> right_grey_reversed_;  // AD-census: H x plane_stride_, rows reversed
  std::size_t plane_stride_ = 0;
  std::vector<std::uint16_t> volume_;  // H x W x D cost sums of the first pass (8 paths only)
  std::vector<std::unique_ptr<Workspace>> workspaces_;
  std::vector<std::uint8_t> p2_lut_;  // |dI| -> P2 (<= 220)
  cv::Mat disp16_, dispf_, confidence_, median_in_, median_out_;
  SpeckleFilter speckle_;
  int finish_tasks_ = 1;
  cv::Mat *out_disparity_ = nullptr, *out_confidence_ = nullptr;
};

}  // namespace omni
