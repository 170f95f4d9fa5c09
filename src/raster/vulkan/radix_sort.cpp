// Device radix sort of the tile keys.
#include "raster/vulkan/radix_sort.h"

#include <utility>

namespace hierslam::vk {

RadixSort::RadixSort(std::shared_ptr<Context> ctx)
    : histogram_(ctx, "radix_sort_histogram"),
      scatter_(ctx, "radix_sort_scatter"),
      scan_(ctx),
      keys_tmp_(ctx, "radix_sort.keys_tmp"),
      values_tmp_(ctx, "radix_sort.values_tmp"),
      hist_(ctx, "radix_sort.hist") {}

int RadixSort::passes(uint32_t tiles) {
  int tile_bits = 0;
  while (tile_bits < 32 && (uint64_t(1) << tile_bits) < tiles) ++tile_bits;  // tiles - 1 fits
  return 8 + (tile_bits + 3) / 4;
}

void RadixSort::record(Batch& batch, Buffer& keys, Buffer& values, uint32_t count, uint32_t tiles) {
  if (count <= 1) return;
  const uint32_t blocks = (count + kBlock - 1) / kBlock;
  keys_tmp_.ensure(size_t(count) * 8);
  values_tmp_.ensure(size_t(count) * 4);
  hist_.ensure(size_t(blocks) * 16 * 4);
  Buffer* src_k = &keys;
  Buffer* src_v = &values;
  Buffer* dst_k = &keys_tmp_;
  Buffer* dst_v = &values_tmp_;
  const int n = passes(tiles);
  for (int p = 0; p < n; ++p) {
    const RadixSortPush push{count, blocks, p < 8 ? 0u : 1u, 4u * uint32_t(p < 8 ? p : p - 8)};
    batch.dispatch_items(histogram_, {{"keys", src_k}, {"hist", &hist_}}, push, uint64_t(blocks) * 256);
    scan_.record(batch, hist_, hist_, blocks * 16, blocks * 16);
    batch.dispatch_items(scatter_, {{"keys_in", src_k}, {"values_in", src_v}, {"keys_out", dst_k},
                                    {"values_out", dst_v}, {"hist", &hist_}}, push, uint64_t(blocks) * 256);
    std::swap(src_k, dst_k);
    std::swap(src_v, dst_v);
  }
  if (src_k != &keys) {  // an odd number of passes ends in the scratch buffers
    batch.copy(*src_k, keys, size_t(count) * 8);
    batch.copy(*src_v, values, size_t(count) * 4);
  }
}

}  // namespace hierslam::vk
