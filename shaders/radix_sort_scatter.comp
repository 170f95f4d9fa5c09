#version 450
// Stage 4, radix sort, pass step 3: each workgroup moves its block of HS_SORT_BLOCK keys (and their
// values) to hist[digit * blocks + block] (scanned) + the key's rank among the block's keys of
// the same digit, in input order: a stable scatter. The ranks come from one workgroup scan of
// per-invocation digit counts packed two 16-bit counters per uint (a count is at most HS_SORT_BLOCK = 4096),
// in shared memory: no subgroup operations, any subgroup size.
#extension GL_GOOGLE_include_directive : require
#include "common.glsl"

layout(local_size_x = 256) in;
layout(std430, binding = 0) readonly buffer KeysIn { uint keys_in[]; };
layout(std430, binding = 1) readonly buffer ValuesIn { uint values_in[]; };
layout(std430, binding = 2) writeonly buffer KeysOut { uint keys_out[]; };
layout(std430, binding = 3) writeonly buffer ValuesOut { uint values_out[]; };
layout(std430, binding = 4) readonly buffer Hist { uint hist[]; };  // scanned, 16 x blocks
layout(push_constant) uniform Push { uint count; uint blocks; uint word; uint shift; } pc;

shared uint s_scan[8][256];

uint field(uint packed[8], uint d) { return (packed[d >> 1] >> (16u * (d & 1u))) & 0xffffu; }

void main() {
  const uint block = hs_group_index();
  if (block >= pc.blocks) return;  // whole workgroup
  const uint t = gl_LocalInvocationID.x;
  const uint base = block * HS_SORT_BLOCK + HS_SORT_ITEMS * t;
  uint digit[HS_SORT_ITEMS], rank[HS_SORT_ITEMS];
  uint packed[8];
  for (uint w = 0u; w < 8u; ++w) packed[w] = 0u;
  for (uint j = 0u; j < HS_SORT_ITEMS; ++j) {
    const uint i = base + j;
    digit[j] = 16u;
    rank[j] = 0u;
    if (i < pc.count) {
      const uint d = (keys_in[2 * i + pc.word] >> pc.shift) & 15u;
      digit[j] = d;
      rank[j] = field(packed, d);
      packed[d >> 1] += 1u << (16u * (d & 1u));
    }
  }
  // Inclusive Hillis-Steele scan of the packed counters over the 256 invocations.
  for (uint w = 0u; w < 8u; ++w) s_scan[w][t] = packed[w];
  barrier();
  for (uint off = 1u; off < 256u; off <<= 1u) {
    uint add[8];
    for (uint w = 0u; w < 8u; ++w) add[w] = t >= off ? s_scan[w][t - off] : 0u;
    barrier();
    for (uint w = 0u; w < 8u; ++w) s_scan[w][t] += add[w];
    barrier();
  }
  uint before[8];  // exclusive: counts of the invocations before this one
  for (uint w = 0u; w < 8u; ++w) before[w] = s_scan[w][t] - packed[w];
  for (uint j = 0u; j < HS_SORT_ITEMS; ++j) {
    const uint d = digit[j];
    if (d == 16u) continue;
    const uint i = base + j;
    const uint dest = hist[d * pc.blocks + block] + field(before, d) + rank[j];
    keys_out[2 * dest] = keys_in[2 * i];
    keys_out[2 * dest + 1] = keys_in[2 * i + 1];
    values_out[dest] = values_in[i];
  }
}
