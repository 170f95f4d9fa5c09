#pragma once
// The radix sort of the (tile | depth) keys with their key slots (radix_sort.cpp), on the
// device: a stable least-significant-digit sort over 4-bit digits, first the 32 depth bits
// (8 passes), then as many digits of the tile index as the tile count needs. Each pass:
// radix_sort_histogram (digit counts per block of 4096 keys), an exclusive scan of the counts
// (digit-major), radix_sort_scatter (stable moves). The result equals a stable sort by
// (tile, depth), i.e. the CPU's order, for any count.
#include <memory>

#include "raster/vulkan/scan.h"

namespace hierslam::vk {

class RadixSort {
 public:
  static constexpr uint32_t kBlock = 4096;  // HS_SORT_BLOCK of shaders/common.glsl
  explicit RadixSort(std::shared_ptr<Context> ctx);

  /// Records the sort of `count` keys (uint pairs (depth, tile), tile < tiles) with their
  /// uint values. The sorted keys and values end in `keys` and `values`.
  void record(Batch& batch, Buffer& keys, Buffer& values, uint32_t count, uint32_t tiles);

  /// Passes for `tiles` tiles: 8 depth digits + the tile digits.
  static int passes(uint32_t tiles);

 private:
  Kernel histogram_, scatter_;
  ScanStage scan_;
  Buffer keys_tmp_, values_tmp_, hist_;
};

}  // namespace hierslam::vk
