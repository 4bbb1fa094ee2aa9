#include "omni/detect/window_detector.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "omni/core/error.hpp"
#include "omni/core/thread_pool.hpp"

namespace omni {

namespace {

double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

void WindowDetectorOptions::check() const {
  require(std::isfinite(threshold), "threshold", "a finite score");
  require(!scales.empty() && scales.size() <= 16, "scales", "a list of 1 to 16 scales");
  for (double s : scales) require(s >= 0.25 && s <= 4, "scales", "scales in [0.25, 4]");
  require(stride_cells >= 1 && stride_cells <= 8, "stride_cells", "cells in [1, 8]");
  require(window_cells >= 4 && window_cells <= 64, "window_cells", "cells in [4, 64]");
  require(min_valid_fraction >= 0 && min_valid_fraction <= 1, "min_valid_fraction",
          "a fraction in [0, 1]");
}

BoostModel load_window_model(const std::string& path, const WindowDetectorOptions& options) {
  return BoostModel::load(path, options.layout().to_json());
}

WindowDetector::WindowDetector(BoostModel model, const WindowDetectorOptions& options,
                               cv::Mat valid_mask)
    : model_(std::move(model)),
      options_(options),
      valid_mask_(std::move(valid_mask)),
      computer_(options.acf) {
  check_options(options_);
  const nlohmann::json expected = options_.layout().to_json();
  if (model_.layout() != expected)
    throw Error("", "detector.model",
                "a model for the detector's feature layout " + expected.dump(),
                "a model for " + model_.layout().dump());
  if (model_.num_features() != options_.layout().num_features())
    throw Error("", "detector.model",
                std::to_string(options_.layout().num_features()) + " features",
                std::to_string(model_.num_features()));
  if (!valid_mask_.empty() && valid_mask_.type() != CV_8UC1)
    throw Error("", "valid_mask", "an 8-bit single-channel mask");
}

void WindowDetector::prepare(const cv::Size& input) {
  if (input == input_size_ && !scales_.empty()) return;
  input_size_ = input;
  scales_.assign(options_.scales.size(), {});
  const AcfWindowLayout layout = options_.layout();
  const int shrink = options_.acf.shrink, n = options_.window_cells;
  cv::Mat mask;
  if (!valid_mask_.empty()) cv::resize(valid_mask_, mask, input, 0, 0, cv::INTER_NEAREST);
  for (std::size_t i = 0; i < scales_.size(); ++i) {
    Scale& sc = scales_[i];
    sc.size = acf_image_size(options_.scales[i], shrink);
    const int cells = sc.size / shrink;
    sc.channels.rows = sc.channels.cols = cells;
    sc.scorer = model_.bind(acf_window_offsets(layout, cells, cells));
    const int stride = options_.stride_cells;
    sc.positions_r = sc.positions_c = cells >= n ? (cells - n) / stride + 1 : 0;
    sc.row_hits.assign(std::size_t(sc.positions_r) * sc.positions_c, {});
    sc.row_count.assign(std::size_t(sc.positions_r), 0);
    sc.valid.assign(std::size_t(sc.positions_r) * sc.positions_c, 1);
    if (mask.empty() || sc.positions_r == 0) continue;
    // Valid fraction per cell, then per window from the cells' integral image.
    cv::Mat scan_mask, cell_valid, integral;
    cv::resize(mask, scan_mask, {sc.size, sc.size}, 0, 0, cv::INTER_AREA);
    cv::resize(scan_mask, cell_valid, {cells, cells}, 0, 0, cv::INTER_AREA);
    cell_valid.convertTo(cell_valid, CV_64F, 1.0 / 255);
    cv::integral(cell_valid, integral, CV_64F);
    for (int r = 0; r < sc.positions_r; ++r)
      for (int c = 0; c < sc.positions_c; ++c) {
        const int y = r * stride, x = c * stride;
        const double sum = integral.at<double>(y + n, x + n) - integral.at<double>(y, x + n) -
                           integral.at<double>(y + n, x) + integral.at<double>(y, x);
        // The window's centre: the 2 x 2 cells around it (n even) or the middle cell.
        const int c0 = (n - 1) / 2, c1 = n / 2;
        const bool centre =
            (cell_valid.at<double>(y + c0, x + c0) + cell_valid.at<double>(y + c0, x + c1) +
             cell_valid.at<double>(y + c1, x + c0) + cell_valid.at<double>(y + c1, x + c1)) >= 2.0;
        sc.valid[std::size_t(r) * sc.positions_c + c] =
            centre && sum >= options_.min_valid_fraction * n * n;
      }
  }
}

void WindowDetector::detect(const cv::Mat& image, std::vector<ScoredBox>& out, ThreadPool* pool) {
  out.clear();
  candidates_.clear();
  timing_ = {};
  if (empty()) return;
  if (image.empty()) throw Error("", "image", "a non-empty image");
  prepare(image.size());
  const int shrink = options_.acf.shrink, n = options_.window_cells;
  const int stride = options_.stride_cells;
  const bool cascade = options_.cascade && model_.has_cascade();
  const float threshold = float(options_.threshold);
  for (std::size_t si = 0; si < scales_.size(); ++si) {
    Scale& sc = scales_[si];
    auto t0 = std::chrono::steady_clock::now();
    acf_input_image(image, sc.size, sc.image);
    computer_.compute(sc.image, sc.channels, pool);
    timing_.channels_ms += ms_since(t0);
    if (sc.positions_r == 0) continue;

    t0 = std::chrono::steady_clock::now();
    const int cols = sc.channels.cols;
    const float* data = sc.channels.data.data();
    const double sx = double(image.cols) / sc.size, sy = double(image.rows) / sc.size;
    const double win = n * shrink;
    const auto scan_rows = [&](std::size_t r0, std::size_t r1) {
      for (std::size_t r = r0; r < r1; ++r) {
        int count = 0;
        ScoredBox* hits = sc.row_hits.data() + r * std::size_t(sc.positions_c);
        const std::uint8_t* valid = sc.valid.data() + r * std::size_t(sc.positions_c);
        const int y = int(r) * stride;
        for (int c = 0; c < sc.positions_c; ++c) {
          if (!valid[c]) continue;
          const int x = c * stride;
          const float* base = data + std::size_t(y) * cols + x;
          float score = 0;
          if (cascade) {
            if (!sc.scorer.score_cascade(base, &score)) continue;
          } else {
            score = sc.scorer.score(base);
          }
          if (score < threshold) continue;
          ScoredBox& b = hits[count++];
          // Scan-image pixel edges x * shrink .. + win map to input edges times sx; in pixel
          // centre coordinates an edge e is at e - 0.5.
          b.x0 = x * shrink * sx - 0.5;
          b.x1 = (x * shrink + win) * sx - 0.5;
          b.y0 = y * shrink * sy - 0.5;
          b.y1 = (y * shrink + win) * sy - 0.5;
          b.score = score;
          b.scale_index = int(si);
        }
        sc.row_count[r] = count;
      }
    };
    if (pool && pool->size() > 1)
      pool->parallel_for(0, std::size_t(sc.positions_r), scan_rows);
    else
      scan_rows(0, std::size_t(sc.positions_r));
    for (int r = 0; r < sc.positions_r; ++r) {
      const ScoredBox* hits = sc.row_hits.data() + std::size_t(r) * sc.positions_c;
      candidates_.insert(candidates_.end(), hits, hits + sc.row_count[r]);
    }
    for (std::uint8_t v : sc.valid) timing_.windows_scanned += v;
    timing_.scan_ms += ms_since(t0);
  }
  timing_.windows_passed = int(candidates_.size());
  const auto t0 = std::chrono::steady_clock::now();
  out = candidates_;
  non_maximum_suppression(out, options_.nms);
  timing_.nms_ms = ms_since(t0);
}

}  // namespace omni
