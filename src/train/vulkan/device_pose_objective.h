#pragma once
// The Vulkan PoseObjective: a tracking iteration without images crossing over. The frame is
// uploaded once; each evaluation runs the forward stages (images kept on the device), the
// tracking loss (shaders/tracking_loss.comp, summed by mapping_loss_reduce.comp) and, when a
// gradient is asked for, the backward stages on the loss's gradient buffers, then reads back
// the loss, the two pixel counts and dL/dxi.
#include <memory>

#include <hierslam/tracking.h>

#include "raster/vulkan/device_loop.h"
#include "train/pose_objective.h"

namespace hierslam::vk {

/// An objective of `map` (synced to the rasterizer's resident map here, which it holds while
/// it lives) against the frame, with the config's weights and silhouette threshold; the
/// rasterizer's parts and the images must outlive it.
std::unique_ptr<train::PoseObjective> make_device_pose_objective(const RasterizerParts& parts, const GaussianMap& map,
                                                                 const ImageF& color, const ImageF& depth,
                                                                 const Intrinsics& intrinsics,
                                                                 const TrackingConfig& config);

}  // namespace hierslam::vk
