#pragma once
// Vector-Jacobian products of the projection, one small helper per piece of maths.
// Each takes the gradient of the output (G) and returns or adds the gradient of the inputs.
#include "raster/cpu/pipeline.h"

namespace hierslam::cpu::vjp {

/// o = sigmoid(l): dL/dl = G o (1 - o)
template <typename S>
inline S sigmoid(S o, S G) { return G * o * (S(1) - o); }

/// Q = Sigma^-1 for symmetric 2x2 Sigma = [[a, b], [b, c]] and conic Q = [[A, B], [B, C]],
/// with the gradient given per conic coefficient of power = A dx^2/2 + B dx dy + C dy^2/2
/// (dA, dB, dC). As a symmetric matrix, dL/dQ = [[dA, dB/2], [dB/2, dC]].
/// Rule: dL/dSigma = -Q (dL/dQ) Q. Returns (dL/da, dL/db, dL/dc) with b counted once
/// (dL/db sums both off-diagonal entries).
template <typename S>
inline void conic_from_cov2d(const S Q[3], const S dQ[3], S dcov[3]) {
  const S A = Q[0], B = Q[1], C = Q[2];
  const S gA = dQ[0], gB = S(0.5) * dQ[1], gC = dQ[2];
  // M = dL/dQ Q, then -Q M
  const S m00 = gA * A + gB * B, m01 = gA * B + gB * C;
  const S m10 = gB * A + gC * B, m11 = gB * B + gC * C;
  dcov[0] = -(A * m00 + B * m10);
  const S off01 = -(A * m01 + B * m11), off10 = -(B * m00 + C * m10);
  dcov[1] = off01 + off10;
  dcov[2] = -(B * m01 + C * m11);
}

/// Sigma = r^2 J J^T + eps I with J = [[j00, 0, j02], [0, j11, j12]] and the gradient
/// (da, db, dc) of Sigma = [[a, b], [b, c]] (db counting both off-diagonal entries).
/// Rule: G = dL/dSigma (symmetric, off-diagonal db/2): dL/dJ = 2 r^2 G J, dL/d(r^2) = <G, J J^T>.
template <typename S>
inline void ewa_cov2d(S r2, S j00, S j02, S j11, S j12, const S dcov[3], S& dj00, S& dj02,
                      S& dj11, S& dj12, S& dr2) {
  const S g00 = dcov[0], g01 = S(0.5) * dcov[1], g11 = dcov[2];
  // (G J) rows: row0 = g00 J_row0 + g01 J_row1, row1 = g01 J_row0 + g11 J_row1
  dj00 = S(2) * r2 * (g00 * j00);
  dj02 = S(2) * r2 * (g00 * j02 + g01 * j12);
  dj11 = S(2) * r2 * (g11 * j11);
  dj12 = S(2) * r2 * (g01 * j02 + g11 * j12);
  dr2 = g00 * (j00 * j00 + j02 * j02) + S(2) * g01 * (j02 * j12) + g11 * (j11 * j11 + j12 * j12);
}

/// J = [[fx/z, 0, -fx x_j/z^2], [0, fy/z, -fy y_j/z^2]] as a function of p = (x, y, z), with
/// (x_j, y_j) the guard-band-clamped point `e` (ewa_point) and its derivatives: adds dL/dp.
template <typename S>
inline void projection_jacobian(S fx, S fy, const EwaPoint<S>& e, S z, S dj00, S dj02, S dj11,
                                S dj12, S dp[3]) {
  const S iz = S(1) / z, iz2 = iz * iz, iz3 = iz2 * iz;
  const S dxj = dj02 * (-fx * iz2), dyj = dj12 * (-fy * iz2);  // dL/dx_j, dL/dy_j
  dp[0] += dxj * e.dx_dx;
  dp[1] += dyj * e.dy_dy;
  dp[2] += dj00 * (-fx * iz2) + dj11 * (-fy * iz2) + dj02 * (S(2) * fx * e.x * iz3) +
           dj12 * (S(2) * fy * e.y * iz3) + dxj * e.dx_dz + dyj * e.dy_dz;
}

/// u = fx x / z + cx, v = fy y / z + cy: adds dL/dp for dL/du, dL/dv.
template <typename S>
inline void pinhole(S fx, S fy, S x, S y, S z, S du, S dv, S dp[3]) {
  const S iz = S(1) / z;
  dp[0] += du * fx * iz;
  dp[1] += dv * fy * iz;
  dp[2] += -(du * fx * x + dv * fy * y) * iz * iz;
}

/// p_c = R p_w + t: dL/dp_w = R^T dL/dp_c. For the left update p_c <- exp(xi^) p_c at xi = 0,
/// dp_c/drho = I and dp_c/dphi = -[p_c]x, so dL/drho = dL/dp_c and dL/dphi = p_c x dL/dp_c.
template <typename S>
inline void rigid_transform(const S R[9], const S dpc[3], S dpw[3]) {
  dpw[0] = R[0] * dpc[0] + R[3] * dpc[1] + R[6] * dpc[2];
  dpw[1] = R[1] * dpc[0] + R[4] * dpc[1] + R[7] * dpc[2];
  dpw[2] = R[2] * dpc[0] + R[5] * dpc[1] + R[8] * dpc[2];
}
inline void left_twist(const double pc[3], const double dpc[3], double xi[6]) {
  xi[0] += dpc[0];
  xi[1] += dpc[1];
  xi[2] += dpc[2];
  xi[3] += pc[1] * dpc[2] - pc[2] * dpc[1];
  xi[4] += pc[2] * dpc[0] - pc[0] * dpc[2];
  xi[5] += pc[0] * dpc[1] - pc[1] * dpc[0];
}

}  // namespace hierslam::cpu::vjp
