#pragma once
// A rigid transform named by direction: `b_from_a` maps points in frame a to frame b,
// p_in_b = b_from_a * p_in_a, and c_from_a = c_from_b * b_from_a.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/core.hpp>

namespace omni {

class Rigid3 {
 public:
  Rigid3() : rotation_(Eigen::Matrix3d::Identity()), translation_(Eigen::Vector3d::Zero()) {}
  // rotation must be orthonormal with det +1 (checked, tolerance 1e-6); it is re-orthonormalised.
  Rigid3(const Eigen::Matrix3d& rotation, const Eigen::Vector3d& translation);
  Rigid3(const Eigen::Quaterniond& rotation, const Eigen::Vector3d& translation)
      : Rigid3(rotation.normalized().toRotationMatrix(), translation) {}

  static Rigid3 identity() { return {}; }
  static Rigid3 from_translation(const Eigen::Vector3d& t) { return {Eigen::Matrix3d::Identity(), t}; }
  // Rotation by angle_rad about a unit axis.
  static Rigid3 from_axis_angle(const Eigen::Vector3d& axis, double angle_rad,
                                const Eigen::Vector3d& t = Eigen::Vector3d::Zero());
  // 4x4 homogeneous matrix (last row must be 0 0 0 1).
  static Rigid3 from_matrix(const Eigen::Matrix4d& m);
  // OpenCV: a Rodrigues vector or 3x3 rotation (CV_64F or CV_32F) and a translation 3-vector.
  static Rigid3 from_cv(const cv::Mat& rotation, const cv::Mat& translation);

  const Eigen::Matrix3d& rotation() const { return rotation_; }
  const Eigen::Vector3d& translation() const { return translation_; }
  Eigen::Quaterniond quaternion() const { return Eigen::Quaterniond(rotation_); }
  Eigen::Matrix4d matrix() const;
  Eigen::Isometry3d isometry() const;
  // 3x3 CV_64F rotation and 3x1 CV_64F translation.
  void to_cv(cv::Mat& rotation, cv::Mat& translation) const;

  Rigid3 inverse() const;
  Eigen::Vector3d operator*(const Eigen::Vector3d& p) const { return rotation_ * p + translation_; }
  Rigid3 operator*(const Rigid3& a_from_x) const;
  // Applies only the rotation (for directions and rays).
  Eigen::Vector3d rotate(const Eigen::Vector3d& v) const { return rotation_ * v; }

  bool is_approx(const Rigid3& other, double tol = 1e-9) const;

 private:
  Eigen::Matrix3d rotation_;
  Eigen::Vector3d translation_;
};

}  // namespace omni
