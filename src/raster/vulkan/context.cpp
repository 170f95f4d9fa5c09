// Instance, device selection, logical device with one compute queue.
#include "raster/vulkan/context.h"
#include "core/environment.h"

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <cstring>

#include <hierslam/error.h>

namespace hierslam::vk {
namespace {

const char* type_name(VkPhysicalDeviceType t) {
  switch (t) {
    case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU: return "discrete";
    case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU: return "integrated";
    case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU: return "virtual";
    case VK_PHYSICAL_DEVICE_TYPE_CPU: return "cpu";
    default: return "other";
  }
}

// One instance for the whole process, made on first use and kept (destroying it while another
// Context lives would break that Context; the loader frees it at exit).
VkInstance process_instance(std::string* why) {
  static std::once_flag once;
  static VkInstance instance = VK_NULL_HANDLE;
  static std::string error;
  std::call_once(once, [] {
    if (!load_loader(&error)) return;
    uint32_t version = VK_API_VERSION_1_0;
    if (vkEnumerateInstanceVersion) vkEnumerateInstanceVersion(&version);
    if (version < VK_API_VERSION_1_1) {
      error = "the Vulkan loader supports only Vulkan 1.0 (1.1 is required)";
      return;
    }
    VkApplicationInfo app{VK_STRUCTURE_TYPE_APPLICATION_INFO};
    app.pApplicationName = "hierslam";
    app.apiVersion = VK_API_VERSION_1_1;
    VkInstanceCreateInfo ci{VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO};
    ci.pApplicationInfo = &app;
    const VkResult r = vkCreateInstance(&ci, nullptr, &instance);
    if (r != VK_SUCCESS) {
      error = std::string("vkCreateInstance failed: ") + result_name(r) +
              (r == VK_ERROR_INCOMPATIBLE_DRIVER ? " (no Vulkan driver is installed)" : "");
      instance = VK_NULL_HANDLE;
      return;
    }
    try {
      load_instance_functions(instance);
    } catch (const Error& e) {
      error = e.what();
      instance = VK_NULL_HANDLE;
    }
  });
  if (!instance && why) *why = error;
  return instance;
}

std::vector<VkPhysicalDevice> physical_devices(VkInstance instance) {
  uint32_t n = 0;
  check(vkEnumeratePhysicalDevices(instance, &n, nullptr), "vkEnumeratePhysicalDevices");
  std::vector<VkPhysicalDevice> devices(n);
  if (n) check(vkEnumeratePhysicalDevices(instance, &n, devices.data()), "vkEnumeratePhysicalDevices");
  devices.resize(n);
  return devices;
}

std::string lower(std::string s) {
  for (char& c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

bool is_index(const std::string& s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; });
}

std::string device_list_text(const std::vector<std::string>& names) {
  std::string s;
  for (const auto& n : names) s += "\n  " + n;
  return s;
}

// The device `selector` picks (a device index, or part of its name, any case; empty: the first
// discrete GPU, else device 0).
int choose_device(const std::vector<VkPhysicalDeviceProperties>& props, const std::string& selector,
                  const std::vector<std::string>& names) {
  if (selector.empty()) {
    for (size_t i = 0; i < props.size(); ++i)
      if (props[i].deviceType == VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU) return int(i);
    return 0;
  }
  if (is_index(selector)) {
    const unsigned long idx = std::strtoul(selector.c_str(), nullptr, 10);
    if (idx >= props.size())
      throw Error("vulkan: device index " + selector + " is out of range; devices found:" +
                  device_list_text(names));
    return int(idx);
  }
  const std::string want = lower(selector);
  for (size_t i = 0; i < props.size(); ++i)
    if (lower(props[i].deviceName).find(want) != std::string::npos) return int(i);
  throw Error("vulkan: no device name contains '" + selector + "'; devices found:" + device_list_text(names));
}

// Whether the device can atomicAdd floats in storage buffers (VK_EXT_shader_atomic_float).
bool has_float_atomic_add(VkPhysicalDevice pd) {
  uint32_t n_ext = 0;
  vkEnumerateDeviceExtensionProperties(pd, nullptr, &n_ext, nullptr);
  std::vector<VkExtensionProperties> exts(n_ext);
  vkEnumerateDeviceExtensionProperties(pd, nullptr, &n_ext, exts.data());
  const bool has_ext = std::any_of(exts.begin(), exts.end(), [](const VkExtensionProperties& e) {
    return std::strcmp(e.extensionName, VK_EXT_SHADER_ATOMIC_FLOAT_EXTENSION_NAME) == 0;
  });
  if (!has_ext) return false;
  VkPhysicalDeviceShaderAtomicFloatFeaturesEXT atomic_float{
      VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_SHADER_ATOMIC_FLOAT_FEATURES_EXT};
  VkPhysicalDeviceFeatures2 f2{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_FEATURES_2};
  f2.pNext = &atomic_float;
  vkGetPhysicalDeviceFeatures2(pd, &f2);
  return atomic_float.shaderBufferFloat32AtomicAdd;
}

// A queue family with compute, preferring the graphics family's.
uint32_t compute_queue_family(VkPhysicalDevice pd, const char* device_name) {
  uint32_t n_fam = 0;
  vkGetPhysicalDeviceQueueFamilyProperties(pd, &n_fam, nullptr);
  std::vector<VkQueueFamilyProperties> fams(n_fam);
  vkGetPhysicalDeviceQueueFamilyProperties(pd, &n_fam, fams.data());
  for (uint32_t i = 0; i < n_fam; ++i)
    if ((fams[i].queueFlags & VK_QUEUE_COMPUTE_BIT) && (fams[i].queueFlags & VK_QUEUE_GRAPHICS_BIT)) return i;
  for (uint32_t i = 0; i < n_fam; ++i)
    if (fams[i].queueFlags & VK_QUEUE_COMPUTE_BIT) return i;
  throw Error(std::string("vulkan: device '") + device_name + "' has no compute queue");
}

// The logical device with one queue of `family`, and float atomics enabled when asked (only
// that feature).
VkDevice create_device(VkPhysicalDevice pd, uint32_t family, bool float_add, const char* device_name) {
  const float priority = 1.f;
  VkDeviceQueueCreateInfo qci{VK_STRUCTURE_TYPE_DEVICE_QUEUE_CREATE_INFO};
  qci.queueFamilyIndex = family;
  qci.queueCount = 1;
  qci.pQueuePriorities = &priority;
  VkPhysicalDeviceShaderAtomicFloatFeaturesEXT enable_float{
      VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_SHADER_ATOMIC_FLOAT_FEATURES_EXT};
  enable_float.shaderBufferFloat32AtomicAdd = VK_TRUE;
  VkDeviceCreateInfo dci{VK_STRUCTURE_TYPE_DEVICE_CREATE_INFO};
  dci.queueCreateInfoCount = 1;
  dci.pQueueCreateInfos = &qci;
  const char* ext_names[] = {VK_EXT_SHADER_ATOMIC_FLOAT_EXTENSION_NAME};
  if (float_add) {
    dci.pNext = &enable_float;
    dci.enabledExtensionCount = 1;
    dci.ppEnabledExtensionNames = ext_names;
  }
  VkDevice device = VK_NULL_HANDLE;
  const VkResult r = vkCreateDevice(pd, &dci, nullptr, &device);
  if (r != VK_SUCCESS)
    throw Error(std::string("vulkan: creating the device '") + device_name + "' failed: " + result_name(r));
  return device;
}

}  // namespace

std::vector<std::string> list_devices(std::string* why) {
  std::vector<std::string> out;
  VkInstance instance = process_instance(why);
  if (!instance) return out;
  const auto devices = physical_devices(instance);
  for (size_t i = 0; i < devices.size(); ++i) {
    VkPhysicalDeviceProperties p;
    vkGetPhysicalDeviceProperties(devices[i], &p);
    out.push_back(std::to_string(i) + ": " + p.deviceName + " (" + type_name(p.deviceType) + ")");
  }
  if (out.empty() && why) *why = "the Vulkan loader found no device (no driver installed?)";
  return out;
}

std::shared_ptr<Context> Context::create(const std::string& selector_arg) {
  std::string why;
  VkInstance instance = process_instance(&why);
  if (!instance) throw Error("vulkan: " + why);
  std::string selector = selector_arg;
  if (selector.empty())
    selector = env::text("HIERSLAM_VULKAN_DEVICE");

  const auto devices = physical_devices(instance);
  const auto names = list_devices();
  if (devices.empty()) throw Error("vulkan: no Vulkan device found (is a driver such as mesa-vulkan-drivers installed?)");

  std::vector<VkPhysicalDeviceProperties> props(devices.size());
  for (size_t i = 0; i < devices.size(); ++i) vkGetPhysicalDeviceProperties(devices[i], &props[i]);
  const int chosen = choose_device(props, selector, names);
  VkPhysicalDevice pd = devices[size_t(chosen)];
  const VkPhysicalDeviceProperties& p = props[size_t(chosen)];
  if (p.apiVersion < VK_API_VERSION_1_1)
    throw Error(std::string("vulkan: device '") + p.deviceName + "' supports only Vulkan 1.0 (1.1 is required)");

  std::shared_ptr<Context> ctx(new Context());
  ctx->physical_ = pd;
  DeviceInfo& info = ctx->info_;
  info.name = p.deviceName;
  info.index = uint32_t(chosen);
  info.type = type_name(p.deviceType);
  info.api_version = p.apiVersion;
  info.max_workgroup_invocations = p.limits.maxComputeWorkGroupInvocations;
  info.max_workgroup_count_x = p.limits.maxComputeWorkGroupCount[0];
  info.max_shared_memory = p.limits.maxComputeSharedMemorySize;
  info.max_push_constants = p.limits.maxPushConstantsSize;
  info.max_storage_buffer_range = p.limits.maxStorageBufferRange;

  // The kernels use 256 invocations per workgroup (one per pixel of a 16x16 tile; 256 x 1 for
  // the others), above Vulkan's guaranteed minimum of 128 but within every GPU's and
  // lavapipe's limits: checked here rather than assumed.
  if (p.limits.maxComputeWorkGroupInvocations < 256 || p.limits.maxComputeWorkGroupSize[0] < 256 ||
      p.limits.maxComputeWorkGroupSize[1] < 16)
    throw Error(std::string("vulkan: device '") + p.deviceName + "' allows only " +
                std::to_string(p.limits.maxComputeWorkGroupInvocations) +
                " invocations per workgroup (the backend needs 256, as 256 x 1 and 16 x 16)");

  VkPhysicalDeviceSubgroupProperties sub{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_SUBGROUP_PROPERTIES};
  VkPhysicalDeviceProperties2 p2{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PROPERTIES_2};
  p2.pNext = &sub;
  vkGetPhysicalDeviceProperties2(pd, &p2);
  info.subgroup_size = sub.subgroupSize;

  // Float atomics: enabled where the device has them (the backward blend then adds gradients
  // with atomicAdd; elsewhere its compare-and-swap variant runs).
  const bool float_add = has_float_atomic_add(pd);
  info.float_atomic_add = float_add && !env::flag("HIERSLAM_VULKAN_NO_FLOAT_ATOMICS");
  info.force_staging = env::flag("HIERSLAM_VULKAN_FORCE_STAGING");
  const uint32_t family = compute_queue_family(pd, p.deviceName);
  ctx->queue_family_ = family;

  ctx->device_ = create_device(pd, family, float_add, p.deviceName);
  vkGetDeviceQueue(ctx->device_, family, 0, &ctx->queue_);

  VkCommandPoolCreateInfo pci{VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO};
  pci.flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT;
  pci.queueFamilyIndex = family;
  check(vkCreateCommandPool(ctx->device_, &pci, nullptr, &ctx->pool_), "vkCreateCommandPool");
  VkFenceCreateInfo fci{VK_STRUCTURE_TYPE_FENCE_CREATE_INFO};
  check(vkCreateFence(ctx->device_, &fci, nullptr, &ctx->fence_), "vkCreateFence");

  vkGetPhysicalDeviceMemoryProperties(pd, &ctx->memory_);
  for (uint32_t i = 0; i < ctx->memory_.memoryHeapCount; ++i)
    if (ctx->memory_.memoryHeaps[i].flags & VK_MEMORY_HEAP_DEVICE_LOCAL_BIT)
      info.device_memory_bytes = std::max<uint64_t>(info.device_memory_bytes, ctx->memory_.memoryHeaps[i].size);
  for (uint32_t i = 0; i < ctx->memory_.memoryTypeCount; ++i) {
    const auto f = ctx->memory_.memoryTypes[i].propertyFlags;
    const auto want = VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT | VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT |
                      VK_MEMORY_PROPERTY_HOST_COHERENT_BIT;
    if ((f & want) == want) info.host_visible_device_memory = true;
  }
  return ctx;
}

Context::~Context() {
  if (device_) {
    vkDeviceWaitIdle(device_);
    run_deferred();
    if (fence_) vkDestroyFence(device_, fence_, nullptr);
    if (pool_) vkDestroyCommandPool(device_, pool_, nullptr);
    vkDestroyDevice(device_, nullptr);
  }
}

int Context::memory_type(uint32_t type_bits, VkMemoryPropertyFlags required,
                         VkMemoryPropertyFlags preferred) const {
  int fallback = -1;
  for (uint32_t i = 0; i < memory_.memoryTypeCount; ++i) {
    if (!(type_bits & (1u << i))) continue;
    const auto f = memory_.memoryTypes[i].propertyFlags;
    if ((f & required) != required) continue;
    if ((f & preferred) == preferred) return int(i);
    if (fallback < 0) fallback = int(i);
  }
  return fallback;
}

void Context::submit_and_wait(VkCommandBuffer cmd) {
  std::lock_guard<std::mutex> lock(queue_mutex_);
  VkSubmitInfo si{VK_STRUCTURE_TYPE_SUBMIT_INFO};
  si.commandBufferCount = 1;
  si.pCommandBuffers = &cmd;
  check(vkResetFences(device_, 1, &fence_), "vkResetFences");
  check(vkQueueSubmit(queue_, 1, &si, fence_), "vkQueueSubmit");
  check(vkWaitForFences(device_, 1, &fence_, VK_TRUE, UINT64_MAX), "vkWaitForFences");
  if (open_batches_ == 0) run_deferred();
}

void Context::defer(std::function<void()> destroy) {
  if (open_batches_ == 0) {
    destroy();
    return;
  }
  deferred_.push_back(std::move(destroy));
}

void Context::run_deferred() {
  auto list = std::move(deferred_);
  deferred_.clear();
  for (auto& f : list) f();
}

}  // namespace hierslam::vk
