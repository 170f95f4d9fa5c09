// Loads the Vulkan loader with dlopen (see vk_api.h for why it is not linked).
#include "raster/vulkan/vk_api.h"

#include <dlfcn.h>

#include <mutex>

#include <hierslam/error.h>

namespace hierslam::vk {

#define HS_VK_DEFINE(name) PFN_##name name = nullptr;
HS_VK_GLOBAL_FUNCTIONS(HS_VK_DEFINE)
HS_VK_INSTANCE_FUNCTIONS(HS_VK_DEFINE)
#undef HS_VK_DEFINE

namespace {
PFN_vkGetInstanceProcAddr get_instance_proc = nullptr;
}

bool load_loader(std::string* why) {
  static std::once_flag once;
  static bool ok = false;
  static std::string error;
  std::call_once(once, [] {
    void* lib = dlopen("libvulkan.so.1", RTLD_NOW | RTLD_LOCAL);
    if (!lib) lib = dlopen("libvulkan.so", RTLD_NOW | RTLD_LOCAL);
    if (!lib) {
      const char* e = dlerror();
      error = std::string("no Vulkan loader (libvulkan.so.1 could not be opened: ") +
              (e ? e : "unknown reason") + "; install libvulkan1 and a driver, e.g. mesa-vulkan-drivers)";
      return;
    }
    get_instance_proc = reinterpret_cast<PFN_vkGetInstanceProcAddr>(dlsym(lib, "vkGetInstanceProcAddr"));
    if (!get_instance_proc) {
      error = "the Vulkan loader has no vkGetInstanceProcAddr";
      return;
    }
#define HS_VK_LOAD_GLOBAL(name) name = reinterpret_cast<PFN_##name>(get_instance_proc(nullptr, #name));
    HS_VK_GLOBAL_FUNCTIONS(HS_VK_LOAD_GLOBAL)
#undef HS_VK_LOAD_GLOBAL
    if (!vkCreateInstance) {
      error = "the Vulkan loader does not provide vkCreateInstance";
      return;
    }
    ok = true;
  });
  if (!ok && why) *why = error;
  return ok;
}

void load_instance_functions(VkInstance instance) {
#define HS_VK_LOAD(name)                                                         \
  name = reinterpret_cast<PFN_##name>(get_instance_proc(instance, #name));       \
  if (!name) throw Error("vulkan: the loader does not provide " #name " (Vulkan 1.1 is required)");
  HS_VK_INSTANCE_FUNCTIONS(HS_VK_LOAD)
#undef HS_VK_LOAD
}

const char* result_name(VkResult r) {
  switch (r) {
#define HS_CASE(x) case x: return #x;
    HS_CASE(VK_SUCCESS)
    HS_CASE(VK_NOT_READY)
    HS_CASE(VK_TIMEOUT)
    HS_CASE(VK_INCOMPLETE)
    HS_CASE(VK_ERROR_OUT_OF_HOST_MEMORY)
    HS_CASE(VK_ERROR_OUT_OF_DEVICE_MEMORY)
    HS_CASE(VK_ERROR_INITIALIZATION_FAILED)
    HS_CASE(VK_ERROR_DEVICE_LOST)
    HS_CASE(VK_ERROR_MEMORY_MAP_FAILED)
    HS_CASE(VK_ERROR_LAYER_NOT_PRESENT)
    HS_CASE(VK_ERROR_EXTENSION_NOT_PRESENT)
    HS_CASE(VK_ERROR_FEATURE_NOT_PRESENT)
    HS_CASE(VK_ERROR_INCOMPATIBLE_DRIVER)
    HS_CASE(VK_ERROR_TOO_MANY_OBJECTS)
    HS_CASE(VK_ERROR_FORMAT_NOT_SUPPORTED)
    HS_CASE(VK_ERROR_FRAGMENTED_POOL)
    HS_CASE(VK_ERROR_OUT_OF_POOL_MEMORY)
#undef HS_CASE
    default: return "VkResult error";
  }
}

void check(VkResult r, const char* what) {
  if (r == VK_SUCCESS) return;
  throw Error(std::string("vulkan: ") + what + " failed: " + result_name(r) + " (" +
              std::to_string(int(r)) + ")");
}

}  // namespace hierslam::vk
