#pragma once
// What the device loops (src/train/vulkan/: the map optimizer and the pose objective) borrow
// from the Vulkan rasterizer: its context, its resident map and its forward and backward
// passes, and the lease on the resident map they hold while they run.
#include <memory>
#include <optional>
#include <string>

#include <hierslam/rasterizer.h>

#include "raster/vulkan/backward_pass.h"
#include "raster/vulkan/forward_pass.h"

namespace hierslam::vk {

/// Who holds the rasterizer's resident map ("" = nobody). A device loop overwrites the
/// resident map (its own copy of the map, ahead of the host's), so while one holds it the
/// rasterizer refuses forward, backward and pose_jacobian, and a second loop cannot start.
class ResidentMapLease {
 public:
  /// Takes the map for `holder` ("a device map optimizer"); throws when someone holds it.
  ResidentMapLease(std::shared_ptr<std::string> holder_slot, const std::string& holder);
  ~ResidentMapLease() { release(); }
  ResidentMapLease(const ResidentMapLease&) = delete;
  ResidentMapLease& operator=(const ResidentMapLease&) = delete;
  /// Gives the map back (once; the destructor calls it too).
  void release();

 private:
  std::shared_ptr<std::string> slot_;
};

struct RasterizerParts {
  std::shared_ptr<Context> ctx;
  std::shared_ptr<DeviceMap> map;
  ForwardPass& forward;
  BackwardPass& backward;
  /// The resident map's holder slot, for a ResidentMapLease.
  std::shared_ptr<std::string> map_holder;
};

/// The parts of `rasterizer` when it is the Vulkan backend, else nothing (the other backends
/// have no device loops).
std::optional<RasterizerParts> device_loop_parts(Rasterizer& rasterizer);

}  // namespace hierslam::vk
