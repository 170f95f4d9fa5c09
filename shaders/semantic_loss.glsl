// Shared by shaders/semantic_loss*.comp (train/vulkan/semantic_loss.h): the block sizes, which
// the host (semantic_loss.cpp) repeats, the staging of a sub-block of embeddings (the wide
// kernels), and the bodies of the register kernels semantic_loss_cross_d<4C> and
// semantic_loss_head_d<4C> (C = 4, 8, .., 32 vec4: semantic_loss_{cross,head}_registers.comp,
// compiled once per C by shaders/variants.cmake, define HS_SL_C and HS_SL_CROSS_BODY or
// HS_SL_HEAD_BODY, then include this file).
#ifndef HS_SEMANTIC_LOSS_GLSL
#define HS_SEMANTIC_LOSS_GLSL
#include "semantic_vjp.glsl"

// Workgroups of 256 invocations (semantic_loss_head_d*: 64).
#define HS_SL_GROUP 256u
// The wide kernels' sub-block: at most 32 pixels whose embeddings are staged in shared memory as
// vec4 rows of D4 = ceil(D / 4) (zero tail), at most HS_SL_HCAP vec4 in all (8 KiB):
// PB = min(32, 512 / D4).
#define HS_SL_PB 32u
#define HS_SL_HCAP 512u
// semantic_loss_cross_wide: logits of 32 classes x PB pixels at a time, 4 per invocation.
#define HS_SL_CB 32u
// semantic_loss_head_wide: a G block of PB pixels x CB2 classes (at most HS_SL_GCAP floats, at
// most 6 per invocation) and CB2 x D4 outputs (at most 4 vec4 per invocation), CB2 <= 256.
#define HS_SL_GCAP 1536u
#define HS_SL_OUTS 4u

// The smallest float, the running maximum before any logit (exp(HS_SL_LOWEST - m) = 0).
#define HS_SL_LOWEST (-3.402823466e38)

// sh_h[pb * D4 + q] = (h_p[4q], ..., h_p[4q + 3]) of the sub-block's pixels p = p0 + pb, zeros
// past D, for counted pixels (sh_k >= 0); zeros for the others and past the image, so that
// uncounted pixels (whose embeddings may hold anything) add exactly 0 to every sum. Needs
// `semantics`, `targets`, `sh_h` and pc.{pixels, dims, dims4, classes} declared. Two items per
// invocation cover HS_SL_HCAP (a constant, unrolled loop).
#define HS_SL_STAGE_EMBEDDINGS(p0, pb_count, li)                                         \
  [[unroll]] for (uint r_ = 0u; r_ < HS_SL_HCAP / HS_SL_GROUP; ++r_) {                   \
    const uint i_ = (li) + HS_SL_GROUP * r_;                                             \
    if (i_ < (pb_count) * pc.dims4) {                                                    \
      const uint pb_ = i_ / pc.dims4, q_ = i_ % pc.dims4;                                \
      const uint p_ = (p0) + pb_;                                                        \
      vec4 v_ = vec4(0.0);                                                               \
      if (p_ < pc.pixels) {                                                              \
        const int k_ = targets[p_];                                                      \
        if (k_ >= 0 && uint(k_) < pc.classes) {                                          \
          const uint b_ = p_ * pc.dims + 4u * q_;                                        \
          const uint left_ = pc.dims - 4u * q_;                                          \
          v_.x = semantics[b_];                                                          \
          if (left_ > 1u) v_.y = semantics[b_ + 1u];                                     \
          if (left_ > 2u) v_.z = semantics[b_ + 2u];                                     \
          if (left_ > 3u) v_.w = semantics[b_ + 3u];                                     \
        }                                                                                \
      }                                                                                  \
      sh_h[i_] = v_;                                                                     \
    }                                                                                    \
  }

// Channels 4q .. 4q + 3 of the embedding at `base` (floats), zeros past D (q >= D4 included):
// every index clamped to the image's last float, the values past D selected away, so no branch.
#define HS_SL_LOAD4(dst, base, q)                                                        \
  {                                                                                      \
    const uint at_ = (base) + 4u * (q), last_ = pc.pixels * pc.dims - 1u;                \
    const int left_ = int(pc.dims) - int(4u * (q));                                      \
    dst = vec4(left_ > 0 ? semantics[min(at_, last_)] : 0.0,                             \
               left_ > 1 ? semantics[min(at_ + 1u, last_)] : 0.0,                        \
               left_ > 2 ? semantics[min(at_ + 2u, last_)] : 0.0,                        \
               left_ > 3 ? semantics[min(at_ + 3u, last_)] : 0.0);                       \
  }

#ifdef HS_SL_CROSS_BODY
// ---------------------------------------------------------------------------------------------
// semantic_loss_cross_d<4C>: step 2 with the cross term for D4 = ceil(D / 4) <= C: L_cross per
// pixel and its part of dL/dh, the twin of the `cross` branch of
// semantics_detail::semantic_loss_impl (src/semantics/semantic_loss_kernel.h). One invocation
// per pixel p with target k >= 0, its embedding h in C vec4 registers (zeros past D), one loop
// over the classes j (the same j in every invocation: on GPUs the W rows are broadcast loads):
//   Linear head: z = W h + b, z_j = b_j + sum_q w4[j][q] . h4[q] (vec4 dot products; w4 rows of
//   C vec4, zero tail, from semantic_loss_prepare);
//   softmax statistics online: M = max_j z_j, S = sum_j exp(z_j - M) and A = sum_j
//   exp(z_j - M) W_j, where a new maximum rescales S and A by exp(M_old - M_new) (one exp per
//   class: exp(-|z - M|) is the new term or the rescale);
//   CE = M + log(S) - z_k; (M, w/(N S)) -> stats[p] for semantic_loss_head_d<4C>.
// Softmax CE: G = dL/dz = (q - onehot(k)) w_cross / N, q_j = exp(z_j - M) / S.
// Linear D = W X + b with G = dL/dD: dL/dX = W^T G, i.e.
//   dL/dh = sum_j G_j W_j = (w/(N S)) A - (w/N) W_k,
// added to grad (which semantic_loss_inter filled with the L_inter part). dL/dW = G X^T and
// dL/db = G are semantic_loss_head_d<4C>'s. The pixels' CE summed per workgroup (a
// shared-memory tree, fixed order) into partials[partial_base + group]. Loops per invocation:
// K (the C-loops are unrolled); the host checks it against lavapipe's limit. Deterministic: no
// atomics, fixed orders.
layout(local_size_x = 256) in;

layout(std430, binding = 0) readonly buffer Semantics { float semantics[]; };
layout(std430, binding = 1) readonly buffer Targets { int targets[]; };
// F's parameters: K D weights, then the K biases (read here at K D + j).
layout(std430, binding = 2) readonly buffer Head { float head[]; };
layout(std430, binding = 3) readonly buffer W4 { vec4 w4[]; };
layout(std430, binding = 4) buffer Grad { float grad[]; };
layout(std430, binding = 5) writeonly buffer Stats { vec2 stats[]; };
layout(std430, binding = 6) writeonly buffer Partials { float partials[]; };

layout(push_constant) uniform Push {
  uint pixels;        // W H
  uint dims;          // D
  uint dims4;         // D4 <= C
  uint classes;       // K
  uint groups;        // workgroups that hold pixels (the dispatch may have more)
  uint partial_base;  // where this kernel's loss partials start
  float scale;        // w_cross / N
} pc;

shared float sh_loss[256];

void main() {
  const uint li = gl_LocalInvocationIndex;
  const uint g = hs_group_index();
  if (g >= pc.groups) return;  // a whole workgroup: the barriers below stay uniform
  const uint K = pc.classes;
  const uint p = g * 256u + li;
  int k = -1;
  if (p < pc.pixels) {
    k = targets[p];
    if (k < 0 || uint(k) >= K) k = -1;
  }
  float loss = 0.0;
  if (k >= 0) {
    const uint base = p * pc.dims;
    vec4 h[HS_SL_C], acc[HS_SL_C];
    [[unroll]] for (uint q = 0u; q < HS_SL_C; ++q) {
      HS_SL_LOAD4(h[q], base, q)
      acc[q] = vec4(0.0);
    }
    const uint bias_at = K * pc.dims;
    float m = HS_SL_LOWEST, s = 0.0, zk = 0.0;
    for (uint j = 0u; j < K; ++j) {
      const uint row = j * HS_SL_C;
      vec4 w[HS_SL_C];
      float z = head[bias_at + j];
      [[unroll]] for (uint q = 0u; q < HS_SL_C; ++q) {
        w[q] = w4[row + q];
        z += dot(w[q], h[q]);
      }
      float f, e;
      online_softmax_add(z, m, s, f, e);
      [[unroll]] for (uint q = 0u; q < HS_SL_C; ++q) acc[q] = acc[q] * f + e * w[q];
      if (j == uint(k)) zk = z;
    }
    const float qs = pc.scale / s;
    stats[p] = vec2(m, qs);
    loss = softmax_cross_entropy(m, s, zk);
    const uint krow = uint(k) * HS_SL_C;
    [[unroll]] for (uint q = 0u; q < HS_SL_C; ++q) {
      if (q < pc.dims4) {
        const vec4 dh = vjp_linear_softmax_cross_entropy(acc[q], qs, pc.scale, w4[krow + q]);
        const uint at = base + 4u * q, left = pc.dims - 4u * q;
        grad[at] += dh.x;
        if (left > 1u) grad[at + 1u] += dh.y;
        if (left > 2u) grad[at + 2u] += dh.z;
        if (left > 3u) grad[at + 3u] += dh.w;
      }
    }
  }
  sh_loss[li] = loss;
  barrier();
  [[unroll]] for (uint half_ = 128u; half_ > 0u; half_ >>= 1u) {
    if (li < half_) sh_loss[li] += sh_loss[li + half_];
    barrier();
  }
  if (li == 0u) partials[pc.partial_base + g] = sh_loss[0];
}
#endif  // HS_SL_CROSS_BODY

#ifdef HS_SL_HEAD_BODY
// ---------------------------------------------------------------------------------------------
// semantic_loss_head_d<4C>: step 3 with the cross term for D4 <= C: F's gradient.
// Linear D = W X + b with G = dL/dD: dL/dW = G X^T, dL/db = G, i.e. over the counted pixels p
//   dL/dW_j = sum_p G_pj h_p,   dL/db_j = sum_p G_pj,
//   G_pj = exp(z_pj - M_p) w/(N S_p) - [j = k_p] w/N   (softmax CE: (q - onehot(k)) w_cross / N),
// z_pj = b_j + W_j . h_p recomputed, (M_p, w/(N S_p)) from semantic_loss_cross_d<4C>'s stats.
// No W H K buffer: the image is cut into chunks of chunk_pixels pixels; workgroup (x, y) sums
// chunk chunk_base + x for the 64 classes j = 64 y + li (one per invocation: W_j and the sums in
// C vec4 registers; the pixels' h, target and statistics are the same for every invocation, so
// broadcast loads on GPUs) over the chunk's pixels in order, into its slot x of partials
// (layout: slots x K x D4 vec4 of weights as floats, then slots x K biases). With more chunks
// than slots the host records several dispatches, chunk_base = 0, slots, 2 slots, ..., and the
// later ones add to the slot (accumulate = 1): slot x holds chunks x, x + slots, ... in that
// order. semantic_loss_head_reduce adds the slots in order. Deterministic. Loops per
// invocation: chunk_pixels (the host sizes the chunks for lavapipe's limit).
layout(local_size_x = 64) in;

layout(std430, binding = 0) readonly buffer Semantics { float semantics[]; };
layout(std430, binding = 1) readonly buffer Targets { int targets[]; };
layout(std430, binding = 2) readonly buffer Head { float head[]; };
layout(std430, binding = 3) readonly buffer W4 { vec4 w4[]; };
layout(std430, binding = 4) readonly buffer Stats { vec2 stats[]; };
layout(std430, binding = 5) buffer Partials { float partials[]; };

layout(push_constant) uniform Push {
  uint pixels;        // W H
  uint dims;          // D
  uint dims4;         // D4 <= C
  uint classes;       // K
  uint chunk_pixels;  // pixels per chunk
  uint chunk_base;    // the chunk of slot 0 in this dispatch
  uint slots;         // slots of the partials' layout
  uint accumulate;    // 1: add to the slot, 0: overwrite it
  float scale;        // w_cross / N
} pc;

void main() {
  const uint li = gl_LocalInvocationIndex;
  const uint slot = gl_WorkGroupID.x;
  const uint chunk = pc.chunk_base + slot;
  const uint K = pc.classes, D4 = pc.dims4;
  const uint j = gl_WorkGroupID.y * 64u + li;
  const uint jj = min(j, K - 1u);  // past K: a real row, the results unused
  vec4 w[HS_SL_C], acc[HS_SL_C];
  [[unroll]] for (uint q = 0u; q < HS_SL_C; ++q) {
    w[q] = w4[jj * HS_SL_C + q];
    acc[q] = vec4(0.0);
  }
  const float b = head[K * pc.dims + jj];
  float acc_b = 0.0;
  const uint p_begin = chunk * pc.chunk_pixels;
  const uint p_end = min(p_begin + pc.chunk_pixels, pc.pixels);
  for (uint p = p_begin; p < p_end; ++p) {
    const int k = targets[p];
    if (k < 0 || uint(k) >= K) continue;  // not counted: G = 0
    const vec2 st = stats[p];
    const uint base = p * pc.dims;
    vec4 h[HS_SL_C];
    [[unroll]] for (uint q = 0u; q < HS_SL_C; ++q) {
      HS_SL_LOAD4(h[q], base, q)
    }
    float z = b;
    [[unroll]] for (uint q = 0u; q < HS_SL_C; ++q) z += dot(w[q], h[q]);
    const float G = vjp_softmax_cross_entropy_scaled(exp(z - st.x), st.y, jj == uint(k), pc.scale);
    [[unroll]] for (uint q = 0u; q < HS_SL_C; ++q) acc[q] += G * h[q];
    acc_b += G;
  }
  if (j >= K) return;
  const bool add = pc.accumulate != 0u;
  [[unroll]] for (uint q = 0u; q < HS_SL_C; ++q) {
    if (q < D4) {
      const uint f = ((slot * K + j) * D4 + q) * 4u;
      [[unroll]] for (uint e = 0u; e < 4u; ++e) partials[f + e] = add ? partials[f + e] + acc[q][e] : acc[q][e];
    }
  }
  const uint fb = pc.slots * K * D4 * 4u + slot * K + j;
  partials[fb] = add ? partials[fb] + acc_b : acc_b;
}
#endif  // HS_SL_HEAD_BODY


#endif
