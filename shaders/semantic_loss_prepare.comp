#version 450
// The hierarchical semantic loss (train/vulkan/semantic_loss.h), step 0 with the cross term:
// F's weights W (K x D row-major, the head buffer's first K D floats, as LinearHead::weights())
// copied to vec4 rows of `stride4` vec4, w4[j stride4 + q] = (W[j][4q], ..., W[j][4q + 3]),
// zeros past D (the register kernels' rows are padded to their fixed C >= D4), so that the
// cross kernels read aligned vec4s for their dot products. One invocation per vec4.
// (A copy, no adjoint.)
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_control_flow_attributes : require
#include "common.glsl"
#include "semantic_loss.glsl"

layout(local_size_x = 256) in;

layout(std430, binding = 0) readonly buffer Head { float head[]; };
layout(std430, binding = 1) writeonly buffer W4 { vec4 w4[]; };

layout(push_constant) uniform Push {
  uint dims;     // D
  uint dims4;    // ceil(D / 4)
  uint classes;  // K
  uint stride4;  // vec4 per row of w4 (>= D4)
} pc;

void main() {
  const uint i = hs_global_index();
  if (i >= pc.classes * pc.stride4) return;
  const uint j = i / pc.stride4, q = i % pc.stride4;
  const uint b = j * pc.dims + 4u * q;
  const uint left = pc.dims - 4u * q;
  vec4 v = vec4(0.0);
  if (q < pc.dims4) {
    v.x = head[b];
    if (left > 1u) v.y = head[b + 1u];
    if (left > 2u) v.z = head[b + 2u];
    if (left > 3u) v.w = head[b + 3u];
  }
  w4[i] = v;
}
