#pragma once
// Pictures a person looks at: obstacles drawn into the fisheye image, a top view of the DEM with
// clusters, cuboids, polygons and the virtual scan, side-by-side composition and video.
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "omni/camera/rig.hpp"
#include "omni/detect/obstacle.hpp"
#include "omni/io/dem_file.hpp"
#include "omni/io/ground_truth.hpp"
#include "omni/io/results.hpp"

namespace omni {

// The paper's colours (Fig. 9): pedestrian green, AGV red, other obstacles blue (BGR).
cv::Scalar class_color(ObjectClass c);

// Draws each obstacle's cuboid (edges sampled, so they bend as the lens bends them) and its id and
// class into a BGR copy of the gray fisheye image of `side`. GT cuboids, when given, are drawn thin
// in white underneath.
// Window detections (windows: obstacles with a window, e.g. hypotheses["window"]) are drawn as
// their 2D boxes with the score, in window_color(). A legend in the top-left corner names the
// colours: the window boxes (when given), the four classes (always) and the GT.
cv::Mat draw_fisheye_overlay(const cv::Mat& gray, const Rig& rig, Side side,
                             const std::vector<Obstacle>& obstacles,
                             const std::vector<GtObject>* ground_truth = nullptr,
                             const std::vector<Obstacle>* windows = nullptr);

// The window detector's colour (magenta, BGR): apart from every class colour.
cv::Scalar window_color();

// Draws scored 2D boxes (px of img) in window_color() with their scores: `omnistereo detect`.
void draw_window_boxes(cv::Mat& bgr, const std::vector<WindowBox>& boxes);

// The top view's virtual-scan points and the visible sides of obstacle polygons (BGR).
cv::Scalar scan_point_color();
cv::Scalar polygon_edge_color();

// A caption in the bottom-left corner on a darkened box (the frame number and time).
void draw_caption(cv::Mat& bgr, const std::string& text);

// A legend box in the top-left corner: one coloured swatch and name a line.
void draw_legend(cv::Mat& bgr, const std::vector<std::pair<std::string, cv::Scalar>>& entries);

struct TopViewOptions {
  double pixels_per_m = 30.0;
  double x_range_m = 12.0;  // shown: x in [-x_range, x_range], y in [-y_range, y_range]
  double y_range_m = 6.0;
};

// Top view (x up, y left, as seen from above with the driving direction up): DEM cells coloured by
// state, obstacle footprints (cuboid) and free-form polygons (visible sides thick), the virtual
// scan's end points, GT footprints in white, the ego vehicle's body. Each obstacle's footprint is
// filled half-transparent in its class colour; a legend in the top-left corner names the classes.
cv::Mat draw_top_view(const DemCells* cells, const std::vector<Obstacle>& obstacles,
                      const ScanFrame* scan, const std::vector<GtObject>* ground_truth,
                      const Rig& rig, const TopViewOptions& options = {});

// A distinct colour for a track id (BGR; hues spread by the golden angle, so neighbouring ids differ).
cv::Scalar id_color(std::int64_t id);

// A track's recent positions in the vehicle frame of the frame drawn (m), oldest first.
struct TrackTrail {
  std::int64_t id = 0;
  std::vector<Eigen::Vector2d> points;
};

// Tracking on a top view made by draw_top_view with the same options (the paper's Fig. 6 b): each
// tracked obstacle's footprint outlined and its id written in its id's colour (the fill keeps the
// class colour), its velocity as an arrow (the distance
// covered in 1 s) and each trail as a line in its id's colour. Untracked obstacles are skipped.
void draw_tracks_top_view(cv::Mat& top, const std::vector<Obstacle>& obstacles,
                          const std::vector<TrackTrail>& trails, const TopViewOptions& options = {});

// Tracking in a fisheye overlay made by draw_fisheye_overlay (the paper's Fig. 6 a): each tracked
// obstacle (whose cuboid the overlay drew in its class colour) gets a disc in its id's colour
// where it stands on the ground (small while coasting) and its "#id" beside it.
void draw_tracks_fisheye(cv::Mat& overlay, const Rig& rig, Side side,
                         const std::vector<Obstacle>& obstacles);

// Places images side by side at a common height (BGR or gray inputs).
cv::Mat hstack(const std::vector<cv::Mat>& images, int height);

// Writes overlay frames to an MP4 (H.264 or MPEG-4 Part 2, whatever this OpenCV's FFmpeg offers).
class VideoSink {
 public:
  VideoSink(std::string path, double fps);
  ~VideoSink();
  void write(const cv::Mat& bgr);
  // The path written (empty when no codec could be opened; then frames are dropped).
  const std::string& path() const { return path_; }
  int frames() const { return frames_; }

 private:
  std::string path_;
  double fps_;
  int frames_ = 0;
  cv::Size size_;
  struct Impl;
  Impl* impl_ = nullptr;
};

}  // namespace omni
