#version 450
// One iteration's class targets on its semantic pixel set (RasterSettings::semantic_pixels,
// src/train/semantic_term.h): a pixel outside the set is not counted (-1), as the host loss's
// mask does; inside it keeps its target. The semantic loss kernels then read these targets.
#extension GL_GOOGLE_include_directive : require
#include "common.glsl"

layout(local_size_x = 128) in;

layout(std430, binding = 0) readonly buffer Targets { int targets[]; };
layout(std430, binding = 1) writeonly buffer Sampled { int sampled[]; };

layout(push_constant) uniform Push {
  uint pixels, width, tiles_x;
  uint semantic_key, semantic_threshold;  // the semantic pixel set (common.glsl)
} pc;

void main() {
  const uint p = hs_global_index();
  if (p >= pc.pixels) return;
  const uint tile = (p / pc.width) / HS_TILE_SIZE * pc.tiles_x + (p % pc.width) / HS_TILE_SIZE;
  sampled[p] = hs_semantic_tile(pc.semantic_key, pc.semantic_threshold, tile) ? targets[p] : -1;
}
