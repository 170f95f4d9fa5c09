#version 450
// Stage 6, blend_forward (src/raster/cpu/blend_forward.cpp; the float path is blend_rows.h):
// one workgroup per 16x16 tile, one invocation per pixel, front to back over the tile's
// depth-sorted list, staged in shared memory in batches of 256 keys (one load per invocation).
//
// Per pixel: C = sum c_i a_i T_i, D = sum z_i a_i T_i, S = sum a_i T_i, H = sum h_i a_i T_i
// (H at the pixels of the semantic pixel set alone, 0 elsewhere),
// T_{i+1} = T_i (1 - a_i); a Gaussian that would take T below 1e-4 is not blended and ends the
// pixel. last_index = position (1-based) in the tile list of the last Gaussian blended, as on
// the CPU. The footprint rule is splat.glsl's, shared with blend_backward.
//
// The workgroup stops loading batches once every pixel is done: the done count is read between
// the two barriers of a batch, when no invocation changes it, so the exit is uniform.
//
// Windows: one dispatch may blend only the keys at positions [window_begin, window_end) of
// every tile list, continuing from the state the previous window left in the output buffers
// (T in final_T, negative once the pixel is done; the sums in the colour, depth, silhouette and
// semantic images; last_index; the tile's pair count). Lavapipe silently ends the loops of an
// invocation after 65535 iterations in all, so on devices of type "cpu" the host splits long
// lists into windows; GPUs run one window.
#extension GL_GOOGLE_include_directive : require
#include "common.glsl"
#include "splat.glsl"

#define HS_BATCH 256

layout(local_size_x = HS_TILE_SIZE, local_size_y = HS_TILE_SIZE) in;
layout(std430, binding = 0) readonly buffer TileRanges { uint tile_ranges[]; };  // 2 per tile
layout(std430, binding = 1) readonly buffer Slots { uint slots[]; };
layout(std430, binding = 2) readonly buffer SlotOwner { uint slot_owner[]; };
layout(std430, binding = 3) readonly buffer Mean2d { float mean2d[]; };
layout(std430, binding = 4) readonly buffer Conic { float conic[]; };
layout(std430, binding = 5) readonly buffer Opacity { float opacity[]; };
layout(std430, binding = 6) readonly buffer PCam { float p_cam[]; };
layout(std430, binding = 7) readonly buffer Colors { float colors[]; };
layout(std430, binding = 8) readonly buffer Semantics { float semantics[]; };     // N x SD
layout(std430, binding = 16) readonly buffer PixelBox { int pixel_box[]; };         // 4N
layout(std430, binding = 9) buffer ColorOut { float color_out[]; };     // W x H x 3
layout(std430, binding = 10) buffer DepthOut { float depth_out[]; };
layout(std430, binding = 11) buffer SilhouetteOut { float silhouette_out[]; };
layout(std430, binding = 12) buffer SemanticsOut { float semantics_out[]; };      // W x H x D
layout(std430, binding = 13) buffer FinalT { float final_T[]; };
layout(std430, binding = 14) buffer LastIndex { int last_index[]; };
layout(std430, binding = 15) buffer TilePairs { uint tile_pairs[]; };   // per tile

layout(push_constant) uniform Push {
  uint width, height, tiles_x;
  uint render_dims;    // D channels rendered (0: none)
  uint semantic_dims;  // D of the map (stride of `semantics`)
  uint window_begin, window_end;  // key positions in the tile list blended by this dispatch
  uint first_window, last_window;
  uint semantic_key, semantic_threshold;  // the semantic pixel set (common.glsl)
} pc;

// 52 bytes per key, 13 KiB per batch: inside the 16 KiB of shared memory every device has.
shared vec4 s_uvoz[HS_BATCH];   // u, v, opacity, z
shared vec4 s_conic[HS_BATCH];  // A, B, C, red
shared vec2 s_gb[HS_BATCH];     // green, blue
shared uvec2 s_box[HS_BATCH];   // pixel box (x0 | y0 << 16, x1 | y1 << 16): coordinates < 65536
shared uint s_gauss[HS_BATCH];
shared uint s_done;
shared uint s_pairs;

void main() {
  const uint tile = gl_WorkGroupID.y * pc.tiles_x + gl_WorkGroupID.x;
  const uint lid = gl_LocalInvocationIndex;
  const uint px = gl_WorkGroupID.x * HS_TILE_SIZE + gl_LocalInvocationID.x;
  const uint py = gl_WorkGroupID.y * HS_TILE_SIZE + gl_LocalInvocationID.y;
  const bool in_image = px < pc.width && py < pc.height;
  const uint pixel = py * pc.width + px;
  // Semantic channels are written everywhere (0 outside the set) and blended in the set.
  const uint D = pc.render_dims;
  const bool semantic_pixel = hs_semantic_tile(pc.semantic_key, pc.semantic_threshold, tile);
  const uint list_begin = tile_ranges[2 * tile], list_end = tile_ranges[2 * tile + 1];
  const uint begin = list_begin + min(pc.window_begin, list_end - list_begin);
  const uint end = list_begin + min(pc.window_end, list_end - list_begin);

  float T = 1.0, r = 0.0, g = 0.0, b = 0.0, depth = 0.0, sil = 0.0;
  int last = 0;
  uint pairs = 0u;
  bool done = !in_image;
  if (pc.first_window != 0u) {
    if (in_image)
      for (uint d = 0u; d < D; ++d) semantics_out[pixel * D + d] = 0.0;
  } else if (in_image) {
    T = final_T[pixel];
    done = T < 0.0;
    T = abs(T);
    r = color_out[3 * pixel];
    g = color_out[3 * pixel + 1];
    b = color_out[3 * pixel + 2];
    depth = depth_out[pixel];
    sil = silhouette_out[pixel];
    last = last_index[pixel];
  }
  if (lid == 0u) {
    s_done = 0u;
    s_pairs = pc.first_window != 0u ? 0u : tile_pairs[tile];
  }
  barrier();
  if (done) atomicAdd(s_done, 1u);

  for (uint batch = begin; batch < end; batch += HS_BATCH) {
    barrier();  // the previous batch is read by everyone; s_done is final for it
    const uint all_done = s_done;
    const uint k = batch + lid;
    if (lid < HS_BATCH && k < end) {
      const uint gi = slot_owner[slots[k]];
      s_gauss[lid] = gi;
      s_uvoz[lid] = vec4(mean2d[2 * gi], mean2d[2 * gi + 1], opacity[gi], p_cam[3 * gi + 2]);
      s_conic[lid] = vec4(conic[3 * gi], conic[3 * gi + 1], conic[3 * gi + 2], colors[3 * gi]);
      s_gb[lid] = vec2(colors[3 * gi + 1], colors[3 * gi + 2]);
      s_box[lid] = uvec2(uint(pixel_box[4 * gi]) | (uint(pixel_box[4 * gi + 1]) << 16),
                         uint(pixel_box[4 * gi + 2]) | (uint(pixel_box[4 * gi + 3]) << 16));
    }
    barrier();
    if (all_done == HS_TILE_PIXELS) break;  // uniform: read between the two barriers
    if (done) continue;
    const uint n = min(uint(HS_BATCH), end - batch);
    for (uint j = 0u; j < n; ++j) {
      // Outside the pixel box means outside the ellipse (the box holds it with a margin): an
      // integer test lets whole subgroups skip the footprint of Gaussians that miss them.
      const uvec2 box = s_box[j];
      if (px < (box.x & 0xffffu) || px > (box.y & 0xffffu) || py < (box.x >> 16) || py > (box.y >> 16)) continue;
      const vec4 uvoz = s_uvoz[j];
      const vec4 Q = s_conic[j];
      Footprint f;
      if (!splat_at(uvoz.x, uvoz.y, Q.x, Q.y, Q.z, uvoz.z, float(px), float(py), f)) continue;
      precise float next_T = T * (1.0 - f.alpha);
      if (next_T < float(HS_T_MIN)) {  // this Gaussian would saturate the pixel: stop here
        done = true;
        atomicAdd(s_done, 1u);
        break;
      }
      precise float w = f.alpha * T;
      const vec2 gb = s_gb[j];
      r += Q.w * w;
      g += gb.x * w;
      b += gb.y * w;
      depth += uvoz.w * w;
      sil += w;
      if (D != 0u && semantic_pixel) {
        // Four channels per iteration: fewer loop iterations (lavapipe's limit, see above).
        const uint h = s_gauss[j] * pc.semantic_dims, o = pixel * D;
        uint d = 0u;
        for (; d + 4u <= D; d += 4u) {
          semantics_out[o + d] += semantics[h + d] * w;
          semantics_out[o + d + 1u] += semantics[h + d + 1u] * w;
          semantics_out[o + d + 2u] += semantics[h + d + 2u] * w;
          semantics_out[o + d + 3u] += semantics[h + d + 3u] * w;
        }
        for (; d < D; ++d) semantics_out[o + d] += semantics[h + d] * w;
      }
      T = next_T;
      last = int(batch - list_begin + j) + 1;
      ++pairs;
    }
  }

  if (in_image) {
    color_out[3 * pixel] = r;
    color_out[3 * pixel + 1] = g;
    color_out[3 * pixel + 2] = b;
    depth_out[pixel] = depth;
    silhouette_out[pixel] = sil;
    final_T[pixel] = done && pc.last_window == 0u ? -T : T;  // T >= 1e-4 > 0: the sign is free
    last_index[pixel] = last;
  }
  if (pairs != 0u) atomicAdd(s_pairs, pairs);
  barrier();
  if (lid == 0u) tile_pairs[tile] = s_pairs;
}
