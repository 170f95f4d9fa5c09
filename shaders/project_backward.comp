#version 450
// Stage 8, project_backward (src/raster/cpu/project_backward.cpp): per Gaussian, the sum of
// what blend_backward found for it, chained through the projection to the map parameters
// (means, log_radii, colors, opacity_logits, semantics, in the map's layout), and its share of
// the pose gradient dL/dxi (left update, translation first) summed over the workgroup's
// Gaussians with a shared-memory tree (a fixed order, whatever the subgroup size);
// pose_reduce.comp sums the workgroups' partials.
//
// The sum per Gaussian comes either from the per key slot records of the deterministic blend
// (summed over its slots offsets[i] .. offsets[i+1] in slot order, as the CPU does) or from
// its accumulator of the atomic blend (one record of the same layout per Gaussian).
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_control_flow_attributes : require

#include "common.glsl"
#include "camera.glsl"
#include "vjp.glsl"

#define HS_GROUP 128
// The record layout: pipeline.h's fixed record (kRecord*), then the D semantic values
// (blend_backward.comp).
#define HS_RECORD_MEAN2D 0
#define HS_RECORD_CONIC 2
#define HS_RECORD_OPACITY 5
#define HS_RECORD_COLOR 6
#define HS_RECORD_DEPTH 9
#define HS_RECORD_SEMANTICS 10

layout(local_size_x = HS_GROUP) in;

layout(std430, binding = 0) readonly buffer Offsets { uint offsets[]; };  // N + 1 key slots
layout(std430, binding = 1) readonly buffer Sums { float sums[]; };  // records or accumulators
layout(std430, binding = 2) readonly buffer TilesTouched { uint tiles_touched[]; };
layout(std430, binding = 3) readonly buffer PCam { float p_cam[]; };
layout(std430, binding = 4) readonly buffer Conic { float conic[]; };
layout(std430, binding = 5) readonly buffer Opacity { float opacity[]; };
layout(std430, binding = 6) readonly buffer LogRadii { float log_radii[]; };
layout(std430, binding = 7) writeonly buffer GradMeans { float grad_means[]; };
layout(std430, binding = 8) writeonly buffer GradLogRadii { float grad_log_radii[]; };
layout(std430, binding = 9) writeonly buffer GradColors { float grad_colors[]; };
layout(std430, binding = 10) writeonly buffer GradOpacity { float grad_opacity_logits[]; };
layout(std430, binding = 11) writeonly buffer GradSemantics { float grad_semantics[]; };
layout(std430, binding = 12) writeonly buffer PosePartials { float pose_partials[]; };  // 6 / group

// host: vk::ProjectBackwardPush
layout(push_constant) uniform Push {
  HsCamera camera;     // the rotation, the intrinsics and, with the image size, the EWA guard band
  uint count;          // N
  uint semantic_dims;  // D
  uint use_records;    // 1: sums are per key slot records, 0: per Gaussian accumulators
} pc;

shared float s_pose[6][HS_GROUP];

/// Values ch .. ch + 3 (those below RW) of Gaussian g's summed record: four channels per walk
/// over the slots, because lavapipe ends a shader's loops after 65535 iterations in all (see
/// blend_backward.comp) and a Gaussian over the whole image has one slot per tile.
vec4 record_sum4(uint g, uint ch, uint RW) {
  vec4 s = vec4(0.0);
  const bool more[3] = bool[3](ch + 1 < RW, ch + 2 < RW, ch + 3 < RW);
  const uint first = pc.use_records == 0 ? g : offsets[g];
  const uint past = pc.use_records == 0 ? g + 1 : offsets[g + 1];
  for (uint slot = first; slot < past; ++slot) {
    const uint at = slot * RW + ch;
    s.x += sums[at];
    if (more[0]) s.y += sums[at + 1];
    if (more[1]) s.z += sums[at + 2];
    if (more[2]) s.w += sums[at + 3];
  }
  return s;
}

void main() {
  const uint i = hs_global_index();
  const uint lid = gl_LocalInvocationIndex;
  const uint D = pc.semantic_dims, RW = HS_RECORD_SEMANTICS + D;
  float xi[6] = float[6](0.0, 0.0, 0.0, 0.0, 0.0, 0.0);

  if (i < pc.count) {
    if (tiles_touched[i] == 0) {  // culled: no gradient
      for (uint k = 0; k < 3; ++k) grad_means[3 * i + k] = 0.0;
      grad_log_radii[i] = 0.0;
      for (uint k = 0; k < 3; ++k) grad_colors[3 * i + k] = 0.0;
      grad_opacity_logits[i] = 0.0;
      for (uint d = 0; d < D; ++d) grad_semantics[D * i + d] = 0.0;
    } else {
      // The fixed part of the record, summed in slot order.
      float sum[HS_RECORD_SEMANTICS];
      [[unroll]] for (uint ch = 0; ch < HS_RECORD_SEMANTICS; ++ch) sum[ch] = 0.0;
      const uint first = pc.use_records == 0 ? i : offsets[i];
      const uint past = pc.use_records == 0 ? i + 1 : offsets[i + 1];
      for (uint slot = first; slot < past; ++slot)
        [[unroll]] for (uint ch = 0; ch < HS_RECORD_SEMANTICS; ++ch) sum[ch] += sums[slot * RW + ch];
      for (uint k = 0; k < 3; ++k) grad_colors[3 * i + k] = sum[HS_RECORD_COLOR + k];
      for (uint d = 0; d < D; d += 4) {
        const vec4 s = record_sum4(i, HS_RECORD_SEMANTICS + d, RW);
        grad_semantics[D * i + d] = s.x;
        if (d + 1 < D) grad_semantics[D * i + d + 1] = s.y;
        if (d + 2 < D) grad_semantics[D * i + d + 2] = s.z;
        if (d + 3 < D) grad_semantics[D * i + d + 3] = s.w;
      }
      grad_opacity_logits[i] = vjp_sigmoid(opacity[i], sum[HS_RECORD_OPACITY]);

      const vec3 p = vec3(p_cam[3 * i], p_cam[3 * i + 1], p_cam[3 * i + 2]);
      const float r = exp(log_radii[i]);
      const float iz = 1.0 / p.z;
      const float fx = pc.camera.intrinsics.x, fy = pc.camera.intrinsics.y;
      const float cx = pc.camera.intrinsics.z, cy = pc.camera.intrinsics.w;
      const EwaPoint e = ewa_point(fx, fy, cx, cy, pc.camera.size.x, pc.camera.size.y, p);
      const float j00 = fx * iz, j02 = -fx * e.x * iz * iz;
      const float j11 = fy * iz, j12 = -fy * e.y * iz * iz;

      const vec3 Q = vec3(conic[3 * i], conic[3 * i + 1], conic[3 * i + 2]);
      const vec3 dQ = vec3(sum[HS_RECORD_CONIC], sum[HS_RECORD_CONIC + 1], sum[HS_RECORD_CONIC + 2]);
      const vec3 dcov = vjp_conic_from_cov2d(Q, dQ);
      float dr2;
      const vec4 dj = vjp_ewa_cov2d(r * r, j00, j02, j11, j12, dcov, dr2);
      // r^2 = exp(2 l): d(r^2)/dl = 2 r^2
      grad_log_radii[i] = dr2 * 2.0 * r * r;

      vec3 dpc = vec3(0.0, 0.0, sum[HS_RECORD_DEPTH]);  // the depth channel blends z directly
      vjp_projection_jacobian(fx, fy, e, p, dj, dpc);
      vjp_pinhole(fx, fy, p, sum[HS_RECORD_MEAN2D], sum[HS_RECORD_MEAN2D + 1], dpc);
      const mat4 T = pc.camera.world_to_camera;  // R row-major, as vjp_rigid_transform takes it
      float R[9] = float[9](T[0][0], T[1][0], T[2][0], T[0][1], T[1][1], T[2][1], T[0][2], T[1][2], T[2][2]);
      const vec3 dpw = vjp_rigid_transform(R, dpc);
      grad_means[3 * i] = dpw.x;
      grad_means[3 * i + 1] = dpw.y;
      grad_means[3 * i + 2] = dpw.z;
      vjp_left_twist(p, dpc, xi);
    }
  }

  // Pose: the workgroup's twists summed as a tree of halves.
  for (uint k = 0; k < 6; ++k) s_pose[k][lid] = xi[k];
  for (uint half_size = HS_GROUP / 2; half_size > 0; half_size /= 2) {
    barrier();
    if (lid < half_size)
      for (uint k = 0; k < 6; ++k) s_pose[k][lid] += s_pose[k][lid + half_size];
  }
  if (lid == 0)
    for (uint k = 0; k < 6; ++k) pose_partials[6 * hs_group_index() + k] = s_pose[k][0];
}
