#include "slam/tracking/se3_manifold.h"

#include <Eigen/Geometry>

namespace hierslam::tracking {
namespace {

using Vec3 = Eigen::Vector3d;
using RowMajor76 = Eigen::Matrix<double, 7, 6, Eigen::RowMajor>;
using RowMajor67 = Eigen::Matrix<double, 6, 7, Eigen::RowMajor>;

/// M(q) = [w I - [v]x ; -v^T] (4 x 3, quaternion rows in (x, y, z, w) order): d(q_d q)/d(v_d)
/// at q_d = identity, from (a b).vec = a.w b.vec + b.w a.vec + a.vec x b.vec and
/// (a b).w = a.w b.w - a.vec . b.vec.
Eigen::Matrix<double, 4, 3> quaternion_left_product_jacobian(const double q[4]) {
  const Vec3 v(q[0], q[1], q[2]);
  Eigen::Matrix<double, 4, 3> M;
  M.topRows<3>() = q[3] * Eigen::Matrix3d::Identity() - hat(v);
  M.row(3) = -v.transpose();
  return M;
}

}  // namespace

void pose_to_parameters(const Mat4& T, double x[7]) {
  const Eigen::Quaterniond q(Eigen::Matrix3d(T.topLeftCorner<3, 3>()));
  const Eigen::Quaterniond qn = q.normalized();
  for (int k = 0; k < 3; ++k) x[k] = T(k, 3);
  x[3] = qn.x(), x[4] = qn.y(), x[5] = qn.z(), x[6] = qn.w();
}

Mat4 parameters_to_pose(const double x[7]) {
  const Eigen::Quaterniond q = Eigen::Quaterniond(x[6], x[3], x[4], x[5]).normalized();
  Mat4 T = Mat4::Identity();
  T.topLeftCorner<3, 3>() = q.toRotationMatrix();
  T.topRightCorner<3, 1>() = Vec3(x[0], x[1], x[2]);
  return T;
}

bool Se3LeftManifold::Plus(const double* x, const double* delta, double* out) const {
  Vec6 xi;
  for (int k = 0; k < 6; ++k) xi[k] = delta[k];
  const Mat4 E = se3_exp(xi);
  const Vec3 t = E.topLeftCorner<3, 3>() * Vec3(x[0], x[1], x[2]) + E.topRightCorner<3, 1>();
  const Vec3 phi = xi.tail<3>();
  const double angle = phi.norm();
  const Eigen::Quaterniond q_d =
      angle > 0 ? Eigen::Quaterniond(Eigen::AngleAxisd(angle, phi / angle))
                : Eigen::Quaterniond::Identity();
  // The product, not a conversion from the matrix, so the quaternion's sign stays continuous.
  const Eigen::Quaterniond q = (q_d * Eigen::Quaterniond(x[6], x[3], x[4], x[5])).normalized();
  for (int k = 0; k < 3; ++k) out[k] = t[k];
  out[3] = q.x(), out[4] = q.y(), out[5] = q.z(), out[6] = q.w();
  return true;
}

bool Se3LeftManifold::PlusJacobian(const double* x, double* jacobian) const {
  Eigen::Map<RowMajor76> J(jacobian);
  J.setZero();
  J.topLeftCorner<3, 3>().setIdentity();
  J.block<3, 3>(0, 3) = -hat(Vec3(x[0], x[1], x[2]));
  J.block<4, 3>(3, 3) = 0.5 * quaternion_left_product_jacobian(x + 3);
  return true;
}

bool Se3LeftManifold::Minus(const double* y, const double* x, double* y_minus_x) const {
  const Vec6 xi = se3_log(parameters_to_pose(y) * se3_inverse(parameters_to_pose(x)));
  for (int k = 0; k < 6; ++k) y_minus_x[k] = xi[k];
  return true;
}

bool Se3LeftManifold::MinusJacobian(const double* x, double* jacobian) const {
  Eigen::Map<RowMajor67> J(jacobian);
  J.setZero();
  const Eigen::Matrix<double, 3, 4> dphi_dq = 2.0 * quaternion_left_product_jacobian(x + 3).transpose();
  J.topLeftCorner<3, 3>().setIdentity();
  J.block<3, 4>(0, 3) = hat(Vec3(x[0], x[1], x[2])) * dphi_dq;
  J.block<3, 4>(3, 3) = dphi_dq;
  return true;
}

}  // namespace hierslam::tracking
