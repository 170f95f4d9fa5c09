#pragma once
// Jacobian-vector products of the projection and the footprint for the forward-mode pose pass
// (pose_jacobian.cpp), one small helper per piece of maths, the counterparts of vjp.h. Each
// takes the tangents of its inputs with respect to the six twist components (arrays [6]) and
// returns the tangents of its outputs.
#include "raster/cpu/pipeline.h"

namespace hierslam::cpu::jvp {

/// p_c <- exp(xi^) p_c at xi = 0 (left update, translation first):
/// dp_c/drho = I, dp_c/dphi = -[p_c]x, i.e. dp/dphi_k = e_k x p.
template <typename S>
inline void left_twist(const S p[3], S dp[3][6]) {
  for (int r = 0; r < 3; ++r)
    for (int k = 0; k < 6; ++k) dp[r][k] = S(0);
  dp[0][0] = dp[1][1] = dp[2][2] = S(1);
  // e_x x p = (0, -z, y), e_y x p = (z, 0, -x), e_z x p = (-y, x, 0)
  dp[1][3] = -p[2], dp[2][3] = p[1];
  dp[0][4] = p[2], dp[2][4] = -p[0];
  dp[0][5] = -p[1], dp[1][5] = p[0];
}

/// u = fx x / z + cx, v = fy y / z + cy:
/// du = fx (dx / z - x dz / z^2), dv = fy (dy / z - y dz / z^2).
template <typename S>
inline void pinhole(S fx, S fy, const S p[3], const S dp[3][6], S du[6], S dv[6]) {
  const S iz = S(1) / p[2];
  for (int k = 0; k < 6; ++k) {
    du[k] = fx * iz * (dp[0][k] - p[0] * iz * dp[2][k]);
    dv[k] = fy * iz * (dp[1][k] - p[1] * iz * dp[2][k]);
  }
}

/// Sigma = r^2 J J^T + eps I, J = [[j00, 0, j02], [0, j11, j12]] with j00 = fx/z,
/// j02 = -fx x_j/z^2, j11 = fy/z, j12 = -fy y_j/z^2 ((x_j, y_j) the guard-band-clamped point
/// `e`, ewa_point in pipeline.h):
///   da = 2 r^2 (j00 dj00 + j02 dj02), db = r^2 (dj02 j12 + j02 dj12), dc = 2 r^2 (j11 dj11 + j12 dj12)
/// with dj00 = -fx dz/z^2, dj02 = -fx (dx_j/z^2 - 2 x_j dz/z^3), and likewise for j11, j12.
template <typename S>
inline void ewa_cov2d(S r2, S fx, S fy, const EwaPoint<S>& e, const S p[3], const S dp[3][6],
                      S dcov[3][6]) {
  const S x = e.x, y = e.y, iz = S(1) / p[2], iz2 = iz * iz, iz3 = iz2 * iz;
  const S j00 = fx * iz, j02 = -fx * x * iz2, j11 = fy * iz, j12 = -fy * y * iz2;
  for (int k = 0; k < 6; ++k) {
    const S dz = dp[2][k];
    const S dxj = e.dx_dx * dp[0][k] + e.dx_dz * dz, dyj = e.dy_dy * dp[1][k] + e.dy_dz * dz;
    const S dj00 = -fx * iz2 * dz, dj11 = -fy * iz2 * dz;
    const S dj02 = -fx * (dxj * iz2 - S(2) * x * iz3 * dz);
    const S dj12 = -fy * (dyj * iz2 - S(2) * y * iz3 * dz);
    dcov[0][k] = S(2) * r2 * (j00 * dj00 + j02 * dj02);
    dcov[1][k] = r2 * (dj02 * j12 + j02 * dj12);
    dcov[2][k] = S(2) * r2 * (j11 * dj11 + j12 * dj12);
  }
}

/// Q = Sigma^-1 with Q = [[A, B], [B, C]] (the conic) and Sigma = [[a, b], [b, c]]:
/// dQ = -Q dSigma Q.
template <typename S>
inline void conic_from_cov2d(const S Q[3], const S dcov[3][6], S dQ[3][6]) {
  const S A = Q[0], B = Q[1], C = Q[2];
  for (int k = 0; k < 6; ++k) {
    const S da = dcov[0][k], db = dcov[1][k], dc = dcov[2][k];
    // M = dSigma Q, then -Q M (symmetric)
    const S m00 = da * A + db * B, m01 = da * B + db * C;
    const S m10 = db * A + dc * B, m11 = db * B + dc * C;
    dQ[0][k] = -(A * m00 + B * m10);
    dQ[1][k] = -(A * m01 + B * m11);
    dQ[2][k] = -(B * m01 + C * m11);
  }
}

/// power = A dx^2 / 2 + B dx dy + C dy^2 / 2 with dx = u - px, dy = v - py:
/// dpower = (A dx + B dy) du + (B dx + C dy) dv + dx^2 / 2 dA + dx dy dB + dy^2 / 2 dC.
/// `t` holds the Gaussian's tangents as rows of L values (the 6 twist components, padded) in
/// the order u, v, A, B, C; dpower gets L values.
template <int L, typename S>
inline void footprint_power(S A, S B, S C, S dx, S dy, const S* t, S* dpower) {
  const S gu = A * dx + B * dy, gv = B * dx + C * dy;
  const S gA = S(0.5) * dx * dx, gB = dx * dy, gC = S(0.5) * dy * dy;
  for (int k = 0; k < L; ++k)
    dpower[k] = gu * t[k] + gv * t[L + k] + gA * t[2 * L + k] + gB * t[3 * L + k] + gC * t[4 * L + k];
}

}  // namespace hierslam::cpu::jvp
