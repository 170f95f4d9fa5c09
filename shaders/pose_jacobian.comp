#version 450
// Stage 2 of the forward-mode pose pass (src/raster/cpu/pose_jacobian.cpp): per pixel of a
// `stride` grid, front to back over the tile's depth-sorted list, the derivatives of the
// rendered colour, depth and silhouette with respect to the pose twist xi. With per pixel T and
// its tangent dT (T_0 = 1, dT_0 = 0), for a blended Gaussian i:
//   dalpha_i = -alpha_i dpower_i            (0 where alpha is clamped at 0.99)
//   dw_i     = dalpha_i T_i + alpha_i dT_i  (w_i = alpha_i T_i)
//   dC += c_i dw_i, dS += dw_i, dD += z_i dw_i + w_i dz_i
//   dT_{i+1} = dT_i (1 - alpha_i) - T_i dalpha_i
// A Gaussian contributes exactly where the forward blended it: the footprint rule of
// splat.glsl (the forward's) and a list position below the pixel's last_index.
//
// One workgroup per 16x16 tile, one invocation per pixel, batches of keys staged in shared
// memory as in blend_forward.comp; the Gaussians' tangents (pose_tangents.comp) are read from
// memory for the pairs that blend. The 6-lane loops are unrolled, so an invocation runs about
// one loop iteration per key (lavapipe ends loops after 65535 in all: lists up to ~60000 keys).
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_control_flow_attributes : require
#include "common.glsl"
#include "splat.glsl"

#define HS_BATCH 128
#define HS_JACOBIAN_WIDTH 30  // 5 channels (r, g, b, depth, silhouette) x 6 twist components

layout(local_size_x = HS_TILE_SIZE, local_size_y = HS_TILE_SIZE) in;

layout(std430, binding = 0) readonly buffer TileRanges { uint tile_ranges[]; };
layout(std430, binding = 1) readonly buffer Slots { uint slots[]; };
layout(std430, binding = 2) readonly buffer SlotOwner { uint slot_owner[]; };
layout(std430, binding = 3) readonly buffer Mean2d { float mean2d[]; };
layout(std430, binding = 4) readonly buffer Conic { float conic[]; };
layout(std430, binding = 5) readonly buffer Opacity { float opacity[]; };
layout(std430, binding = 6) readonly buffer PCam { float p_cam[]; };
layout(std430, binding = 7) readonly buffer Colors { float colors[]; };
layout(std430, binding = 8) readonly buffer LastIndex { int last_index[]; };
layout(std430, binding = 9) readonly buffer Tangents { float tangents[]; };  // 36 N
layout(std430, binding = 10) writeonly buffer Jacobian { float jacobian[]; };  // W H 30, zeroed

layout(push_constant) uniform Push {
  uint width, height, tiles_x, stride;
} pc;

shared uint s_ids[HS_BATCH];
shared vec4 s_uvoz[HS_BATCH];   // u, v, opacity, z
shared vec4 s_conic[HS_BATCH];  // A, B, C
shared vec4 s_color[HS_BATCH];
shared uint s_tile_last;

void main() {
  const uint tile = gl_WorkGroupID.y * pc.tiles_x + gl_WorkGroupID.x;
  const uint begin = tile_ranges[2 * tile], end = tile_ranges[2 * tile + 1];
  if (begin == end) return;  // uniform over the workgroup
  const uint lid = gl_LocalInvocationIndex;
  const uint px = gl_WorkGroupID.x * HS_TILE_SIZE + gl_LocalInvocationID.x;
  const uint py = gl_WorkGroupID.y * HS_TILE_SIZE + gl_LocalInvocationID.y;
  const bool computed = px < pc.width && py < pc.height && px % pc.stride == 0 && py % pc.stride == 0;
  const uint pixel = py * pc.width + px;
  const int last = computed ? last_index[pixel] : 0;  // the others never blend

  // No computed pixel blends a key at or past this position.
  if (lid == 0) s_tile_last = 0;
  barrier();
  atomicMax(s_tile_last, uint(last));
  barrier();
  const uint live_end = begin + min(end - begin, s_tile_last);

  float T = 1.0;
  float dT[6];
  float J[HS_JACOBIAN_WIDTH];
  [[unroll]] for (int k = 0; k < 6; ++k) dT[k] = 0.0;
  [[unroll]] for (int k = 0; k < HS_JACOBIAN_WIDTH; ++k) J[k] = 0.0;

  for (uint batch = begin; batch < live_end; batch += HS_BATCH) {
    barrier();  // the previous batch is consumed
    if (lid < HS_BATCH && batch + lid < live_end) {
      const uint gi = slot_owner[slots[batch + lid]];
      s_ids[lid] = gi;
      s_uvoz[lid] = vec4(mean2d[2 * gi], mean2d[2 * gi + 1], opacity[gi], p_cam[3 * gi + 2]);
      s_conic[lid] = vec4(conic[3 * gi], conic[3 * gi + 1], conic[3 * gi + 2], 0.0);
      s_color[lid] = vec4(colors[3 * gi], colors[3 * gi + 1], colors[3 * gi + 2], 0.0);
    }
    barrier();
    const uint n = min(uint(HS_BATCH), live_end - batch);
    for (uint j = 0; j < n; ++j) {
      if (int(batch - begin + j) >= last) break;  // past this pixel's last contributor
      const vec4 uvoz = s_uvoz[j];
      const vec3 Q = s_conic[j].xyz;
      Footprint f;
      if (!splat_at(uvoz.x, uvoz.y, Q.x, Q.y, Q.z, uvoz.z, float(px), float(py), f)) continue;
      // dpower = (A dx + B dy) du + (B dx + C dy) dv + dx^2 / 2 dA + dx dy dB + dy^2 / 2 dC
      // (jvp.h footprint_power); dalpha = -alpha dpower, or 0 when clamped.
      const float gu = Q.x * f.dx + Q.y * f.dy, gv = Q.y * f.dx + Q.z * f.dy;
      const float gA = 0.5 * f.dx * f.dx, gB = f.dx * f.dy, gC = 0.5 * f.dy * f.dy;
      const float dalpha_dpower = f.clamped ? 0.0 : -f.alpha;
      const uint t = 36 * s_ids[j];
      const vec3 c = s_color[j].xyz;
      const float Ti = T, w = f.alpha * Ti;
      [[unroll]] for (int k = 0; k < 6; ++k) {
        const float dpower = gu * tangents[t + k] + gv * tangents[t + 6 + k] +
                             gA * tangents[t + 12 + k] + gB * tangents[t + 18 + k] +
                             gC * tangents[t + 24 + k];
        const float dalpha = dpower * dalpha_dpower;
        const float dw = dalpha * Ti + f.alpha * dT[k];
        J[k] += c.x * dw;
        J[6 + k] += c.y * dw;
        J[12 + k] += c.z * dw;
        J[18 + k] += uvoz.w * dw + w * tangents[t + 30 + k];
        J[24 + k] += dw;
        dT[k] = dT[k] * (1.0 - f.alpha) - Ti * dalpha;
      }
      T = Ti * (1.0 - f.alpha);
    }
  }

  if (computed)
    [[unroll]] for (int k = 0; k < HS_JACOBIAN_WIDTH; ++k)
      jacobian[pixel * HS_JACOBIAN_WIDTH + k] = J[k];
}
