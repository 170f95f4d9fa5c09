// Lookup of the embedded SPIR-V (the table itself is generated: shaders_embedded.cpp).
#include "raster/vulkan/shaders.h"

#include <hierslam/error.h>

namespace hierslam::vk {

const SpirvBlob& find_spirv(const std::string& name) {
  for (const SpirvBlob& b : all_spirv())
    if (name == b.name) return b;
  std::string names;
  for (const SpirvBlob& b : all_spirv()) names += std::string(names.empty() ? "" : ", ") + b.name;
  throw Error("vulkan: no embedded shader '" + name + "' (embedded: " + names + ")");
}

}  // namespace hierslam::vk
