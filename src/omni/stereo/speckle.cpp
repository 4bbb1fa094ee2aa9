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
    total_.assign(n, 0);
  }
}

void SpeckleFilter::run_strip(int strip) {
  Strip& st = strips_[std::size_t(strip)];
  const int W = disp_.cols, y0 = st.y0, y1 = st.y1;
  std::int16_t* d = disp_.ptr<std::int16_t>();
  int* label = label_.data();
  const bool top_border = strip > 0, bottom_border = strip + 1 < strips();
  st.order.resize(std::size_t(y1 - y0) * W);
  st.parts.clear();
  std::fill(label + std::size_t(y0) * W, label + std::size_t(y1) * W, 0);
  int* order = st.order.data();
  int n = 0;    // pixels labelled so far; order[n0, n) is the current component (its queue too)
  int cur = 0;  // the current component's label: its first pixel + 1
  const auto visit = [&](int q, int dp) {
    if (label[q] == 0 && d[q] != new_value_ && std::abs(dp - d[q]) <= max_diff_) {
      label[q] = cur;
      order[n++] = q;
    }
  };
  for (int y = y0; y < y1; ++y)
    for (int x = 0; x < W; ++x) {
      const int p = y * W + x;
      if (label[p] != 0 || d[p] == new_value_) continue;
      // Breadth-first over order[] itself: order[n0, n) holds the component, order[head] next.
      const int n0 = n;
      cur = p + 1;
      label[p] = cur;
      order[n++] = p;
      bool touches = false;
      for (int head = n0; head < n; ++head) {
        const int q = order[head];
        const int qy = q / W, qx = q - qy * W;
        const int dq = d[q];
        touches |= (top_border && qy == y0) || (bottom_border && qy == y1 - 1);
        if (qx + 1 < W) visit(q + 1, dq);
        if (qx > 0) visit(q - 1, dq);
        if (qy + 1 < y1) visit(q + W, dq);
        if (qy > y0) visit(q - W, dq);
      }
      const int size = n - n0;
      if (touches)
        st.parts.push_back({p, n0, size});
      else if (size <= max_size_)
        for (int i = n0; i < n; ++i) d[order[i]] = std::int16_t(new_value_);
    }
}

int SpeckleFilter::find(int i) {
  while (parent_[std::size_t(i)] != i) {
    parent_[std::size_t(i)] = parent_[std::size_t(parent_[std::size_t(i)])];
    i = parent_[std::size_t(i)];
  }
  return i;
}

void SpeckleFilter::merge() {
  const int W = disp_.cols;
  const std::int16_t* d = disp_.ptr<std::int16_t>();
  for (const Strip& st : strips_)
    for (const Part& part : st.parts) {
      parent_[std::size_t(part.root)] = part.root;
      total_[std::size_t(part.root)] = 0;
    }
  // Join the components that meet across each strip border.
  for (std::size_t s = 1; s < strips_.size(); ++s) {
    const int b = strips_[s].y0;
    if (b <= 0) continue;
    for (int x = 0; x < W; ++x) {
      const int a = (b - 1) * W + x, c = b * W + x;
      if (d[a] == new_value_ || d[c] == new_value_ || std::abs(d[a] - d[c]) > max_diff_) continue;
      const int ra = find(label_[std::size_t(a)] - 1), rc = find(label_[std::size_t(c)] - 1);
      if (ra != rc) parent_[std::size_t(std::max(ra, rc))] = std::min(ra, rc);
    }
  }
  for (const Strip& st : strips_)
    for (const Part& part : st.parts) total_[std::size_t(find(part.root))] += part.size;
  std::int16_t* out = disp_.ptr<std::int16_t>();
  for (const Strip& st : strips_)
    for (const Part& part : st.parts)
      if (total_[std::size_t(find(part.root))] <= max_size_)
        for (int i = part.start; i < part.start + part.size; ++i)
          out[st.order[std::size_t(i)]] = std::int16_t(new_value_);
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
