#pragma once
// The paper's sliding-window pedestrian detector over the fisheye image (section III.B): the
// image resized to 512 s x 512 s per scale s, ACF channels (acf_channels.hpp), an 80 x 80 px
// window at every cell position (4 px stride: 109 x 109 windows at scale 1), each scored by a
// boosted model (boost/model.hpp) in place in the channels, with its soft cascade; the windows
// above the threshold, mapped back to the input image's pixels, then non-maximum suppression.
//
// Only windows inside the image circle and off the ego body are scored: the caller gives the
// image's valid mask (Rig::valid_mask), and a window is scanned when at least half of its centre
// (the 2 x 2 cells around it) and min_valid_fraction of all its pixels are valid.
#include <opencv2/core.hpp>

#include <string>
#include <vector>

#include "omni/boost/model.hpp"
#include "omni/core/options.hpp"
#include "omni/detect/acf_channels.hpp"
#include "omni/detect/nms.hpp"
#include "omni/detect/window_features.hpp"
#include "omni/detect/window_to_3d.hpp"

namespace omni {

class ThreadPool;

struct WindowDetectorOptions {
  // Model file (boost/model.hpp). "auto": the shipped models/pedestrian-acf.json when it exists
  // (else the detector is off, with a log line); "" or "none": off. Read by the pipeline and the
  // commands, not by WindowDetector itself.
  std::string model = "auto";
  double threshold = 0.0;           // model score a window needs (real AdaBoost: half log-odds)
  std::vector<double> scales{1.0};  // image side 512 s px per scale; the paper: 1 only
  int stride_cells = 1;             // window step in cells (1 = 4 px at shrink 4)
  int window_cells = 20;            // window side in cells (80 px at shrink 4)
  bool cascade = true;              // use the model's soft cascade (when it has one)
  double min_valid_fraction = 0.5;  // of a window's pixels in the image circle, off the body
  AcfOptions acf;
  NmsOptions nms;
  WindowTo3dOptions cuboid;  // 2D -> 3D (window_to_3d.hpp)

  template <class V>
  void visit(V& v) {
    v("model", model, "model file, auto (the shipped one if present) or none");
    v("threshold", threshold, "model score a window needs");
    v("scales", scales, "list of scales in [0.25, 4]: image side 512 s px");
    v("stride_cells", stride_cells, "cells, [1, 8]");
    v("window_cells", window_cells, "cells, [4, 64], must match the model");
    v("cascade", cascade, "use the model's soft cascade");
    v("min_valid_fraction", min_valid_fraction, "[0, 1], of the window inside the valid mask");
    v("acf", acf);
    v("nms", nms);
    v("cuboid", cuboid);
  }
  void check() const;

  AcfWindowLayout layout() const { return {window_cells, acf}; }
};

// Per-call stage times, ms (the bench and timing.json).
struct WindowDetectorTiming {
  double channels_ms = 0, scan_ms = 0, nms_ms = 0;
  int windows_scanned = 0, windows_passed = 0;
};

class WindowDetector {
 public:
  WindowDetector() = default;
  // model: its layout must equal options.layout().to_json() (otherwise omni::Error naming both).
  // valid_mask: CV_8U, 255 where the pixel is usable, any size (resized to each input image);
  // empty: every window is scanned.
  WindowDetector(BoostModel model, const WindowDetectorOptions& options, cv::Mat valid_mask = {});

  bool empty() const { return model_.num_trees() == 0; }
  const WindowDetectorOptions& options() const { return options_; }
  const BoostModel& model() const { return model_; }

  // Detections in image's pixels (edges; pixel centres at integers), after NMS, in decreasing
  // score. image: 8-bit gray or colour, any size. out is reused.
  void detect(const cv::Mat& image, std::vector<ScoredBox>& out, ThreadPool* pool = nullptr);
  // The windows above the threshold before NMS, of the last detect.
  const std::vector<ScoredBox>& candidates() const { return candidates_; }
  const WindowDetectorTiming& timing() const { return timing_; }
  // The channels of scale i of the last detect.
  const AcfChannels& channels(std::size_t scale_index = 0) const {
    return scales_.at(scale_index).channels;
  }

 private:
  struct Scale {
    int size = 0;   // px, square scan image side
    cv::Mat image;  // the resized gray image
    AcfChannels channels;
    BoostScorer scorer;
    std::vector<std::uint8_t> valid;  // per window position (row-major over positions)
    int positions_r = 0, positions_c = 0;
    std::vector<ScoredBox> row_hits;  // per position row: up to positions_c hits
    std::vector<int> row_count;
  };
  void prepare(const cv::Size& input);

  BoostModel model_;
  WindowDetectorOptions options_;
  cv::Mat valid_mask_;
  cv::Size input_size_;
  std::vector<Scale> scales_;
  AcfChannelComputer computer_;
  std::vector<ScoredBox> candidates_;
  WindowDetectorTiming timing_;
};

// Loads a model file for the detector's options: omni::Error naming the file when it is missing,
// malformed or trained for another feature layout.
BoostModel load_window_model(const std::string& path, const WindowDetectorOptions& options);

}  // namespace omni
