#version 450
// The hierarchical semantic loss (train/vulkan/semantic_loss.h), last step: the two loss
// values from the per-workgroup sums of semantic_loss_inter.comp (partials[0 .. inter_groups))
// and semantic_loss_cross_d* / _wide (partials[cross_base .. cross_base + cross_groups)):
//   values[slot]     = mean L_inter = (sum of the per-pixel sum_l CE) / N,
//   values[slot + 1] = mean L_cross = (sum of the per-pixel CE of F) / N, 0 without the term,
// unweighted (SemanticLossValue::inter / cross); N = 0 writes 0 and 0. Only these two slots are
// written. (Values, no adjoint: the gradients come from the other kernels.)
//
// One workgroup of 256 invocations, in a fixed order (deterministic, no float atomics): each
// invocation adds the partials g = i, i + 256, ... in turn (the host keeps the loop count far
// below lavapipe's 65535-iteration limit), then a shared-memory tree of halves.
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_control_flow_attributes : require
#include "common.glsl"
#include "semantic_loss.glsl"

layout(local_size_x = 256) in;

layout(std430, binding = 0) readonly buffer Partials { float partials[]; };
layout(std430, binding = 1) buffer Values { float values[]; };

layout(push_constant) uniform Push {
  uint inter_groups;
  uint cross_base;
  uint cross_groups;  // 0 without the cross term
  uint slot;
  float count;        // N (0: both values 0)
} pc;

shared float sh_i[256], sh_c[256];

void main() {
  const uint li = gl_LocalInvocationIndex;
  float si = 0.0, sc = 0.0;
  for (uint g = li; g < pc.inter_groups; g += 256u) si += partials[g];
  for (uint g = li; g < pc.cross_groups; g += 256u) sc += partials[pc.cross_base + g];
  sh_i[li] = si;
  sh_c[li] = sc;
  barrier();
  [[unroll]] for (uint half_ = 128u; half_ > 0u; half_ >>= 1u) {
    if (li < half_) {
      sh_i[li] += sh_i[li + half_];
      sh_c[li] += sh_c[li + half_];
    }
    barrier();
  }
  if (li == 0u) {
    values[pc.slot] = pc.count > 0.0 ? sh_i[0] / pc.count : 0.0;
    values[pc.slot + 1u] = pc.count > 0.0 && pc.cross_groups > 0u ? sh_c[0] / pc.count : 0.0;
  }
}
