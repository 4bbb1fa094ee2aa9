// `omnistereo calibrate mounting`: the cameras' pose on the vehicle (height, tilt, yaw over the
// floor) from chessboards lying flat on the floor at measured places; updates rig.yaml and writes
// a JSON report. `--synthesize DIR` writes a try-out set: corner files, or images rendered here by
// ray casting the rig's own fisheye model onto a floor with the board (docs/calibration.md).
#include <array>
#include <cmath>
#include <filesystem>
#include <fmt/format.h>
#include <iostream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <optional>
#include <random>
#include <regex>

#include "command.hpp"
#include "omni/camera/calibration.hpp"
#include "omni/camera/mounting.hpp"
#include "omni/camera/mounting_floor.hpp"
#include "omni/camera/rig_io.hpp"
#include "omni/core/error.hpp"
#include "omni/core/input_limits.hpp"
#include "omni/core/thread_pool.hpp"
#include "omni/stereo/frontend.hpp"

namespace omni::cli {
namespace {

namespace fs = std::filesystem;

struct Args {
  std::string rig, camera = "left", board, corners, out, report, synthesize, true_mounting;
  std::string floor_left, floor_right;
  std::optional<double> yaw_deg;
  std::vector<std::string> images, origins;
  std::vector<double> yaws;
  double square_m = 0, max_rms_px = MountingOptions{}.max_rms_px, noise_px = 0.3;
  double place_sigma_m = MountingOptions{}.placement_sigma_m, place_sigma_deg = MountingOptions{}.placement_sigma_deg;
  unsigned seed = 1;
  bool force = false, keep_order = false, render = false;
};

// The placements `--synthesize` uses when none are given: around the built-in rig, clear of its
// ego body (from 4.5 m it hides the floor from about x -3.1 to 1.6 m and y -1.5 to 1.0 m).
const std::vector<FloorPlacement> kDefaultPlacements = {
    {2.2, 1.0, 0}, {-1.0, 2.8, 0}, {0.0, -1.8, 0}, {-4.2, 0.6, 90}};

// Comma-separated numbers, exactly `count` of them, each finite.
std::vector<double> parse_numbers(const std::string& text, std::size_t count, const std::string& option,
                                  const std::string& expected) {
  static const std::regex num(R"(\s*([-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?)\s*)");
  std::vector<double> out;
  std::size_t start = 0;
  for (;;) {
    const std::size_t comma = text.find(',', start);
    const std::string part = text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    std::smatch m;
    if (!std::regex_match(part, m, num)) throw UsageError("", option, expected, "'" + text + "'");
    out.push_back(std::stod(m[1]));
    if (!std::isfinite(out.back())) throw UsageError("", option, expected, "'" + text + "'");
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  if (out.size() != count) throw UsageError("", option, expected, "'" + text + "'");
  return out;
}

cv::Size parse_board(const std::string& text) {
  std::smatch m;
  static const std::regex re(R"((\d{1,4})[xX](\d{1,4}))");
  if (!std::regex_match(text, m, re))
    throw UsageError("", "--board", "COLSxROWS inner corners, e.g. 9x6", "'" + text + "'");
  const cv::Size s(std::stoi(m[1]), std::stoi(m[2]));
  try {
    check_board_size(s, "--board");
  } catch (const Error& e) {
    throw UsageError(e);
  }
  return s;
}

Side parse_side(const std::string& camera) {
  if (camera == "left") return Side::kLeft;
  if (camera == "right") return Side::kRight;
  throw UsageError("", "--camera", "left or right", "'" + camera + "'");
}

nlohmann::json angles_json(const MountingAngles& m) {
  return {{"x_m", m.x_m}, {"y_m", m.y_m}, {"height_m", m.height_m}, {"tilt_deg", m.tilt_deg},
          {"tilt_heading_deg", m.tilt_heading_deg}, {"yaw_deg", m.yaw_deg},
          {"pitch_deg", m.pitch_deg}, {"roll_deg", m.roll_deg}};
}

nlohmann::json matrix_json(const Eigen::Matrix4d& m) {
  nlohmann::json j = nlohmann::json::array();
  for (int r = 0; r < 4; ++r) j.push_back({m(r, 0), m(r, 1), m(r, 2), m(r, 3)});
  return j;
}

// The rig with `side`'s camera at vehicle_from_camera and the other moved with it.
Rig moved_to(const Rig& rig, Side side, const Rigid3& vehicle_from_camera) {
  const Rigid3 correction = vehicle_from_camera * rig.camera(side).vehicle_from_camera.inverse();
  RigCamera l = rig.left(), r = rig.right();
  l.vehicle_from_camera = correction * l.vehicle_from_camera;
  r.vehicle_from_camera = correction * r.vehicle_from_camera;
  return Rig(l, r, rig.body());
}

// An 8-bit image of the side camera seeing one face-up board on a grey floor: each pixel the mean
// of 2x2 rays through the fisheye model, the ego body dark, sensor noise on top (seeded per row).
cv::Mat render_floor_board(const Rig& rig, Side side, cv::Size board, double square,
                           const FloorPlacement& place, double noise_dn, unsigned seed) {
  const RigCamera& cam = rig.camera(side);
  const Fisheye& m = cam.model;
  const Rigid3 board_from_vehicle = floor_board_pose(place.x_m, place.y_m, place.yaw_deg).inverse();
  const Eigen::Vector3d centre = cam.vehicle_from_camera.translation();
  const cv::Mat body = rig.body_mask(side);
  cv::Mat img(m.height(), m.width(), CV_8U);
  // The board: (cols + 1) x (rows + 1) squares around the inner corners, a white margin of half a
  // square around them.
  const double x0 = -square, x1 = board.width * square, y0 = -square, y1 = board.height * square;
  const double margin = 0.5 * square;
  ThreadPool::shared().parallel_for(0, std::size_t(m.height()), [&](std::size_t begin, std::size_t end) {
    for (std::size_t v = begin; v < end; ++v) {
      std::mt19937 rng(seed * 7919u + unsigned(v));
      std::normal_distribution<double> noise(0, noise_dn);
      auto* row = img.ptr<std::uint8_t>(int(v));
      for (int u = 0; u < m.width(); ++u) {
        double sum = 0;
        for (int s = 0; s < 4; ++s) {
          const Eigen::Vector2d px(u + (s % 2 - 0.5) / 2.0, double(v) + (s / 2 - 0.5) / 2.0);
          const Unprojection ray = m.unproject(px);
          double value = 0.0;  // outside the lens's image circle
          if (ray.valid) {
            const Eigen::Vector3d d = cam.vehicle_from_camera.rotate(ray.ray);
            value = 0.55;  // walls and ceiling
            if (d.z() < -1e-9) {
              const Eigen::Vector3d p = centre + d * (-centre.z() / d.z());
              const Eigen::Vector3d q = board_from_vehicle * p;
              value = 0.35 + 0.04 * std::sin(1.3 * p.x()) * std::sin(1.1 * p.y());  // the floor
              if (q.x() >= x0 - margin && q.x() <= x1 + margin && q.y() >= y0 - margin && q.y() <= y1 + margin) {
                value = 0.9;
                if (q.x() >= x0 && q.x() < x1 && q.y() >= y0 && q.y() < y1) {
                  const int i = int(std::floor(q.x() / square)), j = int(std::floor(q.y() / square));
                  value = ((i + j) & 1) ? 0.9 : 0.05;
                }
              }
            }
          }
          sum += value;
        }
        double dn = 255.0 * sum / 4.0;
        if (body.at<std::uint8_t>(int(v), u)) dn = 40;
        row[u] = cv::saturate_cast<std::uint8_t>(dn + noise(rng));
      }
    }
  });
  return img;
}

int synthesize(const Args& a) {
  const Side side = parse_side(a.camera);
  const Rig start = a.rig.empty() ? default_forklift_rig() : read_rig(a.rig);
  Rig truth = start;
  if (!a.true_mounting.empty()) {
    const auto v = parse_numbers(a.true_mounting, 6, "--true-mounting",
                                 "X,Y,HEIGHT,YAW,PITCH,ROLL (m and degrees), e.g. 0,0.15,4.4,2,1,-1");
    truth = moved_to(start, side, mounting_pose(v[0], v[1], v[2], v[3], v[4], v[5]));
  }
  const cv::Size board = a.board.empty() ? cv::Size(9, 6) : parse_board(a.board);
  const double square = a.square_m > 0 ? a.square_m : 0.15;
  if (a.origins.size() != a.yaws.size())
    throw UsageError("", "--board-yaw", fmt::format("one --board-yaw for each --board-origin ({})", a.origins.size()),
                     std::to_string(a.yaws.size()));
  std::vector<FloorPlacement> places;
  for (std::size_t i = 0; i < a.origins.size(); ++i) {
    const auto xy = parse_numbers(a.origins[i], 2, "--board-origin", "X,Y in metres, e.g. 2.2,1.0");
    places.push_back({xy[0], xy[1], a.yaws[i]});
  }
  if (places.empty()) places = kDefaultPlacements;
  std::vector<FloorBoard> boards;
  try {
    boards = synthesize_floor_boards(truth, side, board, square, places, a.noise_px, a.seed);
  } catch (const Error& e) {
    throw Error("", e.field() + " (--board-origin/--board-yaw)", e.expected(), e.got());
  }

  const fs::path d(a.synthesize);
  std::vector<std::string> files = {"rig.yaml", "truth_rig.yaml", "floor_corners.yaml"};
  for (std::size_t i = 0; a.render && i < places.size(); ++i) files.push_back(fmt::format("floor_{}.png", i));
  fs::create_directories(d);
  for (const auto& f : files) check_output_file(d / f, a.force, "--synthesize");
  for (const auto& f : files) remove_symlink(d / f);
  write_rig(start, (d / "rig.yaml").string());
  write_rig(truth, (d / "truth_rig.yaml").string());
  std::vector<std::vector<cv::Point2d>> corners;
  for (const auto& b : boards) corners.push_back(b.corners);
  write_corner_file(corners, (d / "floor_corners.yaml").string());
  for (std::size_t i = 0; a.render && i < places.size(); ++i)
    write_image_atomic(d / fmt::format("floor_{}.png", i),
                       render_floor_board(truth, side, board, square, places[i], 2.0, a.seed + unsigned(i)));

  const MountingAngles t = mounting_angles(truth.camera(side).vehicle_from_camera);
  std::cout << fmt::format(
      "wrote {} board placements ({}x{} board, {} m squares, {} px corner noise) seen by the {} camera to {}\n"
      "  true mounting: height {:.4f} m, tilt {:.3f} deg, yaw {:.3f} deg (truth_rig.yaml; rig.yaml is the start)\n"
      "try: omnistereo calibrate mounting --rig {} {} --board {}x{} --square {}",
      places.size(), board.width, board.height, square, a.noise_px, a.camera, d.string(), t.height_m,
      t.tilt_deg, t.yaw_deg, (d / "rig.yaml").string(),
      a.render ? "--image " + (d / "floor_0.png").string() + " ..." : "--corners " + (d / "floor_corners.yaml").string(),
      board.width, board.height, square);
  for (const auto& p : places) std::cout << fmt::format(" --board-origin {},{} --board-yaw {}", p.x_m, p.y_m, p.yaw_deg);
  if (side != Side::kLeft) std::cout << " --camera " << a.camera;
  std::cout << " --out " << (d / "mounted_rig.yaml").string() << "\n";
  return 0;
}

cv::Mat read_gray(const std::string& path, const Fisheye& m, const std::string& option) {
  check_readable_file(path, "an image", limits::kMaxImageBytes);
  const cv::Mat img = cv::imread(path, cv::IMREAD_GRAYSCALE);
  if (img.empty()) throw Error(path, "", "a readable image (PNG, JPEG, ...)");
  if (img.cols != m.width() || img.rows != m.height())
    throw Error(path, "image size", fmt::format("{}x{} as the rig's cameras ({})", m.width(), m.height(), option),
                fmt::format("{}x{}", img.cols, img.rows));
  return img;
}

// Height and tilt from the floor plane of one stereo pair (the project's stereo front end over
// the whole disparity range, so that a wrong present mounting does not narrow the search).
int run_floor(const Args& a) {
  if (a.rig.empty()) throw UsageError("", "--rig", "the rig.yaml to update (intrinsics and the left-right pose)");
  if (a.out.empty()) throw UsageError("", "--out", "the rig.yaml path to write");
  if (a.floor_left.empty() || a.floor_right.empty())
    throw UsageError("", a.floor_left.empty() ? "--floor-left" : "--floor-right",
                     "--floor-left and --floor-right together (a stereo pair of the floor)");
  if (!a.images.empty() || !a.corners.empty())
    throw UsageError("", "--floor-left", "either a floor stereo pair or boards (--image/--corners), not both");
  if (a.yaw_deg && !std::isfinite(*a.yaw_deg)) throw UsageError("", "--yaw", "a finite angle in degrees");
  if (a.camera != "left")
    throw UsageError("", "--camera", "left with --floor-left/--floor-right (the stereo cloud is the left camera's)",
                     "'" + a.camera + "'");
  const std::vector<std::pair<std::string, std::string>> inputs = {{a.floor_left, "--floor-left"},
                                                                   {a.floor_right, "--floor-right"}};
  refuse_output_is_input(a.out, "--out", inputs);
  refuse_output_is_input(a.report, "--report", inputs);
  refuse_output_is_input(a.report, "--report", {{a.out, "--out"}, {a.rig, "--rig"}});
  check_output_file(a.out, a.force, "--out");
  if (!a.report.empty()) check_output_file(a.report, a.force, "--report");
  const Rig rig = read_rig(a.rig);
  const cv::Mat left = read_gray(a.floor_left, rig.left().model, "--floor-left");
  const cv::Mat right = read_gray(a.floor_right, rig.right().model, "--floor-right");
  StereoFrontendOptions so;
  so.disparity_window.size_px = 0;
  StereoFrontend frontend(rig, so);
  PointCloud cloud;
  frontend.process(left, right, cloud);
  // The cloud is in the vehicle frame of the present mounting: back into the left camera's.
  const Rigid3 camera_from_vehicle = rig.left().vehicle_from_camera.inverse();
  std::vector<Eigen::Vector3d> pts;
  pts.reserve(cloud.size());
  for (const auto& p : cloud.points) pts.push_back(camera_from_vehicle * p.p_vehicle.cast<double>());
  FloorPlaneFit fit;
  try {
    fit = fit_floor_plane(pts, rig.left().vehicle_from_camera, {}, a.yaw_deg);
  } catch (const Error& e) {
    throw Error(a.floor_left, "floor plane", e.expected(), e.got());
  }
  const Rig out = moved_to(rig, Side::kLeft, fit.vehicle_from_camera);
  remove_symlink(a.out);
  write_rig(out, a.out);
  const MountingAngles m = mounting_angles(fit.vehicle_from_camera);
  const MountingAngles before = mounting_angles(rig.left().vehicle_from_camera);
  std::printf("floor plane: %d of %d stereo points within 8 m on it, rms %.4f m\n", fit.inliers, fit.used, fit.rms_m);
  std::printf("left camera mounting (vehicle frame, x forward, y left, z up):\n");
  std::printf("  height %.4f m, tilt %.3f deg off vertical, leaning towards heading %.1f deg\n", m.height_m,
              m.tilt_deg, m.tilt_heading_deg);
  std::printf("  yaw    %.3f deg (%s), x %.4f m, y %.4f m (kept: a plane does not give them)\n", m.yaw_deg,
              a.yaw_deg ? "--yaw" : "kept", m.x_m, m.y_m);
  std::printf("  was    height %.4f m, tilt %.3f deg, yaw %.3f deg (%s)\n", before.height_m, before.tilt_deg,
              before.yaw_deg, a.rig.c_str());
  std::printf("wrote %s (both cameras moved together; their relative pose kept)\n", a.out.c_str());
  if (!a.report.empty()) {
    const nlohmann::json rep = {
        {"camera", "left"},
        {"source", "floor plane"},
        {"mounting", angles_json(m)},
        {"vehicle_from_camera", matrix_json(fit.vehicle_from_camera.matrix())},
        {"previous", angles_json(before)},
        {"floor_plane", {{"normal_camera", {fit.normal_camera.x(), fit.normal_camera.y(), fit.normal_camera.z()}},
                         {"distance_m", fit.distance_m}, {"inliers", fit.inliers}, {"points", fit.used},
                         {"rms_m", fit.rms_m}}},
        {"yaw", a.yaw_deg ? "--yaw" : "kept"},
        {"rig", a.out}};
    remove_symlink(a.report);
    write_json_atomic(a.report, rep);
    std::printf("wrote %s\n", a.report.c_str());
  }
  return 0;
}

int run(const Args& a) {
  if (!a.synthesize.empty()) return synthesize(a);
  if (!a.floor_left.empty() || !a.floor_right.empty()) return run_floor(a);
  if (a.rig.empty()) throw UsageError("", "--rig", "the rig.yaml to update (intrinsics and the left-right pose)");
  if (a.out.empty()) throw UsageError("", "--out", "the rig.yaml path to write");
  if (a.images.empty() == a.corners.empty())
    throw UsageError("", "input", "either --image (once per board placement) or --corners");
  if (a.board.empty() || !(a.square_m > 0))
    throw UsageError("", "--board", "--board COLSxROWS and --square M (the board's inner corners and square size)");
  const cv::Size board = parse_board(a.board);
  if (!a.images.empty() && board.width == board.height)
    throw UsageError("", "--board", "a board whose column and row counts differ (a square one has no first row)",
                     "'" + a.board + "'");
  const Side side = parse_side(a.camera);
  std::vector<std::pair<std::string, std::string>> inputs = {{a.corners, "--corners"}};
  for (const auto& i : a.images) inputs.emplace_back(i, "--image");
  refuse_output_is_input(a.out, "--out", inputs);
  inputs.emplace_back(a.rig, "--rig");
  refuse_output_is_input(a.report, "--report", inputs);
  refuse_output_is_input(a.report, "--report", {{a.out, "--out"}});
  // --out may be --rig itself (updating it in place), with --force as for any existing file.
  check_output_file(a.out, a.force, "--out");
  if (!a.report.empty()) check_output_file(a.report, a.force, "--report");
  const Rig rig = read_rig(a.rig);

  // The corners of each placement, in order.
  std::vector<std::pair<std::string, std::vector<cv::Point2d>>> found;
  std::vector<cv::Mat> images;
  if (!a.corners.empty()) {
    const auto lists = read_corner_file(a.corners);
    for (std::size_t i = 0; i < lists.size(); ++i)
      found.emplace_back(fs::path(a.corners).filename().string() + " image_" + std::to_string(i), lists[i]);
  } else {
    for (const auto& path : a.images) {
      check_readable_file(path, "an image", limits::kMaxImageBytes);
      const cv::Mat img = cv::imread(path, cv::IMREAD_GRAYSCALE);
      if (img.empty()) throw Error(path, "", "a readable image (PNG, JPEG, ...)");
      const Fisheye& m = rig.camera(side).model;
      if (img.cols != m.width() || img.rows != m.height())
        throw Error(path, "image size", fmt::format("{}x{} as the {} camera in {}", m.width(), m.height(), a.camera, a.rig),
                    fmt::format("{}x{}", img.cols, img.rows));
      images.push_back(img);
    }
  }
  const std::size_t count = a.corners.empty() ? images.size() : found.size();
  const std::string per = a.corners.empty() ? "--image" : "node of --corners";
  if (a.origins.size() != count)
    throw UsageError("", "--board-origin", fmt::format("one --board-origin X,Y for each {} ({})", per, count),
                     std::to_string(a.origins.size()));
  if (a.yaws.size() != count)
    throw UsageError("", "--board-yaw", fmt::format("one --board-yaw DEG for each {} ({})", per, count),
                     std::to_string(a.yaws.size()));
  std::vector<FloorPlacement> places;
  for (std::size_t i = 0; i < count; ++i) {
    const auto xy = parse_numbers(a.origins[i], 2, "--board-origin", "X,Y in metres, e.g. 2.2,1.0");
    if (!std::isfinite(a.yaws[i])) throw UsageError("", "--board-yaw", "a finite angle in degrees");
    places.push_back({xy[0], xy[1], a.yaws[i]});
  }
  // In an image, the board is looked for where the rig's present mounting puts it (then anywhere).
  for (std::size_t i = 0; i < images.size(); ++i) {
    const cv::Rect w = predicted_board_window(rig.camera(side), board, a.square_m, places[i]);
    std::vector<cv::Point2d> corners;
    try {
      corners = find_floor_board(images[i](w), board, a.images[i]);
      for (auto& c : corners) c += cv::Point2d(w.x, w.y);
    } catch (const Error&) {
      if (w.area() == images[i].size().area()) throw;
      corners = find_floor_board(images[i], board, a.images[i]);
    }
    found.emplace_back(fs::path(a.images[i]).filename().string(), corners);
  }
  std::vector<FloorBoard> boards;
  for (std::size_t i = 0; i < found.size(); ++i) {
    const auto xy = std::array<double, 2>{places[i].x_m, places[i].y_m};
    boards.push_back({found[i].first, board, a.square_m, found[i].second, xy[0], xy[1], a.yaws[i]});
  }

  MountingOptions opts;
  opts.either_order = !a.keep_order;
  opts.max_rms_px = a.max_rms_px;
  opts.placement_sigma_m = a.place_sigma_m;
  opts.placement_sigma_deg = a.place_sigma_deg;
  const MountingResult r = calibrate_mounting(rig, side, boards, opts);
  remove_symlink(a.out);
  write_rig(r.rig, a.out);

  const MountingAngles& m = r.angles;
  const MountingAngles before = mounting_angles(rig.camera(side).vehicle_from_camera);
  std::printf("%-28s %7s %-16s %7s %7s %9s %8s   %s\n", "board", "corners", "order", "rms px", "max px",
              "moved m", "turn deg", "alone: height m, tilt deg, yaw deg");
  for (const auto& b : r.boards)
    std::printf("%-28s %7d %-16s %7.3f %7.3f %9.4f %8.3f   %.4f %.3f %.3f\n", b.name.c_str(), b.corners,
                board_order_name(b.order), b.rms_px, b.max_px, b.shift_m, b.turn_deg, b.alone.height_m,
                b.alone.tilt_deg, b.alone.yaw_deg);
  for (const auto& b : r.boards)
    if (b.order >= 2)
      std::printf("note: %s's corners fit only mirrored: the detector numbered them so, or its place was "
                  "measured from a corner with the board on the left (then x, y are off)\n", b.name.c_str());
  std::printf("%s camera mounting (vehicle frame, x forward, y left, z up):\n", a.camera.c_str());
  std::printf("  height %.4f m (+- %.4f), at x %.4f m, y %.4f m\n", m.height_m, r.height_sigma_m, m.x_m, m.y_m);
  std::printf("  tilt   %.3f deg off vertical (+- %.3f), leaning towards heading %.1f deg\n", m.tilt_deg,
              r.tilt_sigma_deg, m.tilt_heading_deg);
  std::printf("  yaw    %.3f deg (+- %.3f), pitch %.3f deg, roll %.3f deg\n", m.yaw_deg, r.yaw_sigma_deg,
              m.pitch_deg, m.roll_deg);
  std::printf("  fit    %d corners on %zu boards: rms %.3f px, median %.3f px, max %.3f px (corner noise %.3f px)\n",
              r.corners, r.boards.size(), r.rms_px, r.median_px, r.max_px, r.corner_sigma_px);
  std::printf("  was    height %.4f m, tilt %.3f deg, yaw %.3f deg (%s)\n", before.height_m, before.tilt_deg,
              before.yaw_deg, a.rig.c_str());
  std::printf("wrote %s (both cameras moved together; their relative pose kept)\n", a.out.c_str());

  if (!a.report.empty()) {
    nlohmann::json per_board = nlohmann::json::array();
    for (std::size_t i = 0; i < r.boards.size(); ++i) {
      const BoardFit& b = r.boards[i];
      per_board.push_back({{"name", b.name}, {"corners", b.corners}, {"order", board_order_name(b.order)},
                           {"placement", {{"x_m", boards[i].x_m}, {"y_m", boards[i].y_m}, {"yaw_deg", boards[i].yaw_deg}}},
                           {"fitted", {{"x_m", b.fitted.x_m}, {"y_m", b.fitted.y_m}, {"yaw_deg", b.fitted.yaw_deg}}},
                           {"moved_m", b.shift_m}, {"turned_deg", b.turn_deg},
                           {"rms_px", b.rms_px}, {"max_px", b.max_px}, {"alone_rms_px", b.alone_rms_px},
                           {"alone", angles_json(b.alone)}});
    }
    const nlohmann::json rep = {
        {"camera", a.camera},
        {"board", {{"cols", board.width}, {"rows", board.height}, {"square_m", a.square_m}}},
        {"mounting", angles_json(m)},
        {"sigma", {{"height_m", r.height_sigma_m}, {"tilt_deg", r.tilt_sigma_deg}, {"yaw_deg", r.yaw_sigma_deg}}},
        {"vehicle_from_camera", matrix_json(r.vehicle_from_camera.matrix())},
        {"previous", angles_json(before)},
        {"fit", {{"corners", r.corners}, {"rms_px", r.rms_px}, {"median_px", r.median_px},
                 {"max_px", r.max_px}, {"corner_sigma_px", r.corner_sigma_px}, {"iterations", r.iterations},
                 {"placement_sigma_m", a.place_sigma_m}, {"placement_sigma_deg", a.place_sigma_deg}}},
        {"boards", per_board},
        {"rig", a.out}};
    remove_symlink(a.report);
    write_json_atomic(a.report, rep);
    std::printf("wrote %s\n", a.report.c_str());
  }
  return 0;
}

const RegisterCommand kMounting(
    "mounting",
    "The cameras' pose on the vehicle (height, tilt, yaw) from chessboards lying on the floor at "
    "measured places; updates rig.yaml",
    [](CLI::App& app) -> std::function<int()> {
      auto a = std::make_shared<Args>();
      app.fallthrough(false);
      app.add_option("--rig", a->rig, "rig.yaml to update: its intrinsics and left-right pose are kept, its mounting is the start (with --synthesize: the rig to simulate, default the built-in one)");
      app.add_option("--camera", a->camera, "The camera that saw the boards: left or right (default left)");
      app.add_option("--image", a->images, "Image of one board placement (repeat, one per placement, in the order of --board-origin)")->group("Input");
      app.add_option("--corners", a->corners, "Corner file (nodes image_0, image_1, ...: one per placement) instead of images")->group("Input");
      app.add_option("--board", a->board, "Inner corners COLSxROWS, e.g. 9x6 (with --synthesize default 9x6)")->group("Input");
      app.add_option("--square", a->square_m, "Chessboard square size, m (with --synthesize default 0.15)")->group("Input")->check(CLI::Range(1e-4, 10.0));
      app.add_option("--board-origin", a->origins, "X,Y of the board's first inner corner on the floor, m, vehicle frame (repeat, one per placement)")->group("Input");
      app.add_option("--board-yaw", a->yaws, "Direction of the board's first row, deg counter-clockwise from +x seen from above (repeat, one per placement)")->group("Input");
      app.add_option("--out", a->out, "rig.yaml to write (may be --rig itself, with --force)");
      app.add_option("--report", a->report, "JSON report to write");
      app.add_flag("--force", a->force, "Replace existing output files");
      app.add_flag("--keep-order", a->keep_order, "Use each board's corners in the order given (default: the order that fits the rig's present mounting best)");
      app.add_option("--max-rms", a->max_rms_px, "A fit worse than this is an error, px")->check(CLI::Range(0.01, 1000.0));
      app.add_option("--placement-sigma-m", a->place_sigma_m, "How well each board's place was measured, m, 1 sigma (default 0.01; 0 holds the places as measured)")->check(CLI::Range(0.0, 10.0));
      app.add_option("--placement-sigma-deg", a->place_sigma_deg, "How well each board's yaw was measured, deg, 1 sigma (default 0.5; 0 holds the places as measured)")->check(CLI::Range(0.0, 90.0));
      app.add_option("--floor-left", a->floor_left, "Left image of a stereo pair of the floor: height and tilt from its plane (instead of boards)")->group("From the floor plane");
      app.add_option("--floor-right", a->floor_right, "Right image of that pair")->group("From the floor plane");
      app.add_option("--yaw", a->yaw_deg, "The left camera's yaw, deg, measured (default: kept from --rig)")->group("From the floor plane");
      app.add_option("--synthesize", a->synthesize, "Write a synthetic set to DIR (rig.yaml, truth_rig.yaml, floor_corners.yaml) and exit")->group("Synthetic boards");
      app.add_option("--true-mounting", a->true_mounting, "X,Y,HEIGHT,YAW,PITCH,ROLL of the simulated camera, m and deg (default: the --rig's)")->group("Synthetic boards");
      app.add_flag("--render", a->render, "Also render floor_N.png, one image per placement")->group("Synthetic boards");
      app.add_option("--noise", a->noise_px, "Synthetic corner noise, px (default 0.3)")->group("Synthetic boards")->check(CLI::Range(0.0, 10.0));
      app.add_option("--seed", a->seed, "Synthetic noise seed")->group("Synthetic boards");
      return [a] { return run(*a); };
    },
    "calibrate");

}  // namespace
}  // namespace omni::cli
