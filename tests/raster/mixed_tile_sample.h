#pragma once
// A semantic pixel set for the sampled-set tests of small views: the set is made of whole
// 16 x 16 tiles (raster/semantic_pixels.h), and a view of a few tiles may draw none or all of
// them; these tests need both kinds.
#include <cstdint>
#include <stdexcept>

#include "raster/semantic_pixels.h"

namespace hierslam::testing {

/// About half of a width x height view's pixels, with seed `seed`, at the first iteration from
/// 0 whose set holds at least a quarter and at most three quarters of the view's tiles.
inline SemanticPixelSample mixed_tile_sample(int width, int height, uint64_t seed) {
  const int tiles_x = (width + HS_TILE_SIZE - 1) / HS_TILE_SIZE, tiles = tiles_x * ((height + HS_TILE_SIZE - 1) / HS_TILE_SIZE);
  for (int iteration = 0; iteration < 1000; ++iteration) {
    const SemanticPixelSample sample{width * height / 2, seed, iteration};
    const auto set = raster::SemanticPixelSet::of(sample, width, height);
    int in = 0;
    for (int t = 0; t < tiles; ++t) in += set.contains_tile(uint32_t(t));
    if (4 * in >= tiles && 4 * in <= 3 * tiles) return sample;
  }
  throw std::logic_error("mixed_tile_sample: no mixed set in 1000 iterations");
}

}  // namespace hierslam::testing
