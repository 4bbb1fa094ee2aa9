#include "omni/viz/draw.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "omni/core/error.hpp"
#include "omni/core/log.hpp"
#include "omni/viz/dem_picture.hpp"

namespace omni {

cv::Scalar class_color(ObjectClass c) {
  switch (c) {
    case ObjectClass::kPedestrian: return {60, 220, 60};
    case ObjectClass::kAgv: return {50, 50, 240};
    case ObjectClass::kLargeObstacle: return {240, 120, 40};
    case ObjectClass::kSmallObstacle: return {230, 200, 60};
    case ObjectClass::kStructure: return {150, 150, 150};
  }
  return {255, 255, 255};
}

cv::Scalar scan_point_color() { return {0, 230, 255}; }     // yellow dots
cv::Scalar polygon_edge_color() { return {0, 140, 255}; }   // orange lines

void draw_caption(cv::Mat& bgr, const std::string& text) {
  int base = 0;
  const cv::Size t = cv::getTextSize(text, cv::FONT_HERSHEY_SIMPLEX, 0.5, 1, &base);
  const cv::Rect box(4, std::max(0, bgr.rows - t.height - 14), std::min(bgr.cols - 4, t.width + 12),
                     std::min(bgr.rows, t.height + 10));
  cv::Mat roi = bgr(box);
  roi *= 0.35;
  cv::putText(bgr, text, {box.x + 6, box.y + t.height + 4}, cv::FONT_HERSHEY_SIMPLEX, 0.5,
              {255, 255, 255}, 1, cv::LINE_AA);
}

namespace {

void draw_cuboid_fisheye(cv::Mat& img, const Fisheye& model, const Rigid3& camera_from_vehicle,
                         const Cuboid& c, const cv::Scalar& color, int thickness) {
  const auto k = c.corners();
  static constexpr int kEdges[12][2] = {{0, 1}, {1, 2}, {2, 3}, {3, 0}, {4, 5}, {5, 6},
                                        {6, 7}, {7, 4}, {0, 4}, {1, 5}, {2, 6}, {3, 7}};
  constexpr int kSteps = 12;
  for (const auto& e : kEdges) {
    std::vector<cv::Point> line;
    for (int s = 0; s <= kSteps; ++s) {
      const Eigen::Vector3d p = k[e[0]] + (k[e[1]] - k[e[0]]) * (double(s) / kSteps);
      const Projection pr = model.project(camera_from_vehicle * p);
      if (!pr.valid) {
        line.clear();
        continue;
      }
      line.emplace_back(int(std::lround(pr.pixel.x() * 16)), int(std::lround(pr.pixel.y() * 16)));
    }
    if (line.size() >= 2) cv::polylines(img, line, false, color, thickness, cv::LINE_AA, 4);
  }
}

cv::Mat to_bgr(const cv::Mat& img) {
  cv::Mat out;
  if (img.channels() == 1) cv::cvtColor(img, out, cv::COLOR_GRAY2BGR);
  else out = img.clone();
  return out;
}

}  // namespace

cv::Scalar window_color() { return {255, 60, 255}; }

void draw_window_boxes(cv::Mat& bgr, const std::vector<WindowBox>& boxes) {
  const cv::Scalar color = window_color();
  for (const WindowBox& b : boxes) {
    const cv::Point p0(int(std::lround(b.x0 * 16)), int(std::lround(b.y0 * 16)));
    const cv::Point p1(int(std::lround(b.x1 * 16)), int(std::lround(b.y1 * 16)));
    cv::rectangle(bgr, p0, p1, color, 2, cv::LINE_AA, 4);
    char text[32];
    std::snprintf(text, sizeof text, "%.2f", b.score);
    cv::putText(bgr, text, {int(b.x0) + 3, int(b.y0) + 14}, cv::FONT_HERSHEY_SIMPLEX, 0.45, color,
                1, cv::LINE_AA);
  }
}

void draw_legend(cv::Mat& bgr, const std::vector<std::pair<std::string, cv::Scalar>>& entries) {
  if (entries.empty()) return;
  const int line = 18, pad = 6;
  int width = 0;
  for (const auto& e : entries) {
    int base = 0;
    width = std::max(width, cv::getTextSize(e.first, cv::FONT_HERSHEY_SIMPLEX, 0.45, 1, &base).width);
  }
  const cv::Rect box(4, 4, std::min(bgr.cols - 4, width + 3 * pad + 14),
                     std::min(bgr.rows - 4, int(entries.size()) * line + 2 * pad));
  cv::Mat roi = bgr(box);
  roi *= 0.35;  // darken behind the text
  for (std::size_t i = 0; i < entries.size(); ++i) {
    const int y = box.y + pad + int(i) * line;
    cv::rectangle(bgr, {box.x + pad, y + 3}, {box.x + pad + 12, y + 13}, entries[i].second,
                  cv::FILLED);
    cv::putText(bgr, entries[i].first, {box.x + 2 * pad + 14, y + 13}, cv::FONT_HERSHEY_SIMPLEX,
                0.45, {255, 255, 255}, 1, cv::LINE_AA);
  }
}

std::vector<std::pair<std::string, cv::Scalar>> class_legend() {
  std::vector<std::pair<std::string, cv::Scalar>> out;
  for (ObjectClass c : {ObjectClass::kPedestrian, ObjectClass::kAgv, ObjectClass::kLargeObstacle,
                        ObjectClass::kSmallObstacle})
    out.emplace_back(std::string(class_name(c)), class_color(c));
  return out;
}

cv::Mat draw_fisheye_overlay(const cv::Mat& gray, const Rig& rig, Side side,
                             const std::vector<Obstacle>& obstacles,
                             const std::vector<GtObject>* ground_truth,
                             const std::vector<Obstacle>* windows) {
  cv::Mat out = to_bgr(gray);
  const RigCamera& cam = rig.camera(side);
  const Rigid3 camera_from_vehicle = cam.vehicle_from_camera.inverse();
  if (ground_truth)
    for (const GtObject& g : *ground_truth)
      if (g.cls != ObjectClass::kStructure)
        draw_cuboid_fisheye(out, cam.model, camera_from_vehicle, g.cuboid, {255, 255, 255}, 1);
  for (const Obstacle& o : obstacles) {
    const cv::Scalar color = class_color(o.cls);
    draw_cuboid_fisheye(out, cam.model, camera_from_vehicle, o.cuboid, color, 2);
    Eigen::Vector3d top = o.cuboid.center;
    top.z() += o.cuboid.size.z() / 2;
    const Projection pr = cam.model.project(camera_from_vehicle * top);
    if (!pr.valid) continue;
    const std::string label = (o.id >= 0 ? std::to_string(o.id) + " " : "") + std::string(class_name(o.cls));
    cv::putText(out, label, {int(pr.pixel.x()) + 4, int(pr.pixel.y()) - 4}, cv::FONT_HERSHEY_SIMPLEX,
                0.4, color, 1, cv::LINE_AA);
  }
  std::vector<std::pair<std::string, cv::Scalar>> legend;
  if (windows) {
    std::vector<WindowBox> boxes;
    for (const Obstacle& o : *windows)
      if (o.window) boxes.push_back(*o.window);
    draw_window_boxes(out, boxes);
    legend.emplace_back("window detection (score)", window_color());
  }
  // Every class, present or not, so that the legend stays the same from frame to frame.
  for (auto& e : class_legend()) legend.push_back(std::move(e));
  if (ground_truth) legend.emplace_back("ground truth", cv::Scalar(255, 255, 255));
  draw_legend(out, legend);
  return out;
}

cv::Mat draw_top_view(const DemCells* cells, const std::vector<Obstacle>& obstacles,
                      const ScanFrame* scan, const std::vector<GtObject>* ground_truth,
                      const Rig& rig, const TopViewOptions& o) {
  const int w = int(std::lround(2 * o.y_range_m * o.pixels_per_m));
  const int h = int(std::lround(2 * o.x_range_m * o.pixels_per_m));
  cv::Mat img(h, w, CV_8UC3, cv::Scalar(25, 25, 25));
  // Vehicle (x, y) -> image: x up, y to the left.
  auto px = [&](double x, double y) {
    return cv::Point2d(w / 2.0 - y * o.pixels_per_m, h / 2.0 - x * o.pixels_per_m);
  };
  auto ipx = [&](const Eigen::Vector2d& p) {
    const cv::Point2d q = px(p.x(), p.y());
    return cv::Point(int(std::lround(q.x * 16)), int(std::lround(q.y * 16)));
  };
  if (cells && !cells->states.empty()) {
    for (int iy = 0; iy < cells->states.rows; ++iy) {
      for (int ix = 0; ix < cells->states.cols; ++ix) {
        const DemCellState state = cells->at(ix, iy);
        if (state == DemCellState::kOutside) continue;
        const cv::Scalar color = dem_state_color(state);  // the DEM picture's colours
        const double x0 = cells->x_min + ix * cells->cell_m, y0 = cells->y_min + iy * cells->cell_m;
        const cv::Point2d a = px(x0, y0), b = px(x0 + cells->cell_m, y0 + cells->cell_m);
        cv::rectangle(img, cv::Point(int(std::lround(a.x)), int(std::lround(a.y))),
                      cv::Point(int(std::lround(b.x)) - 1, int(std::lround(b.y)) - 1), color, cv::FILLED);
      }
    }
  }
  // Range rings every 2 m and the axes, for scale.
  for (int r = 2; r <= 12; r += 2) {
    cv::circle(img, px(0, 0), int(r * o.pixels_per_m), {70, 70, 70}, 1, cv::LINE_AA);
    // Labelled where the ring crosses the -y axis (the right-hand side), inside the picture.
    const cv::Point2d at = px(0, -r);
    if (at.x + 4 < w - 24)
      cv::putText(img, std::to_string(r) + " m", {int(at.x) + 3, int(at.y) - 3}, cv::FONT_HERSHEY_SIMPLEX,
                  0.35, {130, 130, 130}, 1, cv::LINE_AA);
  }
  const EgoBody& body = rig.body();
  if (body.size.minCoeff() > 0) {
    Cuboid b{body.center, body.size, 0.0};
    std::vector<cv::Point> fp;
    for (const auto& c : b.footprint()) fp.push_back(ipx(c));
    cv::fillConvexPoly(img, fp, {120, 120, 120}, cv::LINE_AA, 4);
  }
  if (ground_truth) {
    for (const GtObject& g : *ground_truth) {
      std::vector<cv::Point> fp;
      for (const auto& c : g.cuboid.footprint()) fp.push_back(ipx(c));
      cv::polylines(img, fp, true, g.cls == ObjectClass::kStructure ? cv::Scalar(110, 110, 110)
                                                                     : cv::Scalar(255, 255, 255),
                    1, cv::LINE_AA, 4);
    }
  }
  if (scan) {
    const double step = scan->bearing_step_deg * CV_PI / 180.0;
    for (std::size_t i = 0; i < scan->ranges.size(); ++i) {
      const float r = scan->ranges[i];
      if (!std::isfinite(r)) continue;
      const double a = i * step;
      cv::circle(img, px(scan->origin.x() + r * std::cos(a), scan->origin.y() + r * std::sin(a)), 2,
                 scan_point_color(), cv::FILLED, cv::LINE_AA);
    }
  }
  // Each footprint filled half-transparent in its class colour (the DEM cells show through).
  if (!obstacles.empty()) {
    cv::Mat layer = img.clone();
    for (const Obstacle& ob : obstacles) {
      if (!ob.cuboid.center.allFinite() || ob.cuboid.center.cwiseAbs().maxCoeff() > 1e4) continue;
      std::vector<cv::Point> fp;
      for (const auto& c : ob.cuboid.footprint()) fp.push_back(ipx(c));
      cv::fillConvexPoly(layer, fp, class_color(ob.cls), cv::LINE_AA, 4);
    }
    cv::addWeighted(layer, 0.5, img, 0.5, 0, img);
  }
  for (const Obstacle& ob : obstacles) {
    const cv::Scalar color = class_color(ob.cls);
    std::vector<cv::Point> fp;
    for (const auto& c : ob.cuboid.footprint()) fp.push_back(ipx(c));
    cv::polylines(img, fp, true, color, 1, cv::LINE_AA, 4);
    for (std::size_t i = 0; i + 1 < ob.polygon.size(); ++i) {
      const bool visible = i < ob.polygon_visible.size() && ob.polygon_visible[i] &&
                           i + 1 < ob.polygon_visible.size() && ob.polygon_visible[i + 1];
      cv::line(img, ipx(ob.polygon[i]), ipx(ob.polygon[i + 1]), visible ? polygon_edge_color() : color,
               visible ? 2 : 1, cv::LINE_AA, 4);
    }
    if (ob.velocity.norm() > 0.05) {
      const Eigen::Vector2d c = ob.cuboid.center.head<2>();
      cv::arrowedLine(img, ipx(c), ipx(c + ob.velocity), color, 1, cv::LINE_AA, 4);
    }
  }
  std::vector<std::pair<std::string, cv::Scalar>> legend = class_legend();
  legend.emplace_back("polygon, visible side", polygon_edge_color());
  if (scan) legend.emplace_back("scan: nearest obstacle", scan_point_color());
  if (cells) legend.emplace_back("DEM obstacle cell", dem_state_color(DemCellState::kObstacle));
  if (ground_truth) legend.emplace_back("ground truth", cv::Scalar(255, 255, 255));
  draw_legend(img, legend);
  return img;
}

cv::Scalar id_color(std::int64_t id) {
  // Golden-angle hue steps at full saturation and value, converted HSV -> BGR by hand.
  const double h = std::fmod(double(id < 0 ? -id : id) * 137.508, 360.0) / 60.0;
  const double x = 1 - std::abs(std::fmod(h, 2.0) - 1);
  double r = 0, g = 0, b = 0;
  switch (int(h)) {
    case 0: r = 1, g = x; break;
    case 1: r = x, g = 1; break;
    case 2: g = 1, b = x; break;
    case 3: g = x, b = 1; break;
    case 4: r = x, b = 1; break;
    default: r = 1, b = x; break;
  }
  return {55 + 200 * b, 55 + 200 * g, 55 + 200 * r};
}

void draw_tracks_top_view(cv::Mat& img, const std::vector<Obstacle>& obstacles,
                          const std::vector<TrackTrail>& trails, const TopViewOptions& o) {
  // The mapping of draw_top_view: vehicle (x, y) -> image, x up, y to the left; 4 fractional bits.
  const auto ipx = [&](const Eigen::Vector2d& p) {
    return cv::Point(int(std::lround((img.cols / 2.0 - p.y() * o.pixels_per_m) * 16)),
                     int(std::lround((img.rows / 2.0 - p.x() * o.pixels_per_m) * 16)));
  };
  const auto finite = [](const Eigen::Vector2d& p) { return p.allFinite() && p.cwiseAbs().maxCoeff() < 1e4; };
  for (const TrackTrail& t : trails) {
    std::vector<cv::Point> line;
    for (const Eigen::Vector2d& p : t.points)
      if (finite(p)) line.push_back(ipx(p));
    if (line.size() >= 2) cv::polylines(img, line, false, id_color(t.id), 1, cv::LINE_AA, 4);
  }
  for (const Obstacle& ob : obstacles) {
    if (ob.track_state.empty() || !finite(ob.cuboid.center.head<2>())) continue;
    // The footprint keeps its class colour (draw_top_view); the track shows as a disc in its id's
    // colour at the centre (hollow while coasting: no detection this frame), with its velocity
    // arrow and its id beside it.
    const cv::Scalar color = id_color(ob.id);
    const Eigen::Vector2d c = ob.cuboid.center.head<2>();
    if (finite(ob.velocity) && ob.speed > 0.2)
      cv::arrowedLine(img, ipx(c), ipx(c + ob.velocity), color, 2, cv::LINE_AA, 4, 0.2);
    const cv::Point at = ipx(c);
    cv::circle(img, at, 4 * 16, color, ob.track_state == "coasting" ? 1 : cv::FILLED, cv::LINE_AA, 4);
    cv::putText(img, std::to_string(ob.id), {at.x / 16 + 6, at.y / 16 - 6}, cv::FONT_HERSHEY_SIMPLEX,
                0.4, color, 1, cv::LINE_AA);
  }
}

void draw_tracks_fisheye(cv::Mat& img, const Rig& rig, Side side,
                         const std::vector<Obstacle>& obstacles) {
  const RigCamera& cam = rig.camera(side);
  const Rigid3 camera_from_vehicle = cam.vehicle_from_camera.inverse();
  for (const Obstacle& o : obstacles) {
    if (o.track_state.empty() || !o.cuboid.center.allFinite()) continue;
    const cv::Scalar color = id_color(o.id);
    // The cuboid is outlined in its class colour (draw_fisheye_overlay); the track shows as a
    // disc in its id's colour where the obstacle stands, with "#id" on a dark plate beside it.
    const Projection pr = cam.model.project(camera_from_vehicle * Eigen::Vector3d(
                                                o.cuboid.center.x(), o.cuboid.center.y(), 0));
    if (!pr.valid) continue;
    const cv::Point at(int(std::lround(pr.pixel.x())), int(std::lround(pr.pixel.y())));
    cv::circle(img, at, o.track_state == "coasting" ? 3 : 5, color, cv::FILLED, cv::LINE_AA);
    std::string text = std::to_string(o.id);
    text.insert(text.begin(), '#');
    int base = 0;
    const cv::Size ts = cv::getTextSize(text, cv::FONT_HERSHEY_SIMPLEX, 0.45, 1, &base);
    const cv::Rect plate(at.x + 7, at.y - ts.height / 2 - 3, ts.width + 4, ts.height + 6);
    const cv::Rect inside = plate & cv::Rect(0, 0, img.cols, img.rows);
    if (inside.area() > 0) {
      cv::Mat roi = img(inside);
      roi *= 0.3;
    }
    cv::putText(img, text, {plate.x + 2, plate.y + ts.height + 2}, cv::FONT_HERSHEY_SIMPLEX, 0.45,
                color, 1, cv::LINE_AA);
  }
}

cv::Mat hstack(const std::vector<cv::Mat>& images, int height) {
  std::vector<cv::Mat> parts;
  for (const cv::Mat& m : images) {
    if (m.empty()) continue;
    cv::Mat bgr = to_bgr(m), r;
    cv::resize(bgr, r, {int(std::lround(bgr.cols * double(height) / bgr.rows)), height}, 0, 0, cv::INTER_AREA);
    parts.push_back(r);
  }
  cv::Mat out;
  if (!parts.empty()) cv::hconcat(parts, out);
  return out;
}

struct VideoSink::Impl {
  cv::VideoWriter writer;
};

VideoSink::VideoSink(std::string path, double fps) : path_(std::move(path)), fps_(fps) {}

VideoSink::~VideoSink() {
  if (impl_) impl_->writer.release();
  delete impl_;
}

void VideoSink::write(const cv::Mat& bgr) {
  if (!impl_) {
    impl_ = new Impl;
    // Even dimensions keep every codec happy.
    size_ = {bgr.cols & ~1, bgr.rows & ~1};
    for (const char* f : {"avc1", "mp4v"})
      if (impl_->writer.open(path_, cv::CAP_FFMPEG, cv::VideoWriter::fourcc(f[0], f[1], f[2], f[3]),
                             fps_, size_))
        break;
    if (!impl_->writer.isOpened()) {
      log::warn("{}: no MP4 codec available in this OpenCV build; video skipped", path_);
      path_.clear();
    }
  }
  if (!impl_->writer.isOpened()) return;
  impl_->writer.write(bgr(cv::Rect(0, 0, size_.width, size_.height)));
  ++frames_;
}

}  // namespace omni
