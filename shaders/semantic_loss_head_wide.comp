#version 450
// The hierarchical semantic loss (train/vulkan/semantic_loss.h), step 3 with the cross term,
// for wide embeddings (D > 128; narrower ones use semantic_loss_head_d*, see
// semantic_loss.glsl): F's gradient. Linear D = W X + b with G = dL/dD: dL/dW = G X^T, dL/db = G, i.e. over the
// counted pixels p
//   dL/dW_jd = sum_p G_pj h_pd,   dL/db_j = sum_p G_pj,
//   G_pj = exp(z_pj - M_p) w/(N S_p) - [j = k_p] w/N   (softmax CE: (q - onehot(k)) w_cross / N),
// z_pj = b_j + W_j . h_p recomputed, (M_p, w/(N S_p)) from semantic_loss_cross_wide.comp's stats.
// No W H K buffer: the image is cut into chunks of nsub sub-blocks of PB pixels; workgroup
// (x, y) sums chunk chunk_base + x for the CB2 classes j0 = y CB2 .. into its slot x of
// partials (layout: slots x K x D4 vec4 of weights as floats, then slots x K biases). With more
// chunks than slots the host records several dispatches, chunk_base = 0, slots, 2 slots, ...,
// and the later ones add to the slot (accumulate = 1): slot x holds chunks x, x + slots, ... in
// that order. semantic_loss_head_reduce.comp adds the slots in order. Deterministic.
//
// Per sub-block: the embeddings staged (zeros at pixels not counted, so they add exactly 0);
// a G block of PB x CB2 in shared memory (ra = ceil(PB CB2 / 256) <= 6 items per invocation,
// usually 1); then each invocation adds, over the sub-block's pixels in order, G times h into
// its <= 4 vec4 outputs (class, 4 channels) and, for li < CB2, G into the bias of class j0 + li.
// Loops per invocation: nsub (ra (D4 + 1) + PB + 1) (the host sizes nsub for lavapipe's limit).
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_control_flow_attributes : require
#include "common.glsl"
#include "semantic_loss.glsl"

layout(local_size_x = 256) in;

layout(std430, binding = 0) readonly buffer Semantics { float semantics[]; };
layout(std430, binding = 1) readonly buffer Targets { int targets[]; };
layout(std430, binding = 2) readonly buffer Head { float head[]; };
layout(std430, binding = 3) readonly buffer W4 { vec4 w4[]; };
layout(std430, binding = 4) readonly buffer Stats { vec2 stats[]; };
layout(std430, binding = 5) buffer Partials { float partials[]; };

layout(push_constant) uniform Push {
  uint pixels;      // W H
  uint dims;        // D
  uint dims4;       // D4
  uint classes;     // K
  uint pb;          // pixels per sub-block
  uint cb2;         // classes per workgroup
  uint nsub;        // sub-blocks per chunk
  uint chunk_base;  // the chunk of slot 0 in this dispatch
  uint slots;       // slots of the partials' layout
  uint accumulate;  // 1: add to the slot, 0: overwrite it
  float scale;      // w_cross / N
} pc;

shared vec4 sh_h[HS_SL_HCAP];
shared float sh_g[HS_SL_GCAP];  // G[pb CB2 + c]
shared int sh_k[HS_SL_PB];
shared float sh_mx[HS_SL_PB];
shared float sh_qs[HS_SL_PB];

void main() {
  const uint li = gl_LocalInvocationIndex;
  const uint slot = gl_WorkGroupID.x;
  const uint chunk = pc.chunk_base + slot;
  const uint K = pc.classes, D4 = pc.dims4, PB = pc.pb, CB2 = pc.cb2;
  const uint j0 = gl_WorkGroupID.y * CB2;

  // G items i = li + 256 r (r < ra): pixel i / CB2, class j0 + i % CB2.
  const uint items = PB * CB2, ra = (items + HS_SL_GROUP - 1u) / HS_SL_GROUP;
  // Outputs o = li + 256 r: class j0 + o / D4, channels 4 (o % D4) ...
  uint oc[HS_SL_OUTS], oq[HS_SL_OUTS];
  bool ov[HS_SL_OUTS];
  vec4 acc[HS_SL_OUTS];
  [[unroll]] for (uint r = 0u; r < HS_SL_OUTS; ++r) {
    const uint o = li + HS_SL_GROUP * r;
    const uint c = o / D4;
    ov[r] = c < CB2 && j0 + c < K;
    oc[r] = ov[r] ? c : 0u;
    oq[r] = o % D4;
    acc[r] = vec4(0.0);
  }
  const bool bias_owner = li < CB2 && j0 + li < K;
  float acc_b = 0.0;
  const uint bias_at = K * pc.dims;

  for (uint sub = 0u; sub < pc.nsub; ++sub) {
    const uint p0 = (chunk * pc.nsub + sub) * PB;
    if (p0 >= pc.pixels) break;  // uniform over the workgroup
    HS_SL_STAGE_EMBEDDINGS(p0, PB, li)
    if (li < PB) {
      const uint p = p0 + li;
      int k = -1;
      vec2 st = vec2(0.0);
      if (p < pc.pixels) {
        k = targets[p];
        if (k < 0 || uint(k) >= K) k = -1;
        else st = stats[p];
      }
      sh_k[li] = k;
      sh_mx[li] = st.x;
      sh_qs[li] = st.y;
    }
    barrier();

    // z = W h + b for the G items (clamped to real rows and classes where invalid).
    for (uint r = 0u; r < ra; ++r) {
      const uint i = li + HS_SL_GROUP * r;
      const bool store = i < items;
      const uint pb = store ? i / CB2 : 0u, c = i % CB2;
      const uint j = min(j0 + c, K - 1u);
      float z = head[bias_at + j];
      for (uint q = 0u; q < D4; ++q) z += dot(w4[j * D4 + q], sh_h[pb * D4 + q]);
      if (store) {
        const int k = sh_k[pb];
        float G = 0.0;
        if (j0 + c < K && k >= 0) {
          G = vjp_softmax_cross_entropy_scaled(exp(z - sh_mx[pb]), sh_qs[pb], int(j) == k, pc.scale);
        }
        sh_g[i] = G;
      }
    }
    barrier();

    // dL/dW_j += G_pj h_p, dL/db_j += G_pj, pixels in order.
    for (uint pp = 0u; pp < PB; ++pp) {
      const uint grow = pp * CB2, hrow = pp * D4;
      [[unroll]] for (uint r = 0u; r < HS_SL_OUTS; ++r) acc[r] += sh_g[grow + oc[r]] * sh_h[hrow + oq[r]];
      if (bias_owner) acc_b += sh_g[grow + li];
    }
    barrier();
  }

  const bool add = pc.accumulate != 0u;
  [[unroll]] for (uint r = 0u; r < HS_SL_OUTS; ++r) {
    if (ov[r]) {
      const uint f = ((slot * K + j0 + oc[r]) * D4 + oq[r]) * 4u;
      [[unroll]] for (uint e = 0u; e < 4u; ++e) partials[f + e] = add ? partials[f + e] + acc[r][e] : acc[r][e];
    }
  }
  if (bias_owner) {
    const uint f = pc.slots * K * D4 * 4u + slot * K + j0 + li;
    partials[f] = add ? partials[f] + acc_b : acc_b;
  }
}
