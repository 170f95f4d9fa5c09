// Device pruning: flags, scan, compaction (see compaction.h).
#include "train/vulkan/compaction.h"

#include <string>

#include <hierslam/error.h>

namespace hierslam::vk {

Compaction::Compaction(std::shared_ptr<Context> ctx)
    : ctx_(ctx), flags_(ctx, "prune_flags"), compact_(ctx, "compact"), scan_(ctx),
      keep_(ctx, "prune keep flags"), offsets_(ctx, "prune offsets"), scratch_(ctx, "compaction scratch") {}

uint32_t Compaction::select(const Buffer& means, const Buffer& log_radii, const Buffer& opacity_logits,
                            uint32_t count, float max_opacity_logit, float max_log_radius) {
  count_ = count;
  keep_.ensure(size_t(count) * 4);
  offsets_.ensure(size_t(count + 1) * 4);
  Batch b(ctx_);
  const PruneFlagsPush push{count, max_opacity_logit, max_log_radius};
  b.dispatch_items(flags_, {{"means", &means}, {"log_radii", &log_radii},
                            {"opacity_logits", &opacity_logits}, {"keep", &keep_}}, push, count);
  scan_.record(b, keep_, offsets_, count, count + 1);
  b.submit_and_wait();
  offsets_.download(&kept_, 4, size_t(count) * 4);  // offsets[count] = survivors
  return kept_;
}

std::vector<unsigned char> Compaction::removed_flags() const {
  std::vector<uint32_t> keep(count_);
  if (count_) keep_.download(keep.data(), size_t(count_) * 4);
  std::vector<unsigned char> removed(count_);
  for (uint32_t i = 0; i < count_; ++i) removed[i] = keep[i] == 0u;
  return removed;
}

void Compaction::record(Batch& b, Buffer& buffer, uint32_t stride) {
  const size_t values = size_t(count_) * stride;
  if (values == 0 || kept_ == count_) return;
  if (values > 0xffffffffull)
    throw Error("vulkan prune: '" + buffer.name() + "' holds more than 2^32 values");
  scratch_.ensure(values * sizeof(float));
  const CompactPush push{uint32_t(values), stride};
  b.dispatch_items(compact_, {{"keep", &keep_}, {"offsets", &offsets_}, {"src", &buffer},
                              {"dst", &scratch_}}, push, values);
  b.copy(scratch_, buffer, size_t(kept_) * stride * sizeof(float));
}

void Compaction::record_map(Batch& batch, DeviceMap& map) {
  if (count_ != map.count())
    throw Error("vulkan prune: flags for " + std::to_string(count_) + " Gaussians, map of " +
                std::to_string(map.count()));
  record(batch, map.means, 3);
  record(batch, map.log_radii, 1);
  record(batch, map.colors, 3);
  record(batch, map.opacity_logits, 1);
  record(batch, map.semantics, uint32_t(map.semantic_dims()));
  map.set_count(kept_);
}

}  // namespace hierslam::vk
