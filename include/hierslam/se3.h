#pragma once
// SE(3) maths in the conventions of docs/formats.md:
//  - the engine holds world-to-camera poses T_cw (4x4, double);
//  - a twist xi = (rho, phi) has the translation part first;
//  - an update is a left perturbation: T_cw <- exp(xi^) T_cw.
#include <Eigen/Core>
#include <Eigen/Geometry>

namespace hierslam {

using Vec6 = Eigen::Matrix<double, 6, 1>;
using Mat4 = Eigen::Matrix4d;

/// Skew-symmetric matrix with hat(a) * b = a x b.
Eigen::Matrix3d hat(const Eigen::Vector3d& a);

/// Rotation exp(phi^) (Rodrigues) and its inverse; log returns phi with |phi| <= pi.
Eigen::Matrix3d so3_exp(const Eigen::Vector3d& phi);
Eigen::Vector3d so3_log(const Eigen::Matrix3d& R);

/// exp of the twist xi = (rho, phi): [[exp(phi^), V(phi) rho], [0, 1]].
Mat4 se3_exp(const Vec6& xi);
/// Inverse of se3_exp.
Vec6 se3_log(const Mat4& T);
/// Inverse of a rigid transform without a general 4x4 inverse.
Mat4 se3_inverse(const Mat4& T);
/// exp(xi^) * T, the left update of docs/formats.md.
Mat4 se3_left_update(const Vec6& xi, const Mat4& T);
/// T with its rotation projected back onto SO(3) (through a normalised quaternion). Products
/// of poses drift from orthonormal in floating point, and a constant-velocity prediction
/// (T_last T_prev^-1 T_last with transposes as inverses) amplifies that drift every frame.
Mat4 se3_orthonormalize(const Mat4& T);
/// True when T is finite, its last row is (0 0 0 1) and its rotation is orthonormal to `tol`.
bool is_valid_rigid(const Mat4& T, double tol = 1e-4);
/// How far T is from a rigid transform: the largest of |R^T R - I| (entrywise), the last row's
/// distance from (0 0 0 1), and 1 + |det R| when det R <= 0 (a reflection is never rigid).
/// Infinite when T is not finite.
double rigid_error(const Mat4& T);
/// The rigid transform nearest to T: its rotation block replaced by the rotation nearest to it
/// in the Frobenius norm (U V^T of its SVD), translation kept, last row (0 0 0 1). Meant for
/// matrices that are rigid up to rounding (poses stored with few digits); check rigid_error
/// first, since any matrix has a nearest rotation.
Mat4 nearest_rigid(const Mat4& T);

}  // namespace hierslam
