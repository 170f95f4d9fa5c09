#version 450
// The tracking loss of src/slam/tracking/tracking_loss.cpp (tracking_loss) on the device, for
// a PoseObjective (train/vulkan/device_pose_objective.h): per pixel with observed depth
// d_obs > 0 (valid) whose rendered silhouette exceeds the threshold (masked),
//   l = w_depth |d - d_obs| + w_color sum_c |c - c_obs|,
// and its gradient with the mask held fixed: dl/dd = w_depth sign(d - d_obs), dl/dc = w_color
// sign(c - c_obs), 0 off the mask. Each workgroup writes the sums of l, of the masked and of
// the valid pixels over its 256 pixels to partials[3 group + 0, 1, 2] (a shared-memory tree in
// a fixed order: deterministic, no atomics; the counts are exact in float below 2^24 per
// workgroup); mapping_loss_reduce.comp adds the groups' partials, one column per slot.
#extension GL_GOOGLE_include_directive : require
#include "common.glsl"

#define HS_GROUP 256u

layout(local_size_x = 256) in;

layout(std430, binding = 0) readonly buffer Color { float color[]; };          // render, W H 3
layout(std430, binding = 1) readonly buffer Depth { float depth[]; };          // render, W H
layout(std430, binding = 2) readonly buffer Silhouette { float silhouette[]; };
layout(std430, binding = 3) readonly buffer ObservedColor { float observed_color[]; };
layout(std430, binding = 4) readonly buffer ObservedDepth { float observed_depth[]; };
layout(std430, binding = 5) writeonly buffer GradColor { float grad_color[]; };
layout(std430, binding = 6) writeonly buffer GradDepth { float grad_depth[]; };
layout(std430, binding = 7) writeonly buffer Partials { float partials[]; };

layout(push_constant) uniform Push {
  uint pixels;
  float depth_weight;
  float color_weight;
  float threshold;
} pc;

shared float sh[3u * HS_GROUP];

float weighted_sign(float diff, float w) { return diff > 0.0 ? w : (diff < 0.0 ? -w : 0.0); }

void main() {
  const uint p = hs_global_index(), li = gl_LocalInvocationIndex;
  float loss = 0.0, masked = 0.0, valid = 0.0;
  if (p < pc.pixels) {
    const float d_obs = observed_depth[p];
    const bool is_valid = d_obs > 0.0;  // NaN fails, as on the CPU
    const bool is_masked = is_valid && silhouette[p] > pc.threshold;
    valid = is_valid ? 1.0 : 0.0;
    float gd = 0.0;
    vec3 gc = vec3(0.0);
    if (is_masked) {
      masked = 1.0;
      const float dd = depth[p] - d_obs;
      loss = pc.depth_weight * abs(dd);
      gd = weighted_sign(dd, pc.depth_weight);
      for (uint c = 0u; c < 3u; ++c) {
        const float dc = color[3u * p + c] - observed_color[3u * p + c];
        loss += pc.color_weight * abs(dc);
        gc[c] = weighted_sign(dc, pc.color_weight);
      }
    }
    grad_depth[p] = gd;
    grad_color[3u * p] = gc.x;
    grad_color[3u * p + 1u] = gc.y;
    grad_color[3u * p + 2u] = gc.z;
  }
  // Every invocation reaches the barriers (those past the image with zeros).
  sh[li] = loss;
  sh[HS_GROUP + li] = masked;
  sh[2u * HS_GROUP + li] = valid;
  barrier();
  for (uint half_ = HS_GROUP / 2u; half_ > 0u; half_ >>= 1u) {
    if (li < half_) {
      sh[li] += sh[li + half_];
      sh[HS_GROUP + li] += sh[HS_GROUP + li + half_];
      sh[2u * HS_GROUP + li] += sh[2u * HS_GROUP + li + half_];
    }
    barrier();
  }
  if (li == 0u) {
    const uint g = hs_group_index();
    partials[3u * g] = sh[0];
    partials[3u * g + 1u] = sh[HS_GROUP];
    partials[3u * g + 2u] = sh[2u * HS_GROUP];
  }
}
