#pragma once
// 2D point-to-point ICP between an obstacle's contour in the previous frame (the model set p) and
// in the current frame (the data set q), the paper's equation 1: R, T minimise
// sum_i |R p_i + T - q_i|^2 over nearest-neighbour correspondences. Each iteration solves the
// least-squares rigid fit in closed form (centred cross-covariance, 2x2 SVD with Eigen, the
// Umeyama / Arun solution with the reflection fixed). Contours are resampled along their edges at
// a fixed spacing first, so that two simplified polygons with different vertices still overlap
// point for point.
#include <Eigen/Core>
#include <vector>

#include "omni/core/options.hpp"

namespace omni {

struct IcpOptions {
  double sample_step_m = 0.05;  // m, (0, 1]: contour resampling spacing
  int max_points = 32;          // [4, 1000]: at most this many samples a contour (step grows)
  int min_points = 6;           // [3, max_points]: fewer samples on either side: no ICP
  int max_iterations = 15;      // [1, 100]
  double tolerance_m = 1e-3;    // m, > 0: converged when an iteration moves no point farther
  double max_pair_m = 0.4;      // m, > 0: correspondences farther apart are outliers (dropped)
  double max_rms_m = 0.08;      // m, > 0: a converged fit must leave at most this RMS residual
  double min_inliers = 0.6;     // (0, 1]: fraction of the model's samples that must pair up
  template <class V>
  void visit(V& v) {
    v("sample_step_m", sample_step_m, "m, (0, 1], contour resampling spacing");
    v("max_points", max_points, "[4, 1000], most samples a contour");
    v("min_points", min_points, "[3, max_points], fewer samples on a side: no ICP");
    v("max_iterations", max_iterations, "[1, 100]");
    v("tolerance_m", tolerance_m, "m, > 0, converged when no point moves farther");
    v("max_pair_m", max_pair_m, "m, > 0, farther correspondences are outliers");
    v("max_rms_m", max_rms_m, "m, > 0, most RMS residual of an accepted fit");
    v("min_inliers", min_inliers, "(0, 1], fraction of model samples that must pair up");
  }
  void check() const;
};

struct IcpResult {
  Eigen::Matrix2d rotation = Eigen::Matrix2d::Identity();  // q ~ rotation * p + translation
  Eigen::Vector2d translation = Eigen::Vector2d::Zero();   // m
  double rms_m = 0;     // RMS distance of the inlier pairs after the fit, m
  int iterations = 0;
  int inliers = 0;
  bool converged = false;  // false: too few points, no convergence or a poor fit
};

// Reused buffers (no allocation once grown).
struct IcpScratch {
  std::vector<Eigen::Vector2d> model, data, moved;
  std::vector<int> pair;
};

// Closed-form least-squares rigid motion (rotation, translation) mapping p[i] onto q[i] (equal
// sizes, >= 2 points): Umeyama without scale, 2x2 SVD.
void fit_rigid_2d(const std::vector<Eigen::Vector2d>& p, const std::vector<Eigen::Vector2d>& q,
                  const std::vector<int>& pair, Eigen::Matrix2d& rotation,
                  Eigen::Vector2d& translation);

// Points every step along the closed polygon's edges (vertices included), at most max_points
// (the step grows for long contours). A single point or an empty polygon is copied as is.
void resample_contour(const std::vector<Eigen::Vector2d>& polygon, double step, int max_points,
                      std::vector<Eigen::Vector2d>& out);

// ICP of model (previous contour) onto data (current contour), both closed polygons in the same
// frame (m). Starts from initial_translation (m, no rotation) when given, else from the centroid
// offset. Never throws.
IcpResult icp_2d(const std::vector<Eigen::Vector2d>& model, const std::vector<Eigen::Vector2d>& data,
                 const IcpOptions& options, IcpScratch& scratch,
                 const Eigen::Vector2d* initial_translation = nullptr);

}  // namespace omni
