#pragma once
// The Vulkan map optimizer: a mapping step's iterations without leaving the device. The views
// are uploaded once; each iteration records the forward stages, the mapping loss and its
// gradient (mapping_loss.h), the semantic term's tree form when there is one (semantic_loss.h),
// the backward stages and the five Adam updates, and reads back only counters (the forward's
// key count) and the loss. Prunes compact the map and the moments on the device
// (compaction.h); finish() downloads the map once.
#include <memory>

#include "raster/vulkan/device_loop.h"
#include "train/map_optimizer.h"

namespace hierslam::vk {

/// An optimizer of `map` (synced to the rasterizer's resident map here, which it holds until
/// finish()); the rasterizer's parts must outlive it.
std::unique_ptr<train::MapOptimizer> make_device_map_optimizer(const RasterizerParts& parts, const GaussianMap& map,
                                                               const train::MapOptimizerSetup& setup);

}  // namespace hierslam::vk
