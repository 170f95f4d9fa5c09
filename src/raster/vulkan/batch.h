#pragma once
// A command batch: one command buffer that records a step's dispatches, with a memory barrier
// after each (every dispatch sees what the previous ones wrote), then one submit and wait.
#include <cstdint>
#include <initializer_list>
#include <memory>
#include <vector>

#include "raster/vulkan/kernel.h"

namespace hierslam::vk {

class Batch {
 public:
  explicit Batch(std::shared_ptr<Context> ctx);
  explicit Batch(Context& ctx) : Batch(ctx.shared_from_this()) {}
  ~Batch();
  Batch(const Batch&) = delete;
  Batch& operator=(const Batch&) = delete;

  /// Records `kernel` on `buffers` (bindings 0..n-1, each named as the shader names it and
  /// checked against the SPIR-V) with `push` as its push constants (a struct of
  /// push_constants.h, checked against the shader's push block), over groups_x * groups_y *
  /// groups_z workgroups.
  /// A dispatch with zero groups records nothing.
  template <typename Push>
  void dispatch(Kernel& kernel, std::initializer_list<Binding> buffers, const Push& push,
                uint32_t groups_x, uint32_t groups_y = 1, uint32_t groups_z = 1) {
    static_assert(sizeof(Push) <= kMaxPushBytes && sizeof(Push) % 4 == 0, "push constants: <= 128 bytes, multiple of 4");
    kernel.check_push(push_layout<Push>());
    kernel.check_bindings(buffers.begin(), buffers.size());
    std::vector<const Buffer*> bound;
    bound.reserve(buffers.size());
    for (const Binding& b : buffers) bound.push_back(b.buffer);
    dispatch_raw(kernel, bound, &push, uint32_t(sizeof(Push)), groups_x, groups_y, groups_z);
  }
  /// Enough workgroups of the kernel's local size x for `items` invocations, spread over x and
  /// y when x alone would pass the device's workgroup count limit (shaders use the linear
  /// index of common.glsl, hs_global_index()).
  template <typename Push>
  void dispatch_items(Kernel& kernel, std::initializer_list<Binding> buffers, const Push& push,
                      uint64_t items) {
    uint32_t gx, gy;
    groups_for(kernel, items, gx, gy);
    dispatch(kernel, buffers, push, gx, gy);
  }
  void dispatch_raw(Kernel& kernel, const std::vector<const Buffer*>& buffers, const void* push,
                    uint32_t push_bytes, uint32_t groups_x, uint32_t groups_y, uint32_t groups_z);
  /// Fills the first `bytes` (rounded up to 4) of `buffer` with the 32-bit `value`.
  void fill(Buffer& buffer, uint32_t value, size_t bytes);
  /// Copies `bytes` from src at src_offset to dst at dst_offset.
  void copy(const Buffer& src, Buffer& dst, size_t bytes, size_t src_offset = 0, size_t dst_offset = 0);
  /// A memory barrier, for work recorded with raw Vulkan calls on command().
  void barrier();
  /// Ends, submits and waits; the batch can then record again.
  void submit_and_wait();
  /// Dispatches recorded since the last submit.
  int recorded() const { return recorded_; }

  VkCommandBuffer command() const { return cmd_; }
  Context& context() const { return *ctx_; }
  /// Workgroups (x, y) covering `items` invocations of kernel's local size x.
  void groups_for(const Kernel& kernel, uint64_t items, uint32_t& gx, uint32_t& gy) const;

 private:
  void begin();

  std::shared_ptr<Context> ctx_;
  VkCommandBuffer cmd_ = VK_NULL_HANDLE;
  bool recording_ = false;
  int recorded_ = 0;
};

}  // namespace hierslam::vk
