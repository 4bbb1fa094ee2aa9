#include "omni/core/rigid3.hpp"

#include <Eigen/SVD>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include "omni/core/error.hpp"

namespace omni {

Rigid3::Rigid3(const Eigen::Matrix3d& rotation, const Eigen::Vector3d& translation)
    : translation_(translation) {
  const double ortho_err = (rotation * rotation.transpose() - Eigen::Matrix3d::Identity()).norm();
  OMNI_CHECK(ortho_err < 1e-6 && rotation.determinant() > 0)
      << "not a rotation matrix (|R R^T - I| = " << ortho_err << ")";
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(rotation, Eigen::ComputeFullU | Eigen::ComputeFullV);
  rotation_ = svd.matrixU() * svd.matrixV().transpose();
}

Rigid3 Rigid3::from_axis_angle(const Eigen::Vector3d& axis, double angle_rad,
                               const Eigen::Vector3d& t) {
  return {Eigen::AngleAxisd(angle_rad, axis.normalized()).toRotationMatrix(), t};
}

Rigid3 Rigid3::from_matrix(const Eigen::Matrix4d& m) {
  OMNI_CHECK((m.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).norm() < 1e-9)
      << "last row of a rigid 4x4 matrix must be 0 0 0 1";
  return {Eigen::Matrix3d(m.topLeftCorner<3, 3>()), Eigen::Vector3d(m.topRightCorner<3, 1>())};
}

Rigid3 Rigid3::from_cv(const cv::Mat& rotation, const cv::Mat& translation) {
  cv::Mat r64, t64;
  rotation.convertTo(r64, CV_64F);
  translation.convertTo(t64, CV_64F);
  if (r64.total() == 3) {
    cv::Mat m;
    cv::Rodrigues(r64.reshape(1, 3), m);
    r64 = m;
  }
  OMNI_CHECK(r64.rows == 3 && r64.cols == 3) << "rotation must be 3x3 or a Rodrigues 3-vector";
  OMNI_CHECK(t64.total() == 3) << "translation must have 3 elements";
  Eigen::Matrix3d r;
  cv::cv2eigen(r64, r);
  const cv::Mat t = t64.reshape(1, 3);
  return {r, Eigen::Vector3d(t.at<double>(0), t.at<double>(1), t.at<double>(2))};
}

Eigen::Matrix4d Rigid3::matrix() const {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.topLeftCorner<3, 3>() = rotation_;
  m.topRightCorner<3, 1>() = translation_;
  return m;
}

Eigen::Isometry3d Rigid3::isometry() const { return Eigen::Isometry3d(matrix()); }

void Rigid3::to_cv(cv::Mat& rotation, cv::Mat& translation) const {
  cv::eigen2cv(rotation_, rotation);
  cv::eigen2cv(translation_, translation);
}

Rigid3 Rigid3::inverse() const {
  const Eigen::Matrix3d rt = rotation_.transpose();
  return {rt, -(rt * translation_)};
}

Rigid3 Rigid3::operator*(const Rigid3& a_from_x) const {
  return {rotation_ * a_from_x.rotation_, rotation_ * a_from_x.translation_ + translation_};
}

bool Rigid3::is_approx(const Rigid3& other, double tol) const {
  return (rotation_ - other.rotation_).norm() <= tol &&
         (translation_ - other.translation_).norm() <= tol;
}

}  // namespace omni
