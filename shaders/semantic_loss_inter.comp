#version 450
// The hierarchical semantic loss (train/vulkan/semantic_loss.h), step 1: L_inter and its
// gradient, the twin of the level loop of semantics_detail::semantic_loss_impl
// (src/semantics/semantic_loss_kernel.h). One invocation per pixel p with target class k >= 0:
// per level l, z = block l of h_p (n_l channels from offset_l), t = code[k][l],
//   CE(softmax(z), t) = m + log(s) - z_t,  m = max_i z_i,  s = sum_i exp(z_i - m);
//   softmax CE: dL/dz_i = p_i - [i = t],  p_i = exp(z_i - m) / s,
// times scale = w_inter / N (the mean over the N counted pixels), written to grad (W H D floats;
// every channel of the pixel is first set to 0, so channels outside every block and pixels not
// counted get 0, and overlapping blocks would add as on the CPU). The per-pixel losses are
// summed per workgroup (a shared-memory tree, fixed order) into partials[group]; the mean is
// taken by semantic_loss_values.comp. The cross term adds its part of dL/dh afterwards
// (semantic_loss_cross_d* / _wide).
//
// Loops per invocation: D + sum_l (3 n_l - 1) + L (the host checks it against lavapipe's
// 65535-iteration limit); the tree is unrolled.
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_control_flow_attributes : require
#include "common.glsl"
#include "semantic_loss.glsl"

layout(local_size_x = 256) in;

layout(std430, binding = 0) readonly buffer Semantics { float semantics[]; };
layout(std430, binding = 1) readonly buffer Targets { int targets[]; };
// offset[L], size[L], code[K L] (class k's target slot within level l's block at k L + l).
layout(std430, binding = 2) readonly buffer Tables { int tables[]; };
layout(std430, binding = 3) buffer Grad { float grad[]; };
layout(std430, binding = 4) writeonly buffer Partials { float partials[]; };

layout(push_constant) uniform Push {
  uint pixels;   // W H
  uint dims;     // D
  uint levels;   // L
  uint classes;  // K
  uint groups;   // workgroups that hold pixels (the dispatch may have more)
  float scale;   // w_inter / N
} pc;

shared float sh[256];

void main() {
  const uint li = gl_LocalInvocationIndex;
  const uint g = hs_group_index();
  if (g >= pc.groups) return;  // a whole workgroup: the barriers below stay uniform
  const uint p = g * 256u + li;
  float loss = 0.0;
  if (p < pc.pixels) {
    const uint base = p * pc.dims;
    for (uint d = 0u; d < pc.dims; ++d) grad[base + d] = 0.0;
    const int k = targets[p];
    if (k >= 0 && uint(k) < pc.classes) {
      const uint L = pc.levels;
      for (uint l = 0u; l < L; ++l) {
        const uint b = base + uint(tables[l]);
        const uint n = uint(tables[L + l]);
        const uint t = uint(tables[2u * L + uint(k) * L + l]);
        float m = semantics[b];
        for (uint i = 1u; i < n; ++i) m = max(m, semantics[b + i]);
        float s = 0.0;
        for (uint i = 0u; i < n; ++i) s += exp(semantics[b + i] - m);
        loss += softmax_cross_entropy(m, s, semantics[b + t]);
        const float inv = 1.0 / s;
        // Blocks may overlap (the CPU adds): the writes of one invocation to its own pixel are
        // ordered, so read back what this invocation wrote.
        for (uint i = 0u; i < n; ++i)
          grad[b + i] += vjp_softmax_cross_entropy(exp(semantics[b + i] - m), inv, i == t, pc.scale);
      }
    }
  }
  sh[li] = loss;
  barrier();
  [[unroll]] for (uint half_ = 128u; half_ > 0u; half_ >>= 1u) {
    if (li < half_) sh[li] += sh[li + half_];
    barrier();
  }
  if (li == 0u) partials[g] = sh[0];
}
