#include "omni/stereo/frontend.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <functional>
#include <limits>

#include "omni/core/error.hpp"
#include "omni/core/thread_pool.hpp"
#include "omni/stereo/sgm.hpp"

namespace omni {

namespace {

void concatenate(const std::vector<std::vector<CloudPoint>>& parts, PointCloud& cloud) {
  cloud.clear();
  std::size_t total = 0;
  for (const auto& p : parts) total += p.size();
  cloud.points.reserve(total);
  for (const auto& p : parts) cloud.points.insert(cloud.points.end(), p.begin(), p.end());
}

constexpr std::size_t kRowBlocks = 2;  // row blocks a channel: finishing steps, post-filters

double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}
}  // namespace

StereoFrontend::StereoFrontend(const Rig& rig, const StereoFrontendOptions& options)
    : options_(options) {
  check_options(options_);
  rectifier_ = MultiChannelRectifier(rig, options_.rectify);
  const std::size_t n = rectifier_.size();
  // One matcher a channel (each keeps its buffers). SGM strips: one per channel, and with an odd
  // number of channels the last one split in two, so that two threads get equal work with a
  // single warm-up overlap; fixed by the channel count, not the thread count (determinism).
  for (std::size_t k = 0; k < n; ++k) {
    matchers_.push_back(make_matcher(options_.matcher));
    if (auto* sgm = dynamic_cast<SgmMatcher*>(matchers_.back().get())) {
      sgm->set_strips(n % 2 == 1 && k + 1 == n ? 2 : 1);
      const int window = options_.disparity_window.size_px;
      if (window > 0 && window < options_.matcher.max_disparity()) {
        const RectifiedChannel& ch = rectifier_.channels()[k];
        sgm->set_row_windows(floor_disparity_windows(ch, options_.disparity_window,
                                                     options_.matcher.max_disparity()),
                             window);
        below_floor_.resize(n);
        for (const double d : floor_row_disparities(ch))
          below_floor_[k].push_back(
              d > 0 ? float(d - options_.disparity_window.below_floor_px) : -1.0f);
      }
    }
  }
  left_rect_.resize(n);
  right_rect_.resize(n);
  matched_.resize(n);
  refiners_.resize(n);
  disparity_.resize(n);
  confidence_.resize(n);
  channel_points_.resize(n);
  channel_weak_points_.resize(n);
  if (rectifier_.channels().front().camera.width() <= options_.matcher.max_disparity())
    throw Error("", "rectify.width_px", "more columns than matcher.max_disparity");
}

StereoFrontend::~StereoFrontend() = default;

void StereoFrontend::process(const cv::Mat& left_fisheye, const cv::Mat& right_fisheye,
                             PointCloud& cloud, StereoFrontendTiming* timing, PointCloud* weak,
                             double weak_min_confidence) {
  auto t0 = std::chrono::steady_clock::now();
  rectifier_.rectify(left_fisheye, right_fisheye, left_rect_, right_rect_);
  const double rectify_ms = ms_since(t0);
  t0 = std::chrono::steady_clock::now();
  const std::size_t n = rectifier_.size();
  if (options_.matcher.backend == "sgm") {
    // All strips of all channels in one parallel loop.
    std::vector<std::pair<SgmMatcher*, int>> tasks;
    for (std::size_t k = 0; k < n; ++k) {
      auto* sgm = static_cast<SgmMatcher*>(matchers_[k].get());
      sgm->begin_setup(left_rect_[k], right_rect_[k], true);
      for (int s = 0; s < sgm->strips(); ++s) tasks.emplace_back(sgm, s);
    }
    // The census of all images in one loop (each image on one thread: small images, and one
    // wake-up of the pool instead of three per channel).
    ThreadPool::shared().parallel_for(
        0, 2 * n,
        [&](std::size_t b, std::size_t e) {
          for (std::size_t i = b; i < e; ++i)
            static_cast<SgmMatcher*>(matchers_[i / 2].get())->begin_side(int(i % 2));
        },
        2 * n);
    ThreadPool::shared().parallel_for(
        0, tasks.size(),
        [&](std::size_t b, std::size_t e) {
          for (std::size_t i = b; i < e; ++i) tasks[i].first->match_strip(tasks[i].second);
        },
        tasks.size());
    if (options_.matcher.sgm.paths == 8) {
      ThreadPool::shared().parallel_for(
          0, tasks.size(),
          [&](std::size_t b, std::size_t e) {
            for (std::size_t i = b; i < e; ++i)
              tasks[i].first->match_strip_second_pass(tasks[i].second);
          },
          tasks.size());
    }
    finish_sgm();
    invalidate_below_floor();
  } else {
    // OpenCV parallelises inside compute().
    for (std::size_t k = 0; k < n; ++k)
      matchers_[k]->compute(left_rect_[k], right_rect_[k], matcher_output(k), &confidence_[k]);
  }
  post_filter();
  const double match_ms = ms_since(t0);
  t0 = std::chrono::steady_clock::now();
  ThreadPool::shared().parallel_for(0, rectifier_.size(), [&](std::size_t b, std::size_t e) {
    for (std::size_t k = b; k < e; ++k) {
      channel_points_[k].clear();
      channel_weak_points_[k].clear();
      build_cloud(k, channel_points_[k], weak ? &channel_weak_points_[k] : nullptr,
                  weak_min_confidence);
    }
  });
  concatenate(channel_points_, cloud);
  if (weak) concatenate(channel_weak_points_, *weak);
  if (timing) {
    timing->rectify_ms = rectify_ms;
    timing->match_ms = match_ms;
    timing->cloud_ms = ms_since(t0);
  }
}

// The channels' finishing steps, all channels' row blocks in one parallel loop a step.
void StereoFrontend::finish_sgm() {
  std::vector<SgmMatcher::FinishJob> jobs;
  for (std::size_t k = 0; k < rectifier_.size(); ++k)
    jobs.push_back(
        {static_cast<SgmMatcher*>(matchers_[k].get()), &matcher_output(k), &confidence_[k]});
  SgmMatcher::finish_all(jobs, int(kRowBlocks));
}

// The post-filters run on two row blocks a channel, all channels' blocks in one parallel loop (as
// the finishing steps); blocks are numbered 0 .. kRowBlocks * channels - 1.
void StereoFrontend::for_each_row_block(
    const std::function<void(std::size_t, int, int, std::size_t)>& fn) const {
  const std::size_t n = rectifier_.size(), per_channel = kRowBlocks;
  ThreadPool::shared().parallel_for(
      0, n * per_channel,
      [&](std::size_t b, std::size_t e) {
        for (std::size_t i = b; i < e; ++i) {
          const std::size_t k = i / per_channel;
          const int rows = channel(k).camera.height(), block = int(i % per_channel);
          fn(k, rows * block / int(per_channel), rows * (block + 1) / int(per_channel), i);
        }
      },
      n * per_channel);
}

// Nothing is farther than the floor: a disparity below the floor's (less the tolerance) is a
// mismatch, drawn to the window's candidates below the floor (which stay as the uniqueness and
// left-right checks' distractors).
void StereoFrontend::invalidate_below_floor() {
  if (below_floor_.empty()) return;
  const float inf = std::numeric_limits<float>::infinity();
  for (std::size_t k = 0; k < rectifier_.size(); ++k) {
    cv::Mat& d = matcher_output(k);
    for (int v = 0; v < d.rows; ++v) {
      const float gate = below_floor_[k][std::size_t(v)];
      float* row = d.ptr<float>(v);
      float* conf = confidence_[k].empty() ? nullptr : confidence_[k].ptr<float>(v);
      // Selects of loaded values, confidence first (it reads the disparity): GCC vectorises both.
      if (conf)
        for (int u = 0; u < d.cols; ++u) {
          const float c = conf[u];
          conf[u] = row[u] < gate ? 0.0f : c;
        }
      for (int u = 0; u < d.cols; ++u) {
        const float x = row[u];
        row[u] = x < gate ? inf : x;
      }
    }
  }
}

// The mean and the photometric step's terms in one parallel loop (a block's terms read only its
// own rows' disparities, which its mean has just written), then the step's fit.
void StereoFrontend::post_filter() {
  const bool mean = options_.subpixel_filter.radius > 0;
  const bool step = options_.photometric_refine.window_px > 0;
  if (mean) {
    for (std::size_t k = 0; k < rectifier_.size(); ++k)
      disparity_[k].create(matched_[k].size(), CV_32FC1);
    filter_scratch_.resize(rectifier_.size() * kRowBlocks);
  }
  if (step)
    for (std::size_t k = 0; k < rectifier_.size(); ++k)
      refiners_[k].begin(left_rect_[k], right_rect_[k], disparity_[k], options_.photometric_refine);
  if (mean || step)
    for_each_row_block([&](std::size_t k, int row_begin, int row_end, std::size_t block) {
      if (mean)
        smooth_subpixel_rows(matched_[k], disparity_[k], row_begin, row_end,
                             options_.subpixel_filter, filter_scratch_[block]);
      if (step) refiners_[k].terms(row_begin, row_end);
    });
  if (step)
    for_each_row_block([&](std::size_t k, int row_begin, int row_end, std::size_t) {
      refiners_[k].apply(row_begin, row_end);
    });
}

std::vector<double> floor_row_disparities(const RectifiedChannel& ch) {
  const int w = ch.camera.width(), h = ch.camera.height();
  const double f = ch.camera.fx(), cx = ch.camera.cx(), cy = ch.camera.cy();
  const Eigen::Matrix3d r = ch.vehicle_from_channel.rotation();
  const double height_m = ch.vehicle_from_channel.translation().z();  // the ground is z = 0
  std::vector<double> floor(std::size_t(h), 0.0);
  if (!(height_m > 0)) return floor;
  for (int v = 0; v < h; ++v) {
    // The ray of pixel (u, v) at channel depth z reaches z * down(u, v) below the camera: the
    // floor is at z = height / down, disparity f b down / height. down is linear in u.
    double smallest = 1e300;
    for (int u = 0; u < w; u += w - 1) {
      const double down = -(r * Eigen::Vector3d((u - cx) / f, (v - cy) / f, 1.0)).z();
      smallest = std::min(smallest, f * ch.baseline_m * down / height_m);
    }
    // A ray at or above the horizon: no bound from the floor.
    floor[std::size_t(v)] = smallest > 0 ? smallest : 0.0;
  }
  return floor;
}

std::vector<int> floor_disparity_windows(const RectifiedChannel& ch,
                                         const DisparityWindowOptions& o, int max_disparity) {
  const std::vector<double> floor = floor_row_disparities(ch);
  const int h = int(floor.size());
  std::vector<int> first(std::size_t(h), 0);
  for (int v = 0; v < h; ++v)
    if (floor[std::size_t(v)] > 0)
      first[std::size_t(v)] = std::clamp(int(std::floor(floor[std::size_t(v)] - o.floor_margin_px)),
                                         0, max_disparity - o.size_px);
  // Neighbouring rows' windows may differ by a few pixels at most (the vertical paths' pads).
  for (int v = 1; v < h; ++v)
    first[std::size_t(v)] = std::clamp(first[std::size_t(v)],
                                       first[std::size_t(v) - 1] - SgmMatcher::kMaxWindowStep,
                                       first[std::size_t(v) - 1] + SgmMatcher::kMaxWindowStep);
  return first;
}

void StereoFrontend::build_cloud(std::size_t k, std::vector<CloudPoint>& out,
                                 std::vector<CloudPoint>* weak, double weak_min_confidence) const {
  disparity_to_points(rectifier_.channels()[k], std::uint8_t(k), disparity_[k], confidence_[k],
                      options_.cloud, rig().body(), out, weak, weak_min_confidence);
}

void disparity_to_points(const RectifiedChannel& ch, std::uint8_t channel_index,
                         const cv::Mat& disparity, const cv::Mat& confidence, const CloudOptions& o,
                         const EgoBody& body, std::vector<CloudPoint>& out,
                         std::vector<CloudPoint>* weak, double weak_min_confidence) {
  OMNI_CHECK(disparity.type() == CV_32FC1 && disparity.rows == ch.camera.height() &&
             disparity.cols == ch.camera.width())
      << "disparity of the channel's size";
  const double f = ch.camera.fx(), cx = ch.camera.cx(), cy = ch.camera.cy();
  const double fb = f * ch.baseline_m;
  const Eigen::Matrix3d r = ch.vehicle_from_channel.rotation();
  const Eigen::Vector3d t = ch.vehicle_from_channel.translation();
  const Eigen::Vector3d half = body.size / 2 + Eigen::Vector3d::Constant(o.body_margin_m);
  const bool has_body = body.size.minCoeff() > 0;
  const double max_range2 = o.max_range_m > 0 ? o.max_range_m * o.max_range_m : 1e300;
  for (int v = ch.own_row_begin; v < ch.own_row_end; v += o.step_px) {
    const float* d = disparity.ptr<float>(v);
    const float* c = confidence.empty() ? nullptr : confidence.ptr<float>(v);
    const std::uint8_t* valid = ch.valid.ptr<std::uint8_t>(v);
    for (int u = 0; u < disparity.cols; u += o.step_px) {
      if (!valid[u] || !std::isfinite(d[u]) || d[u] < o.min_disparity_px) continue;
      const float conf = c ? c[u] : 1.0f;
      std::vector<CloudPoint>* dst = &out;
      if (conf < o.min_confidence) {
        if (!weak || conf < weak_min_confidence) continue;
        dst = weak;
      }
      const double z = fb / d[u];
      const Eigen::Vector3d p_channel((u - cx) * z / f, (v - cy) * z / f, z);
      if (p_channel.squaredNorm() > max_range2) continue;
      const Eigen::Vector3d p = r * p_channel + t;
      if (has_body && ((p - body.center).cwiseAbs() - half).maxCoeff() < 0) continue;
      CloudPoint cp;
      cp.p_vehicle = p.cast<float>();
      cp.confidence = conf;
      cp.u = std::uint16_t(u);
      cp.v = std::uint16_t(v);
      cp.channel = channel_index;
      dst->push_back(cp);
    }
  }
}

void write_ply(const std::string& path, const PointCloud& cloud) {
  std::ofstream out(path, std::ios::binary);
  if (!out) throw Error(path, "", "a writable file path");
  out << "ply\nformat binary_little_endian 1.0\nelement vertex " << cloud.size()
      << "\nproperty float x\nproperty float y\nproperty float z\nproperty float confidence\n"
         "property uchar channel\nproperty ushort u\nproperty ushort v\nend_header\n";
  for (const CloudPoint& p : cloud.points) {
    out.write(reinterpret_cast<const char*>(p.p_vehicle.data()), 12);
    out.write(reinterpret_cast<const char*>(&p.confidence), 4);
    out.write(reinterpret_cast<const char*>(&p.channel), 1);
    out.write(reinterpret_cast<const char*>(&p.u), 2);
    out.write(reinterpret_cast<const char*>(&p.v), 2);
  }
  if (!out) throw Error(path, "", "a writable file (write failed)");
}

}  // namespace omni
