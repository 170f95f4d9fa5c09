#version 450
// The mapping loss's value (train/vulkan/mapping_loss.h) from the per-workgroup partial sums
// of mapping_loss_forward.comp (partials[3 g + k]: depth L1, colour L1, SSIM dissimilarity
// sum_c (1 - S)), written to loss_values[slot]:
//   L = depth_mean sum_depth + color_mean sum_color + ssim_weight (ssim_mean sum_dissim)
// with depth_mean = w_depth / valid pixels (0 when none), color_mean = w_color (1 - s) / (3 W H),
// ssim_weight = w_color s (0 without SSIM), ssim_mean = 1 / (3 W H): the CPU's
// w_depth mean|d - d_obs| + w_color ((1 - s) mean|c - c_obs| + s (1 - mean SSIM)).
// (A value, no adjoint: the gradients are written by the forward and backward shaders.)
//
// One workgroup of 256 invocations, in a fixed order (deterministic, no float atomics): each
// invocation adds the partials g = i, i + 256, ... in turn (groups / 256 iterations: 13 at
// 1200 x 680; the host keeps it far below lavapipe's 65535-iteration loop limit), then a
// shared-memory tree of halves. Only loss_values[slot] is written.
#extension GL_GOOGLE_include_directive : require
#include "common.glsl"
#include "mapping_loss.glsl"

layout(local_size_x = 256) in;

layout(std430, binding = 0) readonly buffer Partials { float partials[]; };
layout(std430, binding = 1) buffer LossValues { float loss_values[]; };

layout(push_constant) uniform Push {
  uint groups;  // workgroups of the forward pass (0: an empty image, L = 0)
  uint slot;
  float depth_mean;
  float color_mean;
  float ssim_weight;
  float ssim_mean;
} pc;

shared float sh[3u * 256u];

void main() {
  const uint li = gl_LocalInvocationIndex;
  float sd = 0.0, sc = 0.0, ss = 0.0;
  for (uint g = li; g < pc.groups; g += 256u) {
    sd += partials[3u * g];
    sc += partials[3u * g + 1u];
    ss += partials[3u * g + 2u];
  }
  sh[li] = sd;
  sh[256u + li] = sc;
  sh[512u + li] = ss;
  barrier();
  for (uint half_ = 128u; half_ > 0u; half_ >>= 1u) {
    if (li < half_) {
      sh[li] += sh[li + half_];
      sh[256u + li] += sh[256u + li + half_];
      sh[512u + li] += sh[512u + li + half_];
    }
    barrier();
  }
  if (li == 0u)
    loss_values[pc.slot] = pc.depth_mean * sh[0] + pc.color_mean * sh[256] +
                           pc.ssim_weight * (pc.ssim_mean * sh[512]);
}
