#version 450
// Stage 4, radix sort, pass step 1 (radix_sort.cpp sorts by tile, then each tile by depth; here
// the same order comes from a stable least-significant-digit sort of the (depth, tile) key:
// 4-bit digits of the depth bits, then of the tile bits). Each workgroup counts the digits of
// one block of HS_SORT_BLOCK keys; hist[digit * blocks + block] (digit-major, so that one exclusive scan
// gives every block's first destination per digit, in block order: stable).
#extension GL_GOOGLE_include_directive : require
#include "common.glsl"

layout(local_size_x = 256) in;
layout(std430, binding = 0) readonly buffer Keys { uint keys[]; };  // 2 per key
layout(std430, binding = 1) writeonly buffer Hist { uint hist[]; };  // 16 x blocks
layout(push_constant) uniform Push { uint count; uint blocks; uint word; uint shift; } pc;

shared uint counts[16];

void main() {
  const uint block = hs_group_index();
  if (block >= pc.blocks) return;  // whole workgroup
  const uint t = gl_LocalInvocationID.x;
  if (t < 16u) counts[t] = 0u;
  barrier();
  const uint base = block * HS_SORT_BLOCK + HS_SORT_ITEMS * t;
  for (uint j = 0u; j < HS_SORT_ITEMS; ++j) {
    const uint i = base + j;
    if (i < pc.count) atomicAdd(counts[(keys[2 * i + pc.word] >> pc.shift) & 15u], 1u);
  }
  barrier();
  if (t < 16u) hist[t * pc.blocks + block] = counts[t];
}
