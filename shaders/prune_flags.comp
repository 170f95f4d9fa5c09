#version 450
// The prune predicate of a mapping step (slam's host map optimizer, MapOptimizer::prune):
// Gaussian i is removed when its opacity logit is below max_opacity_logit, its log radius
// above max_log_radius, or a coordinate of its mean or its log radius is not finite. Writes keep[i] = 1
// for the survivors and 0 for the removed, the input of the compaction's scan.
#extension GL_GOOGLE_include_directive : require
#include "common.glsl"

layout(local_size_x = 128) in;

layout(std430, binding = 0) readonly buffer Means { float means[]; };
layout(std430, binding = 1) readonly buffer LogRadii { float log_radii[]; };
layout(std430, binding = 2) readonly buffer OpacityLogits { float opacity_logits[]; };
layout(std430, binding = 3) writeonly buffer Keep { uint keep[]; };

layout(push_constant) uniform Push {
  uint count;
  float max_opacity_logit;
  float max_log_radius;
} pc;

bool not_finite(float v) { return isnan(v) || isinf(v); }

void main() {
  const uint i = hs_global_index();
  if (i >= pc.count) return;
  const float lr = log_radii[i];
  const bool removed = opacity_logits[i] < pc.max_opacity_logit || lr > pc.max_log_radius ||
                       not_finite(means[3 * i]) || not_finite(means[3 * i + 1]) ||
                       not_finite(means[3 * i + 2]) || not_finite(lr);
  keep[i] = removed ? 0u : 1u;
}
