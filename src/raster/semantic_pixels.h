#pragma once
// The random pixel set of RasterSettings::semantic_pixels as a per-tile test: every backend
// draws the same set from the same numbers (shaders/common.glsl has the GLSL twin,
// hs_semantic_tile), so the set is never stored nor sent to a device.
//
// The set is made of whole tiles of the rasterizer (HS_TILE_SIZE x HS_TILE_SIZE, row-major
// index t = (y / 16) tiles_x + x / 16): tile t is in it when mix32(key ^ t) < threshold, with
// key = mix32(seed_lo ^ mix32(seed_hi ^ mix32(iteration))) and threshold = pixels / (W H) 2^32,
// so about `pixels` pixels in all. Whole tiles because a tile's semantic channels then cost
// what they cost in a full render, once a tile, and the other tiles nothing: the rasterizers
// blend a tile's pixels together (a 16 x 16 block of threads on a GPU, rows of vector lanes on
// the CPU), and pixels scattered one by one would pay a tile's set-up for each of them.
#include <cstdint>

#include <hierslam/rasterizer.h>

#include "raster/raster_constants.h"

namespace hierslam::raster {

/// A 32-bit integer hash with good avalanche (the "lowbias32" mixer: xor-shifts and two odd
/// multipliers), cheap on CPUs and in GLSL alike.
inline uint32_t mix32(uint32_t x) {
  x ^= x >> 16;
  x *= 0x7feb352dU;
  x ^= x >> 15;
  x *= 0x846ca68bU;
  x ^= x >> 16;
  return x;
}

/// The set of one render. threshold 0 stands for every pixel (a non-empty set of a view of
/// fewer than 2^32 pixels has threshold >= 1).
struct SemanticPixelSet {
  uint32_t key = 0, threshold = 0;
  uint32_t width = 0, tiles_x = 0;  // the view's width in pixels and in tiles

  static SemanticPixelSet of(const SemanticPixelSample& sample, int width, int height) {
    SemanticPixelSet s;
    const double n = double(width) * double(height);
    if (sample.pixels <= 0 || double(sample.pixels) >= n) return s;
    s.threshold = uint32_t(double(sample.pixels) / n * 4294967296.0);
    if (s.threshold == 0) s.threshold = 1;
    s.key = mix32(uint32_t(sample.seed) ^ mix32(uint32_t(sample.seed >> 32) ^ mix32(uint32_t(sample.iteration))));
    s.width = uint32_t(width);
    s.tiles_x = uint32_t((width + HS_TILE_SIZE - 1) / HS_TILE_SIZE);
    return s;
  }
  bool every_pixel() const { return threshold == 0; }
  /// Whether tile `tile` ((y / 16) tiles_x + x / 16) is in the set.
  bool contains_tile(uint32_t tile) const { return every_pixel() || mix32(key ^ tile) < threshold; }
  /// Whether pixel `index` (y W + x) is in the set.
  bool contains(uint32_t index) const {
    if (every_pixel()) return true;
    const uint32_t x = index % width, y = index / width;
    return contains_tile(y / HS_TILE_SIZE * tiles_x + x / HS_TILE_SIZE);
  }
};

}  // namespace hierslam::raster
