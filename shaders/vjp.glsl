// Vector-Jacobian products of the projection, one small helper per piece of maths: the GLSL
// twin of src/raster/cpu/vjp.h (same names, same rules, same operation order), so that the
// device's project_backward computes what the CPU's does. Each takes the gradient of the
// output (G) and returns or adds the gradient of the inputs.
#ifndef HS_VJP_GLSL
#define HS_VJP_GLSL
#include "ewa.glsl"

/// o = sigmoid(l): dL/dl = G o (1 - o)
float vjp_sigmoid(float o, float G) { return G * o * (1.0 - o); }

/// Q = Sigma^-1 for symmetric 2x2 Sigma = [[a, b], [b, c]] and conic Q = [[A, B], [B, C]],
/// with the gradient given per conic coefficient of power = A dx^2/2 + B dx dy + C dy^2/2
/// (dA, dB, dC). As a symmetric matrix, dL/dQ = [[dA, dB/2], [dB/2, dC]].
/// Rule: dL/dSigma = -Q (dL/dQ) Q. Returns (dL/da, dL/db, dL/dc) with b counted once
/// (dL/db sums both off-diagonal entries).
vec3 vjp_conic_from_cov2d(vec3 Q, vec3 dQ) {
  const float A = Q.x, B = Q.y, C = Q.z;
  const float gA = dQ.x, gB = 0.5 * dQ.y, gC = dQ.z;
  // M = dL/dQ Q, then -Q M
  const float m00 = gA * A + gB * B, m01 = gA * B + gB * C;
  const float m10 = gB * A + gC * B, m11 = gB * B + gC * C;
  const float off01 = -(A * m01 + B * m11), off10 = -(B * m00 + C * m10);
  return vec3(-(A * m00 + B * m10), off01 + off10, -(B * m01 + C * m11));
}

/// Sigma = r^2 J J^T + eps I with J = [[j00, 0, j02], [0, j11, j12]] and the gradient
/// (da, db, dc) of Sigma = [[a, b], [b, c]] (db counting both off-diagonal entries).
/// Rule: G = dL/dSigma (symmetric, off-diagonal db/2): dL/dJ = 2 r^2 G J, dL/d(r^2) = <G, J J^T>.
/// Returns (dj00, dj02, dj11, dj12); dr2 through the out parameter.
vec4 vjp_ewa_cov2d(float r2, float j00, float j02, float j11, float j12, vec3 dcov,
                   out float dr2) {
  const float g00 = dcov.x, g01 = 0.5 * dcov.y, g11 = dcov.z;
  // (G J) rows: row0 = g00 J_row0 + g01 J_row1, row1 = g01 J_row0 + g11 J_row1
  dr2 = g00 * (j00 * j00 + j02 * j02) + 2.0 * g01 * (j02 * j12) + g11 * (j11 * j11 + j12 * j12);
  return vec4(2.0 * r2 * (g00 * j00), 2.0 * r2 * (g00 * j02 + g01 * j12),
              2.0 * r2 * (g11 * j11), 2.0 * r2 * (g01 * j02 + g11 * j12));
}

/// J = [[fx/z, 0, -fx x_j/z^2], [0, fy/z, -fy y_j/z^2]] as a function of p = (x, y, z), with
/// (x_j, y_j) the guard-band-clamped point `e` (ewa_point) and its derivatives: adds dL/dp.
/// dj = (dj00, dj02, dj11, dj12).
void vjp_projection_jacobian(float fx, float fy, EwaPoint e, vec3 p, vec4 dj, inout vec3 dp) {
  const float iz = 1.0 / p.z, iz2 = iz * iz, iz3 = iz2 * iz;
  const float dxj = dj.y * (-fx * iz2), dyj = dj.w * (-fy * iz2);  // dL/dx_j, dL/dy_j
  dp.x += dxj * e.dx_dx;
  dp.y += dyj * e.dy_dy;
  dp.z += dj.x * (-fx * iz2) + dj.z * (-fy * iz2) + dj.y * (2.0 * fx * e.x * iz3) +
          dj.w * (2.0 * fy * e.y * iz3) + dxj * e.dx_dz + dyj * e.dy_dz;
}

/// u = fx x / z + cx, v = fy y / z + cy: adds dL/dp for dL/du, dL/dv.
void vjp_pinhole(float fx, float fy, vec3 p, float du, float dv, inout vec3 dp) {
  const float iz = 1.0 / p.z;
  dp.x += du * fx * iz;
  dp.y += dv * fy * iz;
  dp.z += -(du * fx * p.x + dv * fy * p.y) * iz * iz;
}

/// p_c = R p_w + t: dL/dp_w = R^T dL/dp_c (R row-major in r[0..8]). For the left update
/// p_c <- exp(xi^) p_c at xi = 0, dp_c/drho = I and dp_c/dphi = -[p_c]x, so dL/drho = dL/dp_c
/// and dL/dphi = p_c x dL/dp_c (left_twist; translation first).
vec3 vjp_rigid_transform(float r[9], vec3 dpc) {
  return vec3(r[0] * dpc.x + r[3] * dpc.y + r[6] * dpc.z,
              r[1] * dpc.x + r[4] * dpc.y + r[7] * dpc.z,
              r[2] * dpc.x + r[5] * dpc.y + r[8] * dpc.z);
}
void vjp_left_twist(vec3 pc, vec3 dpc, inout float xi[6]) {
  xi[0] += dpc.x;
  xi[1] += dpc.y;
  xi[2] += dpc.z;
  xi[3] += pc.y * dpc.z - pc.z * dpc.y;
  xi[4] += pc.z * dpc.x - pc.x * dpc.z;
  xi[5] += pc.x * dpc.y - pc.y * dpc.x;
}

#endif
