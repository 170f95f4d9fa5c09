// Backend selection by name, and the Vulkan factory of builds without the Vulkan backend.
#include <hierslam/error.h>
#include <hierslam/rasterizer.h>

#include "raster/vulkan_device.h"

namespace hierslam {

#if !defined(HIERSLAM_WITH_VULKAN)
void open_vulkan_device(const std::string& selector) { make_vulkan_rasterizer(selector); }

std::unique_ptr<Rasterizer> make_vulkan_rasterizer(const std::string&) {
  throw Error("this build has no Vulkan backend (configured with HIERSLAM_WITH_VULKAN=OFF: it needs "
              "the Vulkan headers from libvulkan-dev and glslangValidator from glslang-tools)");
}
#endif

namespace {

std::string auto_fallback_note(const Error& e) {
  return std::string("backend auto: using the CPU backend because the Vulkan backend is unavailable: ") + e.what();
}

}  // namespace

std::string resolve_backend(const std::string& backend, std::string* note) {
  if (note) note->clear();
  if (backend != "auto") return backend;
  try {
    open_vulkan_device("");
    return "vulkan";
  } catch (const Error& e) {
    if (note) *note = auto_fallback_note(e);
    return "cpu";
  }
}

std::unique_ptr<Rasterizer> make_rasterizer(const std::string& backend, std::string* note) {
  if (note) note->clear();
  if (backend == "cpu") return make_cpu_rasterizer();
  if (backend == "vulkan") return make_vulkan_rasterizer("");
  if (backend.rfind("vulkan:", 0) == 0) return make_vulkan_rasterizer(backend.substr(7));
  if (backend == "auto") {
    try {
      return make_vulkan_rasterizer("");
    } catch (const Error& e) {
      if (note) *note = auto_fallback_note(e);
      return make_cpu_rasterizer();
    }
  }
  throw Error("unknown rasterizer backend '" + backend + "' (available: cpu, vulkan, vulkan:<device>, auto)");
}

}  // namespace hierslam
