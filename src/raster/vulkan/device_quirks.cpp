#include "raster/vulkan/device_quirks.h"

#include <limits>

#include "core/environment.h"

namespace hierslam::vk::quirks {

// Read at every pass, not once: the tests change it between renders.
uint32_t forced_keys_per_pass() {
  const long n = env::positive_integer("HIERSLAM_VULKAN_PASS_KEYS");
  return n > long(std::numeric_limits<uint32_t>::max()) ? std::numeric_limits<uint32_t>::max() : uint32_t(n);
}

}  // namespace hierslam::vk::quirks
