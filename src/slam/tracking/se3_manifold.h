#pragma once
// SE(3) as a Ceres manifold for the world-to-camera pose, in the engine's conventions (se3.h):
// ambient 7 = the translation t of T_cw then the unit quaternion (x, y, z, w) of its rotation,
// tangent 6 = the twist xi = (rho, phi), Plus(x, xi) = exp(xi^) T(x) (the left update).
#include <ceres/manifold.h>

#include <hierslam/se3.h>

namespace hierslam::tracking {

/// T_cw -> (t, q); the quaternion is normalised.
void pose_to_parameters(const Mat4& world_to_camera, double x[7]);
/// (t, q) -> T_cw; q need not be normalised.
Mat4 parameters_to_pose(const double x[7]);

class Se3LeftManifold final : public ceres::Manifold {
 public:
  int AmbientSize() const override { return 7; }
  int TangentSize() const override { return 6; }
  /// exp(delta^) T(x): t' = R_d t + V(phi) rho, q' = q_d q (q_d of exp(phi^)), normalised.
  bool Plus(const double* x, const double* delta, double* x_plus_delta) const override;
  /// d Plus(x, delta) / d delta at delta = 0, 7 x 6 row-major:
  ///   dt/drho = I, dt/dphi = -[t]x, dq/drho = 0, dq/dphi = M(q) / 2,
  /// with M(q) = [w I - [v]x ; -v^T] (q = (v, w)): q_d = (phi / 2, 1) to first order.
  bool PlusJacobian(const double* x, double* jacobian) const override;
  /// log(T(y) T(x)^-1), the twist that takes x to y.
  bool Minus(const double* y, const double* x, double* y_minus_x) const override;
  /// d Minus(y, x) / d y at y = x, 6 x 7 row-major:
  ///   drho/dt = I, drho/dq = 2 [t]x M(q)^T, dphi/dt = 0, dphi/dq = 2 M(q)^T.
  /// M^T M = I and M^T q = 0, so MinusJacobian * PlusJacobian = I (6 x 6): a cost function
  /// that reports J_ambient = J_xi * MinusJacobian(x) gives Ceres J_ambient * PlusJacobian = J_xi.
  bool MinusJacobian(const double* x, double* jacobian) const override;
};

}  // namespace hierslam::tracking
