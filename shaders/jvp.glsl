// Jacobian-vector products of the projection and the footprint for the forward-mode pose pass:
// the GLSL twin of src/raster/cpu/jvp.h (same names, same rules), the counterparts of
// vjp.glsl. Each takes the tangents of its inputs with respect to the six twist components
// (arrays [6]) and returns the tangents of its outputs.
#ifndef HS_JVP_GLSL
#define HS_JVP_GLSL
#include "ewa.glsl"

/// p_c <- exp(xi^) p_c at xi = 0 (left update, translation first):
/// dp_c/drho = I, dp_c/dphi = -[p_c]x, i.e. dp/dphi_k = e_k x p.
void jvp_left_twist(vec3 p, out float dp[3][6]) {
  [[unroll]] for (int r = 0; r < 3; ++r)
    [[unroll]] for (int k = 0; k < 6; ++k) dp[r][k] = 0.0;
  dp[0][0] = 1.0;
  dp[1][1] = 1.0;
  dp[2][2] = 1.0;
  // e_x x p = (0, -z, y), e_y x p = (z, 0, -x), e_z x p = (-y, x, 0)
  dp[1][3] = -p.z, dp[2][3] = p.y;
  dp[0][4] = p.z, dp[2][4] = -p.x;
  dp[0][5] = -p.y, dp[1][5] = p.x;
}

/// u = fx x / z + cx, v = fy y / z + cy:
/// du = fx (dx / z - x dz / z^2), dv = fy (dy / z - y dz / z^2).
void jvp_pinhole(float fx, float fy, vec3 p, float dp[3][6], out float du[6], out float dv[6]) {
  const float iz = 1.0 / p.z;
  [[unroll]] for (int k = 0; k < 6; ++k) {
    du[k] = fx * iz * (dp[0][k] - p.x * iz * dp[2][k]);
    dv[k] = fy * iz * (dp[1][k] - p.y * iz * dp[2][k]);
  }
}

/// Sigma = r^2 J J^T + eps I, J = [[j00, 0, j02], [0, j11, j12]] with j00 = fx/z,
/// j02 = -fx x_j/z^2, j11 = fy/z, j12 = -fy y_j/z^2 ((x_j, y_j) the guard-band-clamped point
/// `e`, ewa_point in ewa.glsl):
///   da = 2 r^2 (j00 dj00 + j02 dj02), db = r^2 (dj02 j12 + j02 dj12), dc = 2 r^2 (j11 dj11 + j12 dj12)
/// with dj00 = -fx dz/z^2, dj02 = -fx (dx_j/z^2 - 2 x_j dz/z^3), and likewise for j11, j12.
void jvp_ewa_cov2d(float r2, float fx, float fy, EwaPoint e, vec3 p, float dp[3][6],
                   out float dcov[3][6]) {
  const float x = e.x, y = e.y, iz = 1.0 / p.z, iz2 = iz * iz, iz3 = iz2 * iz;
  const float j00 = fx * iz, j02 = -fx * x * iz2, j11 = fy * iz, j12 = -fy * y * iz2;
  [[unroll]] for (int k = 0; k < 6; ++k) {
    const float dz = dp[2][k];
    const float dxj = e.dx_dx * dp[0][k] + e.dx_dz * dz, dyj = e.dy_dy * dp[1][k] + e.dy_dz * dz;
    const float dj00 = -fx * iz2 * dz, dj11 = -fy * iz2 * dz;
    const float dj02 = -fx * (dxj * iz2 - 2.0 * x * iz3 * dz);
    const float dj12 = -fy * (dyj * iz2 - 2.0 * y * iz3 * dz);
    dcov[0][k] = 2.0 * r2 * (j00 * dj00 + j02 * dj02);
    dcov[1][k] = r2 * (dj02 * j12 + j02 * dj12);
    dcov[2][k] = 2.0 * r2 * (j11 * dj11 + j12 * dj12);
  }
}

/// Q = Sigma^-1 with Q = [[A, B], [B, C]] (the conic) and Sigma = [[a, b], [b, c]]:
/// dQ = -Q dSigma Q.
void jvp_conic_from_cov2d(vec3 Q, float dcov[3][6], out float dQ[3][6]) {
  const float A = Q.x, B = Q.y, C = Q.z;
  [[unroll]] for (int k = 0; k < 6; ++k) {
    const float da = dcov[0][k], db = dcov[1][k], dc = dcov[2][k];
    // M = dSigma Q, then -Q M (symmetric)
    const float m00 = da * A + db * B, m01 = da * B + db * C;
    const float m10 = db * A + dc * B, m11 = db * B + dc * C;
    dQ[0][k] = -(A * m00 + B * m10);
    dQ[1][k] = -(A * m01 + B * m11);
    dQ[2][k] = -(B * m01 + C * m11);
  }
}

// footprint_power (dpower = (A dx + B dy) du + (B dx + C dy) dv + dx^2 / 2 dA + dx dy dB
// + dy^2 / 2 dC) is written out in pose_jacobian.comp, where the tangents are read from memory.

#endif
