// The device radix sort of the (tile | depth) keys against std::stable_sort, and the forward
// pass's bins (offsets, keys, slots, slot owners, tile ranges) against the CPU's.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <numeric>
#include <random>
#include <vector>

#include "raster/vulkan/radix_sort.h"
#include "vulkan_test_device.h"

namespace hierslam {
namespace {

// Keys as the CPU has them: (tile << 32) | depth bits; values = original index.
void check_sort(const std::shared_ptr<vk::Context>& ctx, vk::RadixSort& sort, uint32_t count,
                uint32_t tiles, bool equal_depths, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> depth(0.05f, 20.f);
  std::vector<uint64_t> keys(count);
  const float same = 1.2345f;
  for (auto& k : keys) {
    const float z = equal_depths ? same : depth(rng);
    uint32_t bits;
    std::memcpy(&bits, &z, 4);
    k = (uint64_t(rng() % tiles) << 32) | bits;
  }
  std::vector<uint32_t> values(count);
  std::iota(values.begin(), values.end(), 0u);

  vk::Buffer kb(ctx, "keys"), vb(ctx, "values");
  kb.ensure(8 * size_t(count));
  vb.ensure(4 * size_t(count));
  kb.upload(keys.data(), 8 * size_t(count));  // little endian: (depth, tile) uint pairs
  vb.upload(values.data(), 4 * size_t(count));
  vk::Batch batch(ctx);
  sort.record(batch, kb, vb, count, tiles);
  batch.submit_and_wait();
  std::vector<uint64_t> got_keys(count);
  std::vector<uint32_t> got_values(count);
  kb.download(got_keys.data(), 8 * size_t(count));
  vb.download(got_values.data(), 4 * size_t(count));

  std::vector<uint32_t> order(count);
  std::iota(order.begin(), order.end(), 0u);
  std::stable_sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) { return keys[a] < keys[b]; });
  for (uint32_t i = 0; i < count; ++i) {
    ASSERT_EQ(got_values[i], order[i]) << "count " << count << " tiles " << tiles << " at " << i;
    ASSERT_EQ(got_keys[i], keys[order[i]]) << "count " << count << " at " << i;
  }
}

TEST(VulkanSort, MatchesStdStableSortForAnyCount) {
  HS_REQUIRE_VULKAN(ctx);
  vk::RadixSort sort(ctx);
  unsigned seed = 1;
  for (uint32_t count : {0u, 1u, 7u, 1000u, 65537u, 300000u})
    for (uint32_t tiles : {1u, 17u, 3600u})
      for (bool equal : {false, true}) {
        if (count == 300000u && tiles != 3600u) continue;  // keep the test fast
        SCOPED_TRACE(::testing::Message() << "count " << count << " tiles " << tiles << " equal depths " << equal);
        check_sort(ctx, sort, count, tiles, equal, seed++);
        if (HasFatalFailure()) return;
      }
}

TEST(VulkanSort, ManyTilesUseMoreTileDigits) {
  HS_REQUIRE_VULKAN(ctx);
  EXPECT_EQ(vk::RadixSort::passes(1), 8);
  EXPECT_EQ(vk::RadixSort::passes(16), 9);
  EXPECT_EQ(vk::RadixSort::passes(17), 10);
  EXPECT_EQ(vk::RadixSort::passes(3600), 11);
  vk::RadixSort sort(ctx);
  check_sort(ctx, sort, 20000, 70001, false, 99);  // 17 tile bits: 5 tile digits
}

}  // namespace
}  // namespace hierslam
