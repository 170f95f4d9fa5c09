#pragma once
// The Vulkan MapOptimizer: a mapping step's iterations without leaving the device. The views
// are uploaded once; each iteration records the forward stages, the mapping loss and its
// gradient (mapping_loss.h), the backward stages and the five Adam updates, and reads back
// only counters (the forward's key count) and the loss. Prunes compact the map and the
// moments on the device (compaction.h); finish() downloads the map once.
#include <memory>

#include <hierslam/rasterizer.h>

#include "raster/vulkan/backward_pass.h"
#include "raster/vulkan/forward_pass.h"

namespace hierslam::vk {

/// An optimizer of `map` (synced to `device_map` here) that uses the rasterizer's passes and
/// resident map; all of them must outlive it.
std::unique_ptr<MapOptimizer> make_device_map_optimizer(std::shared_ptr<Context> ctx,
                                                        std::shared_ptr<DeviceMap> device_map,
                                                        ForwardPass& forward, BackwardPass& backward,
                                                        const GaussianMap& map,
                                                        const RasterSettings& settings,
                                                        const MapLossWeights& loss,
                                                        const MapAdamSettings& adam);

}  // namespace hierslam::vk
