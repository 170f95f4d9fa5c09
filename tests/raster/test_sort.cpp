#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>
#include <random>

#include "raster/cpu/pipeline.h"

using namespace hierslam;

TEST(TileKeySort, MatchesStableSortForAnyCount) {
  std::mt19937_64 rng(5);
  for (size_t n : {0u, 1u, 2u, 7u, 255u, 256u, 257u, 1000u, 65537u}) {
    for (int threads : {1, 2}) {
      const size_t tiles = 37;
      std::vector<uint64_t> keys(n);
      for (auto& k : keys) k = ((rng() % tiles) << 32) | (rng() % 1000);  // many equal keys
      std::vector<uint32_t> values(n);
      std::iota(values.begin(), values.end(), 0u);
      std::vector<size_t> order(n);
      std::iota(order.begin(), order.end(), size_t(0));
      std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return keys[a] < keys[b]; });
      const std::vector<uint64_t> original = keys;
      std::vector<uint64_t> scratch;
      cpu::sort_tile_keys(keys, values, tiles, scratch, threads);
      for (size_t i = 0; i < n; ++i) {
        ASSERT_EQ(values[i], order[i]) << "n=" << n << " i=" << i;
        ASSERT_EQ(keys[i], original[order[i]]);
      }
    }
  }
}
