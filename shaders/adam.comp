#version 450
// The per-parameter Adam update of src/optim/adam.cpp (Adam::step), on device buffers, so that
// a mapping iteration can stay on the device. One dispatch per parameter group (each group has
// its own learning rate and moments):
//   m = b1 m + (1 - b1) g,  v = b2 v + (1 - b2) g^2,
//   p -= lr * (m / (1 - b1^t)) / (sqrt(v / (1 - b2^t)) + eps),
// with the bias corrections folded into `step` = lr / (1 - b1^t) and `inv_sqrt_c2` =
// 1 / sqrt(1 - b2^t), computed on the host in double exactly as the CPU does. `precise` keeps
// the compiler from fusing or reordering, so the arithmetic is the CPU's operation for
// operation (up to the device's sqrt and division, which Vulkan allows a few ulp).
#extension GL_GOOGLE_include_directive : require
#include "common.glsl"

#define HS_GROUP 128

layout(local_size_x = HS_GROUP) in;

layout(std430, binding = 0) buffer Params { float params[]; };
layout(std430, binding = 1) readonly buffer Grads { float grads[]; };
layout(std430, binding = 2) buffer FirstMoment { float m[]; };
layout(std430, binding = 3) buffer SecondMoment { float v[]; };

layout(push_constant) uniform Push {
  uint count;
  float b1, b2, eps;
  float step;         // lr / (1 - b1^t)
  float inv_sqrt_c2;  // 1 / sqrt(1 - b2^t)
} pc;

void main() {
  const uint i = hs_global_index();
  if (i >= pc.count) return;
  const float g = grads[i];
  precise float mi = pc.b1 * m[i] + (1.0 - pc.b1) * g;
  precise float vi = pc.b2 * v[i] + (1.0 - pc.b2) * g * g;
  m[i] = mi;
  v[i] = vi;
  precise float denom = sqrt(vi) * pc.inv_sqrt_c2 + pc.eps;
  precise float p = params[i] - pc.step * mi / denom;
  params[i] = p;
}
