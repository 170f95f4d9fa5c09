#version 450
// Exclusive scan, last step: adds to every value of block b the scanned total of the blocks
// before it (see scan_blocks.comp).
#extension GL_GOOGLE_include_directive : require
#include "common.glsl"

layout(local_size_x = 256) in;
layout(std430, binding = 0) buffer Data { uint data[]; };
layout(std430, binding = 1) readonly buffer BlockOffsets { uint block_offsets[]; };
layout(push_constant) uniform Push { uint n; } pc;

void main() {
  const uint i = hs_global_index();
  if (i < pc.n) data[i] += block_offsets[i / 1024u];
}
