#pragma once
// The Vulkan MapOptimizer: a mapping step's iterations without leaving the device. The views
// are uploaded once; each iteration records the forward stages, the mapping loss and its
// gradient (mapping_loss.h), the backward stages and the five Adam updates, and reads back
// only counters (the forward's key count) and the loss. Prunes compact the map and the
// moments on the device (compaction.h); finish() downloads the map once.
#include <memory>

#include <hierslam/rasterizer.h>

#include "raster/vulkan/device_loop.h"

namespace hierslam::vk {

/// An optimizer of `map` (synced to the rasterizer's resident map here); the rasterizer's
/// parts must outlive it.
std::unique_ptr<MapOptimizer> make_device_map_optimizer(const RasterizerParts& parts, const GaussianMap& map,
                                                        const RasterSettings& settings,
                                                        const MapLossWeights& loss,
                                                        const MapAdamSettings& adam);

}  // namespace hierslam::vk
