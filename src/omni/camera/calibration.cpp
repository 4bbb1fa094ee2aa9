#include "omni/camera/calibration.hpp"

#include <glob.h>

#include <algorithm>
#include <filesystem>
#include <fmt/format.h>
#include <numbers>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <regex>

#include "omni/core/error.hpp"
#include "omni/core/input_limits.hpp"
#include "omni/core/yaml_input.hpp"
#include "omni/core/log.hpp"

namespace omni {
namespace {

template <class P>
std::vector<P> read_points_node(const cv::FileNode& node, const std::string& path,
                                const std::string& field) {
  constexpr int kDim = std::is_same_v<P, cv::Point3d> ? 3 : 2;
  const std::string expected =
      "a flat list of " + std::string(kDim == 3 ? "3D (x, y, z)" : "2D (x, y)") + " coordinates";
  std::vector<double> flat;
  if (node.isSeq()) {
    for (const auto& v : node) {
      if (!v.isReal() && !v.isInt()) throw Error(path, field, expected, "a non-number");
      flat.push_back(double(v));
    }
  } else if (node.isMap()) {
    // OpenCV allocates rows x cols before it compares with the data: check the sizes first.
    const cv::FileNode rows = node["rows"], cols = node["cols"], data = node["data"];
    if (!rows.isInt() || !cols.isInt() || !data.isSeq() || int(rows) < 0 || int(cols) < 0 ||
        double(int(rows)) * double(int(cols)) > double(data.size()))
      throw Error(path, field, expected, "a matrix whose rows x cols do not match its data");
    cv::Mat m;
    try {
      node >> m;
    } catch (const cv::Exception&) {
      throw Error(path, field, expected, "an unreadable matrix");
    }
    m.convertTo(m, CV_64F);
    m = m.reshape(1, 1);
    flat.assign(m.begin<double>(), m.end<double>());
  } else {
    throw Error(path, field, expected);
  }
  if (flat.empty() || flat.size() % kDim != 0)
    throw Error(path, field, expected + " (a multiple of " + std::to_string(kDim) + " values)",
                std::to_string(flat.size()) + " values");
  std::vector<P> out;
  for (std::size_t i = 0; i < flat.size(); i += kDim) {
    if constexpr (kDim == 3) out.emplace_back(flat[i], flat[i + 1], flat[i + 2]);
    else out.emplace_back(flat[i], flat[i + 1]);
  }
  return out;
}

cv::FileStorage open_storage(const std::string& path) {
  const std::string text = read_text_file(path, "a corner file", limits::kMaxCornerFileBytes);
  // OpenCV's parsers recurse per nesting level, and the YAML one loops for ever on some invalid
  // text: bound the nesting, and vet YAML (neither XML nor JSON) with yaml-cpp first.
  check_storage_nesting(text, path);
  const std::size_t first = text.find_first_not_of(" \t\r\n");
  if (first != std::string::npos && text[first] != '<' && text[first] != '{')
    check_yaml_text(text, path, limits::kMaxCornerFileBytes / 2);
  cv::FileStorage fs;
  try {
    fs.open(text, cv::FileStorage::READ | cv::FileStorage::MEMORY);
  } catch (const cv::Exception&) {
    throw Error(path, "", "an OpenCV FileStorage file (YAML/XML/JSON)", "unparsable (truncated?)");
  }
  if (!fs.isOpened()) throw Error(path, "", "an OpenCV FileStorage file", "unreadable");
  return fs;
}

template <class P>
std::vector<std::vector<P>> read_views_of(const std::string& path) {
  cv::FileStorage fs = open_storage(path);
  std::vector<std::vector<P>> views;
  for (int i = 0;; ++i) {
    const std::string key = "image_" + std::to_string(i);
    const cv::FileNode n = fs[key];
    if (n.empty() || n.isNone()) break;
    views.push_back(read_points_node<P>(n, path, key));
  }
  if (views.empty()) throw Error(path, "image_0", "nodes image_0, image_1, ... of corner lists");
  return views;
}

// OpenCV's parser and nodes throw std::exception-derived errors besides cv::Exception (a node
// lookup on a root that is a list asserts): any of them is a bad file.
template <class P>
std::vector<std::vector<P>> read_views(const std::string& path) {
  try {
    return read_views_of<P>(path);
  } catch (const Error&) {
    throw;
  } catch (const cv::Exception& e) {
    throw Error(path, "", "an OpenCV FileStorage file of corner lists", truncate_for_message(e.err));
  } catch (const std::exception& e) {
    throw Error(path, "", "an OpenCV FileStorage file of corner lists",
                truncate_for_message(e.what()));
  }
}

double rms(const std::vector<cv::Point2d>& a, const std::vector<cv::Point2d>& b) {
  double s = 0;
  for (std::size_t i = 0; i < a.size(); ++i) s += std::pow(cv::norm(a[i] - b[i]), 2);
  return std::sqrt(s / std::max<std::size_t>(1, a.size()));
}

}  // namespace

CornerViews read_corner_files(const std::string& left_path, const std::string& right_path,
                              const std::string& object_path, cv::Size image_size) {
  if (image_size.width <= 0 || image_size.height <= 0)
    throw Error("", "--image-size", "WxH with positive width and height");
  CornerViews v;
  v.image_size = image_size;
  v.left = read_views<cv::Point2d>(left_path);
  v.right = read_views<cv::Point2d>(right_path);
  v.object_points = read_views<cv::Point3d>(object_path);
  if (v.left.size() != v.right.size())
    throw Error(right_path, "", std::to_string(v.left.size()) + " views as in " + left_path,
                std::to_string(v.right.size()));
  // One board may serve all views (OpenCV's test data stores it once per view or once).
  if (v.object_points.size() == 1) v.object_points.resize(v.left.size(), v.object_points[0]);
  if (v.object_points.size() != v.left.size())
    throw Error(object_path, "", std::to_string(v.left.size()) + " views (or 1) as in " + left_path,
                std::to_string(v.object_points.size()));
  for (std::size_t i = 0; i < v.left.size(); ++i) {
    const std::string key = "image_" + std::to_string(i);
    const std::size_t n = v.object_points[i].size();
    if (v.left[i].size() != n || v.right[i].size() != n)
      throw Error(v.left[i].size() != n ? left_path : right_path, key,
                  std::to_string(n) + " points as in " + object_path,
                  std::to_string(v.left[i].size() != n ? v.left[i].size() : v.right[i].size()));
    for (const auto* pts : {&v.left[i], &v.right[i]})
      for (const auto& p : *pts)
        if (p.x < -0.5 || p.y < -0.5 || p.x > image_size.width - 0.5 || p.y > image_size.height - 0.5)
          throw Error(pts == &v.left[i] ? left_path : right_path, key,
                      "corners inside the " + std::to_string(image_size.width) + "x" +
                          std::to_string(image_size.height) + " image (--image-size)",
                      "(" + std::to_string(p.x) + ", " + std::to_string(p.y) + ")");
    v.names.push_back(key);
  }
  v.pairs = v.found_left = v.found_right = v.found_both = int(v.size());
  return v;
}

void write_corner_files(const CornerViews& views, const std::string& left_path,
                        const std::string& right_path, const std::string& object_path) {
  auto write = [&](const std::string& path, auto get) {
    cv::FileStorage fs(path, cv::FileStorage::WRITE);
    if (!fs.isOpened()) throw Error(path, "", "a writable path");
    for (std::size_t i = 0; i < views.size(); ++i) {
      fs << ("image_" + std::to_string(i)) << "[:";
      get(fs, i);
      fs << "]";
    }
  };
  write(left_path, [&](cv::FileStorage& fs, std::size_t i) {
    for (const auto& p : views.left[i]) fs << p.x << p.y;
  });
  write(right_path, [&](cv::FileStorage& fs, std::size_t i) {
    for (const auto& p : views.right[i]) fs << p.x << p.y;
  });
  write(object_path, [&](cv::FileStorage& fs, std::size_t i) {
    for (const auto& p : views.object_points[i]) fs << p.x << p.y << p.z;
  });
}

std::vector<std::vector<cv::Point2d>> read_corner_file(const std::string& path) {
  return read_views<cv::Point2d>(path);
}

void write_corner_file(const std::vector<std::vector<cv::Point2d>>& corners, const std::string& path) {
  cv::FileStorage fs(path, cv::FileStorage::WRITE);
  if (!fs.isOpened()) throw Error(path, "", "a writable path");
  for (std::size_t i = 0; i < corners.size(); ++i) {
    fs << ("image_" + std::to_string(i)) << "[:";
    for (const auto& p : corners[i]) fs << p.x << p.y;
    fs << "]";
  }
}

std::vector<std::string> expand_glob(const std::string& pattern, const std::string& option) {
  glob_t g{};
  std::vector<std::string> out;
  if (::glob(pattern.c_str(), 0, nullptr, &g) == 0)
    for (std::size_t i = 0; i < g.gl_pathc; ++i) out.emplace_back(g.gl_pathv[i]);
  globfree(&g);
  if (out.empty()) throw Error("", option, "a pattern matching image files", "'" + pattern + "' (no match)");
  std::sort(out.begin(), out.end());
  return out;
}

void check_board_size(cv::Size board_size, const std::string& option) {
  if (board_size.width < 2 || board_size.height < 2 || board_size.width > kMaxBoardSide ||
      board_size.height > kMaxBoardSide || board_size.area() > kMaxBoardCorners)
    throw Error("", option,
                "COLSxROWS inner corners, each 2-" + std::to_string(kMaxBoardSide) + " and at most " +
                    std::to_string(kMaxBoardCorners) + " in all",
                std::to_string(board_size.width) + "x" + std::to_string(board_size.height));
}

CornerViews detect_chessboard_views(const std::vector<std::string>& left_images,
                                    const std::vector<std::string>& right_images,
                                    cv::Size board_size, double square_m) {
  if (left_images.size() != right_images.size())
    throw Error("", "--right-images", std::to_string(left_images.size()) + " images as --left-images",
                std::to_string(right_images.size()));
  check_board_size(board_size, "--board");
  if (!(square_m > 0 && std::isfinite(square_m)))
    throw Error("", "--square", "a positive square size in metres");
  std::vector<cv::Point3d> board;
  for (int r = 0; r < board_size.height; ++r)
    for (int c = 0; c < board_size.width; ++c) board.emplace_back(c * square_m, r * square_m, 0.0);
  CornerViews v;
  ImageCircleFinder circles[2];
  for (std::size_t i = 0; i < left_images.size(); ++i) {
    std::vector<cv::Point2d> found[2];
    bool ok[2] = {false, false};
    for (int s = 0; s < 2; ++s) {
      const std::string& path = s == 0 ? left_images[i] : right_images[i];
      const cv::Mat img = cv::imread(path, cv::IMREAD_GRAYSCALE);
      if (img.empty()) throw Error(path, "", "a readable image");
      if (v.image_size.area() == 0) v.image_size = img.size();
      if (img.size() != v.image_size)
        throw Error(path, "image size", std::to_string(v.image_size.width) + "x" +
                                            std::to_string(v.image_size.height) + " like the first image");
      circles[s].add(img);
      std::vector<cv::Point2f> corners;
      ok[s] = cv::findChessboardCorners(img, board_size, corners,
                                        cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE);
      if (!ok[s]) continue;
      cv::cornerSubPix(img, corners, {5, 5}, {-1, -1},
                       {cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 50, 0.01});
      for (const auto& c : corners) found[s].emplace_back(c.x, c.y);
    }
    ++v.pairs;
    v.found_left += ok[0];
    v.found_right += ok[1];
    v.found_both += ok[0] && ok[1];
    const std::string name = std::filesystem::path(left_images[i]).filename().string();
    if (!ok[0] || !ok[1]) {
      v.rejected.push_back(name + ": board not found in the " +
                           (!ok[0] && !ok[1] ? std::string("left and right images")
                                             : std::string(!ok[0] ? "left" : "right") + " image"));
      continue;
    }
    v.names.push_back(name);
    v.object_points.push_back(board);
    v.left.push_back(found[0]);
    v.right.push_back(found[1]);
  }
  for (int s = 0; s < 2; ++s) v.circles[std::size_t(s)] = circles[s].find();
  return v;
}

namespace {

// Why a view cannot enter a calibration, or "" when it can: non-finite values, corners that
// coincide, or corners that span less than kMinSpanPx in either image direction.
std::string unusable(const std::vector<cv::Point3d>& obj, const std::vector<cv::Point2d>& l,
                     const std::vector<cv::Point2d>& r) {
  constexpr double kMinSpanPx = 4;
  if (obj.size() < 4) return "fewer than 4 corners";
  for (const auto& p : obj)
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) return "a non-finite board point";
  for (int s = 0; s < 2; ++s) {
    const auto& pts = s == 0 ? l : r;
    const std::string side = s == 0 ? "left" : "right";
    for (std::size_t i = 0; i < pts.size(); ++i)
      if (!std::isfinite(pts[i].x) || !std::isfinite(pts[i].y))
        return side + " corner " + std::to_string(i) + " is not a finite number";
    double x0 = pts[0].x, x1 = x0, y0 = pts[0].y, y1 = y0;
    for (const auto& p : pts) {
      x0 = std::min(x0, p.x), x1 = std::max(x1, p.x), y0 = std::min(y0, p.y), y1 = std::max(y1, p.y);
    }
    if (x1 - x0 < kMinSpanPx || y1 - y0 < kMinSpanPx)
      return side + " corners span " + fmt::format("{:.1f}x{:.1f}", x1 - x0, y1 - y0) +
             " px (at least " + std::to_string(int(kMinSpanPx)) + " px each way)";
    std::vector<cv::Point2d> sorted = pts;
    std::sort(sorted.begin(), sorted.end(), [](const auto& a, const auto& b) {
      return a.x < b.x || (a.x == b.x && a.y < b.y);
    });
    for (std::size_t i = 1; i < sorted.size(); ++i)
      if (sorted[i] == sorted[i - 1]) return side + " corners coincide";
  }
  return "";
}

// The view index in OpenCV's CALIB_CHECK_COND message ("... for input array 3"), or -1.
int ill_conditioned_view(const cv::Exception& e) {
  static const std::regex re(R"(CALIB_CHECK_COND.*input array (\d+))");
  std::smatch m;
  const std::string msg = e.what();
  if (!std::regex_search(msg, m, re)) return -1;
  return std::stoi(m[1]);
}

// The RMS reprojection error (px) of one view seen by a camera of intrinsics K, D: the board
// pose from PnP on the undistorted corners, then cv::fisheye::projectPoints.
double view_rms(const std::vector<cv::Point3d>& obj, const std::vector<cv::Point2d>& pts,
                const cv::Matx33d& K, const cv::Vec4d& D) {
  std::vector<cv::Point2d> normalized, proj;
  cv::fisheye::undistortPoints(pts, normalized, K, D);
  cv::Vec3d rvec, tvec;
  if (!cv::solvePnP(obj, normalized, cv::Matx33d::eye(), cv::noArray(), rvec, tvec)) return NAN;
  cv::fisheye::projectPoints(obj, proj, rvec, tvec, K, D);
  return rms(proj, pts);
}

}  // namespace

CalibrationResult calibrate_stereo(const CornerViews& input, const CalibrationOptions& o) {
  CalibrationResult res;
  res.rejected = input.rejected;
  CornerViews views;
  views.image_size = input.image_size;
  for (std::size_t i = 0; i < input.size(); ++i) {
    const std::string why = unusable(input.object_points[i], input.left[i], input.right[i]);
    if (!why.empty()) {
      res.rejected.push_back(input.names[i] + ": " + why);
      continue;
    }
    views.names.push_back(input.names[i]);
    views.object_points.push_back(input.object_points[i]);
    views.left.push_back(input.left[i]);
    views.right.push_back(input.right[i]);
  }
  const cv::TermCriteria crit(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, o.max_iterations, o.epsilon);
  const int flags = cv::fisheye::CALIB_RECOMPUTE_EXTRINSIC | cv::fisheye::CALIB_CHECK_COND |
                    cv::fisheye::CALIB_FIX_SKEW;
  CameraCalibration* cams[2] = {&res.left, &res.right};
  const std::vector<std::vector<cv::Point2d>>* pts[2] = {&views.left, &views.right};
  // Each camera alone, then both jointly; a view OpenCV names ill-conditioned is dropped and the
  // whole calibration starts again without it.
  for (;;) {
    if (views.size() < 3)
      throw Error("", "views", "at least 3 views with the board found in both images",
                  std::to_string(views.size()) +
                      (res.rejected.empty() ? "" : " (rejected: " + std::to_string(res.rejected.size()) + ")"));
    try {
      for (int s = 0; s < 2; ++s) {
        cams[s]->K = cv::Matx33d::eye();
        cams[s]->D = cv::Vec4d::all(0);
        cams[s]->alone_rms_px = cv::fisheye::calibrate(views.object_points, *pts[s], views.image_size,
                                                       cams[s]->K, cams[s]->D, cv::noArray(),
                                                       cv::noArray(), flags, crit);
      }
      cv::Mat R, T;
      res.stereo_rms_px = cv::fisheye::stereoCalibrate(
          views.object_points, views.left, views.right, res.left.K, res.left.D, res.right.K,
          res.right.D, views.image_size, R, T, flags | cv::fisheye::CALIB_USE_INTRINSIC_GUESS, crit);
      res.R = cv::Matx33d(R);
      res.T = cv::Vec3d(T.reshape(1, 3));
      break;
    } catch (const cv::Exception& e) {
      const int bad = ill_conditioned_view(e);
      if (bad < 0 || bad >= int(views.size()))
        throw Error("", "views", "views OpenCV's fisheye calibration can use (board poses within the "
                                 "lens's first 90 degrees, varied tilts)",
                    e.err);
      const auto at = std::ptrdiff_t(bad);
      res.rejected.push_back(views.names[std::size_t(bad)] + ": ill-conditioned (OpenCV CALIB_CHECK_COND)");
      views.names.erase(views.names.begin() + at);
      views.object_points.erase(views.object_points.begin() + at);
      views.left.erase(views.left.begin() + at);
      views.right.erase(views.right.begin() + at);
    }
  }
  double sum[2] = {0, 0};
  std::size_t corners = 0;
  for (std::size_t i = 0; i < views.size(); ++i) {
    ViewError ve{views.names[i]};
    for (int s = 0; s < 2; ++s) {
      const double e = view_rms(views.object_points[i], (*pts[s])[i], cams[s]->K, cams[s]->D);
      (s == 0 ? ve.left_rms_px : ve.right_rms_px) = e;
      sum[s] += e * e * double(views.object_points[i].size());
    }
    corners += views.object_points[i].size();
    res.per_view.push_back(ve);
  }
  for (int s = 0; s < 2; ++s) cams[s]->rms_px = std::sqrt(sum[s] / double(std::max<std::size_t>(1, corners)));
  res.views_used = int(views.size());

  auto model = [&](CameraCalibration& c, int side) {
    const std::array<double, 4> k{c.D[0], c.D[1], c.D[2], c.D[3]};
    c.fov = choose_field_of_view(c.K(0, 0), c.K(1, 1), c.K(0, 2), c.K(1, 2), k, views.image_size,
                                 input.circles[std::size_t(side)]);
    if (o.fov_deg > 0) {
      c.fov.fov_deg = o.fov_deg;
      c.fov.bound = "--fov-deg";
    }
    try {
      return Fisheye(views.image_size.width, views.image_size.height, c.K(0, 0), c.K(1, 1),
                     c.K(0, 2), c.K(1, 2), k, c.fov.fov_deg);
    } catch (const Error& e) {
      throw Error("", "--fov-deg", std::string(side == 0 ? "left" : "right") + " camera: " + e.expected(),
                  fmt::format("{}", c.fov.fov_deg));
    }
  };
  const Rigid3 right_from_left = Rigid3::from_cv(cv::Mat(res.R), cv::Mat(res.T));
  const Rigid3 vehicle_from_left = o.mounting.left().vehicle_from_camera;
  res.rig = Rig({"left", model(res.left, 0), vehicle_from_left},
                {"right", model(res.right, 1), vehicle_from_left * right_from_left.inverse()},
                o.mounting.body());
  return res;
}

CornerViews synthesize_board_views(const Rig& rig, cv::Size board_size, double square_m, int count,
                                   double noise_px, unsigned seed, double max_angle_deg) {
  check_board_size(board_size, "--board");
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uni(0, 1);
  std::normal_distribution<double> noise(0, noise_px);
  const Rigid3 right_from_left = rig.right_from_left();
  const Fisheye& lm = rig.left().model;
  const Fisheye& rm = rig.right().model;
  const Eigen::Vector3d board_centre(0.5 * (board_size.width - 1) * square_m,
                                     0.5 * (board_size.height - 1) * square_m, 0);
  CornerViews v;
  v.image_size = {lm.width(), lm.height()};
  const double max_angle = max_angle_deg * std::numbers::pi / 180;
  for (int attempt = 0; int(v.size()) < count && attempt < count * 200; ++attempt) {
    // Board centre in the left camera frame: a random direction and distance; the board faces
    // the camera with a random tilt and roll so the poses constrain every intrinsic.
    const double theta = max_angle * std::sqrt(uni(rng)), phi = 2 * std::numbers::pi * uni(rng);
    const double dist = 0.8 + 1.7 * uni(rng);
    const Eigen::Vector3d dir(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi),
                              std::cos(theta));
    const Eigen::Matrix3d facing = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), dir).toRotationMatrix();
    const Eigen::Matrix3d tilt =
        (Eigen::AngleAxisd(2 * std::numbers::pi * uni(rng), Eigen::Vector3d::UnitZ()) *
         Eigen::AngleAxisd((uni(rng) - 0.5) * 1.0, Eigen::Vector3d::UnitX()) *
         Eigen::AngleAxisd((uni(rng) - 0.5) * 1.0, Eigen::Vector3d::UnitY()))
            .toRotationMatrix();
    const Rigid3 left_from_board =
        Rigid3(facing * tilt, dir * dist) * Rigid3::from_translation(-board_centre);
    std::vector<cv::Point3d> obj;
    std::vector<cv::Point2d> l, r;
    bool ok = true;
    for (int row = 0; row < board_size.height && ok; ++row) {
      for (int col = 0; col < board_size.width && ok; ++col) {
        const Eigen::Vector3d pb(col * square_m, row * square_m, 0);
        const Eigen::Vector3d pl = left_from_board * pb, pr = right_from_left * pl;
        const Projection a = lm.project(pl), b = rm.project(pr);
        // OpenCV's fisheye calibration works in front of the camera only.
        ok = a.valid && b.valid && pl.z() > 0.2 * pl.norm() && pr.z() > 0.2 * pr.norm() &&
             lm.in_image(a.pixel) && rm.in_image(b.pixel);
        obj.emplace_back(pb.x(), pb.y(), pb.z());
        l.emplace_back(a.pixel.x() + noise(rng), a.pixel.y() + noise(rng));
        r.emplace_back(b.pixel.x() + noise(rng), b.pixel.y() + noise(rng));
      }
    }
    if (!ok) continue;
    v.names.push_back("view_" + std::to_string(v.size()));
    v.object_points.push_back(std::move(obj));
    v.left.push_back(std::move(l));
    v.right.push_back(std::move(r));
  }
  return v;
}

}  // namespace omni
