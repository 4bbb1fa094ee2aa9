#include "omni/track/icp.hpp"

#include <Eigen/LU>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>

namespace omni {

void IcpOptions::check() const {
  require(sample_step_m > 0 && sample_step_m <= 1, "sample_step_m", "a spacing in (0, 1] m");
  require(max_points >= 4 && max_points <= 1000, "max_points", "an integer in [4, 1000]");
  require(min_points >= 3 && min_points <= max_points, "min_points", "an integer in [3, max_points]");
  require(max_iterations >= 1 && max_iterations <= 100, "max_iterations", "an integer in [1, 100]");
  require(tolerance_m > 0, "tolerance_m", "a positive distance (m)");
  require(max_pair_m > 0, "max_pair_m", "a positive distance (m)");
  require(max_rms_m > 0, "max_rms_m", "a positive distance (m)");
  require(min_inliers > 0 && min_inliers <= 1, "min_inliers", "a fraction in (0, 1]");
}

void fit_rigid_2d(const std::vector<Eigen::Vector2d>& p, const std::vector<Eigen::Vector2d>& q,
                  const std::vector<int>& pair, Eigen::Matrix2d& rotation,
                  Eigen::Vector2d& translation) {
  Eigen::Vector2d pc = Eigen::Vector2d::Zero(), qc = Eigen::Vector2d::Zero();
  int n = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (pair[i] < 0) continue;
    pc += p[i];
    qc += q[pair[i]];
    ++n;
  }
  rotation.setIdentity();
  translation.setZero();
  if (n == 0) return;
  pc /= n;
  qc /= n;
  Eigen::Matrix2d h = Eigen::Matrix2d::Zero();  // cross-covariance sum (p - pc)(q - qc)^T
  for (std::size_t i = 0; i < p.size(); ++i)
    if (pair[i] >= 0) h += (p[i] - pc) * (q[pair[i]] - qc).transpose();
  if (n >= 2) {
    const Eigen::JacobiSVD<Eigen::Matrix2d> svd(h, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Eigen::Matrix2d d = Eigen::Matrix2d::Identity();
    // A reflection would fit a mirrored contour better; rigid motion forbids it.
    d(1, 1) = (svd.matrixV() * svd.matrixU().transpose()).determinant() < 0 ? -1.0 : 1.0;
    rotation = svd.matrixV() * d * svd.matrixU().transpose();
  }
  translation = qc - rotation * pc;
}

void resample_contour(const std::vector<Eigen::Vector2d>& polygon, double step, int max_points,
                      std::vector<Eigen::Vector2d>& out) {
  out.clear();
  const std::size_t n = polygon.size();
  if (n < 2) {
    out.assign(polygon.begin(), polygon.end());
    return;
  }
  double perimeter = 0;
  for (std::size_t i = 0; i < n; ++i) perimeter += (polygon[(i + 1) % n] - polygon[i]).norm();
  step = std::max(step, perimeter / max_points);
  if (!(step > 0)) {
    out.push_back(polygon[0]);
    return;
  }
  // Walk the perimeter, emitting a point every `step` metres.
  double carry = 0;  // distance along the current edge to the next sample
  for (std::size_t i = 0; i < n && int(out.size()) < max_points; ++i) {
    const Eigen::Vector2d a = polygon[i], b = polygon[(i + 1) % n];
    const double len = (b - a).norm();
    double s = carry;
    for (; s < len && int(out.size()) < max_points; s += step) out.push_back(a + (b - a) * (s / len));
    carry = s - len;
  }
}

namespace {

Eigen::Vector2d centroid(const std::vector<Eigen::Vector2d>& pts) {
  Eigen::Vector2d c = Eigen::Vector2d::Zero();
  for (const auto& p : pts) c += p;
  return pts.empty() ? c : Eigen::Vector2d(c / double(pts.size()));
}

}  // namespace

IcpResult icp_2d(const std::vector<Eigen::Vector2d>& model, const std::vector<Eigen::Vector2d>& data,
                 const IcpOptions& o, IcpScratch& s, const Eigen::Vector2d* initial_translation) {
  IcpResult r;
  resample_contour(model, o.sample_step_m, o.max_points, s.model);
  // The data side three times denser: a model sample then finds a data sample within a sixth of
  // the step of the true contour point, which keeps the point-to-point fit's bias from the
  // samples' placement small.
  resample_contour(data, o.sample_step_m / 3, 3 * o.max_points, s.data);
  if (int(s.model.size()) < o.min_points || int(s.data.size()) < 3 * o.min_points) return r;
  r.translation = initial_translation ? *initial_translation : centroid(s.data) - centroid(s.model);
  s.moved.resize(s.model.size());
  s.pair.resize(s.model.size());
  const double max_pair2 = o.max_pair_m * o.max_pair_m;
  bool settled = false;
  for (r.iterations = 1; r.iterations <= o.max_iterations; ++r.iterations) {
    // Correspondences: each model sample, moved by the current estimate, to its nearest data
    // sample (brute force: a few dozen samples a side).
    r.inliers = 0;
    double sum2 = 0;
    for (std::size_t i = 0; i < s.model.size(); ++i) {
      s.moved[i] = r.rotation * s.model[i] + r.translation;
      double best = max_pair2;
      int bj = -1;
      for (std::size_t j = 0; j < s.data.size(); ++j) {
        const double d2 = (s.data[j] - s.moved[i]).squaredNorm();
        if (d2 < best) {
          best = d2;
          bj = int(j);
        }
      }
      s.pair[i] = bj;
      if (bj >= 0) {
        ++r.inliers;
        sum2 += best;
      }
    }
    r.rms_m = r.inliers ? std::sqrt(sum2 / r.inliers) : 0;
    if (r.inliers < o.min_points) return r;
    if (settled) break;  // the pairs and residual of the final estimate
    Eigen::Matrix2d dr;
    Eigen::Vector2d dt;
    fit_rigid_2d(s.moved, s.data, s.pair, dr, dt);
    r.rotation = dr * r.rotation;
    r.translation = dr * r.translation + dt;
    // The farthest any model sample moved in this update.
    double step2 = 0;
    for (std::size_t i = 0; i < s.moved.size(); ++i)
      step2 = std::max(step2, (dr * s.moved[i] + dt - s.moved[i]).squaredNorm());
    settled = step2 <= o.tolerance_m * o.tolerance_m;
  }
  r.iterations = std::min(r.iterations, o.max_iterations);
  r.converged = settled && r.rms_m <= o.max_rms_m &&
                r.inliers >= o.min_inliers * double(s.model.size());
  return r;
}

}  // namespace omni
