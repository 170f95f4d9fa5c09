// Device buffers: allocation, growth, host transfers.
#include "raster/vulkan/buffer.h"

#include <algorithm>
#include <atomic>
#include <cstring>

#include <hierslam/error.h>

namespace hierslam::vk {
namespace {
std::atomic<uint64_t> next_generation{1};

std::string mib(size_t bytes) {
  char s[64];
  std::snprintf(s, sizeof s, "%zu bytes, %.1f MiB", bytes, bytes / 1048576.0);
  return s;
}

/// One buffer-to-buffer copy on the queue, waited for (the transfers that cannot be memcpy).
void copy_and_wait(Context& ctx, VkBuffer src, VkBuffer dst, const VkBufferCopy& region) {
  VkCommandBufferAllocateInfo ai{VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO};
  ai.commandPool = ctx.command_pool();
  ai.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
  ai.commandBufferCount = 1;
  VkCommandBuffer cmd;
  check(vkAllocateCommandBuffers(ctx.device(), &ai, &cmd), "vkAllocateCommandBuffers");
  VkCommandBufferBeginInfo bi{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
  bi.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
  vkBeginCommandBuffer(cmd, &bi);
  vkCmdCopyBuffer(cmd, src, dst, 1, &region);
  vkEndCommandBuffer(cmd);
  ctx.submit_and_wait(cmd);
  vkFreeCommandBuffers(ctx.device(), ctx.command_pool(), 1, &cmd);
}
}  // namespace

Buffer::Buffer(std::shared_ptr<Context> ctx, std::string name, Kind kind)
    : ctx_(std::move(ctx)), name_(std::move(name)), kind_(kind) {}

Buffer::~Buffer() { release(a_); }

Buffer::Allocation Buffer::allocate(size_t bytes, bool host_side) const {
  VkDevice dev = ctx_->device();
  Allocation a;
  VkBufferCreateInfo bci{VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO};
  bci.size = bytes;
  bci.usage = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_SRC_BIT |
              VK_BUFFER_USAGE_TRANSFER_DST_BIT;
  bci.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
  VkResult r = vkCreateBuffer(dev, &bci, nullptr, &a.buffer);
  if (r != VK_SUCCESS)
    throw Error("vulkan: creating buffer '" + name_ + "' (" + mib(bytes) + ") failed: " + result_name(r));
  VkMemoryRequirements req;
  vkGetBufferMemoryRequirements(dev, a.buffer, &req);
  const auto host = VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT;
  int type = -1;
  if (host_side || kind_ == Kind::Readback) {
    type = ctx_->memory_type(req.memoryTypeBits, host, VK_MEMORY_PROPERTY_HOST_CACHED_BIT);
  }
  if (type < 0) {
    // Device-local and mapped if the device has it; else device-local with staging copies.
    type = ctx_->memory_type(req.memoryTypeBits, VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT | host, 0);
    if (type < 0) type = ctx_->memory_type(req.memoryTypeBits, VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT, 0);
    if (type < 0) type = ctx_->memory_type(req.memoryTypeBits, 0, 0);
  }
  if (type < 0) {
    vkDestroyBuffer(dev, a.buffer, nullptr);
    throw Error("vulkan: no memory type can hold buffer '" + name_ + "'");
  }
  VkMemoryAllocateInfo mai{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO};
  mai.allocationSize = req.size;
  mai.memoryTypeIndex = uint32_t(type);
  r = vkAllocateMemory(dev, &mai, nullptr, &a.memory);
  if (r != VK_SUCCESS && !host_side) {
    // A small host-visible device-local heap (a 256 MiB BAR without resizable BAR) runs out
    // first: fall back to plain device-local memory (uploads then go through staging).
    const int plain = ctx_->memory_type(req.memoryTypeBits, VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT, 0);
    for (uint32_t t = 0; t < 32 && r != VK_SUCCESS; ++t) {
      if (!(req.memoryTypeBits & (1u << t)) || int(t) == type) continue;
      if (!(ctx_->memory_flags(int(t)) & VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT) && plain >= 0) continue;
      mai.memoryTypeIndex = t;
      r = vkAllocateMemory(dev, &mai, nullptr, &a.memory);
      if (r == VK_SUCCESS) type = int(t);
    }
  }
  if (r != VK_SUCCESS) {
    vkDestroyBuffer(dev, a.buffer, nullptr);
    if (r == VK_ERROR_OUT_OF_DEVICE_MEMORY || r == VK_ERROR_OUT_OF_HOST_MEMORY)
      throw Error("vulkan: out of " + std::string(r == VK_ERROR_OUT_OF_DEVICE_MEMORY ? "device" : "host") +
                  " memory allocating buffer '" + name_ + "' (" + mib(bytes) + ") on '" +
                  ctx_->info().name + "'");
    throw Error("vulkan: allocating buffer '" + name_ + "' (" + mib(bytes) + ") failed: " + result_name(r));
  }
  check(vkBindBufferMemory(dev, a.buffer, a.memory, 0), "vkBindBufferMemory");
  // Host-visible memory stays mapped for the buffer's life.
  if ((ctx_->memory_flags(type) & VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT) && (host_side || !ctx_->info().force_staging)) {
    r = vkMapMemory(dev, a.memory, 0, VK_WHOLE_SIZE, 0, &a.mapped);
    if (r != VK_SUCCESS) a.mapped = nullptr;  // not host-visible after all: staging copies
  }
  return a;
}

void Buffer::release(Allocation a) {
  if (!a.buffer) return;
  Context* ctx = ctx_.get();
  ctx->defer([ctx, a] {
    if (a.mapped) vkUnmapMemory(ctx->device(), a.memory);
    vkDestroyBuffer(ctx->device(), a.buffer, nullptr);
    vkFreeMemory(ctx->device(), a.memory, nullptr);
  });
}

void Buffer::ensure(size_t bytes) { ensure_keep(bytes, 0); }

void Buffer::ensure_keep(size_t bytes, size_t keep) {
  bytes = std::max<size_t>(bytes, 256);
  if (a_.buffer && bytes <= capacity_) return;
  const size_t cap = std::max(bytes, 2 * capacity_);
  Allocation next = allocate(cap, false);
  keep = std::min(keep, capacity_);
  if (keep && a_.buffer) {
    if (a_.mapped && next.mapped) {
      std::memcpy(next.mapped, a_.mapped, keep);
    } else {
      copy_and_wait(*ctx_, a_.buffer, next.buffer, VkBufferCopy{0, 0, keep});  // on the device
    }
  }
  release(a_);
  a_ = next;
  capacity_ = cap;
  generation_ = next_generation++;
}

void Buffer::upload(const void* src, size_t bytes, size_t offset) {
  if (!bytes) return;
  if (offset + bytes > capacity_)
    throw Error("vulkan: upload of " + std::to_string(bytes) + " bytes at " + std::to_string(offset) +
                " overflows buffer '" + name_ + "' (" + std::to_string(capacity_) + " bytes)");
  ctx_->count_transfer(bytes);
  if (a_.mapped) {
    std::memcpy(static_cast<char*>(a_.mapped) + offset, src, bytes);
    return;
  }
  staging_copy(true, const_cast<void*>(src), bytes, offset);
}

void Buffer::download(void* dst, size_t bytes, size_t offset) const {
  if (!bytes) return;
  if (offset + bytes > capacity_)
    throw Error("vulkan: download of " + std::to_string(bytes) + " bytes at " + std::to_string(offset) +
                " overflows buffer '" + name_ + "' (" + std::to_string(capacity_) + " bytes)");
  ctx_->count_transfer(bytes);
  if (a_.mapped) {
    std::memcpy(dst, static_cast<const char*>(a_.mapped) + offset, bytes);
    return;
  }
  staging_copy(false, dst, bytes, offset);
}

void Buffer::staging_copy(bool to_device, void* host, size_t bytes, size_t offset) const {
  // A temporary host buffer and one copy on the queue; pieces of at most 64 MiB.
  const size_t piece = std::min<size_t>(bytes, size_t(64) << 20);
  Allocation s = allocate(piece, true);
  for (size_t done = 0; done < bytes; done += piece) {
    const size_t n = std::min(piece, bytes - done);
    if (to_device) {
      std::memcpy(s.mapped, static_cast<const char*>(host) + done, n);
      copy_and_wait(*ctx_, s.buffer, a_.buffer, VkBufferCopy{0, offset + done, n});
    } else {
      copy_and_wait(*ctx_, a_.buffer, s.buffer, VkBufferCopy{offset + done, 0, n});
      std::memcpy(static_cast<char*>(host) + done, s.mapped, n);
    }
  }
  VkDevice dev = ctx_->device();
  vkUnmapMemory(dev, s.memory);
  vkDestroyBuffer(dev, s.buffer, nullptr);
  vkFreeMemory(dev, s.memory, nullptr);
}

}  // namespace hierslam::vk
