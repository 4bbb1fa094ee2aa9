// `omnistereo calibrate`: fisheye stereo calibration from chessboard images or corner files, and
// Kalibr camchain import; writes rig.yaml and a JSON report. `calibrate mounting`
// (cmd_calibrate_mounting.cpp) is its subcommand.
#include <algorithm>
#include <array>
#include <filesystem>
#include <iostream>
#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <regex>

#include "command.hpp"
#include "image_mask.hpp"
#include "omni/camera/calibration.hpp"
#include "omni/camera/image_circle.hpp"
#include "omni/camera/rig_io.hpp"
#include "omni/core/error.hpp"
#include "omni/core/log.hpp"

namespace omni::cli {
namespace {

namespace fs = std::filesystem;

// "WxH" with each side in [1, max_side].
cv::Size parse_size(const std::string& text, const std::string& option, const std::string& what,
                    int max_side) {
  std::smatch m;
  static const std::regex re(R"((\d{1,9})[xX](\d{1,9}))");
  const std::string expected = what + ", each 1-" + std::to_string(max_side);
  if (!std::regex_match(text, m, re)) throw UsageError("", option, expected, "'" + text + "'");
  const int w = std::stoi(m[1]), h = std::stoi(m[2]);
  if (w < 1 || h < 1 || w > max_side || h > max_side) throw UsageError("", option, expected, "'" + text + "'");
  return {w, h};
}

nlohmann::json matrix_json(const cv::Matx33d& m) {
  nlohmann::json j = nlohmann::json::array();
  for (int r = 0; r < 3; ++r) j.push_back({m(r, 0), m(r, 1), m(r, 2)});
  return j;
}

void refuse_overwrite(const std::string& path, bool force, const std::string& option) {
  if (!path.empty()) check_output_file(path, force, option);
}

// rig.yaml and corner files are written by the camera layer, which opens the path as given: a
// link there is removed first so that the file replaces it instead of being written through.
void replace_link(const std::string& path) { remove_symlink(path); }

struct Args {
  std::string left_images, right_images, board, left_corners, right_corners, object_points;
  std::string image_size, out, report, mounting, kalibr, synthesize;
  double square_m = 0, fov_deg = 0, noise_px = 0.2;
  int views = 25;
  unsigned seed = 1;
  bool force = false;
};

int write_synthetic(const Args& a) {
  const Rig truth = a.mounting.empty() ? default_forklift_rig() : read_rig(a.mounting);
  const cv::Size board = a.board.empty() ? cv::Size(9, 6) : parse_size(a.board, "--board", "COLSxROWS inner corners", kMaxBoardSide);
  const double square = a.square_m > 0 ? a.square_m : 0.08;
  const CornerViews views = synthesize_board_views(truth, board, square, a.views, a.noise_px, a.seed);
  fs::create_directories(a.synthesize);
  const fs::path d(a.synthesize);
  const char* files[] = {"left_corners.yaml", "right_corners.yaml", "object_points.yaml",
                         "truth_rig.yaml", "camchain.yaml"};
  for (const char* f : files) refuse_overwrite((d / f).string(), a.force, "--synthesize");
  for (const char* f : files) replace_link((d / f).string());
  write_corner_files(views, (d / "left_corners.yaml").string(), (d / "right_corners.yaml").string(),
                     (d / "object_points.yaml").string());
  write_rig(truth, (d / "truth_rig.yaml").string());
  write_kalibr_camchain(truth, (d / "camchain.yaml").string());  // to try --from-kalibr
  std::cout << "wrote " << views.size() << " synthetic views (" << board.width << "x" << board.height
            << " board, " << square << " m squares, " << a.noise_px << " px noise) to " << d.string()
            << "\n  image size " << views.image_size.width << "x" << views.image_size.height
            << ", true baseline " << truth.baseline() << " m, true fx " << truth.left().model.fx()
            << "\n";
  return 0;
}

int run(const Args& a) {
  if (!a.synthesize.empty()) return write_synthetic(a);
  if (a.out.empty()) throw UsageError("", "--out", "the rig.yaml path to write");
  const std::vector<std::pair<std::string, std::string>> inputs = {
      {a.left_corners, "--left-corners"}, {a.right_corners, "--right-corners"},
      {a.object_points, "--object-points"}, {a.mounting, "--mounting"}, {a.kalibr, "--from-kalibr"}};
  refuse_output_is_input(a.out, "--out", inputs);
  refuse_output_is_input(a.report, "--report", inputs);
  refuse_output_is_input(a.report, "--report", {{a.out, "--out"}});
  refuse_overwrite(a.out, a.force, "--out");
  refuse_overwrite(a.report, a.force, "--report");
  const Rig mounting = a.mounting.empty() ? default_forklift_rig() : read_rig(a.mounting);

  if (!a.kalibr.empty()) {
    // Kalibr records neither the field of view nor the mounting: say what stands in for them.
    std::array<ImageCircle, 2> circles;
    const std::string* globs[2] = {&a.left_images, &a.right_images};
    const char* flags[2] = {"--left-images", "--right-images"};
    for (int side = 0; side < 2; ++side) {
      if (globs[side]->empty() || a.fov_deg > 0) continue;
      ImageCircleFinder finder;
      for (const std::string& p : expand_glob(*globs[side], flags[side])) finder.add(load_gray(p, flags[side]));
      circles[side] = finder.find();
      if (!circles[side].found) log::warn("{}: no image circle found in those images", flags[side]);
    }
    std::vector<std::string> choices;
    const Rig rig = import_kalibr_camchain(a.kalibr, mounting.left().vehicle_from_camera, a.fov_deg,
                                           mounting.body(), &choices, circles);
    for (const auto& c : choices)
      std::cout << c << " (Kalibr records none; --fov-deg sets it, or --left-images/--right-images "
                        "find the image circle)\n";
    const Eigen::Vector3d at = rig.left().vehicle_from_camera.translation();
    std::cout << fmt::format("mounting (Kalibr records none): the left camera at x {:.2f}, y {:.2f}, "
                             "z {:.2f} m in the vehicle frame, from {}; --mounting RIG sets it\n",
                             at.x(), at.y(), at.z(),
                             a.mounting.empty() ? std::string("the built-in forklift rig") : a.mounting);
    replace_link(a.out);
    write_rig(rig, a.out);
    std::cout << "imported " << a.kalibr << " -> " << a.out << " (baseline " << rig.baseline() << " m)\n";
    return 0;
  }

  CornerViews views;
  const bool from_images = !a.left_images.empty() || !a.right_images.empty();
  const bool from_corners = !a.left_corners.empty() || !a.right_corners.empty() || !a.object_points.empty();
  if (from_images == from_corners)
    throw UsageError("", "input", "either --left-images/--right-images/--board/--square or "
                                  "--left-corners/--right-corners/--object-points/--image-size");
  if (from_images) {
    if (a.left_images.empty() || a.right_images.empty() || a.board.empty() || !(a.square_m > 0))
      throw UsageError("", "--left-images", "--left-images, --right-images, --board COLSxROWS and --square M together");
    const cv::Size board = parse_size(a.board, "--board", "COLSxROWS inner corners", kMaxBoardSide);
    check_board_size(board, "--board");
    const auto left = expand_glob(a.left_images, "--left-images");
    const auto right = expand_glob(a.right_images, "--right-images");
    views = detect_chessboard_views(left, right, board, a.square_m);
  } else {
    if (a.left_corners.empty() || a.right_corners.empty() || a.object_points.empty() || a.image_size.empty())
      throw UsageError("", "--left-corners", "--left-corners, --right-corners, --object-points and --image-size together");
    views = read_corner_files(a.left_corners, a.right_corners, a.object_points,
                              parse_size(a.image_size, "--image-size", "WxH in pixels", limits::kMaxImageSide));
  }
  for (const auto& r : views.rejected) log::warn("view rejected: {}", r);

  CalibrationOptions opts;
  opts.fov_deg = a.fov_deg;
  opts.mounting = mounting;
  const CalibrationResult r = calibrate_stereo(views, opts);
  replace_link(a.out);
  write_rig(r.rig, a.out);

  std::printf("%-24s %10s %10s\n", "view", "left px", "right px");
  for (const auto& v : r.per_view) std::printf("%-24s %10.3f %10.3f\n", v.name.c_str(), v.left_rms_px, v.right_rms_px);
  for (const auto* c : {&r.left, &r.right})
    std::printf("%-5s fx %.3f fy %.3f cx %.3f cy %.3f  k %.6f %.6f %.6f %.6f  rms %.3f px\n",
                c == &r.left ? "left" : "right", c->K(0, 0), c->K(1, 1), c->K(0, 2), c->K(1, 2),
                c->D[0], c->D[1], c->D[2], c->D[3], c->rms_px);
  std::printf("stereo T [%.5f %.5f %.5f] m, baseline %.5f m, rms %.3f px, %d views used, %zu rejected\n",
              r.T[0], r.T[1], r.T[2], r.rig.baseline(), r.stereo_rms_px, r.views_used, r.rejected.size());
  std::printf("views: %d pairs, board found in %d left, %d right, %d both\n", views.pairs,
              views.found_left, views.found_right, views.found_both);
  for (int s = 0; s < 2; ++s) {
    const ImageCircle& c = views.circles[std::size_t(s)];
    const std::string circle =
        !c.found ? "image circle unknown (corner files: the frame corners bound the view)"
        : c.cropped ? "the lens lights the frame to its border"
                    : fmt::format("image circle centre ({:.1f}, {:.1f}) px, radius {:.1f} px",
                                  c.centre.x, c.centre.y, c.radius_px);
    const FieldOfViewChoice& f = (s == 0 ? r.left : r.right).fov;
    std::printf("%-5s %s; %s\n", s == 0 ? "left" : "right", circle.c_str(),
                f.bound == "--fov-deg" ? fmt::format("field of view {:.2f} deg (--fov-deg)", f.fov_deg).c_str()
                                       : f.explain().c_str());
  }
  std::printf("wrote %s\n", a.out.c_str());

  if (!a.report.empty()) {
    nlohmann::json per_view = nlohmann::json::array();
    for (const auto& v : r.per_view) per_view.push_back({{"name", v.name}, {"left_rms", v.left_rms_px}, {"right_rms", v.right_rms_px}});
    auto cam = [&](const CameraCalibration& c, const ImageCircle& circle) {
      nlohmann::json fov{{"fov_deg", c.fov.fov_deg}, {"bound", c.fov.bound}, {"reach_deg", c.fov.reach_deg},
                         {"measured_at", c.fov.rim}, {"polynomial_turn_deg", c.fov.turn_deg}};
      nlohmann::json circ{{"found", circle.found}, {"cropped", circle.cropped}};
      if (circle.found && !circle.cropped)
        circ.update({{"centre", {circle.centre.x, circle.centre.y}}, {"radius_px", circle.radius_px}});
      return nlohmann::json{{"K", matrix_json(c.K)}, {"D", {c.D[0], c.D[1], c.D[2], c.D[3]}},
                            {"rms", c.rms_px}, {"alone_rms", c.alone_rms_px},
                            {"field_of_view", fov}, {"image_circle", circ}};
    };
    const nlohmann::json rep = {
        {"left", cam(r.left, views.circles[0])},
        {"right", cam(r.right, views.circles[1])},
        {"stereo", {{"R", matrix_json(r.R)}, {"T", {r.T[0], r.T[1], r.T[2]}}, {"rms", r.stereo_rms_px}, {"baseline", r.rig.baseline()}}},
        {"views_used", r.views_used},
        {"views", {{"pairs", views.pairs}, {"found_left", views.found_left},
                   {"found_right", views.found_right}, {"found_both", views.found_both},
                   {"used", r.views_used}}},
        {"per_view", per_view},
        {"rejected", r.rejected}};
    write_json_atomic(a.report, rep);
    std::printf("wrote %s\n", a.report.c_str());
  }
  return 0;
}

const RegisterCommand kCalibrate(
    "calibrate", "Calibrate a fisheye stereo rig (cv::fisheye) from chessboard images or corner files",
    [](CLI::App& app) -> std::function<int()> {
      auto a = std::make_shared<Args>();
      app.add_option("--left-images", a->left_images, "Glob of left chessboard images")->group("From images");
      app.add_option("--right-images", a->right_images, "Glob of right chessboard images")->group("From images");
      app.add_option("--board", a->board, "Inner corners COLSxROWS, e.g. 9x6")->group("From images");
      app.add_option("--square", a->square_m, "Chessboard square size, m")->group("From images");
      app.add_option("--left-corners", a->left_corners, "FileStorage file: image_0, image_1, ... 2D corners")->group("From corner files");
      app.add_option("--right-corners", a->right_corners, "FileStorage file of right-image corners")->group("From corner files");
      app.add_option("--object-points", a->object_points, "FileStorage file of 3D board points")->group("From corner files");
      app.add_option("--image-size", a->image_size, "WxH of the images the corners come from")->group("From corner files");
      app.add_option("--from-kalibr", a->kalibr, "Import a Kalibr camchain.yaml (pinhole + equidistant) instead; with "
                     "--left-images/--right-images (any pictures of the cameras) the field of view "
                     "is the image circle's");
      app.add_option("--out", a->out, "rig.yaml to write");
      app.add_option("--report", a->report, "JSON report to write");
      app.add_option("--mounting", a->mounting, "rig.yaml whose left-camera mounting and ego body the result keeps (default: the built-in forklift rig)");
      app.add_option("--fov-deg", a->fov_deg,
                     "Field of view written into the rig, deg (default: each camera's, from its image "
                     "circle and distortion polynomial)")
          ->check(CLI::Range(1.0, 359.0));
      app.add_flag("--force", a->force, "Replace existing output files");
      app.add_option("--synthesize", a->synthesize, "Write synthetic corner files of the --mounting rig (default rig) to DIR and exit")->group("Synthetic corners");
      app.add_option("--views", a->views, "Synthetic views")->group("Synthetic corners")->check(CLI::Range(1, 1000));
      app.add_option("--noise", a->noise_px, "Synthetic corner noise, px")->group("Synthetic corners")->check(CLI::Range(0.0, 10.0));
      app.add_option("--seed", a->seed, "Synthetic views seed")->group("Synthetic corners");
      // Calibrations other than the stereo one (`calibrate mounting`) are its subcommands.
      auto& list = commands("calibrate");
      std::sort(list.begin(), list.end(), [](auto& x, auto& y) { return x.name < y.name; });
      app.require_subcommand(0, 1);
      std::vector<std::pair<CLI::App*, std::function<int()>>> subs;
      for (const auto& c : list) {
        CLI::App* sub = app.add_subcommand(c.name, c.help);
        subs.emplace_back(sub, c.setup(*sub));
      }
      return [a, subs] {
        for (const auto& [sub, run_sub] : subs)
          if (sub->parsed()) return run_sub();
        return run(*a);
      };
    });

}  // namespace
}  // namespace omni::cli
