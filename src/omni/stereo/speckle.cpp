#include "omni/stereo/speckle.hpp"

#include <algorithm>
#include <cstdlib>

#include "omni/core/error.hpp"
#include "omni/core/thread_pool.hpp"

namespace omni {

void SpeckleFilter::begin(cv::Mat& disparity, int new_value, int max_size, int max_diff,
                          int strips) {
  OMNI_CHECK(disparity.type() == CV_16SC1 && disparity.isContinuous()) << "CV_16SC1 disparity";
  disp_ = disparity;
  new_value_ = new_value;
  max_size_ = max_size;
  max_diff_ = max_diff;
  const int H = disp_.rows;
  strips = std::clamp(strips, 1, std::max(1, H));
  strips_.resize(std::size_t(strips));
  for (int s = 0; s < strips; ++s) {
    strips_[std::size_t(s)].y0 = H * s / strips;
    strips_[std::size_t(s)].y1 = H * (s + 1) / strips;
  }
  const std::size_t n = disp_.total();
  if (label_.size() != n) {
    label_.assign(n, 0);
    parent_.assign(n, 0);
    size_.assign(n, 0);
    touch_.assign(n, 0);
  }
}

// Components as unions of runs: a run is a row's maximal stretch of linked pixels, named by its
// first pixel's index; label_, parent_, size_ and touch_ are indexed by pixel, and a strip only
// touches its own pixels' entries, so strips run in parallel.
void SpeckleFilter::run_strip(int strip) {
  Strip& st = strips_[std::size_t(strip)];
  const int W = disp_.cols, y0 = st.y0, y1 = st.y1;
  const std::int16_t* d = disp_.ptr<std::int16_t>();
  int* run = label_.data();
  st.runs.clear();
  for (int y = y0; y < y1; ++y) {
    const int row = y * W;
    for (int p = row; p < row + W;) {
      if (d[p] == new_value_) {
        ++p;
        continue;
      }
      // A run from p: still its own root (rows are joined below).
      const int start = p;
      for (++p; p < row + W && linked(p - 1, p); ++p) run[p] = start;
      run[start] = start;
      parent_[std::size_t(start)] = start;
      size_[std::size_t(start)] = p - start;
      touch_[std::size_t(start)] = 0;
      st.runs.push_back({start, p - start});
    }
    if (y == y0) continue;
    int last_a = -1, last_b = -1;  // runs overlap over many pixels: join each pair once
    for (int p = row; p < row + W; ++p) {
      if (!linked(p - W, p) || (run[p - W] == last_a && run[p] == last_b)) continue;
      last_a = run[p - W];
      last_b = run[p];
      unite(last_a, last_b);
    }
  }
  // Components that reach a strip border wait for merge(); the others are final.
  for (const Run& r : st.runs) {
    const int y = r.start / W;
    if ((strip > 0 && y == y0) || (strip + 1 < strips() && y == y1 - 1))
      touch_[std::size_t(find(r.start))] = 1;
  }
  st.parts.clear();
  std::int16_t* out = disp_.ptr<std::int16_t>();
  for (const Run& r : st.runs) {
    const int root = find(r.start);
    if (touch_[std::size_t(root)])
      st.parts.push_back(r);
    else if (size_[std::size_t(root)] <= max_size_)
      std::fill(out + r.start, out + r.start + r.size, std::int16_t(new_value_));
  }
}

int SpeckleFilter::find(int i) {
  while (parent_[std::size_t(i)] != i) {
    parent_[std::size_t(i)] = parent_[std::size_t(parent_[std::size_t(i)])];
    i = parent_[std::size_t(i)];
  }
  return i;
}

void SpeckleFilter::unite(int a, int b) {
  a = find(a);
  b = find(b);
  if (a == b) return;
  if (a > b) std::swap(a, b);
  parent_[std::size_t(b)] = a;
  size_[std::size_t(a)] += size_[std::size_t(b)];
  touch_[std::size_t(a)] |= touch_[std::size_t(b)];
}

void SpeckleFilter::merge() {
  const int W = disp_.cols;
  for (std::size_t s = 1; s < strips_.size(); ++s) {
    const int b = strips_[s].y0;
    if (b <= 0) continue;
    for (int c = b * W; c < (b + 1) * W; ++c)
      if (linked(c - W, c)) unite(label_[std::size_t(c - W)], label_[std::size_t(c)]);
  }
  std::int16_t* out = disp_.ptr<std::int16_t>();
  for (const Strip& st : strips_)
    for (const Run& r : st.parts)
      if (size_[std::size_t(find(r.start))] <= max_size_)
        std::fill(out + r.start, out + r.start + r.size, std::int16_t(new_value_));
  disp_.release();
}

void filter_speckles(cv::Mat& disparity, int new_value, int max_size, int max_diff) {
  SpeckleFilter f;
  f.begin(disparity, new_value, max_size, max_diff, int(ThreadPool::shared().size()));
  ThreadPool::shared().parallel_for(0, std::size_t(f.strips()), [&](std::size_t b, std::size_t e) {
    for (std::size_t s = b; s < e; ++s) f.run_strip(int(s));
  });
  f.merge();
}

}  // namespace omni
