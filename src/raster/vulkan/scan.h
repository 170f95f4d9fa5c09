#pragma once
// The exclusive scan of bin.cpp (and of the radix sort's histograms) on the device: level 1
// scans blocks of 1024 values (scan_blocks), the block totals are scanned the same way, level
// by level, until one block remains, then scan_add adds each block's offset. Any count.
#include <memory>
#include <vector>

#include "raster/vulkan/batch.h"

namespace hierslam::vk {

class ScanStage {
 public:
  static constexpr uint32_t kBlock = 1024;
  explicit ScanStage(std::shared_ptr<Context> ctx);

  /// Records out[i] = sum_{j < i} in[j] for i < n_out, where in[j] = 0 for j >= n_in (in and
  /// out may be the same buffer). Buffers must hold n_in and n_out uints.
  void record(Batch& batch, const Buffer& in, Buffer& out, uint32_t n_in, uint32_t n_out);

 private:
  void record_level(Batch& batch, const Buffer& in, Buffer& out, uint32_t n_in, uint32_t n_out,
                    size_t level);

  std::shared_ptr<Context> ctx_;
  Kernel blocks_, add_;
  std::vector<std::unique_ptr<Buffer>> sums_;  // block totals, one buffer per level
};

}  // namespace hierslam::vk
