#pragma once
// A device storage buffer that grows by doubling. Host-visible (mapped, coherent) where the
// device has such memory (lavapipe: all of it; GPUs with resizable BAR); elsewhere upload and
// download go through a staging buffer and a copy on the queue.
#include <cstddef>
#include <memory>
#include <string>

#include "raster/vulkan/context.h"

namespace hierslam::vk {

class Buffer {
 public:
  /// Where the storage lives.
  enum class Kind {
    /// Device-local (mapped too where the device allows): the map, intermediate buffers.
    Device,
    /// Written by the device, read by the host every call (images, gradients): host-visible
    /// and host-cached memory where the device has it, because host reads of device-local
    /// mapped memory on a discrete GPU are uncached reads over PCIe (slow); the device writes
    /// it over the bus once. Same as Device on lavapipe and integrated GPUs.
    Readback,
  };
  /// `name` appears in error messages ("out of device memory allocating <name> (N bytes)").
  Buffer(std::shared_ptr<Context> ctx, std::string name, Kind kind = Kind::Device);
  ~Buffer();
  Buffer(const Buffer&) = delete;
  Buffer& operator=(const Buffer&) = delete;

  /// At least `bytes` of storage. When it grows, the capacity becomes max(bytes, 2 x old) and
  /// the contents are NOT kept. A buffer always has storage (256 bytes at least) once ensured,
  /// so that it can be bound even when empty.
  void ensure(size_t bytes);
  /// ensure() for `count` elements of T (float, int32_t, uint32_t: the shaders' words).
  template <typename T>
  void ensure_of(size_t count) {
    ensure(count * sizeof(T));
  }
  /// Like ensure() but keeps the first `keep` bytes of the contents when growing.
  void ensure_keep(size_t bytes, size_t keep);
  void upload(const void* src, size_t bytes, size_t offset = 0);
  void download(void* dst, size_t bytes, size_t offset = 0) const;
  /// The capacity in bytes.
  size_t size() const { return capacity_; }
  const std::string& name() const { return name_; }

  VkBuffer handle() const { return a_.buffer; }
  /// Changes whenever the VkBuffer does (descriptor caches key on it).
  uint64_t generation() const { return generation_; }
  Context& context() const { return *ctx_; }

 private:
  struct Allocation {
    VkBuffer buffer = VK_NULL_HANDLE;
    VkDeviceMemory memory = VK_NULL_HANDLE;
    void* mapped = nullptr;
  };
  Allocation allocate(size_t bytes, bool host_side) const;
  void release(Allocation a);
  void staging_copy(bool to_device, void* host, size_t bytes, size_t offset) const;

  std::shared_ptr<Context> ctx_;
  std::string name_;
  Kind kind_;
  Allocation a_;
  size_t capacity_ = 0;
  uint64_t generation_ = 0;
};

}  // namespace hierslam::vk
