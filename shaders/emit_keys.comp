#version 450
// Stage 3, key emission (bin.cpp): one invocation per Gaussian writes one (tile | depth) key
// per tile of its pixel box, into its key slots offsets[g] .. offsets[g+1]-1, tiles in row
// order; slots[s] = s and slot_owner[s] = g. A key is two uints, (depth float bits, tile): the
// memory of the CPU's uint64 (tile << 32) | depth on a little-endian machine, with no 64-bit
// integers in the shader.
#extension GL_GOOGLE_include_directive : require
#include "common.glsl"

layout(local_size_x = 256) in;
layout(std430, binding = 0) readonly buffer TilesTouched { uint tiles_touched[]; };
layout(std430, binding = 1) readonly buffer PixelBox { int pixel_box[]; };
layout(std430, binding = 2) readonly buffer PCam { float p_cam[]; };
layout(std430, binding = 3) readonly buffer Offsets { uint offsets[]; };
layout(std430, binding = 4) writeonly buffer Keys { uint keys[]; };     // 2K
layout(std430, binding = 5) writeonly buffer Slots { uint slots[]; };   // K
layout(std430, binding = 6) writeonly buffer SlotOwner { uint slot_owner[]; };  // K
layout(push_constant) uniform Push { uint count; uint tiles_x; } pc;

void main() {
  const uint i = hs_global_index();
  if (i >= pc.count || tiles_touched[i] == 0u) return;
  // Positive floats order as their bit patterns (depth >= near plane > 0).
  const uint depth = floatBitsToUint(p_cam[3 * i + 2]);
  const int x0 = pixel_box[4 * i] / HS_TILE_SIZE, y0 = pixel_box[4 * i + 1] / HS_TILE_SIZE;
  const int x1 = pixel_box[4 * i + 2] / HS_TILE_SIZE, y1 = pixel_box[4 * i + 3] / HS_TILE_SIZE;
  uint slot = offsets[i];
  for (int ty = y0; ty <= y1; ++ty)
    for (int tx = x0; tx <= x1; ++tx, ++slot) {
      keys[2 * slot] = depth;
      keys[2 * slot + 1] = uint(ty) * pc.tiles_x + uint(tx);
      slots[slot] = slot;
      slot_owner[slot] = i;
    }
}
