// Multi-level exclusive scan.
#include "raster/vulkan/scan.h"

#include <string>

namespace hierslam::vk {

ScanStage::ScanStage(std::shared_ptr<Context> ctx)
    : ctx_(ctx), blocks_(ctx, "scan_blocks"), add_(ctx, "scan_add") {}

void ScanStage::record(Batch& batch, const Buffer& in, Buffer& out, uint32_t n_in, uint32_t n_out) {
  if (n_out == 0) return;
  record_level(batch, in, out, n_in, n_out, 0);
}

void ScanStage::record_level(Batch& batch, const Buffer& in, Buffer& out, uint32_t n_in,
                             uint32_t n_out, size_t level) {
  const uint32_t blocks = (n_out + kBlock - 1) / kBlock;
  while (sums_.size() <= level)
    sums_.push_back(std::make_unique<Buffer>(ctx_, "scan.block_sums." + std::to_string(sums_.size())));
  Buffer& sums = *sums_[level];
  sums.ensure(size_t(blocks) * 4);
  const ScanBlocksPush push{n_in, n_out};
  batch.dispatch_items(blocks_, {{"in_data", &in}, {"out_data", &out}, {"block_sums", &sums}}, push, uint64_t(blocks) * 256);
  if (blocks == 1) return;
  record_level(batch, sums, sums, blocks, blocks, level + 1);
  const ScanAddPush add_push{n_out};
  batch.dispatch_items(add_, {{"data", &out}, {"block_offsets", &sums}}, add_push, n_out);
}

}  // namespace hierslam::vk
