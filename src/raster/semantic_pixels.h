#pragma once
// The random pixel set of RasterSettings::semantic_pixels as a per-pixel test: every backend
// draws the same set from the same two numbers (shaders/common.glsl has the GLSL twin,
// semantic_pixel_sampled), so the set is never stored nor sent to a device.
//
// Pixel p (row-major index y W + x) is in the set when mix32(key ^ p) < threshold, with
// key = mix32(seed_lo ^ mix32(seed_hi ^ mix32(iteration))) and threshold = pixels / (W H) 2^32:
// each pixel is drawn on its own, about `pixels` of them in all.
#include <cstdint>

#include <hierslam/rasterizer.h>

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

  static SemanticPixelSet of(const SemanticPixelSample& sample, int width, int height) {
    SemanticPixelSet s;
    const double n = double(width) * double(height);
    if (sample.pixels <= 0 || double(sample.pixels) >= n) return s;
    s.threshold = uint32_t(double(sample.pixels) / n * 4294967296.0);
    if (s.threshold == 0) s.threshold = 1;
    s.key = mix32(uint32_t(sample.seed) ^ mix32(uint32_t(sample.seed >> 32) ^ mix32(uint32_t(sample.iteration))));
    return s;
  }
  bool every_pixel() const { return threshold == 0; }
  /// Whether pixel `index` (y W + x) is in the set.
  bool contains(uint32_t index) const { return every_pixel() || mix32(key ^ index) < threshold; }
};

}  // namespace hierslam::raster
