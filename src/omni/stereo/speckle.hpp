#pragma once
// Speckle filter with the result of cv::filterSpeckles on CV_16SC1 disparities, in row strips on
// several threads (cv::filterSpeckles is single-threaded: ~10 ms on a 1282x1110 image).
//
// A speckle is a 4-connected component of pixels != new_value whose neighbours differ by at most
// max_diff; components of at most max_size pixels become new_value. Each strip labels its own
// rows as unions of horizontal runs (and removes its small components that do not reach another
// strip); merge() then joins the components that meet across strip borders and removes the small
// ones among them. The result
// does not depend on the strip count.
#include <cstdint>
#include <cstdlib>
#include <opencv2/core.hpp>
#include <vector>

namespace omni {

class SpeckleFilter {
 public:
  // Prepares filtering `disparity` (CV_16SC1, kept by reference until merge) in `strips` strips.
  void begin(cv::Mat& disparity, int new_value, int max_size, int max_diff, int strips);
  int strips() const { return int(strips_.size()); }
  void run_strip(int strip);  // any order, in parallel
  void merge();               // after every run_strip

 private:
  struct Run {
    int start, size;  // first pixel index, length
  };
  struct Strip {
    int y0 = 0, y1 = 0;
    std::vector<Run> runs;
    std::vector<Run> parts;  // the runs of components that reach a strip border
  };
  bool linked(int a, int b) const {
    const std::int16_t* d = disp_.ptr<std::int16_t>();
    return d[a] != new_value_ && d[b] != new_value_ && std::abs(d[a] - d[b]) <= max_diff_;
  }
  int find(int i);
  void unite(int a, int b);

  cv::Mat disp_;
  int new_value_ = 0, max_size_ = 0, max_diff_ = 0;
  std::vector<Strip> strips_;
  std::vector<int> label_;   // per pixel: its run
  std::vector<int> parent_;  // per run: union-find parent
  std::vector<int> size_;    // per root run: pixels of the component
  std::vector<std::uint8_t> touch_;  // per root run: the component reaches a strip border
};

// cv::filterSpeckles(disparity, new_value, max_size, max_diff) on the shared thread pool.
void filter_speckles(cv::Mat& disparity, int new_value, int max_size, int max_diff);

}  // namespace omni
