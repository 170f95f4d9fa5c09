// The choice between the device and the host map optimizer.
#include "train/map_optimizer.h"

#include "train/host_loops.h"
#if defined(HIERSLAM_WITH_VULKAN)
#include "raster/vulkan/device_loop.h"
#include "train/vulkan/device_map_optimizer.h"
#endif

namespace hierslam::train {

std::unique_ptr<MapOptimizer> make_map_optimizer(GaussianMap& map, Rasterizer& rasterizer,
                                                 const MapOptimizerSetup& setup) {
#if defined(HIERSLAM_WITH_VULKAN)
  if (!host_loops_forced())
    if (const auto parts = vk::device_loop_parts(rasterizer)) return vk::make_device_map_optimizer(*parts, map, setup);
#endif
  return make_host_map_optimizer(map, rasterizer, setup);
}

}  // namespace hierslam::train
