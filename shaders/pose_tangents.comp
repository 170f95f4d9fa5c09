#version 450
// Stage 1 of the forward-mode pose pass (src/raster/cpu/pose_jacobian.cpp,
// gaussian_pose_tangents): per visible Gaussian, the tangents of what the blend reads,
// d(u, v, A, B, C, z)/dxi, from dp_c/dxi = [I | -[p_c]x] through the pinhole, the EWA
// covariance and the conic inverse (jvp.glsl). Opacity and colour do not depend on the pose.
// Layout: 36 floats per Gaussian, row q of (u, v, A, B, C, z) at [6 q, 6 q + 6).
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_control_flow_attributes : require
#include "common.glsl"
#include "camera.glsl"
#include "jvp.glsl"

layout(local_size_x = 128) in;

layout(std430, binding = 0) readonly buffer TilesTouched { uint tiles_touched[]; };
layout(std430, binding = 1) readonly buffer PCam { float p_cam[]; };
layout(std430, binding = 2) readonly buffer Conic { float conic[]; };
layout(std430, binding = 3) readonly buffer LogRadii { float log_radii[]; };
layout(std430, binding = 4) writeonly buffer Tangents { float tangents[]; };  // 36 N

// host: vk::PoseTangentsPush; the intrinsics and, with the image size, the EWA guard band (ewa.glsl)
layout(push_constant) uniform Push {
  HsCamera camera;
  uint count;
} pc;

void main() {
  const uint i = hs_global_index();
  if (i >= pc.count || tiles_touched[i] == 0) return;
  const vec3 p = vec3(p_cam[3 * i], p_cam[3 * i + 1], p_cam[3 * i + 2]);
  const float fx = pc.camera.intrinsics.x, fy = pc.camera.intrinsics.y;
  const float cx = pc.camera.intrinsics.z, cy = pc.camera.intrinsics.w;
  float dp[3][6];
  jvp_left_twist(p, dp);
  float du[6], dv[6];
  jvp_pinhole(fx, fy, p, dp, du, dv);
  const float r = exp(log_radii[i]);
  float dcov[3][6], dQ[3][6];
  jvp_ewa_cov2d(r * r, fx, fy, ewa_point(fx, fy, cx, cy, pc.camera.size.x, pc.camera.size.y, p), p,
                dp, dcov);
  jvp_conic_from_cov2d(vec3(conic[3 * i], conic[3 * i + 1], conic[3 * i + 2]), dcov, dQ);
  const uint at = 36 * i;
  [[unroll]] for (int k = 0; k < 6; ++k) {
    tangents[at + k] = du[k];
    tangents[at + 6 + k] = dv[k];
    tangents[at + 12 + k] = dQ[0][k];
    tangents[at + 18 + k] = dQ[1][k];
    tangents[at + 24 + k] = dQ[2][k];
    tangents[at + 30 + k] = dp[2][k];
  }
}
