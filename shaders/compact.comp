#version 450
// Stream compaction of one per-Gaussian buffer after a prune: the `stride` values of each
// kept Gaussian i move to slot offsets[i] (offsets = exclusive scan of keep), so the
// survivors stay in order, as GaussianMap::remove_if and optim::Adam::remove_if keep them.
// Reads src, writes dst (a different buffer: moving in place would race).
#extension GL_GOOGLE_include_directive : require
#include "common.glsl"

layout(local_size_x = 128) in;

layout(std430, binding = 0) readonly buffer Keep { uint keep[]; };
layout(std430, binding = 1) readonly buffer Offsets { uint offsets[]; };
layout(std430, binding = 2) readonly buffer Src { float src[]; };
layout(std430, binding = 3) writeonly buffer Dst { float dst[]; };

layout(push_constant) uniform Push {
  uint values;  // count * stride
  uint stride;
} pc;

void main() {
  const uint v = hs_global_index();
  if (v >= pc.values) return;
  const uint i = v / pc.stride, k = v - i * pc.stride;
  if (keep[i] != 0u) dst[offsets[i] * pc.stride + k] = src[v];
}
