#version 450
// Exclusive scan, level 1 of bin.cpp's scan: each workgroup scans one block of 1024 values
// (4 consecutive per invocation) and writes the block's total; scan_add then adds the scanned
// block totals. The host recurses on the totals, so any count works with three or four levels.
// Values at or past n_in read as 0 (offsets has N + 1 entries: the last is the grand total).
// The workgroup scan uses shared memory only (no subgroup operations, no subgroup size).
#extension GL_GOOGLE_include_directive : require
#include "common.glsl"

layout(local_size_x = 256) in;
layout(std430, binding = 0) readonly buffer InData { uint in_data[]; };
layout(std430, binding = 1) writeonly buffer OutData { uint out_data[]; };
layout(std430, binding = 2) writeonly buffer BlockSums { uint block_sums[]; };
layout(push_constant) uniform Push { uint n_in; uint n_out; } pc;

shared uint partial[256];

void main() {
  const uint t = gl_LocalInvocationID.x;
  const uint block = hs_group_index();
  const uint base = block * 1024u + 4u * t;
  uint v[4];
  uint total = 0u;
  for (uint j = 0u; j < 4u; ++j) {
    const uint i = base + j;
    v[j] = i < pc.n_in ? in_data[i] : 0u;
    total += v[j];
  }
  // Hillis-Steele inclusive scan of the 256 invocation totals.
  partial[t] = total;
  barrier();
  for (uint off = 1u; off < 256u; off <<= 1u) {
    const uint add = t >= off ? partial[t - off] : 0u;
    barrier();
    partial[t] += add;
    barrier();
  }
  uint run = partial[t] - total;
  for (uint j = 0u; j < 4u; ++j) {
    const uint i = base + j;
    if (i < pc.n_out) out_data[i] = run;
    run += v[j];
  }
  if (t == 255u) block_sums[block] = partial[255];
}
