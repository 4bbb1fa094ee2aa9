#include "omni/camera/mounting.hpp"

#include <algorithm>
#include <cmath>
#include <Eigen/Geometry>
#include <Eigen/LU>
#include <Eigen/Eigenvalues>
#include <fmt/format.h>
#include <numbers>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "omni/core/error.hpp"

namespace omni {
namespace {

constexpr double kDeg = 180.0 / std::numbers::pi;
constexpr double kMaxSquareM = 10;   // a board square, m
constexpr double kMaxPlaceM = 1000;  // a board's place from the vehicle origin, m

Eigen::Matrix3d rz(double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()).toRotationMatrix(); }
Eigen::Matrix3d ry(double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitY()).toRotationMatrix(); }
Eigen::Matrix3d rx(double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitX()).toRotationMatrix(); }

double wrap_deg(double a) {
  a = std::fmod(a + 180.0, 360.0);
  return (a < 0 ? a + 360.0 : a) - 180.0;
}

// One board: its corners in the board frame, where the camera saw them, and its measured place.
struct BoardPoints {
  std::vector<Eigen::Vector3d> object;  // m, board frame
  std::vector<Eigen::Vector2d> pixel;   // px
  FloorPlacement place;
};

// How residuals are weighted: pixel residuals divided by px (the corner noise, px); each board's
// place free to move with 1-sigma m (metres) and rad (radians), or held fixed when either is 0.
struct Weights {
  double px = 1, m = 0, rad = 0;
  bool free_places() const { return m > 0 && rad > 0; }
};

// A camera pose as 6 parameters around a reference rotation: vehicle_from_camera =
// (exp(omega) * rotation0, t), omega = p[0..2] (rad, vehicle frame), t = p[3..5] (m); with free
// places, p[6 + 3b ..] = board b's shift dx, dy (m) and turn (rad) from its measured place.
struct PoseParams {
  Eigen::Matrix3d rotation0 = Eigen::Matrix3d::Identity();

  Rigid3 pose(const double* p) const {
    const Eigen::Vector3d w(p[0], p[1], p[2]);
    const double a = w.norm();
    // A non-finite step (from non-finite residuals) gives a pose whose residuals are NaN, which
    // the solver rejects.
    if (!std::isfinite(a)) return Rigid3(rotation0, Eigen::Vector3d::Constant(NAN));
    const Eigen::Matrix3d r =
        a > 0 ? Eigen::AngleAxisd(a, w / a).toRotationMatrix() : Eigen::Matrix3d::Identity();
    return Rigid3(r * rotation0, Eigen::Vector3d(p[3], p[4], p[5]));
  }
};

// Weighted reprojection residuals (u then v per corner) of boards seen by a camera of `model`,
// then, with free places, each board's shift and turn over their sigmas.
class Residuals : public cv::LMSolver::Callback {
 public:
  Residuals(const Fisheye& model, std::vector<const BoardPoints*> boards, PoseParams params, Weights w)
      : model_(model), boards_(std::move(boards)), params_(params), w_(w) {
    for (const auto* b : boards_) first_.push_back(2 * corners_), corners_ += b->pixel.size();
  }

  std::size_t corners() const { return corners_; }
  int params() const { return 6 + (w_.free_places() ? 3 * int(boards_.size()) : 0); }
  std::size_t residuals() const { return 2 * corners_ + (w_.free_places() ? 3 * boards_.size() : 0); }
  const Weights& weights() const { return w_; }

  // The place board b is fitted at.
  FloorPlacement place(const double* p, std::size_t b) const {
    FloorPlacement pl = boards_[b]->place;
    if (w_.free_places()) {
      pl.x_m += p[6 + 3 * b], pl.y_m += p[7 + 3 * b];
      pl.yaw_deg += p[8 + 3 * b] * kDeg;
    }
    return pl;
  }

  // Board b's pixel residuals, written from out[first_[b]].
  void evaluate_board(const double* p, const Rigid3& camera_from_vehicle, std::size_t b, double* out) const {
    const FloorPlacement pl = place(p, b);
    const Rigid3 camera_from_board = camera_from_vehicle * floor_board_pose(pl.x_m, pl.y_m, pl.yaw_deg);
    const BoardPoints& bp = *boards_[b];
    std::size_t k = first_[b];
    for (std::size_t i = 0; i < bp.pixel.size(); ++i, k += 2) {
      const Projection pr = model_.project(camera_from_board * bp.object[i]);
      out[k] = (pr.pixel.x() - bp.pixel[i].x()) / w_.px;
      out[k + 1] = (pr.pixel.y() - bp.pixel[i].y()) / w_.px;
    }
  }

  void evaluate(const double* p, double* out) const {
    const Rigid3 camera_from_vehicle = params_.pose(p).inverse();
    for (std::size_t b = 0; b < boards_.size(); ++b) evaluate_board(p, camera_from_vehicle, b, out);
    if (!w_.free_places()) return;
    std::size_t k = 2 * corners_;
    for (std::size_t b = 0; b < boards_.size(); ++b) {
      out[k++] = p[6 + 3 * b] / w_.m;
      out[k++] = p[7 + 3 * b] / w_.m;
      out[k++] = p[8 + 3 * b] / w_.rad;
    }
  }

  // Central differences: the model's own projection is the reference, and the parameters are few.
  // A board's place moves only that board's residuals.
  void jacobian(const double* p, cv::Mat& J) const {
    const int n = params();
    J.create(int(residuals()), n, CV_64F);
    J.setTo(0);
    std::vector<double> plus(residuals()), minus(residuals()), q(p, p + n);
    const double h = 1e-7;
    for (int j = 0; j < 6; ++j) {
      q[std::size_t(j)] = p[j] + h;
      evaluate(q.data(), plus.data());
      q[std::size_t(j)] = p[j] - h;
      evaluate(q.data(), minus.data());
      q[std::size_t(j)] = p[j];
      for (std::size_t i = 0; i < plus.size(); ++i) J.at<double>(int(i), j) = (plus[i] - minus[i]) / (2 * h);
    }
    if (n == 6) return;
    const Rigid3 camera_from_vehicle = params_.pose(p).inverse();
    for (int j = 6; j < n; ++j) {
      const std::size_t b = std::size_t(j - 6) / 3;
      q[std::size_t(j)] = p[j] + h;
      evaluate_board(q.data(), camera_from_vehicle, b, plus.data());
      q[std::size_t(j)] = p[j] - h;
      evaluate_board(q.data(), camera_from_vehicle, b, minus.data());
      q[std::size_t(j)] = p[j];
      for (std::size_t i = first_[b]; i < first_[b] + 2 * boards_[b]->pixel.size(); ++i)
        J.at<double>(int(i), j) = (plus[i] - minus[i]) / (2 * h);
      const std::size_t prior_row = 2 * corners_ + std::size_t(j - 6);
      J.at<double>(int(prior_row), j) = 1.0 / ((j - 6) % 3 == 2 ? w_.rad : w_.m);
    }
  }

  bool compute(cv::InputArray param, cv::OutputArray err, cv::OutputArray J) const override {
    const cv::Mat pm = param.getMat();
    const double* p = pm.ptr<double>();
    err.create(int(residuals()), 1, CV_64F);
    cv::Mat e = err.getMat();
    evaluate(p, e.ptr<double>());
    if (J.needed()) {
      J.create(int(residuals()), params(), CV_64F);
      cv::Mat jm = J.getMat();
      jacobian(p, jm);
    }
    return true;
  }

 private:
  const Fisheye& model_;
  std::vector<const BoardPoints*> boards_;
  PoseParams params_;
  Weights w_;
  std::size_t corners_ = 0;
  std::vector<std::size_t> first_;  // each board's first residual
};

struct Fit {
  Rigid3 vehicle_from_camera;
  double sse = 0;   // px^2, the pixel residuals alone
  double chi2 = 0;  // every weighted residual squared
  int iterations = 0;
  cv::Mat params;   // the solution's parameters (around rotation0)
  PoseParams pose_params;
};

// Levenberg-Marquardt from `start` over the given boards.
Fit refine(const Fisheye& model, const std::vector<const BoardPoints*>& boards, const Rigid3& start,
           int max_iterations, const Weights& w = {}) {
  PoseParams pp{start.rotation()};
  auto cb = cv::makePtr<Residuals>(model, boards, pp, w);
  cv::Mat p = cv::Mat::zeros(cb->params(), 1, CV_64F);
  p.at<double>(3) = start.translation().x();
  p.at<double>(4) = start.translation().y();
  p.at<double>(5) = start.translation().z();
  Fit f;
  f.iterations = cv::LMSolver::create(cb, max_iterations, 1e-12)->run(p);
  f.vehicle_from_camera = pp.pose(p.ptr<double>());
  if (!cv::checkRange(p) || !f.vehicle_from_camera.translation().allFinite()) {
    f.sse = f.chi2 = INFINITY;
    f.params = p;
    f.pose_params = pp;
    return f;
  }
  std::vector<double> r(cb->residuals());
  cb->evaluate(p.ptr<double>(), r.data());
  for (std::size_t i = 0; i < r.size(); ++i) {
    f.chi2 += r[i] * r[i];
    if (i < 2 * cb->corners()) f.sse += r[i] * r[i] * w.px * w.px;
  }
  f.params = p;
  f.pose_params = pp;
  return f;
}

std::string point_text(const cv::Point2d& p) { return fmt::format("({:.2f}, {:.2f}) px", p.x, p.y); }

// Rays of a board's corners, after checking each corner; throws naming the board and corner.
std::vector<Eigen::Vector3d> corner_rays(const Fisheye& model, const FloorBoard& b,
                                         const MountingOptions& o) {
  const int expected = b.board_size.width * b.board_size.height;
  if (b.board_size.width < 2 || b.board_size.height < 2)
    throw Error("", b.name, "a board of at least 2x2 inner corners",
                fmt::format("{}x{}", b.board_size.width, b.board_size.height));
  if (!(b.square_m > 0 && b.square_m <= kMaxSquareM))
    throw Error("", b.name, fmt::format("a square size in (0, {}] m", kMaxSquareM), fmt::format("{}", b.square_m));
  if (!(std::abs(b.x_m) <= kMaxPlaceM && std::abs(b.y_m) <= kMaxPlaceM && std::abs(b.yaw_deg) <= 3600))
    throw Error("", b.name, fmt::format("a placement within {} m of the vehicle origin, its yaw within 3600 deg", kMaxPlaceM),
                fmt::format("({}, {}) m, {} deg", b.x_m, b.y_m, b.yaw_deg));
  if (int(b.corners.size()) < o.min_corners)
    throw Error("", b.name, fmt::format("at least {} corners", o.min_corners),
                std::to_string(b.corners.size()));
  if (int(b.corners.size()) != expected)
    throw Error("", b.name,
                fmt::format("{} corners ({}x{} board)", expected, b.board_size.width, b.board_size.height),
                std::to_string(b.corners.size()));
  std::vector<Eigen::Vector3d> rays;
  for (std::size_t i = 0; i < b.corners.size(); ++i) {
    const cv::Point2d& c = b.corners[i];
    const std::string field = b.name + " corner " + std::to_string(i);
    if (!std::isfinite(c.x) || !std::isfinite(c.y)) throw Error("", field, "a finite pixel position");
    if (!model.in_image({c.x, c.y}))
      throw Error("", field, fmt::format("a corner inside the {}x{} image", model.width(), model.height()),
                  point_text(c));
    const Unprojection u = model.unproject({c.x, c.y});
    if (!u.valid)
      throw Error("", field, fmt::format("a corner within the lens's {:.1f}-degree field of view", model.fov_deg()),
                  point_text(c));
    rays.push_back(u.ray);
  }
  return rays;
}

// The poses of the camera that planar PnP finds for one board (both IPPE solutions), in a virtual
// pinhole camera looking along the corners' mean ray so that rays past 90 degrees work too.
std::vector<Rigid3> pnp_camera_poses(const std::vector<Eigen::Vector3d>& rays,
                                     const std::vector<cv::Point3d>& object, const Rigid3& vehicle_from_board) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& r : rays) mean += r;
  const Eigen::Matrix3d virtual_from_camera =
      Eigen::Quaterniond::FromTwoVectors(mean.normalized(), Eigen::Vector3d::UnitZ()).toRotationMatrix();
  std::vector<cv::Point2d> normalized;
  for (const auto& r : rays) {
    const Eigen::Vector3d v = virtual_from_camera * r;
    if (v.z() < 1e-3) return {};  // a board spread over more than 180 degrees: no initial pose
    normalized.emplace_back(v.x() / v.z(), v.y() / v.z());
  }
  std::vector<cv::Mat> rvecs, tvecs;
  try {
    cv::solvePnPGeneric(object, normalized, cv::Matx33d::eye(), cv::noArray(), rvecs, tvecs, false,
                        cv::SOLVEPNP_IPPE);
  } catch (const cv::Exception&) {
    return {};
  }
  std::vector<Rigid3> out;
  const Rigid3 camera_from_virtual(virtual_from_camera.transpose(), Eigen::Vector3d::Zero());
  for (std::size_t i = 0; i < rvecs.size(); ++i) {
    if (!cv::checkRange(rvecs[i]) || !cv::checkRange(tvecs[i])) continue;
    const Rigid3 virtual_from_board = Rigid3::from_cv(rvecs[i], tvecs[i]);
    if (!virtual_from_board.translation().allFinite()) continue;
    out.push_back(vehicle_from_board * (camera_from_virtual * virtual_from_board).inverse());
  }
  return out;
}

// How far apart two camera poses are: metres, a rotation counting as the displacement it causes
// on the floor `height_m` below.
double pose_distance(const Rigid3& a, const Rigid3& b, double height_m) {
  const double angle = Eigen::AngleAxisd(a.rotation().transpose() * b.rotation()).angle();
  return (a.translation() - b.translation()).norm() + std::max(1.0, height_m) * angle;
}

}  // namespace

const char* board_order_name(int order) {
  switch (order) {
    case 0: return "as given";
    case 1: return "turned round";
    case 2: return "rows mirrored";
    case 3: return "columns mirrored";
    default: return "?";
  }
}

std::vector<cv::Point2d> find_floor_board(const cv::Mat& image, cv::Size board_size, const std::string& name) {
  if (board_size.width == board_size.height)
    throw Error(name, "--board", "a board whose column and row counts differ (a square one has no first row)",
                fmt::format("{}x{}", board_size.width, board_size.height));
  cv::Mat gray;
  if (image.channels() == 1) gray = image;
  else cv::cvtColor(image, gray, cv::COLOR_BGR2GRAY);
  if (gray.depth() != CV_8U) throw Error(name, "", "an 8-bit image");
  std::vector<cv::Point2f> corners;
  bool ok = false;
  try {
    ok = cv::findChessboardCornersSB(gray, board_size, corners,
                                     cv::CALIB_CB_EXHAUSTIVE | cv::CALIB_CB_ACCURACY | cv::CALIB_CB_NORMALIZE_IMAGE);
    if (!ok) {
      ok = cv::findChessboardCorners(gray, board_size, corners,
                                     cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE);
      if (ok) {
        // A refinement window inside one square: half the smallest corner spacing.
        double spacing = 1e9;
        for (int r = 0; r < board_size.height; ++r)
          for (int c = 0; c + 1 < board_size.width; ++c)
            spacing = std::min(spacing, double(cv::norm(corners[std::size_t(r * board_size.width + c + 1)] -
                                                        corners[std::size_t(r * board_size.width + c)])));
        const int win = std::clamp(int(spacing / 2) - 1, 1, 5);
        cv::cornerSubPix(gray, corners, {win, win}, {-1, -1},
                         {cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 50, 0.01});
      }
    }
  } catch (const cv::Exception& e) {
    throw Error(name, "", "an image OpenCV's chessboard detector can read", e.err);
  }
  if (!ok)
    throw Error(name, "", fmt::format("a {}x{} chessboard (inner corners) in view", board_size.width, board_size.height),
                "no board found");
  std::vector<cv::Point2d> out;
  for (const auto& c : corners) out.emplace_back(c.x, c.y);
  return out;
}

cv::Rect predicted_board_window(const RigCamera& camera, cv::Size board_size, double square_m,
                                const FloorPlacement& place) {
  const Fisheye& m = camera.model;
  const cv::Rect all(0, 0, m.width(), m.height());
  const Rigid3 camera_from_board = camera.vehicle_from_camera.inverse() * floor_board_pose(place.x_m, place.y_m, place.yaw_deg);
  double u0 = 1e300, u1 = -1e300, v0 = 1e300, v1 = -1e300;
  // The board's outer edge: a square beyond the inner corners on every side.
  for (int i = 0; i <= 8; ++i)
    for (int j = 0; j <= 8; ++j) {
      const Eigen::Vector3d q((board_size.width + 1) * square_m * i / 8.0 - square_m,
                              (board_size.height + 1) * square_m * j / 8.0 - square_m, 0);
      const Projection p = m.project(camera_from_board * q);
      if (!p.valid || !p.pixel.allFinite()) return all;
      u0 = std::min(u0, p.pixel.x()), u1 = std::max(u1, p.pixel.x());
      v0 = std::min(v0, p.pixel.y()), v1 = std::max(v1, p.pixel.y());
    }
  const double grow = std::max({150.0, u1 - u0, v1 - v0});
  const double left = std::clamp(u0 - grow, 0.0, double(m.width())), right = std::clamp(u1 + grow, 0.0, double(m.width()));
  const double top = std::clamp(v0 - grow, 0.0, double(m.height())), bottom = std::clamp(v1 + grow, 0.0, double(m.height()));
  const cv::Rect r(int(left), int(top), int(right - left), int(bottom - top));
  return r.area() >= 64 * 64 ? r : all;
}

void MountingOptions::check() const {
  require(min_corners >= 4 && min_corners <= 10000, "min_corners", "an integer in [4, 10000]");
  require(max_iterations >= 1 && max_iterations <= 10000, "max_iterations", "an integer in [1, 10000]");
  require(max_rms_px > 0 && max_rms_px <= 1000, "max_rms_px", "a number in (0, 1000]");
  require(placement_sigma_m >= 0 && placement_sigma_m <= 10, "placement_sigma_m", "a number in [0, 10]");
  require(placement_sigma_deg >= 0 && placement_sigma_deg <= 90, "placement_sigma_deg", "a number in [0, 90]");
  require(max_placement_sigmas > 0 && max_placement_sigmas <= 1000, "max_placement_sigmas", "a number in (0, 1000]");
}

Rigid3 floor_board_pose(double x_m, double y_m, double yaw_deg) {
  const double a = yaw_deg / kDeg;
  Eigen::Matrix3d r;
  r.col(0) = Eigen::Vector3d(std::cos(a), std::sin(a), 0);   // along the first row
  r.col(1) = Eigen::Vector3d(std::sin(a), -std::cos(a), 0);  // to its right, seen from above
  r.col(2) = Eigen::Vector3d(0, 0, -1);                      // into the floor
  return Rigid3(r, Eigen::Vector3d(x_m, y_m, 0));
}

std::vector<cv::Point3d> board_corner_points(cv::Size board_size, double square_m) {
  std::vector<cv::Point3d> out;
  for (int r = 0; r < board_size.height; ++r)
    for (int c = 0; c < board_size.width; ++c) out.emplace_back(c * square_m, r * square_m, 0.0);
  return out;
}

MountingAngles mounting_angles(const Rigid3& vehicle_from_camera) {
  const Eigen::Matrix3d& r = vehicle_from_camera.rotation();
  const Eigen::Matrix3d rel = r * vehicle_from_downward_camera_rotation().transpose();
  MountingAngles m;
  m.x_m = vehicle_from_camera.translation().x();
  m.y_m = vehicle_from_camera.translation().y();
  m.height_m = vehicle_from_camera.translation().z();
  const Eigen::Vector3d axis = r.col(2);
  m.tilt_deg = std::acos(std::clamp(-axis.z(), -1.0, 1.0)) * kDeg;
  m.tilt_heading_deg = axis.head<2>().norm() > 1e-12 ? std::atan2(axis.y(), axis.x()) * kDeg : 0.0;
  m.yaw_deg = std::atan2(rel(1, 0), rel(0, 0)) * kDeg;
  m.pitch_deg = std::asin(std::clamp(-rel(2, 0), -1.0, 1.0)) * kDeg;
  m.roll_deg = std::atan2(rel(2, 1), rel(2, 2)) * kDeg;
  return m;
}

Rigid3 mounting_pose(double x_m, double y_m, double height_m, double yaw_deg, double pitch_deg,
                     double roll_deg) {
  const Eigen::Matrix3d rel = rz(yaw_deg / kDeg) * ry(pitch_deg / kDeg) * rx(roll_deg / kDeg);
  return Rigid3(rel * vehicle_from_downward_camera_rotation(), Eigen::Vector3d(x_m, y_m, height_m));
}

MountingResult calibrate_mounting(const Rig& rig, Side side, const std::vector<FloorBoard>& boards,
                                  const MountingOptions& o) {
  o.check();
  if (boards.empty()) throw Error("", "boards", "at least one board on the floor");
  const RigCamera& cam = rig.camera(side);
  const Fisheye& model = cam.model;
  const Rigid3 prior = cam.vehicle_from_camera;
  const double prior_height = std::abs(prior.translation().z());

  MountingResult res;
  res.side = side;
  // Per board, each corner order that fits a camera above the floor, fitted on that board alone.
  struct Candidate {
    int order = 0;
    BoardPoints points;
    Fit fit;
  };
  std::vector<std::vector<Candidate>> candidates(boards.size());
  std::vector<std::size_t> nearest_prior(boards.size(), 0);
  for (std::size_t b = 0; b < boards.size(); ++b) {
    const FloorBoard& fb = boards[b];
    const std::vector<Eigen::Vector3d> rays = corner_rays(model, fb, o);
    const std::vector<cv::Point3d> object = board_corner_points(fb.board_size, fb.square_m);
    const Rigid3 vehicle_from_board = floor_board_pose(fb.x_m, fb.y_m, fb.yaw_deg);
    // Each corner order (as given, turned round, rows or columns mirrored: a mirrored order fits
    // only a camera below the floor unless the list itself was mirrored), each PnP solution
    // refined on this board alone: the best fit per order.
    bool below = false;
    double below_height = 0, best_score = 0;
    const int cols = fb.board_size.width, rows = fb.board_size.height;
    for (int order = 0; order < (o.either_order ? 4 : 1); ++order) {
      BoardPoints bp;
      bp.place = {fb.x_m, fb.y_m, fb.yaw_deg};
      std::vector<Eigen::Vector3d> ordered_rays = rays;
      for (std::size_t i = 0; i < object.size(); ++i) {
        const int r = int(i) / cols, c = int(i) % cols;
        const int rr = order == 1 || order == 3 ? rows - 1 - r : r;
        const int cc = order == 1 || order == 2 ? cols - 1 - c : c;
        const std::size_t j = std::size_t(rr * cols + cc);
        bp.object.emplace_back(object[i].x, object[i].y, object[i].z);
        bp.pixel.emplace_back(fb.corners[j].x, fb.corners[j].y);
        ordered_rays[i] = rays[j];
      }
      bool have = false;
      Fit best;
      for (const Rigid3& start : pnp_camera_poses(ordered_rays, object, vehicle_from_board)) {
        Fit f = refine(model, {&bp}, start, o.max_iterations);
        if (!std::isfinite(f.sse)) continue;
        if (!have || f.sse < best.sse) best = f, have = true;
      }
      if (!have) continue;
      if (best.vehicle_from_camera.translation().z() <= 0) {
        below = true;
        below_height = best.vehicle_from_camera.translation().z();
        continue;
      }
      const double score = pose_distance(best.vehicle_from_camera, prior, prior_height);
      if (candidates[b].empty() || score < best_score) best_score = score, nearest_prior[b] = candidates[b].size();
      candidates[b].push_back({order, std::move(bp), best});
    }
    if (candidates[b].empty()) {
      if (below)
        throw Error("", fb.name,
                    "corners that fit a camera above the floor (a board lying face up, its first row "
                    "along the measured yaw and its columns to the right of that row)",
                    fmt::format("a camera {:.3f} m below the floor", -below_height));
      throw Error("", fb.name, "corners of one flat board (planar PnP found no pose)");
    }
  }

  // The corner noise, pooled over the boards' own fits (6 parameters each, the orders nearest the
  // rig's present mounting): it weighs the pixels against the placements' sigmas.
  double alone_sse = 0, alone_dof = 0;
  for (std::size_t b = 0; b < boards.size(); ++b) {
    const Candidate& c = candidates[b][nearest_prior[b]];
    alone_sse += c.fit.sse, alone_dof += double(2 * c.points.pixel.size()) - 6;
  }
  Weights w;
  w.px = std::max(0.05, std::sqrt(alone_sse / std::max(1.0, alone_dof)));
  w.m = o.placement_sigma_m;
  w.rad = o.placement_sigma_deg / kDeg;
  res.corner_sigma_px = w.px;

  // Which order each board takes: the assignment nearest the rig's present mounting, and for each
  // board's own pose (any order) the assignment nearest that pose, so that a present mounting
  // turned round does not turn every board. Each distinct assignment gets a joint fit over every
  // board, started from the pose that first suggested it; the lowest chi^2 wins (a tie keeps the
  // present mounting's: one board alone fits either way).
  std::vector<std::pair<std::vector<std::size_t>, std::vector<Rigid3>>> assignments;
  auto add_assignment = [&](const std::vector<std::size_t>& pick, const Rigid3& start) {
    for (const auto& known : assignments)
      if (known.first == pick) return;
    assignments.push_back({pick, {start}});
  };
  {
    // The present mounting's assignment starts from the board whose own fit is best.
    std::size_t best = 0;
    for (std::size_t b = 1; b < boards.size(); ++b)
      if (candidates[b][nearest_prior[b]].fit.sse / double(boards[b].corners.size()) <
          candidates[best][nearest_prior[best]].fit.sse / double(boards[best].corners.size()))
        best = b;
    add_assignment(nearest_prior, candidates[best][nearest_prior[best]].fit.vehicle_from_camera);
  }
  for (std::size_t b = 0; b < boards.size(); ++b) {
    for (const Candidate& c : candidates[b]) {
      const Rigid3& pose = c.fit.vehicle_from_camera;
      std::vector<std::size_t> pick(boards.size());
      for (std::size_t e = 0; e < boards.size(); ++e) {
        double best = 0;
        for (std::size_t k = 0; k < candidates[e].size(); ++k) {
          const double d = pose_distance(candidates[e][k].fit.vehicle_from_camera, pose, pose.translation().z());
          if (k == 0 || d < best) best = d, pick[e] = k;
        }
      }
      add_assignment(pick, pose);
    }
  }
  Fit joint;
  std::vector<std::size_t> chosen;
  bool have = false;
  for (const auto& [pick, starts] : assignments) {
    std::vector<const BoardPoints*> pts;
    for (std::size_t b = 0; b < boards.size(); ++b) pts.push_back(&candidates[b][pick[b]].points);
    for (const Rigid3& start : starts) {
      Fit f = refine(model, pts, start, o.max_iterations, w);
      if (!std::isfinite(f.chi2)) continue;
      if (!have || f.chi2 < joint.chi2 * (1 - 1e-6) - 1e-12) joint = f, chosen = pick, have = true;
    }
  }
  if (!have) throw Error("", "boards", "corners that one camera pose fits", "no finite fit");
  if (joint.vehicle_from_camera.translation().z() <= 0)
    throw Error("", "boards", "boards that fit a camera above the floor",
                fmt::format("a camera {:.3f} m below the floor", -joint.vehicle_from_camera.translation().z()));

  std::vector<BoardPoints> points(boards.size());
  std::vector<Fit> alone(boards.size());
  res.boards.resize(boards.size());
  for (std::size_t b = 0; b < boards.size(); ++b) {
    const Candidate& c = candidates[b][chosen[b]];
    points[b] = c.points;
    alone[b] = c.fit;
    BoardFit& bf = res.boards[b];
    bf.name = boards[b].name;
    bf.order = c.order;
    bf.corners = int(boards[b].corners.size());
    bf.alone_rms_px = std::sqrt(c.fit.sse / double(boards[b].corners.size()));
    bf.alone = mounting_angles(c.fit.vehicle_from_camera);
  }
  std::vector<const BoardPoints*> all;
  for (const auto& p : points) all.push_back(&p);

  // Per-corner errors, overall and per board, and where each board was fitted.
  const Residuals cb(model, all, joint.pose_params, w);
  std::vector<double> r(cb.residuals());
  const double* jp = joint.params.ptr<double>();
  cb.evaluate(jp, r.data());
  std::vector<double> err;
  std::size_t k = 0;
  double sse = 0;
  for (std::size_t b = 0; b < points.size(); ++b) {
    double s = 0, mx = 0;
    for (std::size_t i = 0; i < points[b].pixel.size(); ++i, k += 2) {
      const double e = std::hypot(r[k], r[k + 1]) * w.px;
      err.push_back(e);
      s += e * e;
      mx = std::max(mx, e);
    }
    sse += s;
    BoardFit& bf = res.boards[b];
    bf.rms_px = std::sqrt(s / double(points[b].pixel.size()));
    bf.max_px = mx;
    bf.fitted = cb.place(jp, b);
    bf.shift_m = std::hypot(bf.fitted.x_m - boards[b].x_m, bf.fitted.y_m - boards[b].y_m);
    bf.turn_deg = bf.fitted.yaw_deg - boards[b].yaw_deg;
  }
  res.corners = int(err.size());
  res.rms_px = std::sqrt(sse / double(err.size()));
  res.max_px = *std::max_element(err.begin(), err.end());
  std::nth_element(err.begin(), err.begin() + std::ptrdiff_t(err.size() / 2), err.end());
  res.median_px = err[err.size() / 2];
  res.iterations = joint.iterations;
  if (!(res.rms_px <= o.max_rms_px)) {
    // The board to blame: with three or more, the one without which the others fit best (a
    // mis-measured board pulls the joint fit, so its own residual need not be the largest).
    std::size_t blame = std::size_t(std::max_element(res.boards.begin(), res.boards.end(),
                                                     [](const auto& a, const auto& b) { return a.rms_px < b.rms_px; }) -
                                    res.boards.begin());
    double rest_rms = -1;
    if (points.size() >= 3) {
      for (std::size_t b = 0; b < points.size(); ++b) {
        std::vector<const BoardPoints*> rest;
        std::size_t n = 0;
        for (std::size_t c = 0; c < points.size(); ++c)
          if (c != b) rest.push_back(&points[c]), n += points[c].pixel.size();
        const Fit f = refine(model, rest, alone[b == 0 ? 1 : 0].vehicle_from_camera, o.max_iterations, w);
        const double rms = std::sqrt(f.sse / double(n));
        if (rest_rms < 0 || rms < rest_rms) rest_rms = rms, blame = b;
      }
    }
    const BoardFit& worst = res.boards[blame];
    throw Error("", worst.name,
                fmt::format("corners that fit the measured placements within {:.2f} px rms (is this "
                            "board's place and yaw measured right?)",
                            o.max_rms_px),
                fmt::format("{:.2f} px rms over all boards, {:.2f} px on this one", res.rms_px, worst.rms_px) +
                    (rest_rms >= 0 ? fmt::format("; the others alone fit within {:.2f} px", rest_rms) : ""));
  }
  // A board the fit had to move far from its measured place was measured wrong.
  if (w.free_places()) {
    std::size_t worst = 0;
    double worst_sigmas = -1;
    for (std::size_t b = 0; b < res.boards.size(); ++b) {
      const double sig = std::max(res.boards[b].shift_m / w.m, std::abs(res.boards[b].turn_deg) / o.placement_sigma_deg);
      if (sig > worst_sigmas) worst_sigmas = sig, worst = b;
    }
    if (worst_sigmas > o.max_placement_sigmas) {
      const BoardFit& bf = res.boards[worst];
      throw Error("", bf.name,
                  fmt::format("a board within {} sigma ({:.3f} m, {:.2f} deg) of its measured place (is "
                              "its place and yaw measured right?)",
                              o.max_placement_sigmas, o.max_placement_sigmas * w.m,
                              o.max_placement_sigmas * o.placement_sigma_deg),
                  fmt::format("its corners put it {:.3f} m and {:.2f} deg from there, at ({:.3f}, {:.3f}) m, {:.2f} deg",
                              bf.shift_m, bf.turn_deg, bf.fitted.x_m, bf.fitted.y_m, bf.fitted.yaw_deg));
    }
  }

  res.vehicle_from_camera = joint.vehicle_from_camera;
  res.angles = mounting_angles(joint.vehicle_from_camera);

  // Uncertainties: the covariance (J^T J)^-1 of the weighted fit, scaled up by its chi^2 per
  // degree of freedom when that exceeds 1, pushed through the angles by central differences.
  const int n = cb.params();
  const double dof = double(cb.residuals()) - n;
  if (dof > 0) {
    cv::Mat J;
    cb.jacobian(jp, J);
    Eigen::MatrixXd jtj = Eigen::MatrixXd::Zero(n, n);
    for (int i = 0; i < J.rows; ++i) {
      const Eigen::Map<const Eigen::RowVectorXd> row(J.ptr<double>(i), n);
      jtj += row.transpose() * row;
    }
    Eigen::FullPivLU<Eigen::MatrixXd> lu(jtj);
    if (lu.isInvertible()) {
      const Eigen::MatrixXd cov = std::max(1.0, joint.chi2 / dof) * lu.inverse();
      Eigen::MatrixXd g = Eigen::MatrixXd::Zero(3, n);  // d(yaw, pitch, roll) / d params, deg
      for (int j = 0; j < 6; ++j) {
        double q[6];
        for (int i = 0; i < 6; ++i) q[i] = jp[i];
        const double h = 1e-6;
        q[j] += h;
        const MountingAngles a = mounting_angles(joint.pose_params.pose(q));
        q[j] -= 2 * h;
        const MountingAngles b = mounting_angles(joint.pose_params.pose(q));
        g(0, j) = wrap_deg(a.yaw_deg - b.yaw_deg) / (2 * h);
        g(1, j) = (a.pitch_deg - b.pitch_deg) / (2 * h);
        g(2, j) = (a.roll_deg - b.roll_deg) / (2 * h);
      }
      const Eigen::Matrix3d ac = g * cov * g.transpose();
      res.height_sigma_m = std::sqrt(std::max(0.0, cov(5, 5)));
      res.yaw_sigma_deg = std::sqrt(std::max(0.0, ac(0, 0)));
      // Tilt is the length of (pitch, roll) near the vertical: the larger principal deviation.
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(ac.bottomRightCorner<2, 2>());
      res.tilt_sigma_deg = std::sqrt(std::max(0.0, es.eigenvalues().maxCoeff()));
    }
  }

  // Both cameras move together: the other keeps its pose relative to this one.
  const Rigid3 correction = res.vehicle_from_camera * prior.inverse();
  RigCamera left = rig.left(), right = rig.right();
  left.vehicle_from_camera = correction * left.vehicle_from_camera;
  right.vehicle_from_camera = correction * right.vehicle_from_camera;
  (side == Side::kLeft ? left : right).vehicle_from_camera = res.vehicle_from_camera;
  res.rig = Rig(left, right, rig.body());
  return res;
}

std::vector<FloorBoard> synthesize_floor_boards(const Rig& rig, Side side, cv::Size board_size,
                                                double square_m,
                                                const std::vector<FloorPlacement>& placements,
                                                double noise_px, unsigned seed) {
  if (!(noise_px >= 0 && std::isfinite(noise_px))) throw Error("", "noise", "a noise of at least 0 px");
  const RigCamera& cam = rig.camera(side);
  const Rigid3 camera_from_vehicle = cam.vehicle_from_camera.inverse();
  const cv::Mat body = rig.body_mask(side);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0, noise_px > 0 ? noise_px : 1.0);
  const std::vector<cv::Point3d> object = board_corner_points(board_size, square_m);
  std::vector<FloorBoard> out;
  for (std::size_t n = 0; n < placements.size(); ++n) {
    const FloorPlacement& pl = placements[n];
    FloorBoard b{"board_" + std::to_string(n), board_size, square_m, {}, pl.x_m, pl.y_m, pl.yaw_deg};
    const Rigid3 vehicle_from_board = floor_board_pose(pl.x_m, pl.y_m, pl.yaw_deg);
    const std::string field = "placement " + std::to_string(n);
    for (std::size_t i = 0; i < object.size(); ++i) {
      const Eigen::Vector3d pv = vehicle_from_board * Eigen::Vector3d(object[i].x, object[i].y, 0);
      const Eigen::Vector3d pc = camera_from_vehicle * pv;
      const Projection p = cam.model.project(pc);
      const std::string where = fmt::format("corner {} at ({:.2f}, {:.2f}) m on the floor", i, pv.x(), pv.y());
      if (!p.valid)
        throw Error("", field, fmt::format("a board within the {} camera's {:.1f}-degree field of view",
                                           cam.name, cam.model.fov_deg()),
                    fmt::format("{} {:.1f} degrees off its axis", where,
                                std::atan2(pc.head<2>().norm(), pc.z()) * kDeg));
      if (!cam.model.in_image(p.pixel))
        throw Error("", field, fmt::format("a board inside the {} camera's image", cam.name),
                    where + fmt::format(" at ({:.1f}, {:.1f}) px", p.pixel.x(), p.pixel.y()));
      const int u = std::clamp(int(std::lround(p.pixel.x())), 0, body.cols - 1);
      const int v = std::clamp(int(std::lround(p.pixel.y())), 0, body.rows - 1);
      if (body.at<std::uint8_t>(v, u))
        throw Error("", field, "a board clear of the ego body in the image", where + " hidden by the body");
      const double du = noise_px > 0 ? noise(rng) : 0, dv = noise_px > 0 ? noise(rng) : 0;
      b.corners.emplace_back(p.pixel.x() + du, p.pixel.y() + dv);
    }
    out.push_back(std::move(b));
  }
  return out;
}

}  // namespace omni
