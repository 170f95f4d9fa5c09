#pragma once
// What the device loops (device_map_optimizer.h, device_pose_objective.h) borrow from the
// Vulkan rasterizer: its context, its resident map and its forward and backward passes.
#include <memory>

#include "raster/vulkan/backward_pass.h"
#include "raster/vulkan/forward_pass.h"

namespace hierslam::vk {

struct RasterizerParts {
  std::shared_ptr<Context> ctx;
  std::shared_ptr<DeviceMap> map;
  ForwardPass& forward;
  BackwardPass& backward;
};

}  // namespace hierslam::vk
