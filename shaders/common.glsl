// Shared by every shader: the rasterizer constants and the linear invocation index.
#ifndef HS_COMMON_GLSL
#define HS_COMMON_GLSL
#extension GL_GOOGLE_include_directive : require
#include "raster_constants.h"

// Dispatches too large for one row of workgroups are spread over y (Batch::dispatch_items):
// the invocation's index in the whole dispatch, and its workgroup's. Macros, not functions:
// gl_WorkGroupSize is only known after the shader's local_size declaration, which follows
// this include (a function here would see the default size 1).
#define hs_group_index() (gl_WorkGroupID.y * gl_NumWorkGroups.x + gl_WorkGroupID.x)
#define hs_global_index() (hs_group_index() * gl_WorkGroupSize.x + gl_LocalInvocationID.x)

// The radix sort's block: keys per workgroup (256 invocations, HS_SORT_ITEMS consecutive keys
// each). Must equal RadixSort::kBlock.
#define HS_SORT_ITEMS 16u
#define HS_SORT_BLOCK (256u * HS_SORT_ITEMS)

// The semantic pixel set (src/raster/semantic_pixels.h, the same hash), made of whole tiles:
// tile (y / 16) tiles_x + x / 16 is in it when mix32(key ^ tile) < threshold; threshold 0
// stands for every pixel.
uint hs_mix32(uint x) {
  x ^= x >> 16;
  x *= 0x7feb352du;
  x ^= x >> 15;
  x *= 0x846ca68bu;
  x ^= x >> 16;
  return x;
}
bool hs_semantic_tile(uint key, uint threshold, uint tile) {
  return threshold == 0u || hs_mix32(key ^ tile) < threshold;
}

#endif
