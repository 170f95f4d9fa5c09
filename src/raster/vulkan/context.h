#pragma once
// The device layer: one Vulkan instance per process, one logical device and compute queue per
// Context. Everything else (buffers, kernels, batches) is made from a Context and keeps it
// alive through a shared_ptr.
//
// Device selection (Context::create): "" = the first discrete GPU, else the first device; a
// decimal index into the device list; or a case-insensitive substring of the device name. The
// environment variable HIERSLAM_VULKAN_DEVICE replaces "". No loader, no device or no match
// throws hierslam::Error naming the devices found.
#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "raster/vulkan/vk_api.h"

namespace hierslam::vk {

struct DeviceInfo {
  std::string name;                    ///< VkPhysicalDeviceProperties::deviceName
  uint32_t index = 0;                  ///< position in the instance's device list
  std::string type;                    ///< "discrete", "integrated", "virtual", "cpu", "other"
  uint32_t api_version = 0;            ///< VK_MAKE_API_VERSION of the device
  uint32_t subgroup_size = 0;          ///< informative only: no kernel may depend on it
  bool float_atomic_add = false;       ///< shaderBufferFloat32AtomicAdd enabled
  uint32_t max_workgroup_invocations = 0;
  uint32_t max_workgroup_count_x = 0;
  uint32_t max_shared_memory = 0;      ///< bytes of shared memory per workgroup
  uint32_t max_push_constants = 0;     ///< bytes
  uint64_t max_storage_buffer_range = 0;
  bool host_visible_device_memory = false;  ///< buffers are mapped directly (no staging copies)
  /// HIERSLAM_VULKAN_FORCE_STAGING=1: buffers are not mapped, every transfer goes through a
  /// staging buffer and a copy on the queue (the path of GPUs without host-visible device
  /// memory, testable on lavapipe).
  bool force_staging = false;
  uint64_t device_memory_bytes = 0;    ///< size of the largest device-local heap
};

/// The names (and types) of every Vulkan device, one per line, for messages; empty when there
/// is no loader or no device (`why` then says which).
std::vector<std::string> list_devices(std::string* why = nullptr);

class Context : public std::enable_shared_from_this<Context> {
 public:
  /// See the file comment for `selector`.
  static std::shared_ptr<Context> create(const std::string& selector = "");
  ~Context();
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;

  const DeviceInfo& info() const { return info_; }

  VkDevice device() const { return device_; }
  VkPhysicalDevice physical_device() const { return physical_; }
  VkQueue queue() const { return queue_; }
  VkCommandPool command_pool() const { return pool_; }
  uint32_t queue_family() const { return queue_family_; }

  /// Index of a memory type allowed by `type_bits` with all of `required` (and, if possible,
  /// all of `preferred`); -1 if none.
  int memory_type(uint32_t type_bits, VkMemoryPropertyFlags required,
                  VkMemoryPropertyFlags preferred) const;

  VkMemoryPropertyFlags memory_flags(int type) const {
    return uint32_t(type) < memory_.memoryTypeCount ? memory_.memoryTypes[type].propertyFlags : 0;
  }

  /// Submits `cmd` and waits for it (the queue is used from one thread at a time).
  void submit_and_wait(VkCommandBuffer cmd);

  /// Runs `destroy` once no recorded work can use the object any more: at the next wait of a
  /// submission with no batch still recording (buffers that grow while a batch references the
  /// old memory must not free it under the batch).
  void defer(std::function<void()> destroy);
  /// Batches register while they record (see defer()).
  void batch_opened() { ++open_batches_; }
  void batch_closed() {
    if (--open_batches_ == 0) run_deferred();
  }
  int open_batches() const { return open_batches_; }

  /// Bytes moved between host and device memory by Buffer::upload / download (the traffic a
  /// discrete GPU sends over PCIe), since the context was made.
  uint64_t transferred_bytes() const { return transferred_; }
  void count_transfer(size_t bytes) { transferred_ += bytes; }

 private:
  Context() = default;
  void run_deferred();

  DeviceInfo info_;
  VkPhysicalDevice physical_ = VK_NULL_HANDLE;
  VkDevice device_ = VK_NULL_HANDLE;
  VkQueue queue_ = VK_NULL_HANDLE;
  uint32_t queue_family_ = 0;
  VkCommandPool pool_ = VK_NULL_HANDLE;
  VkFence fence_ = VK_NULL_HANDLE;
  VkPhysicalDeviceMemoryProperties memory_{};
  std::vector<std::function<void()>> deferred_;
  int open_batches_ = 0;
  std::atomic<uint64_t> transferred_{0};
  std::mutex queue_mutex_;
};

}  // namespace hierslam::vk
