#version 450
// The hierarchical semantic loss (train/vulkan/semantic_loss.h), step 2 with the cross term,
// for wide embeddings (D > 128; narrower ones use the register kernels semantic_loss_cross_d*,
// see semantic_loss.glsl): L_cross per pixel and its part of dL/dh, the twin of the `cross`
// branch of semantics_detail::semantic_loss_impl (src/semantics/semantic_loss_kernel.h). Any
// D <= 2048. One workgroup per sub-block of PB pixels (their embeddings staged in shared memory, zeros at pixels not
// counted), two sweeps over the K classes, 32 classes at a time:
//
// 1. the logits and their softmax statistics. Linear head: z = W h + b (K logits),
//      z_j = b_j + sum_q w4[j][q] . h4[q]     (vec4 dot products over D, zero tail);
//    per pixel 8 invocations keep running (m, s) over their classes (online: a new maximum
//    rescales s by exp(m_old - m_new)), combined in a fixed order into the pixel's
//    M = max_j z_j and S = sum_j exp(z_j - M); CE = M + log(S) - z_k. The pixel's (M, w/(N S))
//    go to stats[p] for semantic_loss_head_wide.comp, the sub-block's loss sum (pixels in order) to
//    partials[partial_base + group].
// 2. the gradient. Softmax CE: G = dL/dz = (q - onehot(k)) w_cross / N, q_j = exp(z_j - M) / S
//    (as the CPU: exp(z_j - M) (w/N / S), then w/N taken off G_k); the logits are recomputed.
//    Linear D = W X + b with G = dL/dD: dL/dX = W^T G, i.e. dL/dh_p = sum_j G_pj W_j, added in
//    class order into grad (which semantic_loss_inter.comp filled with the L_inter part).
//    dL/dW = G X^T and dL/db = G are semantic_loss_head_wide.comp's.
//
// Invocation roles: for the logits, class j0 + (li % 32) of the pixels li / 32 + 8 r (r < 4,
// unrolled: one W row load serves 4 pixels); for the statistics, pixel li / 8, classes
// j0 + (li % 8) + 8 u; for dL/dh, the outputs (pixel, vec4 of channels) li and li + 256.
// Loops per invocation: 2 ceil(K / 32) (D4 + 1) + PB (the rest is unrolled); the host checks
// it against lavapipe's 65535-iteration limit. Deterministic: no atomics, fixed orders.
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_control_flow_attributes : require
#include "common.glsl"
#include "semantic_loss.glsl"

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
  uint dims4;         // D4 = ceil(D / 4)
  uint classes;       // K
  uint pb;            // pixels per workgroup, min(32, 512 / D4)
  uint groups;        // workgroups that hold pixels (the dispatch may have more)
  uint partial_base;  // where this kernel's loss partials start
  float scale;        // w_cross / N
} pc;

shared vec4 sh_h[HS_SL_HCAP];           // the sub-block's embeddings, PB rows of D4
shared float sh_z[HS_SL_PB * HS_SL_CB];  // logits (sweep 1) or G (sweep 2) of 32 classes
shared float sh_m[256], sh_s[256];      // per-invocation softmax statistics
shared int sh_k[HS_SL_PB];              // target class, -1 = not counted
shared float sh_zk[HS_SL_PB];           // z_k
shared float sh_mx[HS_SL_PB];           // M
shared float sh_qs[HS_SL_PB];           // w_cross / (N S)
shared float sh_loss[HS_SL_PB];

// z of class j at the pixels pbase + 8 r (r < 4; rows past PB are clamped, their values unused).
vec4 logits(uint j, uint pbase) {
  const uint D4 = pc.dims4;
  const uint row = j * D4;
  uint rows[4];
  [[unroll]] for (uint r = 0u; r < 4u; ++r) rows[r] = min(pbase + 8u * r, pc.pb - 1u) * D4;
  vec4 z = vec4(head[pc.classes * pc.dims + j]);
  for (uint q = 0u; q < D4; ++q) {
    const vec4 w = w4[row + q];
    [[unroll]] for (uint r = 0u; r < 4u; ++r) z[r] += dot(w, sh_h[rows[r] + q]);
  }
  return z;
}

void main() {
  const uint li = gl_LocalInvocationIndex;
  const uint g = hs_group_index();
  if (g >= pc.groups) return;  // a whole workgroup: the barriers below stay uniform
  const uint K = pc.classes, D4 = pc.dims4;
  const uint p0 = g * pc.pb;

  HS_SL_STAGE_EMBEDDINGS(p0, pc.pb, li)
  if (li < HS_SL_PB) {
    const uint p = p0 + li;
    int k = -1;
    if (li < pc.pb && p < pc.pixels) {
      k = targets[p];
      if (k < 0 || uint(k) >= K) k = -1;
    }
    sh_k[li] = k;
    sh_zk[li] = 0.0;
  }
  barrier();

  const uint cb = li % HS_SL_CB, pbase = li / HS_SL_CB;  // logits: class j0 + cb, pixels pbase + 8 r
  const uint lp = li / 8u, lt = li % 8u;                 // statistics: pixel lp, classes j0 + lt + 8 u

  // Sweep 1: M, S and z_k per pixel.
  float m = HS_SL_LOWEST, s = 0.0;
  for (uint j0 = 0u; j0 < K; j0 += HS_SL_CB) {
    const vec4 z = logits(min(j0 + cb, K - 1u), pbase);
    [[unroll]] for (uint r = 0u; r < 4u; ++r) sh_z[(pbase + 8u * r) * HS_SL_CB + cb] = z[r];
    barrier();
    if (lp < pc.pb) {
      const int k = sh_k[lp];
      [[unroll]] for (uint u = 0u; u < HS_SL_CB / 8u; ++u) {
        const uint c = lt + 8u * u;
        if (j0 + c < K) {
          const float zc = sh_z[lp * HS_SL_CB + c];
          if (zc > m) {
            s = s * exp(m - zc) + 1.0;
            m = zc;
          } else {
            s += exp(zc - m);
          }
          if (int(j0 + c) == k) sh_zk[lp] = zc;
        }
      }
    }
    barrier();
  }
  sh_m[li] = m;
  sh_s[li] = s;
  barrier();
  if (li < pc.pb) {
    float M = HS_SL_LOWEST;
    [[unroll]] for (uint t = 0u; t < 8u; ++t) M = max(M, sh_m[li * 8u + t]);
    float S = 0.0;
    [[unroll]] for (uint t = 0u; t < 8u; ++t) S += sh_s[li * 8u + t] * exp(sh_m[li * 8u + t] - M);
    const float qs = pc.scale / S;
    sh_mx[li] = M;
    sh_qs[li] = qs;
    const uint p = p0 + li;
    if (p < pc.pixels) stats[p] = vec2(M, qs);
    sh_loss[li] = sh_k[li] >= 0 ? softmax_cross_entropy(M, S, sh_zk[li]) : 0.0;
  }
  barrier();
  if (li == 0u) {
    float sum = 0.0;
    for (uint pb = 0u; pb < pc.pb; ++pb) sum += sh_loss[pb];
    partials[pc.partial_base + g] = sum;
  }

  // Sweep 2: dL/dh += sum_j G_j W_j. Outputs (pixel po, channels 4 qo .. 4 qo + 3).
  uint po[2], qo[2];
  bool ov[2];
  vec4 acc[2];
  [[unroll]] for (uint r = 0u; r < 2u; ++r) {
    const uint o = li + HS_SL_GROUP * r;
    ov[r] = o < pc.pb * D4;
    po[r] = ov[r] ? o / D4 : 0u;
    qo[r] = ov[r] ? o % D4 : 0u;
    acc[r] = vec4(0.0);
  }
  for (uint j0 = 0u; j0 < K; j0 += HS_SL_CB) {
    const uint j = j0 + cb;
    const vec4 z = logits(min(j, K - 1u), pbase);
    [[unroll]] for (uint r = 0u; r < 4u; ++r) {
      const uint pb = pbase + 8u * r;
      float G = 0.0;
      if (pb < pc.pb && j < K) {
        const int k = sh_k[pb];
        if (k >= 0) {
          G = vjp_softmax_cross_entropy_scaled(exp(z[r] - sh_mx[pb]), sh_qs[pb], int(j) == k, pc.scale);
        }
      }
      sh_z[pb * HS_SL_CB + cb] = G;
    }
    barrier();
    [[unroll]] for (uint r = 0u; r < 2u; ++r) {
      if (ov[r]) {
        vec4 a = acc[r];
        const uint zrow = po[r] * HS_SL_CB;
        // Classes past K have G = 0; their W row is clamped to a real one.
        [[unroll]] for (uint c = 0u; c < HS_SL_CB; ++c)
          a += sh_z[zrow + c] * w4[min(j0 + c, K - 1u) * D4 + qo[r]];
        acc[r] = a;
      }
    }
    barrier();
  }
  [[unroll]] for (uint r = 0u; r < 2u; ++r) {
    if (ov[r]) {
      const uint p = p0 + po[r];
      if (p < pc.pixels && sh_k[po[r]] >= 0) {
        const uint b = p * pc.dims + 4u * qo[r];
        const uint left = pc.dims - 4u * qo[r];
        grad[b] += acc[r].x;
        if (left > 1u) grad[b + 1u] += acc[r].y;
        if (left > 2u) grad[b + 2u] += acc[r].z;
        if (left > 3u) grad[b + 3u] += acc[r].w;
      }
    }
  }
}
