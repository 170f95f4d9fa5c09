#pragma once
// One compute kernel: shader module + descriptor set layout (storage buffers at bindings
// 0..n-1 of set 0) + pipeline; uniforms go in push constants. The binding count is read from
// the SPIR-V (the highest Binding decoration + 1); the push-constant range is the device's
// guaranteed minimum of 128 bytes. The shader's push block (each member's offset and size) is
// read from the SPIR-V too, and check_push() compares a host struct (push_constants.h) with it;
// so are the bindings' names (each block's array), which check_bindings() compares with the
// names a dispatch binds its buffers under.
//
// Descriptor sets are cached per combination of bound buffers: a kernel dispatched again with
// the same buffers rebinds its set without writing it; different buffers (the ping-pong passes
// of the sort) get their own set, written once. The cache is dropped when it grows large and
// no batch is recording.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "raster/vulkan/buffer.h"
#include "raster/vulkan/push_constants.h"

namespace hierslam::vk {

constexpr uint32_t kMaxPushBytes = 128;

/// A buffer bound to a kernel under the name the shader gives its array (binding 13 of
/// blend_forward is `float final_T[]`: {"final_T", &state.final_T}).
struct Binding {
  const char* name;
  const Buffer* buffer;
};

class Kernel {
 public:
  /// `name`: an embedded shader (shaders.h). `bindings` < 0: read from the SPIR-V.
  Kernel(std::shared_ptr<Context> ctx, const std::string& name, int bindings = -1);
  Kernel(Context& ctx, const std::string& name, int bindings = -1)
      : Kernel(ctx.shared_from_this(), name, bindings) {}
  ~Kernel();
  Kernel(const Kernel&) = delete;
  Kernel& operator=(const Kernel&) = delete;

  const std::string& name() const { return name_; }
  uint32_t bindings() const { return bindings_; }
  /// The local size (x, y, z) declared in the shader.
  const uint32_t* local_size() const { return local_size_; }

  VkPipeline pipeline() const { return pipeline_; }
  VkPipelineLayout layout() const { return layout_; }
  /// The shader's push block as the SPIR-V declares it (empty: the shader has none).
  const std::vector<PushMember>& push_block() const { return push_block_; }
  /// Throws naming the kernel, the struct and the first member that differ when `layout` is
  /// not the shader's push block member for member; a layout once checked is not checked again.
  void check_push(const PushLayout& layout);
  /// The array name of each binding as the SPIR-V declares it ("" where it carries none).
  const std::vector<std::string>& binding_names() const { return binding_names_; }
  /// Throws naming the kernel, the binding and both names when `bindings` are not the
  /// shader's bindings 0..n-1 in number and, name for name, in order.
  void check_bindings(const Binding* bindings, size_t count) const;
  /// A descriptor set with `buffers` at bindings 0..n-1 (cached).
  VkDescriptorSet descriptor_set(const std::vector<const Buffer*>& buffers);

 private:
  struct CachedSet {
    std::vector<uint64_t> key;  // generation of each bound buffer
    VkDescriptorSet set;
  };
  void new_pool();

  std::shared_ptr<Context> ctx_;
  std::string name_;
  uint32_t bindings_ = 0;
  uint32_t local_size_[3] = {1, 1, 1};
  std::vector<PushMember> push_block_;
  std::vector<std::string> binding_names_;
  const PushLayout* checked_push_ = nullptr;
  VkShaderModule module_ = VK_NULL_HANDLE;
  VkDescriptorSetLayout set_layout_ = VK_NULL_HANDLE;
  VkPipelineLayout layout_ = VK_NULL_HANDLE;
  VkPipeline pipeline_ = VK_NULL_HANDLE;
  std::vector<VkDescriptorPool> pools_;
  size_t pool_index_ = 0;
  uint32_t sets_in_pool_ = 0;
  std::vector<CachedSet> cache_;
};

}  // namespace hierslam::vk
