#version 450
// Stage 7, blend_backward (src/raster/cpu/blend_backward.cpp; the float path is blend_rows.h):
// per tile, walk the depth-sorted list back to front and find, for every key, dL/d of what the
// blend read from that Gaussian (2D mean, conic, opacity, colour, z, semantics).
//
// One workgroup per 16x16 tile, one invocation per pixel. Each pixel rebuilds its
// transmittance from the final T by dividing by (1 - a_i) and keeps the suffix sums already
// weighted by the output gradient, P = sum_k dL/dO_k s_k with s_k = sum_{j > i} f_jk a_j T_j
// (as the CPU float path does), so that
//   dL/da_i = T_i q_i - P / (1 - a_i),   q_i = sum_k dL/dO_k f_ik,
// with f_i = (colour, z, 1, semantics), and dO_k/df_ik = a_i T_i. The footprint rule and
// the thresholds are those of blend_forward.comp (splat.glsl), so both make the same
// decisions; a pixel blends key k iff it passes the footprint and k < last_index.
//
// The tile's keys are staged in shared memory in batches; per key the tile's pixels are summed
// in one of three ways (variants of this file):
//   default                 subgroupAdd (vectors of 4 channels), then one float atomicAdd per
//                           subgroup and channel into the Gaussian's accumulator
//                           (GL_EXT_shader_atomic_float)
//   HS_NO_FLOAT_ATOMICS     the same with a compare-and-swap loop (blend_backward_cas)
//   HS_RECORDS              deterministic: the per key slot record of the CPU, subgroupAdd
//                           then the per-subgroup partials summed in subgroup order from shared
//                           memory (blend_backward_records); project_backward sums each
//                           Gaussian's records in key-slot order, like the CPU.
// Nothing assumes a subgroup size: partials are indexed by gl_SubgroupID and summed over
// gl_NumSubgroups (records need gl_NumSubgroups <= HS_MAX_SUBGROUPS, i.e. subgroups of at
// least 4 invocations, which the host checks).
//
// Passes: a dispatch may handle only a window of `pass_keys` keys of every tile's list (pass p:
// the p-th window counted from the back), keeping each pixel's T and P in `pixel_state`
// between the dispatches. GPUs run one pass. Lavapipe needs several on long lists: llvmpipe
// ends every loop of an invocation after 65535 iterations in total (LP_MAX_TGSI_LOOP_ITERATIONS,
// shared by all loops of the shader), silently; so loops with constant bounds are unrolled and
// the host sizes the windows to stay far below that (backward_pass.cpp).
#extension GL_GOOGLE_include_directive : require
#extension GL_KHR_shader_subgroup_basic : require
#extension GL_KHR_shader_subgroup_arithmetic : require
#extension GL_KHR_shader_subgroup_vote : require
#extension GL_EXT_control_flow_attributes : require
#if !defined(HS_RECORDS) && !defined(HS_NO_FLOAT_ATOMICS)
#extension GL_EXT_shader_atomic_float : require
#endif

#include "common.glsl"
#include "splat.glsl"

#define HS_BATCH 128
#define HS_MAX_SUBGROUPS 64
#define HS_REDUCE_CHANNELS 16
// The record layout: pipeline.h's fixed record ([0,1] mean2d, [2,3,4] conic, [5] opacity,
// [6,7,8] colour, [9] depth z), then the D semantic values in the same record. (The CPU keeps
// semantic rows apart, for the semantic pixel set's slots alone; here the default is one
// accumulator per Gaussian, which has no slots to leave out.)
#define HS_RECORD_FIXED 10

layout(local_size_x = HS_TILE_SIZE, local_size_y = HS_TILE_SIZE, local_size_z = 1) in;

layout(std430, binding = 0) readonly buffer TileRanges { uint tile_ranges[]; };  // 2 per tile
layout(std430, binding = 1) readonly buffer Slots { uint slots[]; };
layout(std430, binding = 2) readonly buffer SlotOwner { uint slot_owner[]; };
layout(std430, binding = 3) readonly buffer Mean2d { float mean2d[]; };
layout(std430, binding = 4) readonly buffer Conic { float conic[]; };
layout(std430, binding = 5) readonly buffer Opacity { float opacity[]; };
layout(std430, binding = 6) readonly buffer PCam { float p_cam[]; };
layout(std430, binding = 7) readonly buffer Colors { float colors[]; };
layout(std430, binding = 8) readonly buffer Semantics { float semantics[]; };
layout(std430, binding = 9) readonly buffer FinalT { float final_T[]; };
layout(std430, binding = 10) readonly buffer LastIndex { int last_index[]; };
layout(std430, binding = 11) readonly buffer GradColor { float grad_color[]; };
layout(std430, binding = 12) readonly buffer GradDepth { float grad_depth[]; };
layout(std430, binding = 13) readonly buffer GradSilhouette { float grad_silhouette[]; };
layout(std430, binding = 14) readonly buffer GradSemantics { float grad_semantics[]; };
#if defined(HS_RECORDS)
layout(std430, binding = 15) writeonly buffer Sums { float sums[]; };  // records: K x RW, zeroed
#elif defined(HS_NO_FLOAT_ATOMICS)
layout(std430, binding = 15) buffer Sums { uint sums[]; };  // accumulators: N x RW float bits
#else
layout(std430, binding = 15) buffer Sums { float sums[]; };  // accumulators: N x RW
#endif
layout(std430, binding = 16) buffer PixelState { vec2 pixel_state[]; };  // T, P between passes

layout(push_constant) uniform Push {
  uint width, height, tiles_x;
  uint semantic_dims;  // D of the map: records are 10 + D wide
  uint grad_dims;      // semantic channels with a gradient (0 when not rendered or no gradient)
  uint has_color, has_depth, has_silhouette;
  uint pass;       // this dispatch's window of keys, counted from the back of each list
  uint pass_keys;  // keys per window (0xffffffff: the whole list in one pass)
  uint last_pass;  // 1: no pass follows (pixel_state is not written)
  uint semantic_key, semantic_threshold;  // the semantic pixel set (common.glsl)
} pc;

shared uint s_ids[HS_BATCH];     // Gaussian index
shared uint s_slot[HS_BATCH];    // key slot
shared vec4 s_uvoz[HS_BATCH];    // u, v, opacity, z
shared vec4 s_conic[HS_BATCH];   // A, B, C
shared vec4 s_color[HS_BATCH];   // r, g, b
shared uint s_tile_last;
#if defined(HS_RECORDS)
shared float s_part[2][HS_REDUCE_CHANNELS][HS_MAX_SUBGROUPS];
#endif

#if defined(HS_NO_FLOAT_ATOMICS)
// atomicAdd on a float stored as bits: retry until no other invocation wrote in between.
void accumulate(uint at, float value) {
  uint seen = sums[at];
  for (;;) {
    const uint want = floatBitsToUint(uintBitsToFloat(seen) + value);
    const uint before = atomicCompSwap(sums[at], seen, want);
    if (before == seen) break;
    seen = before;
  }
}
#elif !defined(HS_RECORDS)
void accumulate(uint at, float value) { atomicAdd(sums[at], value); }
#endif

void main() {
  const uint tile = gl_WorkGroupID.y * pc.tiles_x + gl_WorkGroupID.x;
  const uint begin = tile_ranges[2 * tile], end = tile_ranges[2 * tile + 1];
  if (begin == end) return;  // uniform over the workgroup
  const uint lid = gl_LocalInvocationIndex;
  const uint px = gl_WorkGroupID.x * HS_TILE_SIZE + gl_LocalInvocationID.x;
  const uint py = gl_WorkGroupID.y * HS_TILE_SIZE + gl_LocalInvocationID.y;
  const bool in_image = px < pc.width && py < pc.height;
  const uint pixel = py * pc.width + px;
  const uint RW = HS_RECORD_FIXED + pc.semantic_dims;

  // Pixels past the image edge keep last = 0: they never contribute, but still take part in
  // the subgroup operations and barriers.
  float T = 0.0, P = 0.0;
  int last = 0;
  float dl_r = 0.0, dl_g = 0.0, dl_b = 0.0, dl_depth = 0.0, dl_sil = 0.0;
  if (in_image) {
    if (pc.pass == 0) {
      T = final_T[pixel];
    } else {
      const vec2 state = pixel_state[pixel];
      T = state.x;
      P = state.y;
    }
    last = last_index[pixel];
    if (pc.has_color != 0) {
      dl_r = grad_color[3 * pixel];
      dl_g = grad_color[3 * pixel + 1];
      dl_b = grad_color[3 * pixel + 2];
    }
    if (pc.has_depth != 0) dl_depth = grad_depth[pixel];
    if (pc.has_silhouette != 0) dl_sil = grad_silhouette[pixel];
  }
  const uint sem_at = pixel * pc.semantic_dims;  // this pixel's semantic gradients
  // Only the semantic pixel set's gradients are read (the forward blended semantics there).
  const uint grad_dims = hs_semantic_tile(pc.semantic_key, pc.semantic_threshold, tile) ? pc.grad_dims : 0u;

  // Keys past every pixel's last contributor touch nothing (their records are zero).
  if (lid == 0) s_tile_last = 0;
  barrier();
  atomicMax(s_tile_last, uint(last));
  barrier();
  const uint live = min(end - begin, s_tile_last);
  // This pass's window [window_begin, window_end) of the live keys, from the back.
  const uint skip = pc.pass * pc.pass_keys;  // pass_keys * pass < live when it matters
  const uint window_end = begin + live - min(live, skip);
  const uint window_begin = window_end - min(window_end - begin, pc.pass_keys);
#if defined(HS_RECORDS)
  uint parity = 0;
#endif

  for (uint batch_end = window_end; batch_end > window_begin;) {
    const uint batch_begin = batch_end - min(batch_end - window_begin, uint(HS_BATCH));
    barrier();  // the previous batch is consumed
    if (lid < batch_end - batch_begin) {
      const uint k = batch_end - 1 - lid;
      const uint slot = slots[k];
      const uint gi = slot_owner[slot];
      s_ids[lid] = gi;
      s_slot[lid] = slot;
      s_uvoz[lid] = vec4(mean2d[2 * gi], mean2d[2 * gi + 1], opacity[gi], p_cam[3 * gi + 2]);
      s_conic[lid] = vec4(conic[3 * gi], conic[3 * gi + 1], conic[3 * gi + 2], 0.0);
      s_color[lid] = vec4(colors[3 * gi], colors[3 * gi + 1], colors[3 * gi + 2], 0.0);
    }
    barrier();

    for (uint j = 0; j < batch_end - batch_begin; ++j) {
      const uint k = batch_end - 1 - j;
      const int position = int(k - begin);  // 0-based; contributes where position < last
      const uint gi = s_ids[j];
      const vec4 uvoz = s_uvoz[j];
      const vec3 Q = s_conic[j].xyz;
      const vec3 c = s_color[j].xyz;
      const uint h_at = gi * pc.semantic_dims;

      // The pixel's share of the record: [0..9] as the record layout; semantics on demand.
      float part[HS_RECORD_FIXED];
      [[unroll]] for (int q = 0; q < HS_RECORD_FIXED; ++q) part[q] = 0.0;
      float w = 0.0;
      Footprint f;
      bool ok = position < last &&
                splat_at(uvoz.x, uvoz.y, Q.x, Q.y, Q.z, uvoz.z, float(px), float(py), f);
      if (ok) {
        const float one_minus_alpha = 1.0 - f.alpha;
        const float T_i = T / one_minus_alpha;  // transmittance in front of this Gaussian
        w = f.alpha * T_i;
        // q = sum_k dL/dO_k f_k; the semantic part is a dot product.
        float q = dl_r * c.x + dl_g * c.y + dl_b * c.z + dl_depth * uvoz.w + dl_sil;
        for (uint d = 0; d < grad_dims; ++d)
          q += grad_semantics[sem_at + d] * semantics[h_at + d];
        const float dL_dalpha = T_i * q - P / one_minus_alpha;
        P += w * q;
        T = T_i;

        // dO_k/df_k = w: colour, z (semantics below).
        part[6] = w * dl_r;
        part[7] = w * dl_g;
        part[8] = w * dl_b;
        part[9] = w * dl_depth;
        // alpha = o G, G = exp(-power); a clamped alpha passes no gradient.
        const float g_alpha = f.clamped ? 0.0 : dL_dalpha;
        part[5] = g_alpha * f.G;
        const float dL_dpower = -g_alpha * f.alpha;
        // power = A dx^2 / 2 + B dx dy + C dy^2 / 2, dx = u - px, dy = v - py
        part[0] = dL_dpower * (Q.x * f.dx + Q.y * f.dy);
        part[1] = dL_dpower * (Q.z * f.dy + Q.y * f.dx);
        part[2] = dL_dpower * 0.5 * f.dx * f.dx;
        part[3] = dL_dpower * f.dx * f.dy;
        part[4] = dL_dpower * (0.5 * f.dy * f.dy);
      }

      // Sum over the tile's pixels. subgroupAny is uniform in the subgroup, so the
      // subgroup operations inside run with the whole subgroup active.
      const bool any_ok = subgroupAny(ok);
      // Whether a pixel of the subgroup has semantics to add (uniform; false for most keys when
      // the semantic pixel set is sparse: their semantic reductions are skipped).
      const bool any_semantic = subgroupAny(ok && grad_dims != 0u);
#if defined(HS_RECORDS)
      const uint rec_at = s_slot[j] * RW;
      for (uint c0 = 0; c0 < RW; c0 += HS_REDUCE_CHANNELS) {
        const uint n = min(RW - c0, uint(HS_REDUCE_CHANNELS));
        [[unroll]] for (uint i = 0; i < HS_REDUCE_CHANNELS; ++i) {
          const uint ch = c0 + i;
          if (i < n) {  // uniform
            float s = 0.0;
            if (ch < HS_RECORD_FIXED ? any_ok : any_semantic) {
              float v = 0.0;
              if (ch < HS_RECORD_FIXED) v = part[ch];
              else if (ok && ch - HS_RECORD_FIXED < grad_dims)
                v = w * grad_semantics[sem_at + ch - HS_RECORD_FIXED];
              s = subgroupAdd(v);
            }
            if (subgroupElect()) s_part[parity][i][gl_SubgroupID] = s;
          }
        }
        barrier();
        if (lid < n) {  // partials summed in subgroup order: the same sum every run
          float sum = 0.0;
          [[unroll]] for (uint sg = 0; sg < HS_MAX_SUBGROUPS; ++sg)
            if (sg < gl_NumSubgroups) sum += s_part[parity][lid][sg];
          if (sum != 0.0) sums[rec_at + c0 + lid] = sum;  // the buffer is zeroed
        }
        parity ^= 1u;  // the next write goes to the other half: no second barrier needed
      }
#else
      if (any_ok) {
        // Vector reductions: 3 subgroup operations for the 10 fixed channels.
        const uint acc_at = gi * RW;
        float sum[HS_RECORD_FIXED];
        const vec4 s0 = subgroupAdd(vec4(part[0], part[1], part[2], part[3]));
        const vec4 s1 = subgroupAdd(vec4(part[4], part[5], part[6], part[7]));
        const vec2 s2 = subgroupAdd(vec2(part[8], part[9]));
        sum[0] = s0.x, sum[1] = s0.y, sum[2] = s0.z, sum[3] = s0.w;
        sum[4] = s1.x, sum[5] = s1.y, sum[6] = s1.z, sum[7] = s1.w;
        sum[8] = s2.x, sum[9] = s2.y;
        if (subgroupElect())
          [[unroll]] for (int ch = 0; ch < HS_RECORD_FIXED; ++ch)
            if (sum[ch] != 0.0) accumulate(acc_at + ch, sum[ch]);
        for (uint d = 0; any_semantic && d < pc.grad_dims; d += 4) {
          vec4 v = vec4(0.0);
          if (ok && grad_dims != 0u) {
            v.x = w * grad_semantics[sem_at + d];
            if (d + 1 < grad_dims) v.y = w * grad_semantics[sem_at + d + 1];
            if (d + 2 < grad_dims) v.z = w * grad_semantics[sem_at + d + 2];
            if (d + 3 < grad_dims) v.w = w * grad_semantics[sem_at + d + 3];
          }
          const vec4 s = subgroupAdd(v);
          if (subgroupElect()) {
            const uint at = acc_at + HS_RECORD_FIXED + d;
            if (s.x != 0.0) accumulate(at, s.x);
            if (s.y != 0.0) accumulate(at + 1, s.y);
            if (s.z != 0.0) accumulate(at + 2, s.z);
            if (s.w != 0.0) accumulate(at + 3, s.w);
          }
        }
      }
#endif
    }
    batch_end = batch_begin;
  }
  if (pc.last_pass == 0 && in_image) pixel_state[pixel] = vec2(T, P);
}
