#version 450
// The pose part of stage 8 (project_backward.cpp "fixed chunks summed in order"): the
// workgroups' partial twists of project_backward.comp summed into dL/dxi (6 values,
// translation first) by one workgroup: invocation l sums partials l, l + 128, ... in order,
// then a shared-memory tree of halves. A fixed order whatever the device: deterministic and
// independent of the subgroup size.
#define HS_GROUP 128

layout(local_size_x = HS_GROUP) in;

layout(std430, binding = 0) readonly buffer PosePartials { float pose_partials[]; };  // 6 / group
layout(std430, binding = 1) writeonly buffer Pose { float pose[]; };                 // 6

layout(push_constant) uniform Push {
  uint partials;  // number of 6-vectors in pose_partials
} pc;

shared float s_pose[6][HS_GROUP];

void main() {
  const uint lid = gl_LocalInvocationIndex;
  float xi[6] = float[6](0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
  for (uint j = lid; j < pc.partials; j += HS_GROUP)
    for (uint k = 0; k < 6; ++k) xi[k] += pose_partials[6 * j + k];
  for (uint k = 0; k < 6; ++k) s_pose[k][lid] = xi[k];
  for (uint half_size = HS_GROUP / 2; half_size > 0; half_size /= 2) {
    barrier();
    if (lid < half_size)
      for (uint k = 0; k < 6; ++k) s_pose[k][lid] += s_pose[k][lid + half_size];
  }
  if (lid == 0)
    for (uint k = 0; k < 6; ++k) pose[k] = s_pose[k][0];
}
