#version 450
// The hierarchical semantic loss (train/vulkan/semantic_loss.h), step 4 with the cross term:
// F's gradient from the slots of semantic_loss_head_d* / _wide, added in slot order (fixed, no atomics):
//   head_grad[j D + d] = dL/dW_jd = sum_s partials[s][j][d],
//   head_grad[K D + j] = dL/db_j  = sum_s bias_partials[s][j],
// the layout of LinearHead::Gradient (weights row-major, then biases). One invocation per
// output; `slots` loop iterations each (the host keeps it far below lavapipe's 65535).
// (A sum, no adjoint.)
#extension GL_GOOGLE_include_directive : require
#include "common.glsl"
#include "semantic_loss.glsl"

layout(local_size_x = 256) in;

layout(std430, binding = 0) readonly buffer Partials { float partials[]; };
layout(std430, binding = 1) writeonly buffer HeadGrad { float head_grad[]; };

layout(push_constant) uniform Push {
  uint dims;     // D
  uint dims4;    // D4
  uint classes;  // K
  uint slots;
} pc;

void main() {
  const uint e = hs_global_index();
  const uint K = pc.classes, weights = K * pc.dims;
  if (e >= weights + K) return;
  float sum = 0.0;
  if (e < weights) {
    const uint j = e / pc.dims, d = e % pc.dims;
    const uint stride = K * pc.dims4 * 4u;
    const uint at = j * pc.dims4 * 4u + d;
    for (uint s = 0u; s < pc.slots; ++s) sum += partials[s * stride + at];
  } else {
    const uint at = pc.slots * K * pc.dims4 * 4u + (e - weights);
    for (uint s = 0u; s < pc.slots; ++s) sum += partials[at + s * K];
  }
  head_grad[e] = sum;
}
