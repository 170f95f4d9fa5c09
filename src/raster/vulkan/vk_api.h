#pragma once
// The Vulkan entry points the backend uses, loaded at run time from the loader
// (libvulkan.so.1) rather than linked: a machine without a Vulkan loader still runs every
// other backend, and asking for this one gives a clear error instead of a failed start.
//
// Every function is fetched with vkGetInstanceProcAddr once the process-wide instance exists
// (device-level functions through the loader's dispatch, so one table serves every device).
#define VK_NO_PROTOTYPES
#include <vulkan/vulkan.h>

#include <string>

namespace hierslam::vk {

#define HS_VK_GLOBAL_FUNCTIONS(X) \
  X(vkCreateInstance)             \
  X(vkEnumerateInstanceVersion)   \
  X(vkEnumerateInstanceExtensionProperties)

#define HS_VK_INSTANCE_FUNCTIONS(X)          \
  X(vkDestroyInstance)                       \
  X(vkEnumeratePhysicalDevices)              \
  X(vkGetPhysicalDeviceProperties)           \
  X(vkGetPhysicalDeviceProperties2)          \
  X(vkGetPhysicalDeviceFeatures2)            \
  X(vkGetPhysicalDeviceQueueFamilyProperties) \
  X(vkGetPhysicalDeviceMemoryProperties)     \
  X(vkEnumerateDeviceExtensionProperties)    \
  X(vkCreateDevice)                          \
  X(vkDestroyDevice)                         \
  X(vkGetDeviceQueue)                        \
  X(vkDeviceWaitIdle)                        \
  X(vkCreateCommandPool)                     \
  X(vkDestroyCommandPool)                    \
  X(vkAllocateCommandBuffers)                \
  X(vkFreeCommandBuffers)                    \
  X(vkBeginCommandBuffer)                    \
  X(vkEndCommandBuffer)                      \
  X(vkQueueSubmit)                           \
  X(vkCreateFence)                           \
  X(vkDestroyFence)                          \
  X(vkWaitForFences)                         \
  X(vkResetFences)                           \
  X(vkCreateBuffer)                          \
  X(vkDestroyBuffer)                         \
  X(vkGetBufferMemoryRequirements)           \
  X(vkAllocateMemory)                        \
  X(vkFreeMemory)                            \
  X(vkBindBufferMemory)                      \
  X(vkMapMemory)                             \
  X(vkUnmapMemory)                           \
  X(vkFlushMappedMemoryRanges)               \
  X(vkInvalidateMappedMemoryRanges)          \
  X(vkCreateShaderModule)                    \
  X(vkDestroyShaderModule)                   \
  X(vkCreateDescriptorSetLayout)             \
  X(vkDestroyDescriptorSetLayout)            \
  X(vkCreatePipelineLayout)                  \
  X(vkDestroyPipelineLayout)                 \
  X(vkCreateComputePipelines)                \
  X(vkDestroyPipeline)                       \
  X(vkCreateDescriptorPool)                  \
  X(vkDestroyDescriptorPool)                 \
  X(vkResetDescriptorPool)                   \
  X(vkAllocateDescriptorSets)                \
  X(vkUpdateDescriptorSets)                  \
  X(vkCmdBindPipeline)                       \
  X(vkCmdBindDescriptorSets)                 \
  X(vkCmdPushConstants)                      \
  X(vkCmdDispatch)                           \
  X(vkCmdPipelineBarrier)                    \
  X(vkCmdFillBuffer)                         \
  X(vkCmdCopyBuffer)

#define HS_VK_DECLARE(name) extern PFN_##name name;
HS_VK_GLOBAL_FUNCTIONS(HS_VK_DECLARE)
HS_VK_INSTANCE_FUNCTIONS(HS_VK_DECLARE)
#undef HS_VK_DECLARE

/// Opens the loader and fetches the global functions. Returns false and sets `why` when there
/// is no loader; later calls return the first answer.
bool load_loader(std::string* why);
/// Fetches the instance-level functions (the whole table above) for `instance`.
void load_instance_functions(VkInstance instance);

/// "VK_ERROR_OUT_OF_DEVICE_MEMORY" etc.
const char* result_name(VkResult r);
/// Throws hierslam::Error("vulkan: <what> failed: <result>") unless r is VK_SUCCESS.
void check(VkResult r, const char* what);

}  // namespace hierslam::vk
