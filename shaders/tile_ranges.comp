#version 450
// Stage 5, tile ranges (bin.cpp): each tile's [begin, end) in the sorted keys, found where the
// tile of the sorted keys changes (tile_ranges is zeroed first: empty tiles stay [0, 0)).
#extension GL_GOOGLE_include_directive : require
#include "common.glsl"

layout(local_size_x = 256) in;
layout(std430, binding = 0) readonly buffer Keys { uint keys[]; };  // 2K: (depth, tile)
layout(std430, binding = 1) writeonly buffer TileRanges { uint tile_ranges[]; };  // 2 per tile
layout(push_constant) uniform Push { uint count; } pc;

void main() {
  const uint k = hs_global_index();
  if (k >= pc.count) return;
  const uint tile = keys[2 * k + 1];
  if (k == 0u || keys[2 * k - 1] != tile) tile_ranges[2 * tile] = k;
  if (k + 1u == pc.count || keys[2 * k + 3] != tile) tile_ranges[2 * tile + 1] = k + 1u;
}
