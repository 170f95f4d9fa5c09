#include <hierslam/se3.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/SVD>

namespace hierslam {

Eigen::Matrix3d hat(const Eigen::Vector3d& a) {
  Eigen::Matrix3d m;
  m << 0, -a.z(), a.y(),
       a.z(), 0, -a.x(),
       -a.y(), a.x(), 0;
  return m;
}

Eigen::Matrix3d so3_exp(const Eigen::Vector3d& phi) {
  const double theta = phi.norm();
  const Eigen::Matrix3d K = hat(phi);
  if (theta < 1e-8) return Eigen::Matrix3d::Identity() + K + 0.5 * K * K;
  return Eigen::Matrix3d::Identity() + std::sin(theta) / theta * K +
         (1 - std::cos(theta)) / (theta * theta) * K * K;
}

Eigen::Vector3d so3_log(const Eigen::Matrix3d& R) {
  // Through the quaternion: stable near 0 and near pi, unlike acos((tr - 1) / 2).
  Eigen::Quaterniond q(R);
  q.normalize();
  if (q.w() < 0) q.coeffs() = -q.coeffs();
  const Eigen::Vector3d v = q.vec();
  const double s = v.norm();
  if (s < 1e-12) return 2.0 * v;  // first order: phi = 2 v
  const double theta = 2.0 * std::atan2(s, q.w());
  return theta / s * v;
}

// V(phi) maps rho to the translation of exp(xi): V = I + (1 - cos t)/t^2 K + (t - sin t)/t^3 K^2.
static Eigen::Matrix3d left_jacobian(const Eigen::Vector3d& phi) {
  const double theta = phi.norm();
  const Eigen::Matrix3d K = hat(phi);
  if (theta < 1e-6) return Eigen::Matrix3d::Identity() + 0.5 * K + K * K / 6.0;
  const double t2 = theta * theta;
  return Eigen::Matrix3d::Identity() + (1 - std::cos(theta)) / t2 * K +
         (theta - std::sin(theta)) / (t2 * theta) * K * K;
}

Mat4 se3_exp(const Vec6& xi) {
  const Eigen::Vector3d rho = xi.head<3>(), phi = xi.tail<3>();
  Mat4 T = Mat4::Identity();
  T.topLeftCorner<3, 3>() = so3_exp(phi);
  T.topRightCorner<3, 1>() = left_jacobian(phi) * rho;
  return T;
}

Vec6 se3_log(const Mat4& T) {
  const Eigen::Vector3d phi = so3_log(T.topLeftCorner<3, 3>());
  Vec6 xi;
  xi.head<3>() = left_jacobian(phi).inverse() * T.topRightCorner<3, 1>();
  xi.tail<3>() = phi;
  return xi;
}

Mat4 se3_inverse(const Mat4& T) {
  Mat4 inv = Mat4::Identity();
  const Eigen::Matrix3d Rt = T.topLeftCorner<3, 3>().transpose();
  inv.topLeftCorner<3, 3>() = Rt;
  inv.topRightCorner<3, 1>() = -Rt * T.topRightCorner<3, 1>();
  return inv;
}

Mat4 se3_left_update(const Vec6& xi, const Mat4& T) { return se3_exp(xi) * T; }

Mat4 se3_orthonormalize(const Mat4& T) {
  Mat4 out = T;
  out.topLeftCorner<3, 3>() = Eigen::Quaterniond(T.topLeftCorner<3, 3>()).normalized().toRotationMatrix();
  out.row(3) << 0, 0, 0, 1;
  return out;
}

bool is_valid_rigid(const Mat4& T, double tol) {
  if (!T.allFinite()) return false;
  if (std::abs(T(3, 0)) > tol || std::abs(T(3, 1)) > tol || std::abs(T(3, 2)) > tol ||
      std::abs(T(3, 3) - 1) > tol)
    return false;
  const Eigen::Matrix3d R = T.topLeftCorner<3, 3>();
  return (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() < tol &&
         R.determinant() > 0;
}

double rigid_error(const Mat4& T) {
  if (!T.allFinite()) return std::numeric_limits<double>::infinity();
  const Eigen::Matrix3d R = T.topLeftCorner<3, 3>();
  const double det = R.determinant();
  if (det <= 0) return 1 + std::abs(det);
  const double last_row = (T.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff();
  const double orthonormal = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  return std::max(last_row, orthonormal);
}

Mat4 nearest_rigid(const Mat4& T) {
  // Polar decomposition: the rotation nearest to R is U V^T (with the smallest singular
  // direction flipped when that would be a reflection).
  const Eigen::Matrix3d R = T.topLeftCorner<3, 3>();
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d U = svd.matrixU();
  const Eigen::Matrix3d V = svd.matrixV();
  if ((U * V.transpose()).determinant() < 0) U.col(2) *= -1;
  Mat4 out = Mat4::Identity();
  out.topLeftCorner<3, 3>() = U * V.transpose();
  out.topRightCorner<3, 1>() = T.topRightCorner<3, 1>();
  return out;
}

}  // namespace hierslam
