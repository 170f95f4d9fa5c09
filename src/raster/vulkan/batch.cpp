// Command batches.
#include "raster/vulkan/batch.h"

#include <algorithm>

#include <hierslam/error.h>

namespace hierslam::vk {

Batch::Batch(std::shared_ptr<Context> ctx) : ctx_(std::move(ctx)) {
  VkCommandBufferAllocateInfo ai{VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO};
  ai.commandPool = ctx_->command_pool();
  ai.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
  ai.commandBufferCount = 1;
  check(vkAllocateCommandBuffers(ctx_->device(), &ai, &cmd_), "vkAllocateCommandBuffers");
}

Batch::~Batch() {
  if (recording_) {
    vkEndCommandBuffer(cmd_);
    ctx_->batch_closed();
  }
  vkFreeCommandBuffers(ctx_->device(), ctx_->command_pool(), 1, &cmd_);
}

void Batch::begin() {
  if (recording_) return;
  VkCommandBufferBeginInfo bi{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
  bi.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
  check(vkBeginCommandBuffer(cmd_, &bi), "vkBeginCommandBuffer");
  recording_ = true;
  recorded_ = 0;
  ctx_->batch_opened();
}

void Batch::barrier() {
  begin();
  // Compute and transfer writes -> compute, transfer and host reads: one global barrier is as
  // cheap as buffer barriers on every driver that matters and cannot miss a buffer.
  VkMemoryBarrier mb{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
  mb.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_WRITE_BIT;
  mb.dstAccessMask = VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_READ_BIT |
                     VK_ACCESS_TRANSFER_WRITE_BIT | VK_ACCESS_HOST_READ_BIT;
  vkCmdPipelineBarrier(cmd_, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT,
                       VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT |
                           VK_PIPELINE_STAGE_HOST_BIT,
                       0, 1, &mb, 0, nullptr, 0, nullptr);
}

void Batch::groups_for(const Kernel& kernel, uint64_t items, uint32_t& gx, uint32_t& gy) const {
  const uint64_t local = std::max<uint32_t>(1, kernel.local_size()[0]);
  const uint64_t groups = (items + local - 1) / local;
  const uint64_t max_x = std::max<uint32_t>(1, std::min<uint32_t>(ctx_->info().max_workgroup_count_x, 65535));
  if (groups <= max_x) {
    gx = uint32_t(groups);
    gy = groups ? 1 : 0;
    return;
  }
  gy = uint32_t((groups + max_x - 1) / max_x);
  gx = uint32_t((groups + gy - 1) / gy);
  if (gy > 65535) throw Error("vulkan: dispatch of " + std::to_string(items) + " items is too large");
}

void Batch::dispatch_raw(Kernel& kernel, const std::vector<const Buffer*>& buffers, const void* push,
                         uint32_t push_bytes, uint32_t gx, uint32_t gy, uint32_t gz) {
  if (!gx || !gy || !gz) return;
  VkDescriptorSet set = kernel.descriptor_set(buffers);
  begin();
  vkCmdBindPipeline(cmd_, VK_PIPELINE_BIND_POINT_COMPUTE, kernel.pipeline());
  vkCmdBindDescriptorSets(cmd_, VK_PIPELINE_BIND_POINT_COMPUTE, kernel.layout(), 0, 1, &set, 0, nullptr);
  if (push_bytes) vkCmdPushConstants(cmd_, kernel.layout(), VK_SHADER_STAGE_COMPUTE_BIT, 0, push_bytes, push);
  vkCmdDispatch(cmd_, gx, gy, gz);
  ++recorded_;
  barrier();
}

void Batch::fill(Buffer& buffer, uint32_t value, size_t bytes) {
  if (!bytes) return;
  bytes = (bytes + 3) & ~size_t(3);
  if (bytes > buffer.size())
    throw Error("vulkan: fill of " + std::to_string(bytes) + " bytes overflows buffer '" + buffer.name() + "'");
  begin();
  vkCmdFillBuffer(cmd_, buffer.handle(), 0, bytes, value);
  barrier();
}

void Batch::copy(const Buffer& src, Buffer& dst, size_t bytes, size_t src_offset, size_t dst_offset) {
  if (!bytes) return;
  if (src_offset + bytes > src.size() || dst_offset + bytes > dst.size())
    throw Error("vulkan: copy of " + std::to_string(bytes) + " bytes from '" + src.name() + "' to '" +
                dst.name() + "' overflows a buffer");
  begin();
  VkBufferCopy region{src_offset, dst_offset, bytes};
  vkCmdCopyBuffer(cmd_, src.handle(), dst.handle(), 1, &region);
  barrier();
}

void Batch::submit_and_wait() {
  if (!recording_) return;
  check(vkEndCommandBuffer(cmd_), "vkEndCommandBuffer");
  recording_ = false;
  try {
    ctx_->submit_and_wait(cmd_);
  } catch (...) {
    ctx_->batch_closed();
    throw;
  }
  ctx_->batch_closed();  // the next begin() resets the buffer (pool made with RESET_COMMAND_BUFFER)
}

}  // namespace hierslam::vk
